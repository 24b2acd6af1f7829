//! The command line: the desktop app by default, subcommands for headless work.

use std::{
    path::{Path, PathBuf},
    sync::Arc,
};

use anyhow::{Context as _, bail};
use clap::{Args, Parser, Subcommand, ValueEnum};

mod dataset;
mod generate;
mod motion;

use crate::scene::{
    self, AnalysisOptions, Scene, SceneAnalysis,
    procedural::{Layout, RoomSpec},
    units::{FrameFix, UpAxis},
};

#[derive(Parser)]
#[command(name = "scenewalk", version, about = "Scene-aware human motion synthesis: the app and its tools")]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Open the desktop app (the default when no command is given).
    App {
        /// Run this program for the first character once the scene is ready, and print a JSON report
        /// of the take (steps reached, frames, timings) when it ends.
        #[arg(long)]
        program: Option<String>,
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Open this scene (.glb / .gltf) at start instead of the generated apartment.
        #[arg(long)]
        scene: Option<PathBuf>,
        /// A rigged humanoid (.glb / .gltf) per character ("F1 | F2"; "mannequin" for the canonical body).
        #[arg(long)]
        character: Option<String>,
    },
    /// Scene tools: export a generated room, compose one from furniture, analyse.
    Scene {
        #[command(subcommand)]
        command: SceneCommand,
    },
    /// The training dataset.
    Dataset {
        #[command(subcommand)]
        command: dataset::DatasetCommand,
    },
    /// Motion tools: inspect imported clips (BVH, ASF/AMC, DeepMimic), forward kinematics, retargeting.
    Motion {
        #[command(subcommand)]
        command: motion::MotionCommand,
    },
    /// Run an action program on a scene and export the motion (.glb with the scene, .bvh, or .json
    /// with the result and its metrics).
    Generate {
        #[command(flatten)]
        args: generate::ProgramArgs,
        #[arg(long)]
        out: PathBuf,
    },
    /// Run an action program for several takes and print (and write) the paper's metrics.
    Eval {
        #[command(flatten)]
        args: generate::ProgramArgs,
        #[arg(long, default_value_t = 10)]
        takes: usize,
        #[arg(long)]
        json: Option<PathBuf>,
    },
    /// Render a scene headless to a PNG (software Vulkan works).
    Render {
        #[command(flatten)]
        input: SceneInput,
        #[arg(long, default_value = "scene.png")]
        out: PathBuf,
        #[arg(long, default_value_t = 960)]
        width: u32,
        #[arg(long, default_value_t = 640)]
        height: u32,
    },
}

#[derive(Subcommand)]
enum SceneCommand {
    /// Write a generated room as GLB.
    Export {
        #[arg(long, default_value_t = 0)]
        seed: u64,
        #[arg(long, value_enum, default_value_t = LayoutArg::Apartment)]
        layout: LayoutArg,
        out: PathBuf,
    },
    /// Furnish a room from a plan (assets/rooms/*.json) with the furniture models, and write it as GLB.
    Compose {
        plan: PathBuf,
        /// The shared data folder (read in place, never copied).
        #[arg(long, default_value = "../shared/data")]
        data: PathBuf,
        #[arg(long)]
        out: PathBuf,
        /// Name every object `node_N` (as many exports and scans arrive), so the analysis must tell
        /// seats, beds and tables from their shapes alone; programs then use bare actions.
        #[arg(long)]
        strip_names: bool,
        /// Remesh the room as one fused surface sampled every SCAN metres, as a scanner delivers it
        /// (no objects, no names; `scene::scan`).
        #[arg(long, value_name = "VOXEL")]
        scan: Option<f32>,
        /// Turn the whole room by DEG degrees about the vertical (counter-clockwise seen from above):
        /// rooms people load stand at any angle to the world's axes.
        #[arg(long, value_name = "DEG", default_value_t = 0.0)]
        turn: f32,
    },
    /// Analyse a scene: units and up axis, floor, walkable area, objects and their affordances.
    Analyse {
        #[command(flatten)]
        input: SceneInput,
        /// Print the full report as JSON.
        #[arg(long)]
        json: bool,
        /// SDF voxel size in metres.
        #[arg(long, default_value_t = 0.05)]
        voxel: f32,
    },
}

