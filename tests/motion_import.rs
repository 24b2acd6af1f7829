//! Every motion source the project uses, loaded for real: Bandai-Namco BVH (a few kinds of both
//! datasets), all HDM05 ASF/AMC clips, all DeepMimic clips. Checks metres and Y up (a standing human's
//! head 1.4-2.0 m above the feet, head above hips), frame rates, feet at the lowest point, and a
//! round trip through `write_bvh` within 1 mm. Skips with a note when ../shared/data is absent.

use std::{
    path::{Path, PathBuf},
    time::Instant,
};

use glam::Vec3;
use scenewalk::motion::{SourceClip, load_amc, load_bvh, load_deepmimic, parse_bvh, write_bvh};

fn data() -> Option<PathBuf> {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data");
    if d.is_dir() {
        Some(d)
    } else {
        eprintln!("note: {} is missing; motion import tests skipped", d.display());
        None
    }
}

fn files(dir: &Path, keep: impl Fn(&str) -> bool) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|r| r.filter_map(|e| e.ok().map(|e| e.path())).collect::<Vec<_>>())
        .unwrap_or_default()
        .into_iter()
        .filter(|p| p.file_name().and_then(|n| n.to_str()).is_some_and(&keep))
        .collect();
    v.sort();
    v
}

/// Named points of one skeleton: where the head top is, the hips, the feet.
struct Landmarks {
    head: &'static str,
    /// How far `head` may be above the feet in the tallest frame, metres.
    height: std::ops::RangeInclusive<f32>,
    /// Joints that are not on the body (Bandai's fixed joint_Root lies on the floor at the origin).
    off_body: &'static [&'static str],
    hips: &'static str,
    feet: [&'static str; 2],
}

// Bandai's Head joint is the skull base (its End Site has a zero offset), some 0.15-0.2 m below the
// top, and its old / tired / elderly styles stoop through the whole clip: 1.28-1.49 m measured.
const BANDAI: Landmarks =
    Landmarks { head: "Head", height: 1.25..=1.8, off_body: &["joint_Root"], hips: "Hips", feet: ["Toes_L", "Toes_R"] };
const HDM05: Landmarks =
    Landmarks { head: "head", height: 1.4..=2.0, off_body: &[], hips: "root", feet: ["ltoes", "rtoes"] };
const DEEPMIMIC: Landmarks =
    Landmarks { head: "neck", height: 1.4..=2.0, off_body: &[], hips: "root", feet: ["left_ankle", "right_ankle"] };

/// A joint's end site if it has one (the head top, the toe tip), else the joint.
fn point(clip: &SourceClip, frame: usize, name: &str) -> Vec3 {
    let j = clip.skeleton.index(name).unwrap_or_else(|| panic!("{}: no joint {name}", clip.name));
    let ends = clip.end_site_positions(frame);
    ends.iter().find(|(k, _)| *k == j).map(|e| e.1).unwrap_or(clip.joint_positions(frame)[j])
}

fn lowest(clip: &SourceClip, frame: usize, off_body: &[&str]) -> f32 {
    let on_body = |j: usize| !off_body.contains(&clip.skeleton.joints[j].name.as_str());
    let joints = clip.joint_positions(frame).into_iter().enumerate().filter(|(j, _)| on_body(*j)).map(|(_, p)| p);
    let ends = clip.end_site_positions(frame).into_iter().filter(|(j, _)| on_body(*j)).map(|(_, p)| p);
    joints.chain(ends).map(|p| p.y).fold(f32::MAX, f32::min)
}

/// The checks of a clip whose `frame` shows the human standing: Y up, feet lowest, and (over the
/// whole clip, at its tallest frame) a human height.
fn check_standing(clip: &SourceClip, frame: usize, l: &Landmarks) {
    let foot = |f: usize| l.feet.map(|n| point(clip, f, n).y).into_iter().fold(f32::MAX, f32::min);
    let head = point(clip, frame, l.head);
    assert!(head.y > point(clip, frame, l.hips).y + 0.3, "{}: head not above hips: not Y up?", clip.name);
    let low = lowest(clip, frame, l.off_body);
    assert!(foot(frame) - low < 0.05, "{}: feet {:.3} m but the lowest point is {low:.3} m", clip.name, foot(frame));
    let height = (0..clip.frame_count()).map(|f| point(clip, f, l.head).y - foot(f)).fold(f32::MIN, f32::max);
    assert!(l.height.contains(&height), "{}: head at most {height:.3} m above the feet", clip.name);
}

