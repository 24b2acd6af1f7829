//! The whole pipeline from the CLI on the default scene: a 3-step program reaches every anchor,
//! bodies stay out of the furniture and touch what they use, each step looks right to a person
//! (`eval::judge`), nothing is NaN, the same seed gives the same bytes; bad programs are errors that
//! name the step, never panics.

use std::process::Command;

fn scenewalk(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_scenewalk")).args(args).output().expect("run scenewalk")
}

const PROGRAM: &str = "sit@sofa_1; lie@bed_1; stand@table_1";
/// Floors for the default scene (stated in the README): anchors are placed by scoring and L-BFGS, so
/// their bodies stay nearly out of the scene and touch it; the motion between them walks free floor.
const ANCHOR_NON_COLLISION: f64 = 0.95;
const ANCHOR_CONTACT: f64 = 0.99;
const MOTION_NON_COLLISION: f64 = 0.90;

fn models_present() -> bool {
    let ok = ["pose", "place_refiner", "mapper_context", "mapper", "motion", "path_refiner", "synthesizer"]
        .iter()
        .all(|m| std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models").join(format!("{m}.onnx")).is_file());
    if !ok {
        eprintln!("note: models/*.onnx missing; pipeline test skipped");
    }
    ok
}

#[test]
fn a_three_step_program_reaches_every_anchor_deterministically() {
    if !models_present() {
        return;
    }
    let dir = std::env::temp_dir().join(format!("scenewalk-pipeline-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let json = dir.join("result.json");
    let out = scenewalk(&["generate", "--program", PROGRAM, "--seed", "3", "--out", json.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let take: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    assert_eq!(take["characters"].as_array().map(Vec::len), Some(1), "{take}");
    let v = &take["characters"][0];
    let steps = v["steps"].as_array().unwrap();
    assert_eq!(steps.len(), 3);
    for s in steps {
        assert!(s["reached"].as_bool().unwrap(), "step not reached: {s}");
    }
    assert_eq!(v["any_nan"], false);
    let a = &v["anchor_metrics"];
    assert!(a["non_collision"].as_f64().unwrap() >= ANCHOR_NON_COLLISION, "anchors: {a}");
    assert!(a["contact"].as_f64().unwrap() >= ANCHOR_CONTACT, "anchors: {a}");
    let m = &v["motion_refined"];
    assert!(m["non_collision"].as_f64().unwrap() >= MOTION_NON_COLLISION, "motion: {m}");
    assert!(v["frames"].as_u64().unwrap() > 100);
    // As a person sees it: on the sofa's seat with a foot down, flat on the bed, standing at the table.
    let judged = v["judged"].as_array().unwrap();
    for (j, (expect, object)) in judged.iter().zip([("sit", "sofa_1"), ("lie", "bed_1"), ("stand", "table_1")]) {
        assert_eq!(j["expect"], expect);
        assert_eq!(j["object"], object, "{j}");
        assert_eq!(j["right"], true, "{j}");
    }
    assert_eq!(v["figures"]["bind_pose_frames"], 0, "no frame in the bind pose");

    let bvh = |name: &str| {
        let p = dir.join(name);
        let out = scenewalk(&["generate", "--program", PROGRAM, "--seed", "3", "--out", p.to_str().unwrap()]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        std::fs::read(p).unwrap()
    };
    assert_eq!(bvh("a.bvh"), bvh("b.bvh"), "same seed, same motion");
    std::fs::remove_dir_all(&dir).ok();
}

/// `P1 | P2` is a take of two characters: both run, the JSON reports both, `--out x.bvh` writes one
/// file per character.
#[test]
fn a_two_character_take_runs_from_the_cli_and_reports_both() {
    if !models_present() {
        return;
    }
    let dir = std::env::temp_dir().join(format!("scenewalk-pipeline-two-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let json = dir.join("take.json");
    let program = "sit@sofa_1 | lie@bed_1; sit@chair_5";
    let out = scenewalk(&["generate", "--program", program, "--seed", "2", "--out", json.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let take: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let characters = take["characters"].as_array().expect("a characters list");
    assert_eq!(characters.len(), 2, "{take}");
    for (c, want) in characters.iter().zip(["sit@sofa_1", "lie@bed_1; sit@chair_5"]) {
        assert_eq!(c["program"], want);
        let steps = c["steps"].as_array().unwrap();
        assert!(steps.iter().all(|s| s["reached"] == true), "{c}");
        assert_eq!(c["conflicting_frames"], 0, "{c}");
    }
    let bvh = dir.join("take.bvh");
    let out = scenewalk(&["generate", "--program", program, "--seed", "2", "--out", bvh.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(dir.join("take_1.bvh").is_file() && dir.join("take_2.bvh").is_file());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_programs_are_clear_errors() {
    for (program, expect) in [
        ("fly@bed_1", "unknown action `fly`"),
        ("sit@sofa_1; sit@spaceship", "step 2"),
        ("lie@table_1", "does not afford lie"),
        ("stand@(1,)", "is not a target"),
        ("", "program is empty"),
    ] {
        let out = scenewalk(&["generate", "--program", program, "--out", "/tmp/never.json"]);
        assert!(!out.status.success(), "{program} should fail");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(expect), "{program}: {err}");
        assert!(!err.contains("panicked"), "{program}: {err}");
    }
}
