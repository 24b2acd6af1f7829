//! The database file (`models/matching.bin`), little-endian, column by column so it compresses well
//! on the wire:
//!
//! ```text
//! b"SWMATCH1"  u32 header length  header JSON {fps, joints, actions, frames, clips}
//! f32 [F][3] root position   f32 [F] facing   u8 [F] action index   u8 [F] contact bits (1 left, 2 right)
//! i16 [F][4] root rotation (x, y, z, w) / 32767
//! i16 [F][24][3] other joints' rotations (x, y, z) / 32767, w >= 0 implied
//! ```
//!
//! 170 bytes per frame. Features are not stored: [`MatchingDb::from_parts`] recomputes them on load,
//! so the file cannot disagree with the code that searches it. Reading checks every count and index,
//! so a damaged or foreign file is an error that says what is wrong, never a panic.

use glam::{Quat, Vec3};
use serde::{Deserialize, Serialize};

use super::{DbClip, MatchingDb, features};
use crate::body::{JOINT_NAMES, NET_JOINTS, Skeleton};
use crate::motion::clip::{Action, FPS};

const MAGIC: &[u8; 8] = b"SWMATCH1";
const Q: f32 = 32767.0;

#[derive(Debug, thiserror::Error)]
pub enum DbError {
    #[error("{0}: not a scenewalk motion-matching database (no SWMATCH1 header)")]
    NotADatabase(String),
    #[error("{file}: {what}")]
    Damaged { file: String, what: String },
    #[error("could not read {file}: {source}")]
    Io { file: String, source: std::io::Error },
}

#[derive(Serialize, Deserialize)]
struct Header {
    fps: f32,
    joints: Vec<String>,
    actions: Vec<String>,
    frames: usize,
    clips: Vec<DbClip>,
}

fn joint_names() -> Vec<String> {
    NET_JOINTS.iter().map(|&j| JOINT_NAMES[j].to_string()).collect()
}

fn q16(x: f32) -> [u8; 2] {
    ((x.clamp(-1.0, 1.0) * Q).round() as i16).to_le_bytes()
}

