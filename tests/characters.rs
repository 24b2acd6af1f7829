//! Users' characters: every Quaternius humanoid of `../shared/data/characters/quaternius-modular`
//! (men: legs under the hips; women: legs under a `Root` beside them) maps onto the canonical joints,
//! runs a three-step program on its own body (sat on the seat with its feet down, lying on the bed,
//! standing), is measured on its own mesh, and its take exports on its own rig: the file's joint
//! names and count, one animation per step, zero validator errors, BVH on the same joints.
//!
//! Skipped with a note when `../shared/data` is missing; the validator needs node (scripts/install-deps.sh).

mod common;

use std::path::{Path, PathBuf};
use std::sync::{Arc, OnceLock};

use scenewalk::body::{BodyModel, Joint};
use scenewalk::character::{Character, export, mapping};
use scenewalk::gpu::Compute;
use scenewalk::motion::clip::{Clip, ClipMeta};
use scenewalk::nn::Backend;
use scenewalk::scene::{self, Scene, SceneAnalysis};
use scenewalk::synth::networks::Networks;
use scenewalk::synth::take::{self, CharacterProgram, TakeInputs};
use scenewalk::synth::{program, steps};

fn humanoids() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/characters/quaternius-modular");
    let mut files: Vec<PathBuf> = ["men", "women"]
        .iter()
        .filter_map(|s| std::fs::read_dir(dir.join(s)).ok())
        .flatten()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "glb"))
        .collect();
    files.sort();
    if files.is_empty() {
        eprintln!("note: {} is missing; the character tests are skipped", dir.display());
    }
    files
}

fn load(path: &Path) -> Arc<Character> {
    let name = path.file_stem().unwrap().to_string_lossy();
    Arc::new(Character::from_glb(&name, &std::fs::read(path).unwrap()).unwrap_or_else(|e| panic!("{name}: {e}")))
}

fn fixture() -> &'static (Scene, SceneAnalysis, Networks) {
    static F: OnceLock<(Scene, SceneAnalysis, Networks)> = OnceLock::new();
    F.get_or_init(|| {
        let scene = scene::procedural::default_scene();
        let analysis = scene::analyse(Arc::new(scene.clone()), Default::default(), |_| {}, || false).unwrap();
        (scene, analysis, Networks::load(Backend::Builtin).expect("models/ holds the trained networks"))
    })
}

fn run(body: &Arc<Character>, text: &str) -> take::CharacterTake {
    let (scene, analysis, networks) = fixture();
    let grid = &analysis.walkable;
    let centre = (grid.cell_center(0, 0) + grid.cell_center(grid.width - 1, grid.depth - 1)) * 0.5;
    let spot = grid.start_spots(centre, &[None])[0];
    let characters = [CharacterProgram {
        steps: steps::resolve(&steps::parse(text).unwrap(), analysis).unwrap(),
        start: program::standing_start(&body.body, analysis, spot, 0.0).unwrap(),
        keep: None,
        style: None,
        body: Some(body.clone()),
    }];
    let compute = Compute::cpu_only();
    let inputs = TakeInputs {
        scene,
        analysis,
        model: BodyModel::canonical(),
        networks,
        compute: &compute,
        characters: &characters,
        seed: 0,
        avoid: &[],
        metrics: true,
        base: Default::default(),
        anchors: Default::default(),
    };
    let t = pollster::block_on(take::run(&inputs, &|_| {}, &|| false)).unwrap();
    let (outcome, _) = t.characters.into_iter().next().unwrap();
    Arc::unwrap_or_clone(outcome.unwrap_or_else(|e| panic!("{}: {e}", body.name)))
}

#[test]
fn every_humanoid_maps_and_its_rig_moves_as_its_fitted_body() {
    for path in humanoids() {
        let c = load(&path);
        assert!(c.map.check(&c.rig).is_ok());
        for j in mapping::REQUIRED {
            assert!(c.map.get(j).is_some(), "{}: no {}", c.name, j.name());
        }
        assert!((1.6..2.1).contains(&c.height()), "{}: {} m tall", c.name, c.height());
        // Its own proportions: the legs are the rig's, not the canonical body's.
        let leg = c.body.skeleton.leg_length();
        let (hip, ankle) = (c.map.get(Joint::LeftUpLeg).unwrap(), c.map.get(Joint::LeftFoot).unwrap());
        let rig_leg = c.rig.rest_position(hip).y - c.rig.rest_position(ankle).y;
        assert!((leg - rig_leg).abs() < 0.05, "{}: fitted leg {leg} against the rig's {rig_leg}", c.name);
        assert!(c.body.points.len() > 500, "{}: {} body points", c.name, c.body.points.len());
    }
}

