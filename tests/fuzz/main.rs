//! The fuzzing harness: seeded mutations of every kind of file a user can hand scenewalk (scenes as GLB
//! and glTF, motion as BVH, ASF/AMC, DeepMimic and GLB, the body GLB, action programs, model cards and
//! ONNX files, room plans, label sidecars, the matching database), each run through the same entry
//! point the app and the CLI use, then through what follows it (analysis, export, retargeting,
//! resolving a program). It asserts zero panics (also ones a guard inside the library caught), zero
//! hangs (a watchdog per case), and that every error names the file it was given.
//!
//! `SCENEWALK_FUZZ_SEED` (default 1) picks the corpus; `SCENEWALK_FUZZ_SCALE` (default 1) multiplies
//! the number of cases (4,312 at 1). The cases that once crashed are regression tests below.

mod mutate;
mod seeds;

use std::sync::{Arc, Mutex, mpsc};
use std::time::{Duration, Instant};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use scenewalk::{
    body::BodyModel,
    motion::{self, FileBytes, LoadOptions},
    nn::{Backend, Model, ModelCard, Tensor},
    scene::{self, compose::RoomPlan, labels::Labels},
    synth::steps,
};

/// Longest a single case may take before it counts as a hang (a debug build on 2 busy cores).
const HANG: Duration = Duration::from_secs(60);
const WORKER: &str = "fuzz-worker";

/// One input kind: how many cases, and how one mutated input is run. `Err` carries the error text.
struct Target {
    name: &'static str,
    cases: usize,
    run: Box<RunCase>,
}

/// Draws case `i` from the generator and runs it.
type RunCase = dyn Fn(&mut ChaCha8Rng, usize) -> Case + Send + Sync;

/// One case's outcome: what was mutated, and the error (if any) with the file labels one of which it
/// must name.
struct Case {
    what: String,
    files: Vec<String>,
    result: Result<(), String>,
}

fn scale() -> usize {
    std::env::var("SCENEWALK_FUZZ_SCALE").ok().and_then(|s| s.parse().ok()).unwrap_or(1)
}

fn corpus_seed() -> u64 {
    std::env::var("SCENEWALK_FUZZ_SEED").ok().and_then(|s| s.parse().ok()).unwrap_or(1)
}

#[test]
fn no_input_crashes_hangs_or_goes_unnamed() {
    let panics: Arc<Mutex<Vec<String>>> = Arc::default();
    let seen = panics.clone();
    let previous = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        if std::thread::current().name() == Some(WORKER) {
            // Where in our code it happened: the backtrace's frames of this crate.
            let trace = std::backtrace::Backtrace::force_capture().to_string();
            let ours: Vec<&str> = trace.lines().filter(|l| l.contains("./src/")).take(4).map(str::trim).collect();
            seen.lock().expect("panic log").push(format!("{info} [{}]", ours.join(" < ")));
        } else {
            previous(info);
        }
    }));

    let seeds = Arc::new(seeds::Seeds::build());
    let targets = targets(&seeds);
    let mut failures = Vec::new();
    let mut report = Vec::new();
    for target in targets {
        let t0 = Instant::now();
        let cases = target.cases * scale();
        let (tx, rx) = mpsc::channel::<(usize, Option<Case>)>();
        let name = target.name;
        let worker = std::thread::Builder::new()
            .name(WORKER.into())
            .stack_size(64 << 20)
            .spawn(move || {
                let mut rng = ChaCha8Rng::seed_from_u64(corpus_seed() ^ hash(name));
                for i in 0..cases {
                    let _ = tx.send((i, None));
                    // A panic is logged by the hook; the worker goes on with the next case.
                    let case = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| (target.run)(&mut rng, i)))
                        .unwrap_or_else(|_| Case {
                            what: "see the panic".into(),
                            files: vec![],
                            result: Err("panicked".into()),
                        });
                    let _ = tx.send((i, Some(case)));
                }
            })
            .expect("spawn the worker");
        let (mut errors, mut oks) = (0, 0);
        let mut current = 0;
        loop {
            match rx.recv_timeout(HANG) {
                Ok((i, None)) => current = i,
                Ok((i, Some(case))) => {
                    let caught: Vec<String> = std::mem::take(&mut *panics.lock().expect("panic log"));
                    if !caught.is_empty() {
                        failures.push(format!("{name} case {i} ({}): panicked: {}", case.what, caught.join(" | ")));
                    }
                    match &case.result {
                        Ok(()) => oks += 1,
                        Err(e) => {
                            errors += 1;
                            if !case.files.is_empty() && !case.files.iter().any(|f| e.contains(f.as_str())) {
                                failures.push(format!(
                                    "{name} case {i} ({}): the error does not name {:?}: {e}",
                                    case.what, case.files
                                ));
                            }
                        }
                    }
                }
                Err(mpsc::RecvTimeoutError::Disconnected) => break,
                Err(mpsc::RecvTimeoutError::Timeout) => {
                    panic!("{name} case {current} hangs (over {} s); corpus seed {}", HANG.as_secs(), corpus_seed())
                }
            }
        }
        if worker.join().is_err() {
            failures.push(format!("{name}: the worker died (a panic outside any case)"));
        }
        report.push(format!(
            "{name}: {cases} cases, {errors} errors, {oks} accepted, {:.1} s",
            t0.elapsed().as_secs_f32()
        ));
    }
    let _ = std::panic::take_hook();
    eprintln!("fuzz corpus seed {}:\n  {}", corpus_seed(), report.join("\n  "));
    assert!(failures.is_empty(), "{} failing cases:\n{}", failures.len(), failures.join("\n"));
}

