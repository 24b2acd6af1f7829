//! Scene-interaction samples for the Place Refiner and the Neural Mapper: procedural rooms populated
//! with library poses placed without penetration, and walking trajectories between them fitted to
//! planned routes, each with its scene context.
//!
//! - **Placements**: for every seat, lying surface and piece of furniture of a room, random points
//!   of the surface (or floor cells in front of the object) x 8 headings (on a seat with a backrest,
//!   its front: people sit facing it, not every way the seat fits) with a random pose of the action,
//!   all scored in one `pose_scoring` batch; kept when under 1% of the body points are inside
//!   geometry, none deeper than 3 cm, and the action's contact parts touch (pelvis on the seat, back on
//!   the bed, both feet on the floor, a hand within reach of a surface).
//! - **Trajectories**: A* between the standing spots of two placements, shortcut and smoothed; a
//!   real walking clip is laid along it (the clip's progress drives the position along the route, its
//!   heading and sway relative to its own direction of travel are kept), then cut into 60-frame pieces.
//! - **Context**: for each placement 2048 scene surface points within [`PLACE_CONTEXT_RADIUS`],
//!   relative to the root's floor point (world axes); for each piece the BPS feature (10^4 basis points, the `bps` kernel's
//!   CPU twin) of the 2 m cube centred 1 m above the floor at the piece's midpoint.

use glam::Vec3;
use rand::seq::IndexedRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use std::path::Path;
use std::sync::Arc;

use super::library::{Entry, EntryReport};
use super::npy;
use super::sources::Split;
use super::write::write_json;
use crate::body::pose_scoring::{self, BodyPointSets, Candidate, PoseScore};
use crate::body::{BodyModel, BodyPart, NET_JOINTS, Pose, rot6d};
use crate::motion::clip::{Action, Clip};
use crate::scene::SceneAnalysis;

/// The disc a placement's context is stored from: the run-time [`crate::scene::points::CONTEXT_RADIUS`]
/// plus the farthest a drawn candidate lies from the true root (a cell's diagonal, 0.28 m). Training
/// crops it to the run-time disc around each candidate: a disc centred on the true root would tell
/// the network where the root is.
pub const PLACE_CONTEXT_RADIUS: f32 = crate::contract::CONTEXT_RADIUS + 0.3;
use crate::scene::affordance::SurfaceKind;
use crate::scene::bps::{self, BasisPoints};
use crate::scene::procedural::{self, Layout, RoomSpec};
use crate::synth::path;

use crate::contract::{BPS_COUNT, BPS_SEED, CONTEXT_POINTS, PIECE_FRAMES};

#[derive(Clone, Debug)]
pub struct InteractionOptions {
    pub rooms: usize,
    pub per_surface: usize,
    pub trajectories_per_room: usize,
    pub seed: u64,
}

/// Library poses of one action, normalised (root over the origin, heading 0), with the height of the
/// surface they rest on (0 for floor poses).
struct Pool {
    poses: Vec<(Pose, f32, String, usize)>,
}

struct Pools {
    sit: Pool,
    lie: Pool,
    stand: Pool,
    reach: Pool,
    walks: Vec<Clip>,
}

fn normalised(p: &Pose) -> Pose {
    let mut q = p.with_heading(0.0);
    q.root.x = 0.0;
    q.root.z = 0.0;
    q
}

