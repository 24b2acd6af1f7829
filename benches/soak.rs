//! Soak and load: the figures of "runs for hours" (not timed tests; the numbers are in the README).
//! `cargo bench --profile dev --bench soak` runs, in one process:
//! 1. `SOAK_PROGRAMS` (500) programs of the default scene's program file, one take each, seeds 0..,
//!    with the resident memory at the start, the middle and the end;
//! 2. 50 scene loads along the app loader's path (import from GLB bytes, analysis, label corrections);
//! 3. a take of 6 characters with 20-step programs in a small room (the procedural bedroom);
//! 4. 100 takes cancelled at random stages (a random count of the take's cancellation polls), each
//!    followed by the time from the cancel to the take's return;
//!
//! and exits non-zero when memory grows by more than `GROWTH_MIB` between the middle and the end of a
//! soak. The lost-device fallback is a test (`tests/gpu_kernels.rs`), as it needs a device of its own.

use std::cell::Cell;
use std::sync::Arc;
use std::time::Instant;

use rand::{Rng, SeedableRng, seq::IndexedRandom};
use rand_chacha::ChaCha8Rng;
use scenewalk::{
    body::BodyModel,
    gpu::Compute,
    nn::Backend,
    scene::{self, Scene, SceneAnalysis, labels::Labels},
    synth::{
        networks::Networks,
        program::{self, RunError},
        steps,
        take::{self, CharacterProgram, TakeInputs},
    },
};

/// Memory may grow this much between the middle and the end of a soak (allocator slack, caches).
const GROWTH_MIB: f64 = 48.0;

fn rss_mib() -> f64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let kb = status.lines().find(|l| l.starts_with("VmRSS:")).and_then(|l| l.split_whitespace().nth(1));
    kb.and_then(|k| k.parse::<f64>().ok()).map_or(0.0, |kb| kb / 1024.0)
}

struct Room {
    scene: Scene,
    analysis: SceneAnalysis,
}

fn room(scene: Scene) -> Room {
    let analysis = scene::analyse(Arc::new(scene.clone()), Default::default(), |_| {}, || false).expect("analysis");
    Room { scene, analysis }
}

/// One character per program, started on open floor near the middle, as `generate` does.
fn characters(room: &Room, programs: &[Vec<steps::Step>]) -> Vec<CharacterProgram> {
    let grid = &room.analysis.walkable;
    let centre = (grid.cell_center(0, 0) + grid.cell_center(grid.width - 1, grid.depth - 1)) * 0.5;
    let spots = grid.start_spots(centre, &vec![None; programs.len()]);
    programs
        .iter()
        .zip(spots)
        .map(|(steps, spot)| CharacterProgram {
            steps: steps.clone(),
            start: program::standing_start(BodyModel::canonical(), &room.analysis, spot, 0.0).expect("a start"),
            keep: None,
            style: None,
            body: None,
        })
        .collect()
}

fn inputs<'a>(
    room: &'a Room,
    networks: &'a Networks,
    compute: &'a Compute,
    chars: &'a [CharacterProgram],
    seed: u64,
) -> TakeInputs<'a> {
    TakeInputs {
        scene: &room.scene,
        analysis: &room.analysis,
        model: BodyModel::canonical(),
        networks,
        compute,
        characters: chars,
        seed,
        avoid: &[],
        metrics: false,
        base: Default::default(),
        anchors: Default::default(),
    }
}

fn resolve(room: &Room, text: &str) -> Vec<steps::Step> {
    steps::resolve(&steps::parse(text).expect("parse"), &room.analysis).expect("resolve")
}

fn report_growth(what: &str, marks: &[(usize, f64)]) -> bool {
    let line: Vec<String> = marks.iter().map(|(n, m)| format!("{m:.0} MiB after {n}")).collect();
    println!("{what}: resident memory {}", line.join(", "));
    let (mid, end) = (marks[marks.len() / 2].1, marks[marks.len() - 1].1);
    let ok = end - mid <= GROWTH_MIB;
    if !ok {
        println!("  GROWTH: {:.0} MiB from the middle to the end (bound {GROWTH_MIB} MiB)", end - mid);
    }
    ok
}

