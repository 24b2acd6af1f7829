//! `scenewalk motion ...`: look at imported clips from the command line, e.g. to check forward
//! kinematics against an independent implementation (training/tests/test_fk.py), and retarget them
//! onto the canonical body (`retarget.rs`).

use std::{collections::BTreeMap, fmt::Write as _, io::Write as _, path::PathBuf};

use anyhow::bail;
use clap::{Args, Subcommand};
use serde::Serialize;

use crate::motion::{LoadOptions, SourceClip, load_source};

mod retarget;

#[derive(Subcommand)]
pub enum MotionCommand {
    /// World positions (metres, Y up) of every joint at the requested frames.
    Fk {
        #[command(flatten)]
        input: MotionInput,
        /// Frame indices, comma separated (0-based).
        #[arg(long, value_delimiter = ',', default_value = "0")]
        frames: Vec<usize>,
        /// Print JSON: {"joints": [...], "parents": [...], "frames": {"0": [[x, y, z], ...]}, ...}.
        #[arg(long)]
        json: bool,
    },
    /// Joints, frame count, frame rate and duration of a clip.
    Info {
        #[command(flatten)]
        input: MotionInput,
        #[arg(long)]
        json: bool,
    },
    /// Retarget a clip onto the canonical body, label it and export it: .glb (the animated skinned
    /// body), .bvh (the canonical skeleton) or .json (per-frame labels, contacts and the report).
    Retarget(retarget::RetargetArgs),
}

#[derive(Args)]
pub struct MotionInput {
    /// A .bvh, an .amc (with its .asf) or a DeepMimic .txt / .json clip.
    file: PathBuf,
    /// The ASF skeleton of an .amc; default: <actor>.asf beside it (HDM_bd_*.amc -> HDM_bd.asf).
    #[arg(long)]
    asf: Option<PathBuf>,
    /// Metres per BVH unit; default: detected (centimetres when the pose is more than 10 units across).
    #[arg(long)]
    scale: Option<f32>,
    /// Frame rate of an .amc; default: from an HDM05 name (_120), else 120.
    #[arg(long)]
    fps: Option<f32>,
}

impl MotionInput {
    fn load(&self) -> anyhow::Result<SourceClip> {
        if let Some(s) = self.scale.filter(|s| !(s.is_finite() && *s > 0.0)) {
            bail!("--scale must be a positive number of metres per unit, got {s}");
        }
        if let Some(f) = self.fps.filter(|f| !(f.is_finite() && *f > 0.0)) {
            bail!("--fps must be a positive number, got {f}");
        }
        let opts = LoadOptions { asf: self.asf.clone(), bvh_scale: self.scale, amc_fps: self.fps };
        Ok(load_source(&self.file, &opts)?)
    }
}

#[derive(Serialize)]
struct FkReport {
    name: String,
    format: crate::motion::SourceFormat,
    fps: f32,
    frame_count: usize,
    joints: Vec<String>,
    parents: Vec<Option<usize>>,
    /// Frame index (as a string key) -> one [x, y, z] per joint.
    frames: BTreeMap<String, Vec<[f32; 3]>>,
    /// Frame index -> (joint index, [x, y, z]) per end site.
    end_sites: BTreeMap<String, Vec<(usize, [f32; 3])>>,
}

pub fn run(command: MotionCommand) -> anyhow::Result<()> {
    let mut out = String::new();
    match command {
        MotionCommand::Retarget(args) => retarget::run(&args, &mut out)?,
        MotionCommand::Fk { input, frames, json } => {
            let clip = input.load()?;
            if let Some(f) = frames.iter().find(|&&f| f >= clip.frame_count()) {
                bail!(
                    "frame {f} is past the end of {} ({} frames: 0..{})",
                    clip.name,
                    clip.frame_count(),
                    clip.frame_count() - 1
                );
            }
            let names: Vec<String> = clip.skeleton.joints.iter().map(|j| j.name.clone()).collect();
            if json {
                let report = FkReport {
                    name: clip.name.clone(),
                    format: clip.format,
                    fps: clip.fps,
                    frame_count: clip.frame_count(),
                    parents: clip.skeleton.joints.iter().map(|j| j.parent).collect(),
                    frames: frames
                        .iter()
                        .map(|&f| (f.to_string(), clip.joint_positions(f).iter().map(|p| p.to_array()).collect()))
                        .collect(),
                    end_sites: frames
                        .iter()
                        .map(|&f| {
                            (
                                f.to_string(),
                                clip.end_site_positions(f).iter().map(|(j, p)| (*j, p.to_array())).collect(),
                            )
                        })
                        .collect(),
                    joints: names,
                };
                writeln!(out, "{}", serde_json::to_string(&report)?)?;
            } else {
                for &f in &frames {
                    writeln!(out, "frame {f}:")?;
                    for (name, p) in names.iter().zip(clip.joint_positions(f)) {
                        writeln!(out, "  {name:<20} {:>9.4} {:>9.4} {:>9.4}", p.x, p.y, p.z)?;
                    }
                }
            }
        }
        MotionCommand::Info { input, json } => {
            let clip = input.load()?;
            if json {
                let info = serde_json::json!({
                    "name": clip.name,
                    "format": clip.format,
                    "joints": clip.skeleton.joints.iter().map(|j| &j.name).collect::<Vec<_>>(),
                    "parents": clip.skeleton.joints.iter().map(|j| j.parent).collect::<Vec<_>>(),
                    "frame_count": clip.frame_count(),
                    "fps": clip.fps,
                    "duration_s": clip.duration_s(),
                });
                writeln!(out, "{info}")?;
            } else {
                writeln!(
                    out,
                    "{} ({:?}): {} joints, {} frames at {:.3} fps, {:.2} s",
                    clip.name,
                    clip.format,
                    clip.skeleton.joints.len(),
                    clip.frame_count(),
                    clip.fps,
                    clip.duration_s()
                )?;
                let mut depth = vec![0usize; clip.skeleton.joints.len()];
                for (j, joint) in clip.skeleton.joints.iter().enumerate() {
                    depth[j] = joint.parent.map_or(0, |p| depth[p] + 1);
                    let end = if joint.end_site.is_some() { " (end site)" } else { "" };
                    writeln!(out, "  {}{}{end}", "  ".repeat(depth[j]), joint.name)?;
                }
            }
        }
    }
    // A reader that stops early (`| head`) is not an error.
    match std::io::stdout().lock().write_all(out.as_bytes()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(e.into()),
        _ => Ok(()),
    }
}