fn pools(entries: &[Entry], split: Split) -> Pools {
    let mut pools = Pools {
        sit: Pool { poses: vec![] },
        lie: Pool { poses: vec![] },
        stand: Pool { poses: vec![] },
        reach: Pool { poses: vec![] },
        walks: vec![],
    };
    for e in entries.iter().filter(|e| e.split == split) {
        let support = match &e.report {
            EntryReport::Derived { support_height, .. } => *support_height,
            EntryReport::Retargeted(_) => 0.0,
        };
        let reversed = e.clip.name.ends_with("_reversed");
        // A few frames per clip, spread over each action's frames, so no clip dominates.
        for (action, pool, keep) in [
            (Action::Sit, &mut pools.sit, e.clip.is_derived()),
            (Action::Lie, &mut pools.lie, e.clip.is_derived() && !reversed),
            (Action::Stand, &mut pools.stand, !e.clip.is_derived()),
            (Action::Reach, &mut pools.reach, true),
        ] {
            if !keep {
                continue;
            }
            let frames: Vec<usize> = (0..e.clip.frame_count()).filter(|&t| e.clip.labels[t] == action).collect();
            for k in 0..frames.len().min(4) {
                let t = frames[frames.len() * (2 * k + 1) / 8];
                pool.poses.push((normalised(&e.clip.poses[t]), support, e.clip.name.clone(), t));
            }
        }
        let walking = e.clip.labels.iter().filter(|l| **l == Action::Walk).count();
        if !e.clip.is_derived() && walking > 90 {
            pools.walks.push(e.clip.clone());
        }
    }
    pools
}

#[derive(Clone, Debug, Serialize)]
pub struct Placement {
    pub room: usize,
    pub action: &'static str,
    pub object: String,
    pub clip: String,
    pub frame: usize,
    /// World root position and heading.
    pub root: [f32; 3],
    pub heading: f32,
    pub penetration_fraction: f32,
    pub max_depth: f32,
    pub contact: f32,
}

#[derive(Clone, Debug, Serialize)]
pub struct Trajectory {
    pub room: usize,
    pub clip: String,
    pub start: usize,
    pub frames: usize,
    pub length_m: f32,
    /// Frames with a body point deeper than 3 cm in the scene.
    pub colliding_fraction: f32,
}

#[derive(Clone, Debug, Serialize)]
pub struct Piece {
    pub trajectory: usize,
    pub start: usize,
    pub start_root: [f32; 3],
    pub end_root: [f32; 3],
    /// Direction of travel start -> end, `(atan2(dx, dz) + pi) / (2 pi)` in [0, 1].
    pub direction01: f32,
    pub centre: [f32; 3],
}

#[derive(Clone, Debug, Serialize)]
pub struct RoomRecord {
    pub index: usize,
    pub layout: &'static str,
    pub seed: u64,
    pub split: &'static str,
    pub placements: usize,
    pub trajectories: usize,
    pub route_failures: usize,
}

#[derive(Default)]
struct Output {
    placements: Vec<Placement>,
    place_poses: Vec<Pose>,
    place_points: Vec<[f32; 3]>,
    trajectories: Vec<Trajectory>,
    traj_poses: Vec<Pose>,
    pieces: Vec<Piece>,
    /// BPS feature of each piece, `basis.len()` values each.
    features: Vec<f32>,
    rooms: Vec<RoomRecord>,
}

struct Trial {
    pose: usize,
    candidate: Candidate,
    object: String,
}

fn accept(action: Action, score: &PoseScore, points: usize) -> Option<f32> {
    let frac = score.penetration_count as f32 / points as f32;
    if frac > 0.01 || score.max_depth > 0.03 {
        return None;
    }
    let c = |p: BodyPart| score.contact[p as usize];
    let contact = match action {
        Action::Sit => c(BodyPart::Pelvis),
        Action::Lie => c(BodyPart::Back),
        Action::Stand => c(BodyPart::LeftFoot).max(c(BodyPart::RightFoot)),
        _ => c(BodyPart::LeftHand).min(c(BodyPart::RightHand)),
    };
    let limit = match action {
        Action::Reach => 0.25,
        Action::Stand => 0.03,
        _ => 0.05,
    };
    (contact < limit).then_some(contact)
}

