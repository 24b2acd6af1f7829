//! `scenewalk generate` and `scenewalk eval`: takes headless, through the same [`crate::synth::take`]
//! the app runs. `--program "P1 | P2"` gives one program per character.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context as _, bail};
use clap::Args;
use serde_json::json;

use super::{LayoutArg, SceneInput};
use crate::body::BodyModel;
use crate::character::Character;
use crate::eval::judge::Expect;
use crate::eval::report;
use crate::gpu::{Compute, GpuContext};
use crate::nn::Backend;
use crate::scene::{self, AnalysisOptions, Scene, SceneAnalysis};
use crate::synth::export::{Format, encode};
use crate::synth::networks::Networks;
use crate::synth::program::{self, MotionBase};
use crate::synth::steps;
use crate::synth::take::{self, AnchorMethod, CharacterProgram, CharacterTake, Take, TakeInputs};

#[derive(Args)]
pub struct ProgramArgs {
    /// The scene (.glb / .gltf); without it, the default generated apartment.
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Corrections of the scene's analysis; by default its sidecar `<scene>.labels.json`.
    #[arg(long)]
    labels: Option<PathBuf>,
    /// Steps such as "sit@sofa_1; lie@bed; stand@(1.2,0.4)"; a bare action means anywhere.
    /// "P1 | P2 | P3" gives each character its own program.
    #[arg(long, required_unless_present = "programs", conflicts_with = "programs")]
    program: Option<String>,
    /// A file of programs, one take per line (# starts a comment); `eval` runs each for --takes seeds.
    #[arg(long)]
    programs: Option<PathBuf>,
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Run the compute kernels on the GPU (software Vulkan is slower than the CPU twins).
    #[arg(long)]
    gpu: bool,
    /// `eval`: the motion data folder whose val walking clips the figures are shown beside.
    #[arg(long, default_value = "../shared/data")]
    data: PathBuf,
    /// `eval`: how many real val walking clips to measure (0: none).
    #[arg(long, default_value_t = 12)]
    real_clips: usize,
    /// Where the walking comes from: motion matching over the real clips along the route as the Path
    /// Refiner refines it with the Motion Synthesizer's upper body (full), with only one of the two
    /// (refined, synthesized), along the planned route as matched (matching), or the paper's networks.
    #[arg(long, value_enum, default_value_t = BaseArg::Full)]
    base: BaseArg,
    /// The anchor-placing parts (the paper's Table 2): the sampling strategy S and the Place Refiner
    /// R (sampling-refiner, the default), S alone, or neither (baseline: the best-fitting candidate).
    #[arg(long, value_enum, default_value_t = AnchorsArg::SamplingRefiner)]
    anchors: AnchorsArg,
    /// Walking style per character ("elderly | any"; one style for all when there is one): a
    /// Bandai-Namco style of the matching database, or "any".
    #[arg(long, default_value = "any")]
    style: String,
    /// A rigged humanoid (.glb / .gltf) per character ("F1 | F2"; one for all when there is one;
    /// "mannequin" for the canonical body): it plans, collides and is measured with its own body, and
    /// `--out take.glb` / `.bvh` is written on its own skeleton.
    #[arg(long)]
    character: Option<String>,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum BaseArg {
    Full,
    Refined,
    Synthesized,
    Matching,
    Network,
}

impl From<BaseArg> for MotionBase {
    fn from(b: BaseArg) -> MotionBase {
        match b {
            BaseArg::Full => MotionBase::Full,
            BaseArg::Refined => MotionBase::RefinedMatching,
            BaseArg::Synthesized => MotionBase::SynthesizedMatching,
            BaseArg::Matching => MotionBase::Matching,
            BaseArg::Network => MotionBase::Network,
        }
    }
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum AnchorsArg {
    Baseline,
    Sampling,
    SamplingRefiner,
}

impl From<AnchorsArg> for AnchorMethod {
    fn from(a: AnchorsArg) -> AnchorMethod {
        match a {
            AnchorsArg::Baseline => AnchorMethod { sampling: false, refiner: false },
            AnchorsArg::Sampling => AnchorMethod { sampling: true, refiner: false },
            AnchorsArg::SamplingRefiner => AnchorMethod { sampling: true, refiner: true },
        }
    }
}

/// The styles of `--style`, checked against the database's.
fn styles(text: &str, networks: &Networks) -> anyhow::Result<Vec<Option<String>>> {
    let known = networks.matching().styles();
    steps::characters(text)
        .into_iter()
        .map(|s| match s.trim() {
            "" | "any" => Ok(None),
            s if known.iter().any(|k| k == s) => Ok(Some(s.to_string())),
            s => bail!("unknown style `{s}`: the matching database has {} (or any)", known.join(", ")),
        })
        .collect()
}

/// One line of programs: its text and per character the resolved steps.
struct TakeProgram {
    text: String,
    characters: Vec<Vec<steps::Step>>,
    /// A line of a programs file that does not resolve in the scene (nothing affords a step): why,
    /// and per character what its steps ask. `eval` counts its steps as not done and goes on.
    unresolved: Option<(String, Vec<Vec<Expect>>)>,
}

struct Prepared {
    scene: Scene,
    analysis: SceneAnalysis,
    programs: Vec<TakeProgram>,
    networks: Networks,
    compute: Compute,
    base: MotionBase,
    anchors: AnchorMethod,
    styles: Vec<Option<String>>,
    /// Per `--character` entry its body (`None`: the mannequin); empty without the option.
    bodies: Vec<Option<Arc<Character>>>,
}

impl Prepared {
    /// Character `c`'s `--style` (`None`: any).
    fn style(&self, c: usize) -> Option<&str> {
        self.styles.get(c).or(self.styles.last()).and_then(Option::as_deref)
    }

