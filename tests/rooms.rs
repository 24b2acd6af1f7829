//! The rooms furnished from the Quaternius pack (assets/rooms/*.json): each composes, exports a GLB
//! the Khronos validator accepts, re-imports with its objects and a floor, and every one of its
//! benchmark programs (assets/rooms/*.programs) parses and resolves against it. Bad plans give errors.

mod common;

use std::path::{Path, PathBuf};
use std::sync::Arc;

use scenewalk::scene::{self, AnalysisOptions, SceneAnalysis, compose};
use scenewalk::synth::steps;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn furniture() -> Option<PathBuf> {
    let dir = root().join("../shared/data/furniture/quaternius-house-interior");
    if !dir.is_dir() {
        eprintln!("note: {} is missing; room test skipped", dir.display());
        return None;
    }
    Some(dir)
}

fn analyse(scene: scene::Scene) -> SceneAnalysis {
    scene::analyse(Arc::new(scene), AnalysisOptions::default(), |_| {}, || false).unwrap()
}

fn programs_resolve(name: &str, analysis: &SceneAnalysis) {
    let text = std::fs::read_to_string(root().join(format!("assets/rooms/{name}.programs"))).unwrap();
    let lines = steps::program_lines(&text);
    assert_eq!(lines.len(), 20, "{name}: 20 programs");
    for line in lines {
        let specs = steps::parse(line).unwrap_or_else(|e| panic!("{name}: '{line}': {e}"));
        assert_eq!(specs.len(), 3, "{name}: '{line}'");
        steps::resolve(&specs, analysis).unwrap_or_else(|e| panic!("{name}: '{line}': {e}"));
    }
}

#[test]
fn furnished_rooms_compose_validate_and_afford_their_programs() {
    let Some(furniture) = furniture() else { return };
    let dir = common::TempDir::new("rooms");
    for name in ["quaternius_living", "quaternius_bedroom", "quaternius_studio"] {
        let plan = compose::load_plan(&root().join(format!("assets/rooms/{name}.json"))).unwrap();
        let scene = compose::compose(&plan, &furniture).unwrap();
        let glb = dir.0.join(format!("{name}.glb"));
        std::fs::write(&glb, scene::export::to_glb(&scene).unwrap()).unwrap();
        common::validate_gltf(&glb);

        let back = scene::import::from_path(&glb, None).unwrap();
        assert_eq!(back.frame.scale, 1.0, "{name}: a composed room is in metres");
        for item in &plan.items {
            assert!(back.object(&item.name).is_some(), "{name}: {} lost in the round trip", item.name);
        }
        let analysis = analyse(back);
        assert!(analysis.floor.height.abs() < 0.01, "{name}: floor at {}", analysis.floor.height);
        assert!(
            analysis.walkable.walkable_fraction() > 0.4,
            "{name}: walkable {}",
            analysis.walkable.walkable_fraction()
        );
        programs_resolve(name, &analysis);
    }
}

#[test]
fn the_default_scene_affords_its_programs() {
    programs_resolve("default", &analyse(scene::procedural::default_scene()));
}

#[test]
fn bad_plans_are_refused_with_the_reason() {
    let Some(furniture) = furniture() else { return };
    let plan = |items: &str| -> compose::RoomPlan {
        serde_json::from_str(&format!(r#"{{"name": "bad", "size": [4.0, 4.0], "scale": 0.5, "items": [{items}]}}"#))
            .unwrap()
    };
    let err = |p: &compose::RoomPlan| compose::compose(p, &furniture).unwrap_err().to_string();
    let through = plan(r#"{"model": "Couch_Large1", "name": "sofa_1", "at": [1.5, 0.0]}"#);
    assert!(err(&through).contains("reaches through a wall"), "{}", err(&through));
    let overlapping = plan(
        r#"{"model": "Chair_1", "name": "chair_1", "at": [0.0, 0.0]}, {"model": "Chair_1", "name": "chair_2", "at": [0.1, 0.0]}"#,
    );
    assert!(err(&overlapping).contains("overlaps 'chair_1'"), "{}", err(&overlapping));
    let missing = plan(r#"{"model": "No_Such_Model", "name": "thing", "at": [0.0, 0.0]}"#);
    assert!(err(&missing).contains("No_Such_Model"), "{}", err(&missing));
    let twice = plan(r#"{"model": "Chair_1", "name": "floor", "at": [0.0, 0.0]}"#);
    assert!(err(&twice).contains("two pieces are called 'floor'"), "{}", err(&twice));
    assert!(
        serde_json::from_str::<compose::RoomPlan>(
            r#"{"name": "x", "size": [4, 4], "scale": 0.5, "items": [], "extra": 1}"#
        )
        .is_err()
    );
}

/// The bare-action programs of the stripped rooms name no object: every target comes from what the
/// geometry affords.
#[test]
fn bare_programs_name_no_object() {
    let text = std::fs::read_to_string(root().join("assets/rooms/bare.programs")).unwrap();
    let lines = steps::program_lines(&text);
    assert_eq!(lines.len(), 20);
    for line in lines {
        let specs = steps::parse(line).unwrap_or_else(|e| panic!("'{line}': {e}"));
        assert_eq!(specs.len(), 3, "'{line}'");
        assert!(specs.iter().all(|s| s.target == steps::TargetSpec::Anywhere), "'{line}'");
    }
}

/// The programs said in words at the default scene's windows (assets/rooms/windows.programs) parse,
/// and each names a window of the default scene among its steps' objects.
#[test]
fn the_window_programs_resolve_on_the_default_scene() {
    let analysis = analyse(scene::procedural::default_scene());
    let text = std::fs::read_to_string(root().join("assets/rooms/windows.programs")).unwrap();
    let lines = steps::program_lines(&text);
    assert_eq!(lines.len(), 5);
    for line in lines {
        let specs = steps::parse(line).unwrap_or_else(|e| panic!("'{line}': {e}"));
        let resolved = steps::resolve(&specs, &analysis).unwrap_or_else(|e| panic!("'{line}': {e}"));
        let windows =
            resolved.iter().flat_map(|s| &s.objects).filter(|&&i| analysis.objects[i].name.starts_with("window_"));
        assert!(windows.count() > 0, "'{line}': no window among its targets");
    }
}

/// The programs said with places at the default scene (assets/rooms/places.programs: "the chair by
/// the window", "sit at the desk") parse and resolve, each step to what affords it.
#[test]
fn the_place_programs_resolve_on_the_default_scene() {
    let analysis = analyse(scene::procedural::default_scene());
    let text = std::fs::read_to_string(root().join("assets/rooms/places.programs")).unwrap();
    let lines = steps::program_lines(&text);
    assert_eq!(lines.len(), 5);
    for line in lines {
        let specs = steps::parse(line).unwrap_or_else(|e| panic!("'{line}': {e}"));
        let resolved = steps::resolve(&specs, &analysis).unwrap_or_else(|e| panic!("'{line}': {e}"));
        for s in resolved.iter().filter(|s| s.spec.action.needs() != scene::affordance::Affordance::StandOn) {
            let need = s.spec.action.needs();
            assert!(!s.objects.is_empty(), "'{line}': `{}` has no target", s.spec);
            assert!(
                s.objects.iter().all(|&i| analysis.objects[i].affordances.contains(&need)),
                "'{line}': `{}`",
                s.spec
            );
        }
    }
}