/// Placements of one action in a room: candidates per target, one scoring batch, the best
/// accepted ones per target at least 0.3 m apart.
fn place(
    analysis: &SceneAnalysis,
    model: &BodyModel,
    pool: &Pool,
    action: Action,
    targets: &[(String, Vec<Candidate>)],
    per_target: usize,
    rng: &mut ChaCha8Rng,
) -> Vec<(Placement, Pose)> {
    if pool.poses.is_empty() {
        return Vec::new();
    }
    let mut sets = BodyPointSets::default();
    let chosen: Vec<usize> = (0..pool.poses.len().min(12)).map(|_| rng.random_range(0..pool.poses.len())).collect();
    for &k in &chosen {
        sets.push_set(model.point_set(&pool.poses[k].0));
    }
    let mut trials = Vec::new();
    for (object, candidates) in targets {
        for c in candidates {
            let set = rng.random_range(0..chosen.len());
            let (_, support, _, _) = &pool.poses[chosen[set]];
            let mut candidate = *c;
            candidate.set = set as u32;
            candidate.translation[1] -= support;
            // A sit candidate's heading is the way the body faces (the Hips' left-right axis), which
            // for a seated pose differs from its stored heading (the Hips' +Z) by the pelvis's turn.
            if action == Action::Sit {
                let pose = &pool.poses[chosen[set]].0;
                candidate.heading += crate::synth::matching::wrap(pose.heading() - pose.facing());
            }
            trials.push(Trial { pose: chosen[set], candidate, object: object.clone() });
        }
    }
    let candidates: Vec<Candidate> = trials.iter().map(|t| t.candidate).collect();
    let scores = pose_scoring::cpu(&analysis.sdf, &sets, &candidates);
    let n = model.points.len();
    let mut ranked: Vec<(f32, usize)> = scores
        .iter()
        .enumerate()
        .filter_map(|(i, s)| accept(action, s, n).map(|c| (s.penetration_depth + c, i)))
        .collect();
    ranked.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut out: Vec<(Placement, Pose)> = Vec::new();
    for (_, i) in ranked {
        let t = &trials[i];
        let (pose, _, clip, frame) = &pool.poses[t.pose];
        let tr = Vec3::from(t.candidate.translation);
        let root = Vec3::new(tr.x, tr.y + pose.root.y, tr.z);
        let same = out.iter().filter(|(p, _)| p.object == t.object);
        if same.clone().count() >= per_target || same.clone().any(|(p, _)| Vec3::from(p.root).distance(root) < 0.3) {
            continue;
        }
        let s = &scores[i];
        let mut placed = pose.rotate_about_y(t.candidate.heading);
        placed.root = root;
        out.push((
            Placement {
                room: 0,
                action: action.name(),
                object: t.object.clone(),
                clip: clip.clone(),
                frame: *frame,
                root: root.to_array(),
                heading: t.candidate.heading,
                penetration_fraction: s.penetration_count as f32 / n as f32,
                max_depth: s.max_depth,
                contact: accept(action, s, n).unwrap_or(0.0),
            },
            placed,
        ));
    }
    out
}

fn headings(rng: &mut ChaCha8Rng) -> impl Iterator<Item = f32> + '_ {
    (0..8).map(move |k| k as f32 * std::f32::consts::FRAC_PI_4 + rng.random_range(-0.2..0.2))
}

/// Candidates on the surfaces of `kind`, `per` random points each x 8 headings: the 8 grid headings,
/// or, on a seat with a backrest, its front (a person sits facing it), each with the same jitter.
fn surface_candidates(
    analysis: &SceneAnalysis,
    kind: SurfaceKind,
    per: usize,
    rng: &mut ChaCha8Rng,
) -> Vec<(String, Vec<Candidate>)> {
    let mut out = Vec::new();
    for o in &analysis.objects {
        let mut cands = Vec::new();
        for s in o.surfaces.iter().filter(|s| s.kind == kind) {
            for _ in 0..per {
                let (u, v) = (rng.random_range(-0.5..0.5), rng.random_range(-0.5..0.5));
                let q = s.rect.point(u, v);
                let p = Vec3::new(q.x, s.height, q.y);
                let hs: Vec<f32> = headings(rng).collect();
                let front = s.front.filter(|_| kind == SurfaceKind::Seat).map(|f| f.x.atan2(f.y));
                for (k, h) in hs.into_iter().enumerate() {
                    let h = front.map_or(h, |f| f + h - k as f32 * std::f32::consts::FRAC_PI_4);
                    cands.push(Candidate { set: 0, heading: h, translation: [p.x, s.height, p.z] });
                }
            }
        }
        if !cands.is_empty() {
            out.push((o.name.clone(), cands));
        }
    }
    out
}