fn main() {
    let count = |name: &str, default: usize| std::env::var(name).ok().and_then(|s| s.parse().ok()).unwrap_or(default);
    let backend = Backend::default_native();
    let networks = Networks::load(backend).expect("the committed networks");
    let compute = Compute::cpu_only();
    let default = room(scene::procedural::default_scene());
    let lines: Vec<String> = steps::program_lines(
        &std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/rooms/default.programs"))
            .expect("programs"),
    )
    .into_iter()
    .map(str::to_owned)
    .collect();
    let mut ok = true;
    println!("backend {}; start: {:.0} MiB", backend.name(), rss_mib());

    // 1. Programs in one process.
    let n = count("SOAK_PROGRAMS", 500);
    let (t0, mut marks, mut reached, mut steps_total) = (Instant::now(), vec![(0, rss_mib())], 0, 0);
    for k in 0..n {
        let chars = characters(&default, &[resolve(&default, &lines[k % lines.len()])]);
        let take =
            pollster::block_on(take::run(&inputs(&default, &networks, &compute, &chars, k as u64), &|_| {}, &|| false))
                .expect("take");
        for (outcome, _) in &take.characters {
            if let Ok(t) = outcome {
                reached += t.result.steps.iter().filter(|s| s.reached).count();
                steps_total += t.result.steps.len();
            }
        }
        if (k + 1) % (n / 4).max(1) == 0 {
            marks.push((k + 1, rss_mib()));
        }
    }
    println!(
        "{n} programs: {reached}/{steps_total} steps reached, {:.2} s per program",
        t0.elapsed().as_secs_f64() / n as f64
    );
    ok &= report_growth("programs", &marks);

    // 2. Scene loads along the app loader's path.
    let loads = count("SOAK_LOADS", 50);
    let glb = scene::export::to_glb(&default.scene).expect("export");
    let labels =
        Labels::from_json(r#"{"objects": {"sofa_1": {"category": "sofa"}}}"#, "soak.labels.json").expect("labels");
    let (t0, mut marks) = (Instant::now(), vec![(0, rss_mib())]);
    for k in 0..loads {
        let s = scene::import::from_bytes(&glb, "soak.glb", None).expect("import");
        let mut a = scene::analyse(Arc::new(s), Default::default(), |_| {}, || false).expect("analysis");
        labels.apply(&mut a);
        drop(a);
        if (k + 1) % (loads / 4).max(1) == 0 {
            marks.push((k + 1, rss_mib()));
        }
    }
    println!("{loads} scene loads: {:.2} s each", t0.elapsed().as_secs_f64() / loads as f64);
    ok &= report_growth("scene loads", &marks);

    // 3. Six characters with 20-step programs in a small room.
    let bedroom = room(scene::procedural::generate(&scene::procedural::RoomSpec {
        layout: scene::procedural::Layout::Bedroom,
        seed: 0,
    }));
    let afford: Vec<String> = bedroom
        .analysis
        .objects
        .iter()
        .flat_map(|o| o.affordances.iter().map(move |a| format!("{}@{}", a.label(), o.name)))
        .filter(|s| ["sit@", "lie@", "stand@", "squat@", "reach@"].iter().any(|a| s.starts_with(a)))
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    let programs: Vec<Vec<steps::Step>> = (0..6)
        .map(|_| {
            let text: Vec<&str> = (0..20).map(|_| afford.choose(&mut rng).expect("affordances").as_str()).collect();
            resolve(&bedroom, &text.join("; "))
        })
        .collect();
    let chars = characters(&bedroom, &programs);
    let t0 = Instant::now();
    let take = pollster::block_on(take::run(&inputs(&bedroom, &networks, &compute, &chars, 6), &|_| {}, &|| false))
        .expect("take");
    let (mut reached, mut conflicts, mut replans, mut frames) = (0, 0, 0, 0);
    for (outcome, _) in &take.characters {
        if let Ok(t) = outcome {
            reached += t.result.steps.iter().filter(|s| s.reached).count();
            conflicts += t.conflicts;
            replans += t.replans;
            frames = frames.max(t.result.refined.len());
        }
    }
    println!(
        "6 characters x 20 steps in the bedroom: {reached}/120 steps reached, {frames} frames, {replans} re-plans, \
         {conflicts} frames too close, {:.1} s, {:.0} MiB",
        t0.elapsed().as_secs_f64(),
        rss_mib()
    );

    // 4. Cancels at random stages: how many polls one take makes, then a cancel after a random share.
    let chars = characters(&default, &[resolve(&default, &lines[0])]);
    // The longest stretch between two polls is the longest a cancel can wait.
    let (polls, last, gap) = (Cell::new(0usize), Cell::new(Instant::now()), Cell::new(0.0f64));
    let (stage, gap_stage) = (Cell::new("start"), Cell::new("start"));
    let progress = |e: take::TakeEvent| {
        if let take::TakeEvent::Progress { stage: s, .. } = e {
            stage.set(s.name());
        }
    };
    pollster::block_on(take::run(&inputs(&default, &networks, &compute, &chars, 0), &progress, &|| {
        polls.set(polls.get() + 1);
        if last.get().elapsed().as_secs_f64() > gap.get() {
            gap.set(last.get().elapsed().as_secs_f64());
            gap_stage.set(stage.get());
        }
        last.set(Instant::now());
        false
    }))
    .expect("take");
    let total = polls.get();
    let (mut cancelled, mut finished, mut worst) = (0, 0, 0.0f64);
    let mut marks = vec![(0, rss_mib())];
    for k in 0..100 {
        let at = rng.random_range(0..total);
        let (seen, flagged) = (Cell::new(0usize), Cell::new(None::<Instant>));
        let stop = || {
            seen.set(seen.get() + 1);
            if seen.get() > at && flagged.get().is_none() {
                flagged.set(Some(Instant::now()));
            }
            flagged.get().is_some()
        };
        match pollster::block_on(take::run(&inputs(&default, &networks, &compute, &chars, k), &|_| {}, &stop)) {
            Err(RunError::Cancelled) => cancelled += 1,
            Ok(_) => finished += 1,
            Err(e) => panic!("cancel {k}: {e}"),
        }
        if let Some(t) = flagged.get() {
            worst = worst.max(t.elapsed().as_secs_f64());
        }
        if (k + 1) % 25 == 0 {
            marks.push((k as usize + 1, rss_mib()));
        }
    }
    println!(
        "100 cancels (a take polls {total} times, at most {:.0} ms apart, in {}): {cancelled} cancelled, \
         {finished} finished first; slowest return after a poll saw the cancel {:.0} ms",
        gap.get() * 1000.0,
        gap_stage.get(),
        worst * 1000.0
    );
    ok &= report_growth("cancels", &marks);
    let again = pollster::block_on(take::run(&inputs(&default, &networks, &compute, &chars, 0), &|_| {}, &|| false));
    println!("a take after the cancels: {}", if again.is_ok() { "runs" } else { "FAILS" });
    ok &= again.is_ok();
    if !ok {
        std::process::exit(1);
    }
}