impl MatchingDb {
    /// The database as file bytes.
    pub fn to_bytes(&self) -> Vec<u8> {
        let header = Header {
            fps: FPS,
            joints: joint_names(),
            actions: Action::ALL.iter().map(|a| a.name().to_string()).collect(),
            frames: self.len(),
            clips: self.clips.clone(),
        };
        let json = serde_json::to_vec(&header).unwrap_or_default();
        let n = self.len();
        let mut out = Vec::with_capacity(16 + json.len() + n * 170);
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&(json.len() as u32).to_le_bytes());
        out.extend_from_slice(&json);
        for r in &self.root {
            for c in r.to_array() {
                out.extend_from_slice(&c.to_le_bytes());
            }
        }
        for f in &self.facing {
            out.extend_from_slice(&f.to_le_bytes());
        }
        out.extend(self.labels.iter().map(|a| a.index() as u8));
        out.extend(self.contacts.iter().map(|c| c[0] as u8 | (c[1] as u8) << 1));
        let joints = NET_JOINTS.len();
        for t in 0..n {
            for c in self.rotations[t * joints].normalize().to_array() {
                out.extend_from_slice(&q16(c));
            }
        }
        for t in 0..n {
            for k in 1..joints {
                let q = self.rotations[t * joints + k].normalize();
                let q = if q.w < 0.0 { -q } else { q };
                for c in [q.x, q.y, q.z] {
                    out.extend_from_slice(&q16(c));
                }
            }
        }
        out
    }

    /// Reads a database written by [`MatchingDb::to_bytes`]; `file` names it in errors.
    pub fn from_bytes(skel: &Skeleton, bytes: &[u8], file: &str) -> Result<MatchingDb, DbError> {
        let damaged = |what: String| DbError::Damaged { file: file.to_string(), what };
        if bytes.len() < 12 || &bytes[..8] != MAGIC {
            return Err(DbError::NotADatabase(file.to_string()));
        }
        let len = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize;
        let json = bytes.get(12..12usize.saturating_add(len)).ok_or_else(|| damaged("header cut short".into()))?;
        let header: Header =
            serde_json::from_slice(json).map_err(|e| damaged(format!("header is not valid JSON: {e}")))?;
        if header.joints != joint_names() {
            return Err(damaged(format!("joints {:?} are not the canonical network joints", header.joints)));
        }
        let actions: Vec<Action> = header
            .actions
            .iter()
            .map(|a| Action::from_name(a).ok_or_else(|| damaged(format!("unknown action `{a}`"))))
            .collect::<Result<_, _>>()?;
        let n = header.frames;
        let mut next = 0;
        for c in &header.clips {
            if c.start != next || c.frames == 0 {
                return Err(damaged(format!("clip `{}` does not start where the previous one ends", c.name)));
            }
            next = c.start.saturating_add(c.frames);
        }
        if next != n {
            return Err(damaged(format!("clips cover {next} frames, the header says {n}")));
        }
        let joints = NET_JOINTS.len();
        let body = &bytes[12 + len..];
        let need = n.checked_mul(12 + 4 + 1 + 1 + 8 + (joints - 1) * 6);
        if need != Some(body.len()) {
            return Err(damaged(format!("{} bytes of frames for {n} frames", body.len())));
        }
        let mut at = 0;
        let mut take = |k: usize| {
            let s = &body[at..at + k];
            at += k;
            s
        };
        let f32s = |s: &[u8]| -> Vec<f32> {
            s.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect()
        };
        let i16s =
            |s: &[u8]| -> Vec<f32> { s.chunks_exact(2).map(|c| i16::from_le_bytes([c[0], c[1]]) as f32 / Q).collect() };
        let root: Vec<Vec3> = f32s(take(n * 12)).chunks_exact(3).map(|c| Vec3::new(c[0], c[1], c[2])).collect();
        let facing = f32s(take(n * 4));
        if root.iter().any(|r| !r.is_finite()) || facing.iter().any(|f| !f.is_finite()) {
            return Err(damaged("a root position or facing is not finite".into()));
        }
        let labels = take(n)
            .iter()
            .map(|&i| actions.get(i as usize).copied().ok_or_else(|| damaged(format!("action index {i} out of range"))))
            .collect::<Result<Vec<_>, _>>()?;
        let contacts: Vec<[bool; 2]> = take(n).iter().map(|&b| [b & 1 != 0, b & 2 != 0]).collect();
        let roots = i16s(take(n * 8));
        let rest = i16s(take(n * (joints - 1) * 6));
        let mut rotations = Vec::with_capacity(n * joints);
        for t in 0..n {
            let r = &roots[t * 4..t * 4 + 4];
            rotations.push(Quat::from_xyzw(r[0], r[1], r[2], r[3]).normalize());
            for k in 0..joints - 1 {
                let c = &rest[(t * (joints - 1) + k) * 3..][..3];
                let w = (1.0 - c[0] * c[0] - c[1] * c[1] - c[2] * c[2]).max(0.0).sqrt();
                rotations.push(Quat::from_xyzw(c[0], c[1], c[2], w).normalize());
            }
        }
        if rotations.iter().any(|q| !q.is_finite()) {
            return Err(damaged("a rotation is not finite".into()));
        }
        Ok(MatchingDb::from_parts(skel, header.clips, root, facing, rotations, labels, contacts))
    }

    /// Reads the database file at `path`.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn load(skel: &Skeleton, path: &std::path::Path) -> Result<MatchingDb, DbError> {
        let file = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|source| DbError::Io { file: file.clone(), source })?;
        MatchingDb::from_bytes(skel, &bytes, &file)
    }

    pub(super) fn from_parts(
        skel: &Skeleton,
        clips: Vec<DbClip>,
        root: Vec<Vec3>,
        facing: Vec<f32>,
        rotations: Vec<Quat>,
        labels: Vec<Action>,
        contacts: Vec<[bool; 2]>,
    ) -> MatchingDb {
        let clip_of = clips.iter().enumerate().flat_map(|(i, c)| std::iter::repeat_n(i as u32, c.frames)).collect();
        let mut db = MatchingDb {
            clips,
            root,
            facing,
            rotations,
            labels,
            contacts,
            clip_of,
            features: features::Table::default(),
            ankle_heights: Vec::new(),
        };
        let ankles = features::ankle_track(skel, &db);
        db.features = features::Table::build(&db, &ankles);
        db.ankle_heights = ankles.iter().map(|a| [a[0].y, a[1].y]).collect();
        db
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::Pose;
    use crate::motion::clip::{Clip, ClipMeta};

    /// A clip of `n` frames gliding along +Z with a bent left knee, standing at its end.
    fn clip(n: usize, name: &str) -> Clip {
        let skel = Skeleton::canonical();
        let poses: Vec<Pose> = (0..n)
            .map(|t| {
                let mut p = Pose::rest(skel);
                p.root.z += t as f32 * 0.04;
                p.rotations[crate::body::Joint::LeftLeg as usize] = Quat::from_rotation_x(0.3 + 0.01 * t as f32);
                p.rotations[0] = Quat::from_rotation_y(2.9);
                p
            })
            .collect();
        let mut labels = vec![Action::Walk; n];
        labels[n - 1] = Action::Stand;
        let meta = ClipMeta::made_up("normal");
        Clip { name: name.into(), meta, poses, labels, contacts: vec![[true, false]; n] }
    }

    fn db() -> MatchingDb {
        let (a, b) = (clip(40, "a"), clip(35, "b"));
        MatchingDb::from_clips(Skeleton::canonical(), &[&a, &b])
    }

    #[test]
    fn a_database_reads_back_as_it_was_written_within_the_quantisation() {
        let db = db();
        let bytes = db.to_bytes();
        assert_eq!(bytes.len() - 12 - u32::from_le_bytes(bytes[8..12].try_into().unwrap()) as usize, db.len() * 170);
        let back = MatchingDb::from_bytes(Skeleton::canonical(), &bytes, "t").unwrap();
        assert_eq!(back.clips, db.clips);
        assert_eq!(back.labels, db.labels);
        assert_eq!(back.contacts, db.contacts);
        for t in 0..db.len() {
            assert_eq!((back.root[t], back.facing[t]), (db.root[t], db.facing[t]));
            let (p, q) = (db.pose(t), back.pose(t));
            for (a, b) in p.rotations.iter().zip(&q.rotations) {
                assert!(a.angle_between(*b) < 0.01, "frame {t}: {a} vs {b}");
            }
        }
    }

    #[test]
    fn damaged_files_are_errors_that_say_what_is_wrong() {
        let skel = Skeleton::canonical();
        let bytes = db().to_bytes();
        let err = |b: &[u8]| MatchingDb::from_bytes(skel, b, "m.bin").unwrap_err().to_string();
        assert!(err(b"PK\x03\x04 not it").contains("not a scenewalk motion-matching database"));
        assert!(err(&bytes[..bytes.len() - 7]).contains("bytes of frames"));
        assert!(err(&bytes[..20]).contains("header cut short"));
        let mut bad_label = bytes.clone();
        let labels_at = bytes.len() - db().len() * (1 + 8 + 24 * 6) - 1;
        bad_label[labels_at] = 200;
        assert!(err(&bad_label).contains("action index 200"), "{}", err(&bad_label));
        let mut shifted = bytes.clone();
        let header_len = u32::from_le_bytes(bytes[8..12].try_into().unwrap()) as usize;
        let header =
            String::from_utf8(bytes[12..12 + header_len].to_vec()).unwrap().replace("\"start\":40", "\"start\":41");
        shifted.splice(12..12 + header_len, header.bytes());
        assert!(err(&shifted).contains("does not start where the previous one ends"), "{}", err(&shifted));
    }

    #[test]
    fn a_frame_is_its_own_nearest_match() {
        let db = db();
        let all = super::super::search::Candidates::new(&db, &Action::ALL, |_| true);
        for t in [0, 3, 10, 41, 50] {
            let q: [f32; super::super::FEATURE_DIM] = db.features(t).try_into().unwrap();
            let (best, cost) = all.nearest(&db, &q).unwrap();
            assert!(cost < 1e-9, "frame {t}: best {best} at {cost}");
        }
    }
}
