//! Writing the library as arrays (one row per frame, all clips concatenated) with its index, splits,
//! normalisation statistics and the summary table.
//!
//! Layout (read by `training/`): `poses.npy` f32 [F, 25, 6] local 6D rotations of the network joints
//! (`body::NET_JOINTS`; the root's is its world rotation), `root.npy` f32 [F, 4] root x, y, z and heading
//! about +Y, `joints.npy` f32 [F, 25, 3] world joint positions, `labels.npy` u8 [F] action index
//! (`actions` in `skeleton.json`), `contacts.npy` u8 [F, 2] left/right foot, `clip.npy` i32 [F] clip
//! index into `clips.json`, `split.npy` u8 [F] 0 train / 1 val / 2 test.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Serialize;
use serde_json::json;

use super::library::{Entry, EntryReport, Failure};
use super::npy;
use super::sources::Split;
use crate::body::{JOINT_NAMES, NET_JOINTS, Skeleton, rot6d};
use crate::motion::clip::{Action, FPS};

#[derive(Serialize)]
struct ClipRecord<'a> {
    index: usize,
    name: &'a str,
    split: &'static str,
    start: usize,
    frames: usize,
    meta: &'a crate::motion::clip::ClipMeta,
    report: &'a EntryReport,
}

/// Feature vector the statistics describe: the 25 joints' 6D rotations then root height.
pub const FEATURE_DIM: usize = NET_JOINTS.len() * 6 + 1;

fn split_index(s: Split) -> u8 {
    match s {
        Split::Train => 0,
        Split::Val => 1,
        Split::Test => 2,
    }
}

/// Minutes per (source dataset, action, real/derived), and the table as Markdown.
pub fn minutes_table(entries: &[Entry]) -> (BTreeMap<String, BTreeMap<String, [f32; 2]>>, String) {
    let mut table: BTreeMap<String, BTreeMap<String, [f32; 2]>> = BTreeMap::new();
    for e in entries {
        let row = table.entry(e.clip.meta.dataset.clone()).or_default();
        for l in &e.clip.labels {
            row.entry(l.name().to_string()).or_default()[e.clip.is_derived() as usize] += 1.0 / FPS / 60.0;
        }
    }
    let mut md = String::from("| action |");
    let datasets: Vec<&String> = table.keys().collect();
    for d in &datasets {
        md.push_str(&format!(" {d} real | {d} derived |"));
    }
    md.push_str(" total real | total derived |\n|---|");
    md.push_str(&"---:|".repeat(datasets.len() * 2 + 2));
    md.push('\n');
    for a in Action::ALL {
        md.push_str(&format!("| {} |", a.name()));
        let mut total = [0.0; 2];
        for d in &datasets {
            let m = table[*d].get(a.name()).copied().unwrap_or_default();
            md.push_str(&format!(" {:.2} | {:.2} |", m[0], m[1]));
            total[0] += m[0];
            total[1] += m[1];
        }
        md.push_str(&format!(" {:.2} | {:.2} |\n", total[0], total[1]));
    }
    (table, md)
}