/// Export, re-import, compare every joint's and end site's world position by name; the worst distance.
fn check_round_trip(clip: &SourceClip) -> f32 {
    let text = write_bvh(clip);
    let back = parse_bvh(&text, &clip.name, 0.01).expect("re-import");
    assert_eq!(back.frame_count(), clip.frame_count());
    assert!((back.fps - clip.fps).abs() < 1e-3 * clip.fps, "{}: fps {} vs {}", clip.name, back.fps, clip.fps);
    let map: Vec<usize> =
        clip.skeleton.joints.iter().map(|j| back.skeleton.index(&j.name).expect("same names")).collect();
    let mut worst = 0f32;
    for f in 0..clip.frame_count() {
        let (a, b) = (clip.joint_positions(f), back.joint_positions(f));
        for (j, &k) in map.iter().enumerate() {
            worst = worst.max(a[j].distance(b[k]));
        }
        let eb = back.end_site_positions(f);
        for (j, p) in clip.end_site_positions(f) {
            let q = eb.iter().find(|(k, _)| *k == map[j]).expect("end site kept").1;
            worst = worst.max(p.distance(q));
        }
    }
    assert!(worst < 1e-3, "{}: round trip moved a point by {worst} m", clip.name);
    worst
}

#[test]
fn bandai_namco_bvh() {
    let Some(d) = data() else { return };
    let kinds = [
        ("dataset-1", ["_walk_", "_run_", "_bow_", "_dance"]),
        (
            "dataset-2",
            ["_walk_normal_", "_raise-up-left-hand_", "_raise-up-right-hand_normal", "_walk-turn-left_active"],
        ),
    ];
    let (mut loaded, mut load_s, mut frames) = (Vec::new(), 0.0, 0);
    for (set, kinds) in kinds {
        let dir = d.join("bandai-namco").join(set).join("data");
        let clips = files(&dir, |n| n.ends_with(".bvh") && kinds.iter().any(|k| n.contains(k)));
        assert!(clips.len() > 20, "{set}: only {} clips", clips.len());
        let t = Instant::now();
        for path in clips {
            loaded.push(load_bvh(&path).unwrap_or_else(|e| panic!("{e}")));
        }
        load_s += t.elapsed().as_secs_f64();
    }
    for clip in &loaded {
        assert_eq!(clip.skeleton.joints.len(), 22);
        assert!((clip.fps - 30.0).abs() < 0.01, "{}: {} fps", clip.name, clip.fps);
        check_standing(clip, 0, &BANDAI);
        frames += clip.frame_count();
    }
    eprintln!("bandai: loaded {} clips ({frames} frames) in {load_s:.3} s", loaded.len());
    for clip in loaded.iter().filter(|c| c.name.contains("dance-short") || c.name.ends_with("_walk_normal_001")) {
        let t = Instant::now();
        let worst = check_round_trip(clip);
        let secs = t.elapsed().as_secs_f64();
        eprintln!("bandai round trip {} ({} frames): worst {worst:.2e} m, {secs:.2} s", clip.name, clip.frame_count());
    }
}

#[test]
fn hdm05_asf_amc() {
    let Some(d) = data() else { return };
    let dir = d.join("hdm05");
    let mut loaded = Vec::new();
    for kind in ["squat1Reps", "lieDownFloor"] {
        let clips = files(&dir, |n| n.ends_with(".amc") && n.contains(kind));
        let t = Instant::now();
        for amc in &clips {
            let stem = amc.file_name().and_then(|n| n.to_str()).unwrap_or_default();
            let asf = dir.join(format!("{}.asf", &stem[..6]));
            loaded.push(load_amc(&asf, amc).unwrap_or_else(|e| panic!("{e}")));
        }
        let frames: usize = loaded.iter().filter(|c| c.name.contains(kind)).map(|c| c.frame_count()).sum();
        eprintln!("hdm05: loaded {} {kind} clips ({frames} frames) in {:.3} s", clips.len(), t.elapsed().as_secs_f64());
    }
    assert_eq!(loaded.len(), 72);
    let analysis: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("ANALYSIS.json")).expect("ANALYSIS.json"))
            .expect("json");
    for clip in &loaded {
        assert_eq!(clip.skeleton.joints.len(), 31);
        assert_eq!(clip.fps, 120.0);
        check_standing(clip, 0, &HDM05);
        check_analysis(clip, &analysis[format!("{}.amc", clip.name)]);
    }
    // The squats go down to chair-seat height (data/README.md: pelvis 0.34-0.52 m).
    for clip in loaded.iter().filter(|c| c.name.contains("squat")) {
        let low = (0..clip.frame_count()).map(|f| clip.joint_positions(f)[0].y).fold(f32::MAX, f32::min);
        assert!((0.3..0.56).contains(&low), "{}: pelvis down to {low:.3} m", clip.name);
    }
    for clip in loaded.iter().filter(|c| c.name.ends_with("_001_120") || c.name.ends_with("_005_120")) {
        let t = Instant::now();
        let worst = check_round_trip(clip);
        let secs = t.elapsed().as_secs_f64();
        eprintln!("hdm05 round trip {} ({} frames): worst {worst:.2e} m, {secs:.2} s", clip.name, clip.frame_count());
    }
}