#[derive(Args)]
struct SceneInput {
    /// A .glb / .gltf file; without it, a generated room (--layout, --seed).
    file: Option<PathBuf>,
    #[arg(long, value_enum, default_value_t = LayoutArg::Apartment)]
    layout: LayoutArg,
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Override the detected up axis of a file.
    #[arg(long, value_enum)]
    up: Option<UpArg>,
    /// Override the detected scale of a file (metres per file unit).
    #[arg(long)]
    scale: Option<f32>,
    /// Corrections of the analysis (categories, affordances); by default the file's sidecar
    /// `<file>.labels.json` where there is one.
    #[arg(long)]
    labels: Option<PathBuf>,
}

#[derive(Clone, Copy, ValueEnum)]
enum LayoutArg {
    Apartment,
    LivingRoom,
    Bedroom,
}

#[derive(Clone, Copy, ValueEnum)]
enum UpArg {
    Y,
    Z,
}

impl From<LayoutArg> for Layout {
    fn from(l: LayoutArg) -> Layout {
        match l {
            LayoutArg::Apartment => Layout::Apartment,
            LayoutArg::LivingRoom => Layout::LivingRoom,
            LayoutArg::Bedroom => Layout::Bedroom,
        }
    }
}

impl SceneInput {
    fn load(&self) -> anyhow::Result<Scene> {
        match &self.file {
            Some(path) => {
                let fix = match (self.up, self.scale) {
                    (None, None) => None,
                    (up, scale) => Some(FrameFix::user(
                        match up {
                            Some(UpArg::Z) => UpAxis::Z,
                            _ => UpAxis::Y,
                        },
                        scale.unwrap_or(1.0),
                    )),
                };
                if let Some(s) = self.scale.filter(|s| !(s.is_finite() && *s > 0.0)) {
                    bail!("--scale must be a positive number of metres per unit, got {s}");
                }
                Ok(scene::import::from_path(path, fix)?)
            }
            None => Ok(scene::procedural::generate(&RoomSpec { layout: self.layout.into(), seed: self.seed })),
        }
    }
}

/// Applies the user's corrections to an analysis: `labels` if given, else the scene file's sidecar
/// where it exists. Labels naming no object are warned about, never fatal.
/// The files of `--character "F1 | F2"`: `None` for "mannequin" (or an empty entry).
pub(crate) fn character_files(text: &str) -> Vec<Option<PathBuf>> {
    crate::synth::steps::characters(text)
        .into_iter()
        .map(|f| match f.trim() {
            "" | "mannequin" => None,
            f => Some(PathBuf::from(f)),
        })
        .collect()
}

/// A user's character from a .glb / .gltf file, its joint mapping printed when the geometry had to
/// correct the names.
pub(crate) fn load_character(path: &Path) -> anyhow::Result<crate::character::Character> {
    let c = crate::character::Character::from_file(path)
        .with_context(|| format!("loading the character {}", path.display()))?;
    for note in &c.map.notes {
        eprintln!("{}: {note}", path.display());
    }
    Ok(c)
}

fn apply_labels(analysis: &mut SceneAnalysis, file: Option<&Path>, labels: Option<&Path>) -> anyhow::Result<()> {
    let path = match (labels, file) {
        (Some(p), _) => p.to_path_buf(),
        (None, Some(f)) if scene::labels::sidecar(f).is_file() => scene::labels::sidecar(f),
        _ => return Ok(()),
    };
    let labels = scene::labels::Labels::load(&path)?;
    for w in labels.apply(analysis) {
        log::warn!("{}: {w}", path.display());
    }
    log::info!("applied {} object labels from {}", labels.objects.len(), path.display());
    Ok(())
}