/// Writes the arrays, `clips.json`, `skeleton.json`, `stats.json`; returns the frame count.
pub fn write_motion(dir: &Path, skel: &Skeleton, entries: &[Entry]) -> std::io::Result<usize> {
    let frames: usize = entries.iter().map(|e| e.clip.frame_count()).sum();
    let mut poses = Vec::with_capacity(frames * NET_JOINTS.len() * 6);
    let mut root = Vec::with_capacity(frames * 4);
    let mut joints = Vec::with_capacity(frames * NET_JOINTS.len() * 3);
    let (mut labels, mut contacts, mut clip_ids, mut splits) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut records = Vec::new();
    for (i, e) in entries.iter().enumerate() {
        records.push(ClipRecord {
            index: i,
            name: &e.clip.name,
            split: e.split.name(),
            start: labels.len(),
            frames: e.clip.frame_count(),
            meta: &e.clip.meta,
            report: &e.report,
        });
        for (t, pose) in e.clip.poses.iter().enumerate() {
            let positions = skel.joint_positions(pose);
            for &j in &NET_JOINTS {
                poses.extend_from_slice(&rot6d::from_quat(pose.rotations[j]));
                joints.extend_from_slice(&positions[j].to_array());
            }
            root.extend_from_slice(&[pose.root.x, pose.root.y, pose.root.z, pose.heading()]);
            labels.push(e.clip.labels[t].index() as u8);
            contacts.extend(e.clip.contacts[t].map(u8::from));
            clip_ids.push(i as i32);
            splits.push(split_index(e.split));
        }
    }
    let n = NET_JOINTS.len();
    npy::write(&dir.join("poses.npy"), &poses, &[frames, n, 6])?;
    npy::write(&dir.join("root.npy"), &root, &[frames, 4])?;
    npy::write(&dir.join("joints.npy"), &joints, &[frames, n, 3])?;
    npy::write(&dir.join("labels.npy"), &labels, &[frames])?;
    npy::write(&dir.join("contacts.npy"), &contacts, &[frames, 2])?;
    npy::write(&dir.join("clip.npy"), &clip_ids, &[frames])?;
    npy::write(&dir.join("split.npy"), &splits, &[frames])?;
    write_json(&dir.join("clips.json"), &records)?;

    let skeleton = json!({
        "joints": JOINT_NAMES,
        "parents": skel.parents,
        "offsets": skel.offsets.iter().map(|o| o.to_array()).collect::<Vec<_>>(),
        "net_joints": NET_JOINTS,
        "net_joint_names": NET_JOINTS.map(|j| JOINT_NAMES[j]),
        "actions": Action::ALL.map(|a| a.name()),
        "fps": FPS,
        "rotation": "6D: the first two columns of the local rotation matrix, column-major [c0x, c0y, c0z, c1x, c1y, c1z]",
        "frame": "Y up, metres, the body faces +Z at heading 0; heading = atan2(x, z) of the Hips' +Z axis",
    });
    write_json(&dir.join("skeleton.json"), &skeleton)?;

    // Normalisation statistics from the training split only.
    let mut sum = vec![0f64; FEATURE_DIM];
    let mut sq = vec![0f64; FEATURE_DIM];
    let mut count = 0f64;
    for t in 0..frames {
        if splits[t] != 0 {
            continue;
        }
        let row = &poses[t * n * 6..(t + 1) * n * 6];
        for (k, v) in row.iter().chain(std::iter::once(&root[t * 4 + 1])).enumerate() {
            sum[k] += *v as f64;
            sq[k] += (*v as f64) * (*v as f64);
        }
        count += 1.0;
    }
    let count = count.max(1.0);
    let mean: Vec<f64> = sum.iter().map(|s| s / count).collect();
    let std: Vec<f64> = sq.iter().zip(&mean).map(|(q, m)| (q / count - m * m).max(0.0).sqrt().max(1e-4)).collect();
    let stats = json!({
        "feature": "poses.npy row flattened (25 x 6) then root height (root.npy[:, 1])",
        "dim": FEATURE_DIM,
        "frames": count,
        "mean": mean,
        "std": std,
    });
    write_json(&dir.join("stats.json"), &stats)?;
    Ok(frames)
}

pub fn write_json<T: Serialize + ?Sized>(path: &Path, value: &T) -> std::io::Result<()> {
    let text = serde_json::to_string_pretty(value).map_err(std::io::Error::other)?;
    crate::atomic::write(path, text)
}

/// Mean of a field over the reports of one kind.
fn mean(values: impl Iterator<Item = f32>) -> f32 {
    let (s, n) = values.fold((0.0, 0), |(s, n), v| (s + v, n + 1));
    if n > 0 { s / n as f32 } else { 0.0 }
}