fn hash(name: &str) -> u64 {
    name.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3))
}

fn case(what: String, files: &[&str], result: Result<(), String>) -> Case {
    Case { what, files: files.iter().map(|f| f.to_string()).collect(), result }
}

fn targets(seeds: &Arc<seeds::Seeds>) -> Vec<Target> {
    let s = seeds.clone();
    let scene_glb = Target {
        name: "scene GLB",
        cases: 900,
        run: Box::new(move |rng, i| {
            let (bytes, what) = s.scene_glb(rng);
            // The analysis is the slow part: it follows every 8th import that succeeds.
            case(what, &["fuzz.glb"], import_and_follow(&bytes, "fuzz.glb", i % 8 == 0))
        }),
    };
    let s = seeds.clone();
    let scene_gltf = Target {
        name: "scene glTF",
        cases: 200,
        run: Box::new(move |rng, _| {
            let (bytes, what) = s.scene_gltf(rng);
            case(what, &["fuzz.gltf"], import_and_follow(&bytes, "fuzz.gltf", false))
        }),
    };
    let s = seeds.clone();
    let motion_glb = Target {
        name: "motion GLB",
        cases: 300,
        run: Box::new(move |rng, _| {
            let (bytes, what) = s.motion_glb(rng);
            // The reader of our own exports takes no file name (nor does the body's): no name to check.
            let r = motion::glb_to_poses(&bytes).map(drop).map_err(|e| e.to_string());
            case(what, &[], r)
        }),
    };
    let s = seeds.clone();
    let body = Target {
        name: "body GLB",
        cases: 100,
        run: Box::new(move |rng, _| {
            let (bytes, what) = s.body_glb(rng);
            let r = BodyModel::from_glb(&bytes, &s.body_points).map(drop).map_err(|e| e.to_string());
            case(what, &[], r)
        }),
    };
    let s = seeds.clone();
    let bvh = Target {
        name: "BVH",
        cases: 500,
        run: Box::new(move |rng, _| {
            let (text, what) = s.bvh(rng);
            case(what, &["fuzz.bvh"], load_motion(FileBytes { name: "fuzz.bvh", bytes: text.as_bytes() }, None))
        }),
    };
    let s = seeds.clone();
    let amc = Target {
        name: "ASF/AMC",
        cases: 500,
        run: Box::new(move |rng, i| {
            let (asf, amc, what) = s.asf_amc(rng, i);
            let asf = FileBytes { name: "fuzz.asf", bytes: asf.as_bytes() };
            let r = load_motion(FileBytes { name: "fuzz.amc", bytes: amc.as_bytes() }, Some(asf));
            // A damaged skeleton may parse and then not fit the clip: the clip's error names the clip.
            case(what, &["fuzz.asf", "fuzz.amc"], r)
        }),
    };
    let s = seeds.clone();
    let deepmimic = Target {
        name: "DeepMimic JSON",
        cases: 300,
        run: Box::new(move |rng, _| {
            let (text, what) = s.deepmimic(rng);
            case(what, &["fuzz.txt"], load_motion(FileBytes { name: "fuzz.txt", bytes: text.as_bytes() }, None))
        }),
    };
    let s = seeds.clone();
    let program = Target {
        name: "action program",
        cases: 500,
        run: Box::new(move |rng, _| {
            let (text, what) = s.program(rng);
            let r = steps::parse(&text)
                .and_then(|specs| steps::resolve(&specs, &s.analysis.lock().expect("analysis")))
                .map(drop)
                .map_err(|e| e.to_string());
            // A program is no file: its errors name the step, or say it is empty.
            case(what, &["step ", "the program is empty"], r)
        }),
    };
    let s = seeds.clone();
    let card = Target {
        name: "model card",
        cases: 300,
        run: Box::new(move |rng, _| {
            let (text, what) = s.card(rng);
            let r = ModelCard::from_json(&text, "fuzz.json").map(drop).map_err(|e| e.to_string());
            case(what, &["fuzz.json"], r)
        }),
    };
    let s = seeds.clone();
    let onnx = Target {
        name: "ONNX",
        cases: 200,
        run: Box::new(move |rng, _| {
            let (bytes, card, what) = s.onnx(rng);
            let r = Model::from_bytes(&bytes, &card, "fuzz.json", Backend::Builtin)
                .and_then(|m| m.run(&[("z", Tensor::zeros(vec![1, 8])), ("cond", Tensor::zeros(vec![1, 4]))]))
                .map(drop)
                .map_err(|e| e.to_string());
            // A model's errors name its ONNX file (the card's `file`) or the card.
            let file = if r.as_ref().is_err_and(|e| e.contains("fuzz.json")) { "fuzz.json" } else { "tiny_mlp.onnx" };
            case(what, &[file], r)
        }),
    };
    let s = seeds.clone();
    let plan = Target {
        name: "room plan",
        cases: 200,
        run: Box::new(move |rng, i| {
            let (text, what) = s.plan(rng);
            let r = RoomPlan::from_json(&text, "fuzz_plan.json").and_then(|plan| {
                // Composing reads the furniture: every 10th plan, where the pack is present.
                match (&s.furniture, i % 10) {
                    (Some(dir), 0) => scene::compose::compose(&plan, dir).map(drop),
                    _ => Ok(()),
                }
            });
            // The plan's own faults name the plan; a model it names that is not there names that model.
            case(what, &["fuzz_plan.json", s.plan_name.as_str(), ".glb"], r.map_err(|e| e.to_string()))
        }),
    };
    let s = seeds.clone();
    let labels = Target {
        name: "label sidecar",
        cases: 300,
        run: Box::new(move |rng, _| {
            let (text, what) = s.labels(rng);
            let r = Labels::from_json(&text, "fuzz.labels.json").map(|l| {
                let mut a = s.analysis.lock().expect("analysis");
                let (objects, warnings) = (a.objects.clone(), a.warnings.len());
                l.apply(&mut a);
                a.objects = objects;
                a.warnings.truncate(warnings);
            });
            case(what, &["fuzz.labels.json"], r.map_err(|e| e.to_string()))
        }),
    };
    let s = seeds.clone();
    let matching = Target {
        name: "matching database",
        cases: 12,
        run: Box::new(move |rng, _| {
            let (bytes, what) = s.matching(rng);
            let skel = &BodyModel::canonical().skeleton;
            let r = motion::matching::MatchingDb::from_bytes(skel, &bytes, "matching.bin").map(drop);
            case(what, &["matching.bin"], r.map_err(|e| e.to_string()))
        }),
    };
    vec![scene_glb, scene_gltf, motion_glb, body, bvh, amc, deepmimic, program, card, onnx, plan, labels, matching]
}

