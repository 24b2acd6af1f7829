//! `scenewalk dataset build` on a small subset: finishes in seconds, writes every array with matching
//! shapes, keeps performers (takes) in one split only, labels every action family, marks derived
//! clips, and populates rooms with placements, trajectories and BPS pieces.

use std::collections::{HashMap, HashSet};
use std::path::Path;

use scenewalk::dataset::{self, BuildOptions, interaction::InteractionOptions};

fn npy_shape(path: &Path) -> Vec<usize> {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(&bytes[..6], b"\x93NUMPY", "{}", path.display());
    let len = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    let header = std::str::from_utf8(&bytes[10..10 + len]).unwrap();
    let shape = header.split("'shape': (").nth(1).unwrap().split(')').next().unwrap();
    shape.split(',').filter_map(|d| d.trim().parse().ok()).collect()
}

#[test]
fn a_small_build_is_fast_complete_and_has_disjoint_splits() {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data");
    if !data.is_dir() {
        eprintln!("note: ../shared/data is missing; dataset test skipped");
        return;
    }
    let out = std::env::temp_dir().join(format!("scenewalk-dataset-test-{}", std::process::id()));
    let interaction = InteractionOptions { rooms: 3, per_surface: 2, trajectories_per_room: 3, seed: 7 };
    let opts = BuildOptions { data, out: out.clone(), per_kind: Some(3), interaction };
    let started = std::time::Instant::now();
    let summary = dataset::build(&opts, |_| {}).unwrap();
    let seconds = started.elapsed().as_secs_f32();
    assert!(seconds < 60.0, "a subset build took {seconds:.1} s");
    assert_eq!(summary.failures, 0);

    let frames = summary.frames;
    assert_eq!(npy_shape(&out.join("poses.npy")), vec![frames, 25, 6]);
    assert_eq!(npy_shape(&out.join("root.npy")), vec![frames, 4]);
    assert_eq!(npy_shape(&out.join("joints.npy")), vec![frames, 25, 3]);
    for f in ["labels.npy", "clip.npy", "split.npy"] {
        assert_eq!(npy_shape(&out.join(f)), vec![frames], "{f}");
    }

    let clips: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("clips.json")).unwrap()).unwrap();
    let clips = clips.as_array().unwrap();
    let mut split_of: HashMap<String, String> = HashMap::new();
    let mut total = 0;
    for c in clips {
        let performer = c["meta"]["performer"].as_str().unwrap().to_string();
        let split = c["split"].as_str().unwrap().to_string();
        if let Some(other) = split_of.insert(performer.clone(), split.clone()) {
            assert_eq!(other, split, "{performer} is in two splits");
        }
        if c["meta"]["derived"].is_string() {
            assert!(c["meta"]["derived"].as_str().unwrap().contains("derived"));
        }
        total += c["frames"].as_u64().unwrap() as usize;
    }
    assert_eq!(total, frames);
    // The motion-matching database of the same build: train clips only, each derived one says so.
    let db = scenewalk::motion::matching::MatchingDb::load(
        scenewalk::body::Skeleton::canonical(),
        &out.join("matching.bin"),
    )
    .unwrap();
    assert!(!db.is_empty() && out.join("matching.json").is_file());
    let train: Vec<&str> = clips.iter().filter(|c| c["split"] == "train").filter_map(|c| c["name"].as_str()).collect();
    for c in &db.clips {
        let source = train.iter().any(|t| c.name.starts_with(t));
        assert!(source, "{} is not from a train clip", c.name);
        assert!(c.derived.is_some() || !c.name.contains("_stop") && !c.name.contains("_start"), "{}", c.name);
    }
    let splits: HashSet<&String> = split_of.values().collect();
    assert_eq!(splits.len(), 3, "the subset must have train, val and test material");

    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    for action in ["walk", "stand", "squat", "reach", "lie", "sit", "stand_to_sit", "stand_to_lie", "lie_to_stand"] {
        let row = md.lines().find(|l| l.starts_with(&format!("| {action} |"))).unwrap();
        let total: f32 = row.split('|').filter_map(|c| c.trim().parse::<f32>().ok()).sum();
        assert!(total > 0.0, "no minutes of {action}: {row}");
    }

    let i = &summary.interaction;
    assert_eq!(i.rooms, 3);
    assert!(i.placements.get("sit").copied().unwrap_or(0) > 0 && i.placements.get("stand").copied().unwrap_or(0) > 0);
    assert!(i.trajectories > 0 && i.pieces > 0, "{i:?}");
    let dir = out.join("interaction");
    let placed: usize = i.placements.values().sum();
    assert_eq!(npy_shape(&dir.join("place_points.npy")), vec![placed, 2048, 3]);
    assert_eq!(npy_shape(&dir.join("piece_bps.npy")), vec![i.pieces, 10_000]);
    assert_eq!(npy_shape(&dir.join("traj_poses.npy")), vec![i.trajectory_frames, 25, 6]);
    std::fs::remove_dir_all(&out).ok();
}