    fn body(&self, c: usize) -> Option<&Arc<Character>> {
        self.bodies.get(c).or(self.bodies.last()).and_then(Option::as_ref)
    }

    fn model(&self, c: usize) -> &BodyModel {
        self.body(c).map_or(BodyModel::canonical(), |b| &b.body)
    }
}

/// The characters of `--character` ("F1 | F2"), each loaded once.
fn bodies(text: Option<&str>) -> anyhow::Result<Vec<Option<Arc<Character>>>> {
    let Some(text) = text else { return Ok(Vec::new()) };
    super::character_files(text)
        .into_iter()
        .map(|f| f.map(|f| super::load_character(&f).map(Arc::new)).transpose())
        .collect()
}

fn prepare(args: &ProgramArgs) -> anyhow::Result<Prepared> {
    let input = SceneInput {
        file: args.scene.clone(),
        layout: LayoutArg::Apartment,
        seed: 0,
        up: None,
        scale: None,
        labels: args.labels.clone(),
    };
    let scene = input.load()?;
    let mut analysis = scene::analyse(Arc::new(scene.clone()), AnalysisOptions::default(), |_| {}, || false)
        .with_context(|| format!("analysing {}", scene.name))?;
    super::apply_labels(&mut analysis, input.file.as_deref(), input.labels.as_deref())?;
    let texts = match (&args.program, &args.programs) {
        (Some(text), _) => vec![text.clone()],
        (None, Some(path)) => program_lines(path)?,
        (None, None) => bail!("give --program or --programs"),
    };
    let programs = texts
        .into_iter()
        .map(|text| {
            let characters = steps::characters(&text)
                .into_iter()
                .enumerate()
                .map(|(c, p)| {
                    let steps = steps::parse(p).and_then(|specs| steps::resolve(&specs, &analysis));
                    steps.with_context(|| format!("program '{p}' (character {})", c + 1))
                })
                .collect::<anyhow::Result<Vec<_>>>();
            match characters {
                Ok(characters) => Ok(TakeProgram { text, characters, unresolved: None }),
                // One program of a file that asks what the scene does not afford is a result, not an
                // end: the other programs still run.
                Err(e) if args.programs.is_some() => {
                    let expects = steps::characters(&text)
                        .into_iter()
                        .map(|p| {
                            steps::parse(p).map(|s| s.iter().map(|s| s.action.expect()).collect()).unwrap_or_default()
                        })
                        .collect();
                    Ok(TakeProgram { text, characters: Vec::new(), unresolved: Some((format!("{e:#}"), expects)) })
                }
                Err(e) => Err(e),
            }
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    let networks = Networks::load(Backend::default_native()).context("loading the networks from models/")?;
    let compute = if args.gpu {
        match pollster::block_on(GpuContext::headless()) {
            Ok(ctx) => Compute::with_gpu(ctx),
            Err(e) => {
                log::warn!("no GPU ({e}); the CPU twins run");
                Compute::cpu_only()
            }
        }
    } else {
        Compute::cpu_only()
    };
    let styles = styles(&args.style, &networks)?;
    let bodies = bodies(args.character.as_deref())?;
    Ok(Prepared {
        scene,
        analysis,
        programs,
        networks,
        compute,
        base: args.base.into(),
        anchors: args.anchors.into(),
        styles,
        bodies,
    })
}

/// The programs of a programs file ([`steps::program_lines`]).
fn program_lines(path: &Path) -> anyhow::Result<Vec<String>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let lines: Vec<String> = steps::program_lines(&text).into_iter().map(str::to_owned).collect();
    if lines.is_empty() {
        bail!("{} holds no programs", path.display());
    }
    Ok(lines)
}

/// Runs one take of `program` with `seed`; every character starts on open floor near the middle.
fn run_take(p: &Prepared, program: &TakeProgram, seed: u64) -> anyhow::Result<Take> {
    let grid = &p.analysis.walkable;
    let centre = (grid.cell_center(0, 0) + grid.cell_center(grid.width - 1, grid.depth - 1)) * 0.5;
    let spots = grid.start_spots(centre, &vec![None; program.characters.len()]);
    let characters = program
        .characters
        .iter()
        .zip(spots)
        .enumerate()
        .map(|(c, (steps, spot))| {
            let start = program::standing_start(p.model(c), &p.analysis, spot, 0.0)
                .context("the scene has no walkable floor to start on")?;
            let style = p.style(c).map(str::to_string);
            let body = p.body(c).cloned();
            Ok(CharacterProgram { steps: steps.clone(), start, keep: None, style, body })
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    let inputs = TakeInputs {
        scene: &p.scene,
        analysis: &p.analysis,
        model: BodyModel::canonical(),
        networks: &p.networks,
        compute: &p.compute,
        characters: &characters,
        seed,
        avoid: &[],
        // generate and eval compute their own figures from the results.
        metrics: false,
        base: p.base,
        anchors: p.anchors,
    };
    let take = pollster::block_on(take::run(&inputs, &|_| {}, &|| false))?;
    for (c, (outcome, _)) in take.characters.iter().enumerate() {
        match outcome {
            Ok(t) => {
                for s in t.result.steps.iter().filter(|s| !s.reached) {
                    eprintln!("character {}: step {} not done: {}", c + 1, s.step, s.error.as_deref().unwrap_or("?"));
                }
            }
            Err(e) => eprintln!("character {}: {e}", c + 1),
        }
    }
    Ok(take)
}

/// The finished characters of a take (a character whose program failed has none).
fn finished(take: &Take) -> impl Iterator<Item = &CharacterTake> {
    take.characters.iter().filter_map(|(o, _)| o.as_deref().ok())
}

fn character_json(
    model: &BodyModel,
    analysis: &SceneAnalysis,
    text: &str,
    steps: &[steps::Step],
    outcome: &take::Outcome,
) -> serde_json::Value {
    let t = match outcome {
        Ok(t) => t,
        Err(e) => return json!({ "program": text, "error": e }),
    };
    let result = &t.result;
    let m = take::measured(result, steps);
    let scenes = m.scenes(analysis);
    json!({
        "judged": report::judge_steps(model, analysis, &m, &result.refined),
        "judged_raw": report::judge_steps(model, analysis, &m, &result.raw),
        "judged_anchors": result.anchor_poses().iter().zip(&m.anchors).map(|((i, pose), (_, frame))| {
            let s = &steps[*i];
            crate::eval::judge::judge_step(model, scenes.at(*frame), s.spec.action.expect(), &s.objects, pose)
        }).collect::<Vec<_>>(),
        "figures": crate::eval::judge::motion_figures_in(&m.scenes(analysis), &model.skeleton, &result.refined),
        "figures_raw": crate::eval::judge::motion_figures_in(&m.scenes(analysis), &model.skeleton, &result.raw),
        "through": through_runs(model, &scenes, &result.refined),
        "jumps": jumps(model, &result.refined),
        "pulls": result.pulls.iter().map(|p| json!({
            "object": analysis.objects[p.object].name, "offset": p.offset.to_array(),
            "frames": [p.frames.start, p.frames.end],
        })).collect::<Vec<_>>(),
        "program": text,
        "steps": result.steps,
        "anchors": result.anchors().iter().map(|(i, a)| json!({
            "step": i, "root": a.pose.root.to_array(), "heading": a.pose.heading(),
            "candidates": a.candidates.len(), "refined_offset": a.refined, "optimisation": a.optimisation,
            "placed_pulled_back": a.pull_first.as_ref().map(|f| f.offset.to_array()),
        })).collect::<Vec<_>>(),
        "frames": result.refined.len(),
        "waited_frames": t.delay,
        "replans": t.replans,
        "style": result.style,
        "conflicting_frames": t.conflicts,
        "anchor_metrics": report::anchor_metrics(model, analysis, &[&m]),
        "motion_raw": report::body_metrics_in(model, &[(m.scenes(analysis), &result.raw)], 5),
        "motion_refined": report::body_metrics_in(model, &[(m.scenes(analysis), &result.refined)], 5),
        "skating_raw": report::foot_skating(model, analysis, &result.raw),
        "skating_refined": report::foot_skating(model, analysis, &result.refined),
        "refine_losses": result.refine.losses,
        "timings": result.timings,
        "any_nan": result.refined.iter().any(|p| !p.root.is_finite() || p.rotations.iter().any(|q| !q.is_finite())),
    })
}

/// The runs of frames with a limb or the head through furniture ([`crate::eval::judge::bone_through`]):
/// first and last frame, the bone and the object, so a figure's frames can be found and watched.
fn through_runs(
    model: &BodyModel,
    scenes: &scene::moved::Timeline<'_>,
    poses: &[crate::body::Pose],
) -> Vec<serde_json::Value> {
    let mut runs: Vec<(usize, usize, &str, String)> = Vec::new();
    for (t, pose) in poses.iter().enumerate() {
        let Some((bone, o)) = crate::eval::judge::bone_through(scenes.at(t), &model.skeleton, pose) else { continue };
        match runs.last_mut() {
            Some(r) if r.1 + 1 == t && r.2 == bone && r.3 == o.name => r.1 = t,
            _ => runs.push((t, t, bone, o.name.clone())),
        }
    }
    runs.into_iter().map(|(a, b, bone, object)| json!({ "frames": [a, b], "bone": bone, "object": object })).collect()
}

/// Joint moves relative to the root over [`JUMP`] in one frame (the figure `max_joint_jump`): frame,
/// joint and metres, so a pop can be found and watched.
fn jumps(model: &BodyModel, poses: &[crate::body::Pose]) -> Vec<serde_json::Value> {
    let skel = &model.skeleton;
    let joints: Vec<Vec<glam::Vec3>> = poses.iter().map(|p| skel.joint_positions(p)).collect();
    let moved = crate::eval::judge::joint_jumps(&joints).into_iter().enumerate();
    moved
        .filter(|&(_, (_, d))| d > JUMP)
        .map(|(t, (j, d))| json!({ "frame": t + 1, "joint": skel.names[j], "metres": d }))
        .collect()
}

/// A joint's move in one frame (m, relative to the root) that [`jumps`] lists: a hand swinging in a
/// brisk walk moves 0.1 m a frame.
const JUMP: f32 = 0.15;

/// `path` for character `c` of `n`: itself for one character, `<stem>_<c+1>.<ext>` for several.
fn character_path(path: &Path, c: usize, n: usize) -> PathBuf {
    if n == 1 {
        return path.to_path_buf();
    }
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("take");
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
    path.with_file_name(format!("{stem}_{}.{ext}", c + 1))
}

pub fn generate(args: &ProgramArgs, out: &Path) -> anyhow::Result<()> {
    let ext = out.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    if !matches!(ext.as_str(), "glb" | "bvh" | "json") {
        bail!("--out must end in .glb (animated body and scene), .bvh (motion) or .json (result and metrics)");
    }
    if args.programs.is_some() {
        bail!("generate runs one take: give --program (--programs is for eval)");
    }
    let p = prepare(args)?;
    let program = &p.programs[0];
    let take = run_take(&p, program, args.seed)?;
    if finished(&take).next().is_none() {
        let why: Vec<String> = take.characters.iter().filter_map(|(o, _)| o.as_ref().err().cloned()).collect();
        bail!("no character's program could be done: {}", why.join("; "));
    }
    let texts = steps::characters(&program.text);
    let mut written = Vec::new();
    if ext == "json" {
        let characters: Vec<_> = take
            .characters
            .iter()
            .zip(&texts)
            .zip(&program.characters)
            .enumerate()
            .map(|(c, (((o, _), t), s))| character_json(p.model(c), &p.analysis, t, s, o))
            .collect();
        let v = json!({ "program": program.text, "seed": args.seed, "scene": p.scene.name, "characters": characters });
        crate::atomic::write(out, serde_json::to_vec_pretty(&v)?)
            .with_context(|| format!("writing {}", out.display()))?;
        written.push(out.to_path_buf());
    } else {
        let n = take.characters.len();
        for (c, (outcome, _)) in take.characters.iter().enumerate() {
            let Ok(t) = outcome else { continue };
            let format = if ext == "glb" { Format::Glb } else { Format::Bvh };
            let name = format!("character_{}", c + 1);
            let bytes = encode(&t.result, &name, p.body(c).map(|b| &**b), Some(&p.scene), format)?;
            let path = character_path(out, c, n);
            crate::atomic::write(&path, bytes).with_context(|| format!("writing {}", path.display()))?;
            written.push(path);
        }
    }
    for (c, t) in finished(&take).enumerate() {
        println!(
            "character {}: {} frames, {} of {} steps reached",
            c + 1,
            t.result.refined.len(),
            t.result.reached(),
            t.result.steps.len()
        );
    }
    let names: Vec<String> = written.iter().map(|p| p.display().to_string()).collect();
    println!("wrote {}", names.join(", "));
    Ok(())
}

pub fn eval(args: &ProgramArgs, takes: usize, json_out: Option<&Path>) -> anyhow::Result<()> {
    let p = prepare(args)?;
    if p.bodies.len() > 1 {
        bail!("eval pools its figures over one body: give one --character (or none)");
    }
    let model = p.model(0);
    let mut groups: Vec<Vec<Take>> = Vec::new();
    let mut per_program = Vec::new();
    let started = web_time::Instant::now();
    for program in &p.programs {
        let program_started = web_time::Instant::now();
        if let Some((why, _)) = &program.unresolved {
            eprintln!("{}: not run, its steps count as not done: {why}", program.text);
            per_program.push(json!({ "program": program.text, "error": why }));
            groups.push(Vec::new());
            continue;
        }
        let group = (0..takes.max(1))
            .map(|k| run_take(&p, program, args.seed + k as u64))
            .collect::<anyhow::Result<Vec<_>>>()?;
        let seconds = program_started.elapsed().as_secs_f64() / group.len() as f64;
        if p.programs.len() > 1 {
            let mut m = report::ProgramMetrics::of_takes(
                model,
                &p.analysis,
                &measured_groups(&[(program, group.as_slice())], takes.max(1)),
                seconds,
            );
            (m.piece_apd, m.piece_apd_styles) = piece_apd(&p, std::slice::from_ref(&group), args.seed)?;
            eprintln!("{}: {:.0}% of steps, {seconds:.2} s per take", program.text, m.steps_reached * 100.0);
            per_program.push(json!({ "program": program.text, "metrics": m }));
        }
        groups.push(group);
    }
    let takes_run: usize = groups.iter().map(Vec::len).sum();
    let seconds = started.elapsed().as_secs_f64() / takes_run as f64;
    let slices: Vec<(&TakeProgram, &[Take])> = p.programs.iter().zip(groups.iter().map(Vec::as_slice)).collect();
    let mut m = report::ProgramMetrics::of_takes(model, &p.analysis, &measured_groups(&slices, takes.max(1)), seconds);
    (m.piece_apd, m.piece_apd_styles) = piece_apd(&p, &groups, args.seed)?;
    println!("{}", m.table());
    let real = real_figures(args);
    if let Some(r) = &real {
        println!(
            "{}",
            report::figures_table(&[
                ("generated w/o opt", &m.figures_raw),
                ("generated w/ opt", &m.figures_refined),
                ("real val walks", r)
            ])
        );
    }
    if let Some(path) = json_out {
        let programs: Vec<&str> = p.programs.iter().map(|t| t.text.as_str()).collect();
        let v = json!({
            "scene": p.scene.name, "programs": programs, "takes_per_program": takes.max(1), "first_seed": args.seed,
            "metrics": m, "per_program": per_program, "real_val_walks": real,
        });
        crate::atomic::write(path, serde_json::to_vec_pretty(&v)?)
            .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}

/// The per-piece APD of the motion base (the network's, [`crate::synth::motion::piece_apd`], or the
/// matching walks', [`crate::synth::matching_apd::piece_apd`]) averaged over every finished
/// character of `groups`, in the style each take played and with a style drawn per sample where the
/// character's program asks for any; `None` when no program has a route.
fn piece_apd(p: &Prepared, groups: &[Vec<Take>], seed: u64) -> anyhow::Result<(Option<f32>, Option<f32>)> {
    use crate::synth::matching_apd::{self, SampleStyle};
    let (mut played, mut drawn) = (Vec::new(), Vec::new());
    for (t, take) in groups.iter().flatten().enumerate() {
        for (c, ch) in finished(take).enumerate() {
            let seed = seed.wrapping_add((t * 16 + c) as u64);
            let (model, r) = (p.model(c), &ch.result);
            let asked = p.style(c).is_some();
            let apd = |style| match p.base {
                MotionBase::Network => {
                    let floor = p.analysis.floor.height;
                    crate::synth::motion::piece_apd(&p.networks, &model.skeleton, r, floor, seed)
                }
                base => matching_apd::piece_apd(&p.networks, model, &p.analysis, r, base, style, seed),
            };
            let Some(apd_played) = apd(SampleStyle::Played)? else { continue };
            let styled = p.base != MotionBase::Network && !asked;
            let apd_drawn = if styled { apd(SampleStyle::Drawn)? } else { None };
            played.push(apd_played);
            drawn.push(apd_drawn.unwrap_or(apd_played));
        }
    }
    let mean = |v: &[f32]| (!v.is_empty()).then(|| v.iter().sum::<f32>() / v.len() as f32);
    Ok((mean(&played), mean(&drawn)))
}

/// The figures' groups: per program and character, that character in each take (APD compares one
/// character's takes with each other); a character that failed counts its steps as not reached.
fn measured_groups<'a>(programs: &[(&TakeProgram, &'a [Take])], takes_each: usize) -> Vec<Vec<report::Measured<'a>>> {
    let failed = |expects: Vec<Expect>| report::Measured {
        anchors: Vec::new(),
        raw: &[],
        refined: &[],
        steps: expects.len(),
        reached: 0,
        timings: &[],
        judged: expects
            .into_iter()
            .map(|expect| report::JudgeAt { expect, targets: Vec::new(), frame: None })
            .collect(),
        moved: Vec::new(),
    };
    let mut out = Vec::new();
    for (program, takes) in programs {
        if let Some((_, expects)) = &program.unresolved {
            out.extend(expects.iter().map(|e| (0..takes_each).map(|_| failed(e.clone())).collect()));
            continue;
        }
        for (c, steps) in program.characters.iter().enumerate() {
            let group = takes.iter().filter_map(|t| t.characters.get(c)).map(|(outcome, _)| match outcome {
                Ok(t) => take::measured(&t.result, steps),
                Err(_) => failed(steps.iter().map(|s| s.spec.action.expect()).collect()),
            });
            out.push(group.collect());
        }
    }
    out
}

/// The walking figures of the real val clips (`dataset::reference`), or `None` (and why, on stderr)
/// when there are none to read.
fn real_figures(args: &ProgramArgs) -> Option<crate::eval::judge::MotionFigures> {
    if args.real_clips == 0 {
        return None;
    }
    let model = BodyModel::canonical();
    let clips = crate::dataset::reference::val_walks(model, &args.data, args.real_clips);
    if clips.is_empty() {
        eprintln!("no real val walking clips under {}: the real column is left out (--data)", args.data.display());
        return None;
    }
    let per: Vec<_> =
        clips.iter().map(|c| crate::eval::judge::motion_figures(&model.skeleton, &c.poses, 0.0)).collect();
    eprintln!("real val walks: {} clips", per.len());
    Some(crate::eval::judge::pooled(&per))
}