/// Import a scene; on success export it again, and (when `analyse`) analyse it.
fn import_and_follow(bytes: &[u8], file: &str, analyse: bool) -> Result<(), String> {
    let scene = scene::import::from_bytes(bytes, file, None).map_err(|e| e.to_string())?;
    scene::export::to_glb(&scene).map_err(|e| format!("{file}: {e}"))?;
    if analyse {
        scene::analyse(Arc::new(scene), Default::default(), |_| {}, || false).map_err(|e| format!("{file}: {e}"))?;
    }
    Ok(())
}

/// Load a motion file as the app does, then retarget it onto the body when its rig is known.
fn load_motion(file: FileBytes<'_>, asf: Option<FileBytes<'_>>) -> Result<(), String> {
    let clip = motion::load_bytes(file, asf, &LoadOptions::default()).map_err(|e| e.to_string())?;
    if motion::rigs::detect(&clip.skeleton).is_some() {
        motion::retarget::retarget(&clip, &BodyModel::canonical().skeleton)
            .map_err(|e| format!("{}: {e}", file.name))?;
    }
    Ok(())
}

/// The inputs that crashed the process before the glTF check: each must be a clear error now.
mod regressions {
    use super::seeds::Seeds;
    use super::*;
    use serde_json::json;

    fn import_error(doc: &serde_json::Value, bin: &[u8]) -> String {
        let bytes = mutate::join_glb(doc, bin);
        scene::import::from_bytes(&bytes, "broken.glb", None).expect_err("a broken file").to_string()
    }