/// ANALYSIS.json beside the clips came from another FK implementation (the data's own tools). Its pelvis
/// heights are the root's height above a floor it estimated per clip (within 2 cm of the clip's
/// lowest point) and rounded to millimetres: ours, minus one offset per clip, must match all four.
fn check_analysis(clip: &SourceClip, a: &serde_json::Value) {
    let n = clip.frame_count();
    assert_eq!(a["frames"].as_u64(), Some(n as u64), "{}", clip.name);
    let root: Vec<f32> = (0..n).map(|f| clip.joint_positions(f)[0].y).collect();
    let (min_at, min) = root.iter().enumerate().fold((0, f32::MAX), |b, (f, &y)| if y < b.1 { (f, y) } else { b });
    let max = root.iter().copied().fold(f32::MIN, f32::max);
    let theirs = |key: &str| a[key].as_f64().unwrap_or(f64::NAN) as f32;
    let floor = root[0] - theirs("pelvis_h_start");
    let lowest = (0..n).map(|f| lowest(clip, f, &[])).fold(f32::MAX, f32::min);
    assert!(
        (floor - lowest).abs() < 0.03,
        "{}: ANALYSIS.json's floor {floor:.4} m, lowest point {lowest:.4} m",
        clip.name
    );
    for (ours, key) in [(min, "pelvis_h_min"), (max, "pelvis_h_max"), (root[n - 1], "pelvis_h_end")] {
        let d = ours - floor - theirs(key);
        assert!(d.abs() < 0.002, "{}: {key} {:.4} m, ANALYSIS.json {}", clip.name, ours - floor, theirs(key));
    }
    let their_min_at = a["frame_of_min"].as_u64().unwrap_or(u64::MAX) as usize;
    assert!(
        min_at.abs_diff(their_min_at) <= 2,
        "{}: lowest at frame {min_at}, ANALYSIS.json {their_min_at}",
        clip.name
    );
}

#[test]
fn deepmimic_json() {
    let Some(d) = data() else { return };
    let clips = files(&d.join("deepmimic"), |n| n.starts_with("humanoid3d_") && n.ends_with(".txt"));
    assert_eq!(clips.len(), 15);
    let t = Instant::now();
    let mut worst = 0f32;
    for path in &clips {
        let clip = load_deepmimic(path).unwrap_or_else(|e| panic!("{e}"));
        assert!((15.0..=61.0).contains(&clip.fps), "{}: {} fps", clip.name, clip.fps);
        // Lying, crawling and rolling clips stand at no frame or not at the first.
        let name = clip.name.trim_start_matches("humanoid3d_");
        if !["crawl", "roll", "getup_faceup", "getup_facedown"].contains(&name) {
            check_standing(&clip, 0, &DEEPMIMIC);
        }
        if name.starts_with("getup") {
            check_standing(&clip, clip.frame_count() - 1, &DEEPMIMIC);
        }
        worst = worst.max(check_round_trip(&clip));
    }
    let secs = t.elapsed().as_secs_f64();
    eprintln!("deepmimic: {} clips loaded, checked, round-tripped (worst {worst:.2e} m) in {secs:.2} s", clips.len());
    let walk = load_deepmimic(d.join("deepmimic/humanoid3d_walk.txt")).unwrap();
    assert!((walk.fps - 30.0).abs() < 0.1, "walk: {} fps", walk.fps);
}