/// Every humanoid reaches every step; at least 95 % of the steps are judged right (one seed each; 63
/// of 63 when written, 61 before the sit anchors weighed how much of the buttocks is over the seat).
#[test]
fn every_humanoid_sits_lies_and_stands_on_its_own_body() {
    let (_, analysis, _) = fixture();
    let program = "sit; lie; stand";
    let (mut judged, mut wrong) = (0, Vec::new());
    for path in humanoids() {
        let c = load(&path);
        let t = run(&c, program);
        let r = &t.result;
        assert_eq!(r.reached(), 3, "{}: {:?}", c.name, r.steps);
        let steps = steps::resolve(&steps::parse(program).unwrap(), analysis).unwrap();
        // Judged and measured on this character's mesh, not the mannequin's.
        let m = take::character_metrics(&c.body, analysis, &take::measured(r, &steps));
        for (k, j) in m.judgements.iter().enumerate() {
            let j = j.as_ref().unwrap_or_else(|| panic!("{}: step {k} not judged", c.name));
            judged += 1;
            if !j.right {
                wrong.push(format!("{} step {k}: {:?}", c.name, j.why));
            }
        }
        assert!(m.refined.non_collision > 0.97, "{}: non-collision {}", c.name, m.refined.non_collision);
        assert!(m.refined.contact > 0.9, "{}: contact {}", c.name, m.refined.contact);
    }
    eprintln!("{} of {judged} steps judged right; wrong: {wrong:?}", judged - wrong.len());
    assert!(wrong.len() * 20 <= judged, "{} of {judged} steps judged wrong: {wrong:#?}", wrong.len());
}

#[test]
fn a_take_exports_on_the_characters_own_rig() {
    let Some(path) = humanoids().into_iter().find(|p| p.ends_with("women/Witch.glb")) else { return };
    let c = load(&path);
    let t = run(&c, "sit; stand");
    let steps: Vec<(String, Option<usize>)> = t.result.steps.iter().map(|s| (s.step.clone(), s.frame)).collect();
    let spans = export::step_spans(&steps, &t.result.labels, t.result.refined.len());
    assert_eq!(spans.len(), 2);
    let meta = ClipMeta {
        dataset: "scenewalk".into(),
        files: Vec::new(),
        performer: "generated".into(),
        style: None,
        content: "test".into(),
        licence: "test".into(),
        derived: Some("generated".into()),
    };
    let clips: Vec<Clip> = spans
        .iter()
        .map(|(name, range)| Clip {
            name: name.clone(),
            meta: meta.clone(),
            poses: t.result.refined[range.clone()].to_vec(),
            labels: t.result.labels[range.clone()].to_vec(),
            contacts: Vec::new(),
        })
        .collect();
    let bytes = export::to_glb(&c, &clips, None, &[]).unwrap();

    let gltf = gltf::Gltf::from_slice(&bytes).unwrap();
    let skin = gltf.skins().next().unwrap();
    let names: Vec<&str> = skin.joints().map(|j| j.name().unwrap()).collect();
    let original = gltf::Gltf::from_slice(&std::fs::read(&path).unwrap()).unwrap();
    let own: Vec<&str> = original.skins().next().unwrap().joints().map(|j| j.name().unwrap()).collect();
    assert_eq!(names.len(), own.len());
    let (mut a, mut b) = (names.clone(), own.clone());
    a.sort_unstable();
    b.sort_unstable();
    assert_eq!(a, b, "the export's joints are the file's");
    let animations: Vec<&str> = gltf.animations().map(|a| a.name().unwrap()).collect();
    assert_eq!(animations, vec!["sit", "stand"]);

    let dir = common::TempDir::new("character-export");
    let file = dir.0.join("take.glb");
    std::fs::write(&file, &bytes).unwrap();
    let report = common::validate_gltf(&file);
    assert_eq!(report["numWarnings"], 0, "validator warnings:\n{report:#}");

    let bvh = export::to_bvh(&c, &clips[0]);
    let back = scenewalk::motion::bvh::parse_bvh(&bvh, "take", 0.01).unwrap();
    assert_eq!(back.skeleton.joints.len(), own.len());
    assert!(own.iter().all(|n| back.skeleton.joints.iter().any(|j| j.name == *n)));
}