/// Candidates on walkable floor 0.3-0.8 m in front of objects, facing them.
fn facing_candidates(
    analysis: &SceneAnalysis,
    filter: impl Fn(&crate::scene::affordance::ObjectInfo) -> bool,
    rng: &mut ChaCha8Rng,
) -> Vec<(String, Vec<Candidate>)> {
    let grid = &analysis.walkable;
    let mut out = Vec::new();
    for o in analysis.objects.iter().filter(|o| filter(o)) {
        let (min, max) = (o.bounds.min, o.bounds.max);
        let centre = (min + max) * 0.5;
        let mut cands = Vec::new();
        for _ in 0..24 {
            let gap = rng.random_range(0.25..0.7);
            let p = Vec3::new(
                rng.random_range(min.x - gap..max.x + gap),
                grid.floor_height,
                rng.random_range(min.z - gap..max.z + gap),
            );
            let outside = p.x < min.x - 0.2 || p.x > max.x + 0.2 || p.z < min.z - 0.2 || p.z > max.z + 0.2;
            if !outside || !grid.is_walkable(p) {
                continue;
            }
            let to = centre - p;
            let h = to.x.atan2(to.z) + rng.random_range(-0.3..0.3);
            cands.push(Candidate { set: 0, heading: h, translation: [p.x, grid.floor_height, p.z] });
        }
        if !cands.is_empty() {
            out.push((o.name.clone(), cands));
        }
    }
    out
}

/// A walking clip laid along `route`: frames of the clip's walk, position driven by its own progress.
fn fit_walk(clip: &Clip, route: &[Vec3]) -> Option<(usize, Vec<Pose>)> {
    let walk: Vec<usize> = (0..clip.frame_count()).filter(|&t| clip.labels[t] == Action::Walk).collect();
    let (first, last) = (*walk.first()?, *walk.last()?);
    let poses = &clip.poses[first..=last];
    let n = poses.len();
    let half = 15;
    let smooth: Vec<Vec3> = (0..n)
        .map(|t| {
            let w = &poses[t.saturating_sub(half)..(t + half + 1).min(n)];
            w.iter().map(|p| Vec3::new(p.root.x, 0.0, p.root.z)).sum::<Vec3>() / w.len() as f32
        })
        .collect();
    let total = path::length(route);
    let mut s = 0.0;
    let mut out = Vec::new();
    for t in 0..n {
        if t > 0 {
            s += smooth[t].distance(smooth[t - 1]);
        }
        if s > total {
            break;
        }
        let ahead = smooth[(t + 1).min(n - 1)] - smooth[t.saturating_sub(1)];
        let clip_dir = ahead.try_normalize().unwrap_or(Vec3::Z);
        let clip_heading = clip_dir.x.atan2(clip_dir.z);
        let (p, dir) = path::at_length(route, s);
        let route_heading = dir.x.atan2(dir.z);
        let lateral_clip = clip_dir.cross(Vec3::Y);
        let sway = (Vec3::new(poses[t].root.x, 0.0, poses[t].root.z) - smooth[t]).dot(lateral_clip);
        let mut pose = poses[t].rotate_about_y(route_heading - clip_heading);
        pose.root = Vec3::new(p.x, poses[t].root.y, p.z) + dir.cross(Vec3::Y) * sway;
        out.push(pose);
    }
    (out.len() >= PIECE_FRAMES).then_some((first, out))
}