/// The summary: minutes per action, retarget and derivation quality, failures.
pub fn summary(entries: &[Entry], failures: &[Failure], seconds: f32) -> (serde_json::Value, String) {
    let (minutes, table) = minutes_table(entries);
    let retargets: Vec<_> = entries
        .iter()
        .filter_map(|e| match &e.report {
            EntryReport::Retargeted(r) => Some((e.clip.meta.dataset.as_str(), r)),
            _ => None,
        })
        .collect();
    let mut skating = BTreeMap::new();
    for dataset in retargets.iter().map(|(d, _)| *d).collect::<std::collections::BTreeSet<_>>() {
        let of = || retargets.iter().filter(move |(d, _)| *d == dataset).map(|(_, r)| *r);
        skating.insert(
            dataset.to_string(),
            json!({
                "clips": of().count(),
                "source_cm_per_frame": mean(of().map(|r| r.skate_source)),
                "solved_cm_per_frame": mean(of().map(|r| r.skate_solved)),
                "final_cm_per_frame": mean(of().map(|r| r.skate_final)),
            }),
        );
    }
    let mut derived = BTreeMap::<String, Vec<(f32, f32, f32)>>::new();
    for e in entries {
        if let EntryReport::Derived { penetration_fraction, max_penetration, skate, .. } = &e.report {
            let kind = if e.clip.name.contains("_sit") {
                "sit"
            } else if e.clip.name.ends_with("_reversed") {
                "get_up"
            } else {
                "lie"
            };
            derived.entry(kind.into()).or_default().push((*penetration_fraction, *max_penetration, *skate));
        }
    }
    let derived_json: BTreeMap<String, serde_json::Value> = derived
        .iter()
        .map(|(k, v)| {
            (
                k.clone(),
                json!({
                    "clips": v.len(),
                    "mean_penetrating_point_fraction": mean(v.iter().map(|x| x.0)),
                    "max_penetration_m": v.iter().map(|x| x.1).fold(0.0, f32::max),
                    "skate_cm_per_frame": mean(v.iter().map(|x| x.2)),
                }),
            )
        })
        .collect();
    let split_frames: BTreeMap<&str, usize> = Split::ALL
        .iter()
        .map(|s| (s.name(), entries.iter().filter(|e| e.split == *s).map(|e| e.clip.frame_count()).sum()))
        .collect();
    let value = json!({
        "clips": entries.len(),
        "real_clips": entries.iter().filter(|e| !e.clip.is_derived()).count(),
        "derived_clips": entries.iter().filter(|e| e.clip.is_derived()).count(),
        "frames_per_split": split_frames,
        "minutes": minutes,
        "foot_skating_retarget": skating,
        "derived": derived_json,
        "failures": failures,
        "build_seconds": seconds,
    });
    let mut md = format!(
        "# scenewalk dataset\n\n{} clips ({} real, {} derived), frames per split {:?}, built in {:.1} s.\n\n## Minutes per action\n\n{}\n",
        entries.len(),
        value["real_clips"],
        value["derived_clips"],
        split_frames,
        seconds,
        table
    );
    md.push_str("## Foot skating (cm per frame at 30 fps, feet within 5 cm of the floor)\n\n| source | clips | source | solved | final |\n|---|---:|---:|---:|---:|\n");
    for (d, s) in &skating {
        md.push_str(&format!(
            "| {d} | {} | {:.3} | {:.3} | {:.3} |\n",
            s["clips"],
            s["source_cm_per_frame"].as_f64().unwrap_or(0.0),
            s["solved_cm_per_frame"].as_f64().unwrap_or(0.0),
            s["final_cm_per_frame"].as_f64().unwrap_or(0.0)
        ));
    }
    md.push_str("\n## Derived clips\n\n| kind | clips | body points inside the support (mean fraction) | deepest (m) | skating (cm/frame) |\n|---|---:|---:|---:|---:|\n");
    for (k, v) in &derived_json {
        md.push_str(&format!(
            "| {k} | {} | {:.4} | {:.3} | {:.3} |\n",
            v["clips"],
            v["mean_penetrating_point_fraction"].as_f64().unwrap_or(0.0),
            v["max_penetration_m"].as_f64().unwrap_or(0.0),
            v["skate_cm_per_frame"].as_f64().unwrap_or(0.0)
        ));
    }
    if !failures.is_empty() {
        md.push_str("\n## Files not used\n\n");
        for f in failures {
            md.push_str(&format!("- {}: {}\n", f.file, f.error));
        }
    }
    (value, md)
}
