//! The CLI end to end: `scene analyse --json` on a generated room and on a furniture file,
//! `scene export`, and clear errors for bad input.

use std::process::Command;

fn scenewalk(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_scenewalk")).args(args).output().expect("run scenewalk")
}

#[test]
fn analyse_json_reports_frame_floor_and_objects() {
    let out = scenewalk(&["scene", "analyse", "--json", "--voxel", "0.08", "--seed", "3"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    assert_eq!(v["frame"]["up"], "y");
    assert!(v["floor"]["height"].as_f64().unwrap().abs() < 0.01);
    assert!(v["walkable_fraction"].as_f64().unwrap() > 0.2);
    let objects = v["objects"].as_array().unwrap();
    assert!(objects.iter().any(|o| o["affordances"].as_array().unwrap().iter().any(|a| a == "sit")));
    for o in objects {
        for s in o["surfaces"].as_array().unwrap() {
            assert!(
                s["height"].is_number()
                    && s["center"].is_array()
                    && s["rect"]["size"].is_array()
                    && s["kind"].is_string()
                    && s["why"].is_string()
            );
        }
    }
}

#[test]
fn labels_correct_the_analysis() {
    let dir = std::env::temp_dir().join(format!("sw-cli-labels-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let labels = dir.join("room.labels.json");
    std::fs::write(
        &labels,
        r#"{"objects": {"sofa_1": {"category": "bed", "affordances": ["lie", "obstacle"]}, "nope": {}}}"#,
    )
    .unwrap();
    let out = scenewalk(&["scene", "analyse", "--json", "--voxel", "0.08", "--labels", labels.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let sofa = v["objects"].as_array().unwrap().iter().find(|o| o["name"] == "sofa_1").expect("sofa_1");
    assert_eq!((sofa["category"].as_str(), sofa["category_source"].as_str()), (Some("bed"), Some("user")));
    assert_eq!(sofa["affordances"], serde_json::json!(["lie", "obstacle"]));
    assert!(
        v["warnings"].as_array().unwrap().iter().any(|w| w.as_str().unwrap().contains("'nope'")),
        "{}",
        v["warnings"]
    );
    std::fs::write(&labels, r#"{"objects": {"sofa_1": {"category": "spaceship"}}}"#).unwrap();
    let out = scenewalk(&["scene", "analyse", "--labels", labels.to_str().unwrap()]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("spaceship"), "{}", String::from_utf8_lossy(&out.stderr));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn analyse_a_furniture_file_with_the_scale_fix() {
    let f =
        concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/data/furniture/quaternius-house-interior/Couch_Medium1.glb");
    let out = scenewalk(&["scene", "analyse", "--json", "--voxel", "0.1", f]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!((v["frame"]["scale"].as_f64().unwrap() - 0.5).abs() < 1e-6, "{}", v["frame"]);
    assert_eq!(v["floor"]["source"], "assumed_ground_plane");
}

#[test]
fn export_writes_a_glb() {
    let dir = std::env::temp_dir().join(format!("scenewalk-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("room.glb");
    let out = scenewalk(&["scene", "export", "--seed", "2", path.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(&bytes[..4], b"glTF");
    let back = scenewalk(&["scene", "analyse", "--voxel", "0.1", path.to_str().unwrap()]);
    assert!(back.status.success(), "{}", String::from_utf8_lossy(&back.stderr));
}

#[test]
fn bad_input_gives_clear_errors() {
    let dir = std::env::temp_dir().join(format!("scenewalk-cli-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let broken = dir.join("broken.glb");
    std::fs::write(&broken, b"glTF\x02\x00\x00\x00garbage").unwrap();
    for (args, needle) in [
        (vec!["scene", "analyse", broken.to_str().unwrap()], "not a valid glTF"),
        (vec!["scene", "analyse", "/nonexistent/room.glb"], "could not read"),
        (vec!["scene", "analyse", "--voxel", "0", "--seed", "1"], "--voxel"),
    ] {
        let out = scenewalk(&args);
        assert!(!out.status.success(), "{args:?} succeeded");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
    }
}

#[test]
fn a_file_that_is_no_character_is_refused_with_why() {
    let couch =
        concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/data/furniture/quaternius-house-interior/Couch_Medium1.glb");
    let dir = std::env::temp_dir().join(format!("scenewalk-cli-character-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("take.json");
    for (file, needle) in [(couch, "no skinned mesh"), ("/nonexistent/hero.glb", "reading the character")] {
        let args = ["generate", "--program", "stand", "--character", file, "--out", out.to_str().unwrap()];
        let run = scenewalk(&args);
        assert!(!run.status.success(), "{file} was taken as a character");
        let err = String::from_utf8_lossy(&run.stderr);
        assert!(err.contains(needle) && !err.contains("panicked"), "{file}: {err}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