fn room(
    index: usize,
    opts: &InteractionOptions,
    model: &BodyModel,
    pools: &Pools,
    basis: &BasisPoints,
    out: &mut Output,
) {
    let layout = Layout::ALL[index % 3];
    let seed = opts.seed + index as u64;
    let scene = Arc::new(procedural::generate(&RoomSpec { layout, seed }));
    let Ok(analysis) = crate::scene::analyse(scene.clone(), Default::default(), |_| {}, || false) else { return };
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5ce9e);
    let floor = analysis.floor.height;
    let cloud = crate::scene::points::surface_points(&scene, 400.0, &mut rng);

    let mut placed = Vec::new();
    let seats = surface_candidates(&analysis, SurfaceKind::Seat, 6, &mut rng);
    placed.extend(place(&analysis, model, &pools.sit, Action::Sit, &seats, opts.per_surface, &mut rng));
    let beds = surface_candidates(&analysis, SurfaceKind::Lying, 10, &mut rng);
    placed.extend(place(&analysis, model, &pools.lie, Action::Lie, &beds, opts.per_surface, &mut rng));
    let furniture = facing_candidates(&analysis, |o| o.surfaces.iter().any(|s| s.kind != SurfaceKind::Floor), &mut rng);
    placed.extend(place(&analysis, model, &pools.stand, Action::Stand, &furniture, opts.per_surface, &mut rng));
    let reachable = facing_candidates(
        &analysis,
        |o| o.surfaces.iter().any(|s| s.kind == SurfaceKind::Table) || o.category == crate::scene::Category::Shelf,
        &mut rng,
    );
    placed.extend(place(
        &analysis,
        model,
        &pools.reach,
        Action::Reach,
        &reachable,
        opts.per_surface.div_ceil(2),
        &mut rng,
    ));

    let spots: Vec<Vec3> = placed
        .iter()
        .filter_map(|(p, _)| {
            let r = Vec3::from(p.root);
            path::nearest_walkable(&analysis.walkable, r, 8).map(|(i, j)| analysis.walkable.cell_center(i, j))
        })
        .collect();
    let placements_here = placed.len();
    // Its own stream: how the contexts are drawn leaves the trajectories' draws as they are.
    let mut context_rng = ChaCha8Rng::seed_from_u64(rng.random());
    for (mut p, pose) in placed {
        p.room = index;
        out.place_points.extend(crate::scene::points::context_within(
            &cloud,
            pose.root,
            floor,
            0.0,
            PLACE_CONTEXT_RADIUS,
            &mut context_rng,
        ));
        out.placements.push(p);
        out.place_poses.push(pose);
    }

    let mut made = 0;
    let mut failures = 0;
    for _ in 0..opts.trajectories_per_room * 3 {
        if made >= opts.trajectories_per_room || spots.len() < 2 || pools.walks.is_empty() {
            break;
        }
        let (a, b) = (*spots.choose(&mut rng).unwrap_or(&Vec3::ZERO), *spots.choose(&mut rng).unwrap_or(&Vec3::ZERO));
        if a.distance(b) < 1.5 {
            continue;
        }
        let Ok(route) = path::astar(&analysis.walkable, a, b, |_, _| 1.0) else {
            failures += 1;
            continue;
        };
        let route = path::smooth(&analysis.walkable, &path::shortcut(&analysis.walkable, &route));
        let clip = pools.walks.choose(&mut rng).expect("non-empty");
        let Some((start, mut poses)) = fit_walk(clip, &route) else { continue };
        for p in &mut poses {
            p.root.y += floor;
        }
        let mut sets = BodyPointSets::default();
        let candidates: Vec<Candidate> = poses
            .iter()
            .map(|p| {
                let set = sets.push_set(model.point_set(p));
                Candidate { set, heading: p.heading(), translation: [p.root.x, 0.0, p.root.z] }
            })
            .collect();
        let scores = pose_scoring::cpu(&analysis.sdf, &sets, &candidates);
        let colliding = scores.iter().filter(|s| s.max_depth > 0.03).count() as f32 / scores.len() as f32;
        let traj = out.trajectories.len();
        let first_frame = out.traj_poses.len();
        for k in 0..poses.len() / PIECE_FRAMES {
            let (s, e) = (&poses[k * PIECE_FRAMES], &poses[(k + 1) * PIECE_FRAMES - 1]);
            let d = e.root - s.root;
            let mid = (s.root + e.root) * 0.5;
            out.pieces.push(Piece {
                trajectory: traj,
                start: first_frame + k * PIECE_FRAMES,
                start_root: s.root.to_array(),
                end_root: e.root.to_array(),
                direction01: (d.x.atan2(d.z) + std::f32::consts::PI) / std::f32::consts::TAU,
                centre: [mid.x, floor + bps::BPS_CUBE_HALF_EXTENT, mid.z],
            });
        }
        out.trajectories.push(Trajectory {
            room: index,
            clip: clip.name.clone(),
            start,
            frames: poses.len(),
            length_m: path::length(&route),
            colliding_fraction: colliding,
        });
        out.traj_poses.extend(poses);
        made += 1;
    }
    let centres: Vec<Vec3> = out.pieces.iter().map(|p| Vec3::from(p.centre)).collect();
    out.features = bps::cpu(&analysis.sdf, basis, &centres);
    out.rooms.push(RoomRecord {
        index,
        layout: layout.name(),
        seed,
        split: room_split(index).name(),
        placements: placements_here,
        trajectories: made,
        route_failures: failures,
    });
}