    #[test]
    fn a_position_accessor_past_the_end_is_named() {
        let (mut doc, bin) = mutate::split_glb(&Seeds::scene_seed());
        let n = doc["accessors"].as_array().unwrap().len();
        doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = json!(n + 5);
        let e = import_error(&doc, &bin);
        assert!(e.contains("broken.glb") && e.contains(&format!("accessor {}", n + 5)), "{e}");
    }

    #[test]
    fn a_node_cycle_is_named() {
        let (mut doc, bin) = mutate::split_glb(&Seeds::scene_seed());
        doc["nodes"][0]["children"] = json!([0]);
        let e = import_error(&doc, &bin);
        assert!(e.contains("broken.glb") && e.contains("node 0") && e.contains("cycle"), "{e}");
        let (mut doc, bin) = mutate::split_glb(&Seeds::scene_seed());
        doc["nodes"][1]["children"] = json!([2]);
        doc["nodes"][2]["children"] = json!([1]);
        let e = import_error(&doc, &bin);
        assert!(e.contains("cycle"), "{e}");
    }

    #[test]
    fn a_deep_chain_and_a_shared_child_are_refused() {
        let (mut doc, bin) = mutate::split_glb(&Seeds::scene_seed());
        let first = doc["nodes"].as_array().unwrap().len();
        let chain: Vec<serde_json::Value> = (0..100_000)
            .map(|k| if k + 1 < 100_000 { json!({"children": [first + k + 1]}) } else { json!({}) })
            .collect();
        doc["nodes"].as_array_mut().unwrap().extend(chain);
        doc["scenes"][0]["nodes"].as_array_mut().unwrap().push(json!(first));
        let e = import_error(&doc, &bin);
        assert!(e.contains("deeper than"), "{e}");
        let (mut doc, bin) = mutate::split_glb(&Seeds::scene_seed());
        doc["nodes"][0]["children"] = json!([2]);
        doc["nodes"][1]["children"] = json!([2]);
        let e = import_error(&doc, &bin);
        assert!(e.contains("two parents"), "{e}");
    }

    #[test]
    fn non_finite_and_huge_transforms_are_refused() {
        let (mut doc, bin) = mutate::split_glb(&Seeds::scene_seed());
        doc["nodes"][0]["scale"] = json!([1e39, 1.0, 1.0]);
        let e = import_error(&doc, &bin);
        assert!(e.contains("infinite transform"), "{e}");
        let (mut doc, bin) = mutate::split_glb(&Seeds::scene_seed());
        for node in doc["nodes"].as_array_mut().unwrap() {
            node["scale"] = json!([1e6, 1e6, 1e6]);
        }
        let e = import_error(&doc, &bin);
        assert!(e.contains("m across"), "{e}");
    }
}