pub fn main() -> anyhow::Result<()> {
    env_logger::Builder::from_env(
        env_logger::Env::default().default_filter_or("info,wgpu_core=warn,wgpu_hal=warn,naga=warn"),
    )
    .init();
    let cli = Cli::parse();
    match cli.command.unwrap_or(Command::App { program: None, seed: 0, scene: None, character: None }) {
        Command::App { program, seed, scene, character } => {
            let characters = character.as_deref().map(character_files).unwrap_or_default();
            crate::app::run_native(program.map(|p| (p, seed)), scene, characters)
        }
        Command::Scene { command: SceneCommand::Export { seed, layout, out } } => {
            let scene = scene::procedural::generate(&RoomSpec { layout: layout.into(), seed });
            let bytes = scene::export::to_glb(&scene)?;
            crate::atomic::write(&out, bytes).with_context(|| format!("writing {}", out.display()))?;
            println!("wrote {} ({} objects, {} triangles)", out.display(), scene.objects.len(), scene.triangle_count());
            Ok(())
        }
        Command::Scene { command: SceneCommand::Compose { plan, data, out, strip_names, scan, turn } } => {
            if !turn.is_finite() {
                bail!("--turn must be a number of degrees, got {turn}");
            }
            let plan = scene::compose::load_plan(&plan)?;
            let mut scene = scene::compose::compose(&plan, &data.join("furniture/quaternius-house-interior"))?
                .turned_about_y(turn.to_radians());
            if strip_names {
                for (i, o) in scene.objects.iter_mut().enumerate() {
                    o.name = format!("node_{i}");
                    o.name_category = None;
                }
            }
            if let Some(voxel) = scan {
                if !(voxel.is_finite() && (0.01..=0.1).contains(&voxel)) {
                    bail!("--scan must be 0.01-0.1 m, got {voxel}");
                }
                scene = scene::scan::scanned(&scene, voxel);
            }
            crate::atomic::write(&out, scene::export::to_glb(&scene)?)
                .with_context(|| format!("writing {}", out.display()))?;
            println!("wrote {} ({} objects, {} triangles)", out.display(), scene.objects.len(), scene.triangle_count());
            Ok(())
        }
        Command::Scene { command: SceneCommand::Analyse { input, json, voxel } } => {
            if !(voxel.is_finite() && voxel >= 0.005) {
                bail!("--voxel must be at least 0.005 m, got {voxel}");
            }
            let scene = Arc::new(input.load()?);
            let opts = AnalysisOptions { voxel, ..Default::default() };
            let mut analysis = scene::analyse(
                scene.clone(),
                opts,
                |p| log::debug!("{}: {:.0}%", p.stage, p.fraction * 100.0),
                || false,
            )?;
            apply_labels(&mut analysis, input.file.as_deref(), input.labels.as_deref())?;
            let report = analysis.report(&scene);
            if json {
                println!("{}", serde_json::to_string_pretty(&report)?);
            } else {
                print_summary(&report);
            }
            Ok(())
        }
        Command::Dataset { command } => dataset::run(command),
        Command::Generate { args, out } => generate::generate(&args, &out),
        Command::Eval { args, takes, json } => generate::eval(&args, takes, json.as_deref()),
        Command::Motion { command } => motion::run(command),
        Command::Render { input, out, width, height } => render_png(&input.load()?, &out, [width, height]),
    }
}

fn print_summary(r: &scene::analysis::AnalysisReport<'_>) {
    println!("scene {}: {} triangles", r.scene, r.triangles);
    println!("frame: {}", r.frame.reason);
    println!("floor: {:.3} m ({:?}), walkable {:.1}%", r.floor.height, r.floor.source, r.walkable_fraction * 100.0);
    println!("sdf: {:?} voxels at {:.3} m", r.sdf_dims, r.sdf_voxel);
    for o in r.objects {
        let affords: Vec<&str> = o.affordances.iter().map(|a| a.label()).collect();
        println!(
            "  {:<20} {:<9?} {:.2}x{:.2}x{:.2} m  {}",
            o.name,
            o.category,
            o.size.x,
            o.size.y,
            o.size.z,
            affords.join(", ")
        );
    }
    for w in r.warnings {
        println!("warning: {w}");
    }
    for (stage, s) in &r.timings_s {
        println!("  {stage}: {:.3} s", s);
    }
}

fn render_png(scene: &Scene, out: &Path, size: [u32; 2]) -> anyhow::Result<()> {
    let ctx = crate::gpu::GpuContext::headless_blocking()?;
    let mut renderer = crate::render::SceneRenderer::new(&ctx.device, 4);
    renderer.set_scene(&ctx.device, &ctx.queue, scene, scene::analysis::detect_floor(scene).height);
    let params = crate::render::FrameParams {
        camera: crate::render::OrbitCamera::framing(scene.bounds()),
        selected: None,
        hovered: None,
        show_grid: true,
    };
    let pixels = pollster::block_on(crate::render::offscreen::render_to_rgba(
        &ctx.device,
        &ctx.queue,
        &renderer,
        &params,
        size,
    ))?;
    image::save_buffer(out, &pixels, size[0], size[1], image::ColorType::Rgba8)?;
    println!("wrote {} on {}", out.display(), ctx.describe());
    Ok(())
}