/// Rooms are split like clips: every tenth for validation, the next for test.
pub fn room_split(index: usize) -> Split {
    match index % 10 {
        8 => Split::Val,
        9 => Split::Test,
        _ => Split::Train,
    }
}

fn pose_rows(poses: &[Pose]) -> (Vec<f32>, Vec<f32>) {
    let mut rot = Vec::with_capacity(poses.len() * NET_JOINTS.len() * 6);
    let mut root = Vec::with_capacity(poses.len() * 4);
    for p in poses {
        for &j in &NET_JOINTS {
            rot.extend_from_slice(&rot6d::from_quat(p.rotations[j]));
        }
        root.extend_from_slice(&[p.root.x, p.root.y, p.root.z, p.heading()]);
    }
    (rot, root)
}

#[derive(Clone, Debug, Serialize)]
pub struct InteractionSummary {
    pub rooms: usize,
    pub placements: std::collections::BTreeMap<&'static str, usize>,
    pub trajectories: usize,
    pub trajectory_frames: usize,
    pub pieces: usize,
    pub mean_colliding_fraction: f32,
    pub seconds: f32,
}

/// Builds and writes the interaction samples into `dir` (`interaction/` of the dataset).
pub fn build(
    dir: &Path,
    model: &BodyModel,
    entries: &[Entry],
    opts: &InteractionOptions,
    mut progress: impl FnMut(&str),
) -> std::io::Result<InteractionSummary> {
    let started = web_time::Instant::now();
    std::fs::create_dir_all(dir)?;
    let by_split: Vec<(Split, Pools)> = Split::ALL.iter().map(|&s| (s, pools(entries, s))).collect();
    let basis = BasisPoints::new(BPS_SEED, BPS_COUNT);
    // Rooms in parallel, each into its own output, merged in order (deterministic).
    let outputs: Vec<Output> = crate::par::map_range(opts.rooms, |index| {
        let split = room_split(index);
        let pools =
            by_split.iter().find(|(s, p)| *s == split && !p.sit.poses.is_empty()).or(by_split.first()).map(|(_, p)| p);
        let mut out = Output::default();
        if let Some(pools) = pools {
            room(index, opts, model, pools, &basis, &mut out);
        }
        out
    });
    progress(&format!("{} rooms populated", opts.rooms));
    let mut all = Output::default();
    for mut o in outputs {
        let traj_offset = all.trajectories.len();
        let frame_offset = all.traj_poses.len();
        for p in &mut o.pieces {
            p.trajectory += traj_offset;
            p.start += frame_offset;
        }
        all.placements.extend(o.placements);
        all.place_poses.extend(o.place_poses);
        all.place_points.extend(o.place_points);
        all.trajectories.extend(o.trajectories);
        all.traj_poses.extend(o.traj_poses);
        all.pieces.extend(o.pieces);
        all.features.extend(o.features);
        all.rooms.extend(o.rooms);
    }

    let j = NET_JOINTS.len();
    let (rot, root) = pose_rows(&all.place_poses);
    npy::write(&dir.join("place_poses.npy"), &rot, &[all.place_poses.len(), j, 6])?;
    npy::write(&dir.join("place_root.npy"), &root, &[all.place_poses.len(), 4])?;
    let flat: Vec<f32> = all.place_points.iter().flatten().copied().collect();
    npy::write(&dir.join("place_points.npy"), &flat, &[all.place_poses.len(), CONTEXT_POINTS, 3])?;
    let (rot, root) = pose_rows(&all.traj_poses);
    npy::write(&dir.join("traj_poses.npy"), &rot, &[all.traj_poses.len(), j, 6])?;
    npy::write(&dir.join("traj_root.npy"), &root, &[all.traj_poses.len(), 4])?;
    npy::write(&dir.join("piece_bps.npy"), &all.features, &[all.pieces.len(), basis.len()])?;
    write_json(&dir.join("rooms.json"), &all.rooms)?;
    write_json(&dir.join("placements.json"), &all.placements)?;
    write_json(&dir.join("trajectories.json"), &all.trajectories)?;
    write_json(&dir.join("pieces.json"), &all.pieces)?;

    let mut placements = std::collections::BTreeMap::new();
    for p in &all.placements {
        *placements.entry(p.action).or_insert(0) += 1;
    }
    let n = all.trajectories.len().max(1) as f32;
    let summary = InteractionSummary {
        rooms: all.rooms.len(),
        placements,
        trajectories: all.trajectories.len(),
        trajectory_frames: all.traj_poses.len(),
        pieces: all.pieces.len(),
        mean_colliding_fraction: all.trajectories.iter().map(|t| t.colliding_fraction).sum::<f32>() / n,
        seconds: started.elapsed().as_secs_f32(),
    };
    write_json(&dir.join("summary.json"), &summary)?;
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use glam::Vec2;

    use super::*;
    use crate::scene::procedural;

    /// On a seat with a backrest every candidate faces the seat's front, give or take the jitter; a
    /// surface without a front (a bed) keeps the 8 grid headings.
    #[test]
    fn sit_candidates_face_the_seat_front() {
        let scene = Arc::new(procedural::default_scene());
        let analysis = crate::scene::analyse(scene, Default::default(), |_| {}, || false).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let seats = surface_candidates(&analysis, SurfaceKind::Seat, 2, &mut rng);
        let mut fronted = 0;
        for (name, cands) in &seats {
            let o = analysis.objects.iter().find(|o| &o.name == name).unwrap();
            for c in cands {
                let p = Vec2::new(c.translation[0], c.translation[2]);
                let s = o.surfaces.iter().find(|s| s.kind == SurfaceKind::Seat && s.rect.contains(p, 1e-3)).unwrap();
                if let Some(f) = s.front {
                    let off = crate::synth::matching::wrap(c.heading - f.x.atan2(f.y));
                    assert!(off.abs() <= 0.2 + 1e-4, "{name}: {off:.2} rad off the front");
                    fronted += 1;
                }
            }
        }
        assert!(fronted >= 16, "{fronted} candidates on backed seats");
        let beds = surface_candidates(&analysis, SurfaceKind::Lying, 1, &mut rng);
        let (_, cands) = &beds[0];
        let spread = cands.iter().map(|c| c.heading).fold(f32::MIN, f32::max)
            - cands.iter().map(|c| c.heading).fold(f32::MAX, f32::min);
        assert!(spread > 5.0, "a bed's candidates turn every way ({spread:.2} rad)");
    }
}
