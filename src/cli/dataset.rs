//! `scenewalk dataset build`: the training dataset from ../shared/data.

use std::path::PathBuf;

use clap::Subcommand;

use crate::dataset::{self, BuildOptions, interaction::InteractionOptions};

#[derive(Subcommand)]
pub enum DatasetCommand {
    /// Retarget, label and derive every used mocap clip, write the arrays, splits, statistics and summary.
    Build {
        /// The shared data folder (read in place, never copied).
        #[arg(long, default_value = "../shared/data")]
        data: PathBuf,
        #[arg(long, default_value = "dataset")]
        out: PathBuf,
        /// Use at most N files of each kind (a quick subset).
        #[arg(long)]
        subset: Option<usize>,
        /// Procedural rooms to populate with scene-interaction samples.
        #[arg(long, default_value_t = 240)]
        rooms: usize,
        /// Walking trajectories per room.
        #[arg(long, default_value_t = 8)]
        trajectories: usize,
        /// Placements kept per object and action.
        #[arg(long, default_value_t = 3)]
        per_surface: usize,
    },
    /// Only the motion-matching database (matching.bin + matching.json), from the clips it uses.
    Matching {
        #[arg(long, default_value = "../shared/data")]
        data: PathBuf,
        #[arg(long, default_value = "models")]
        out: PathBuf,
    },
}

pub fn run(command: DatasetCommand) -> anyhow::Result<()> {
    match command {
        DatasetCommand::Build { data, out, subset, rooms, trajectories, per_surface } => {
            let interaction =
                InteractionOptions { rooms, per_surface, trajectories_per_room: trajectories, seed: 1000 };
            let opts = BuildOptions { data, out: out.clone(), per_kind: subset, interaction };
            let summary = dataset::build(&opts, |stage| eprintln!("dataset: {stage}"))?;
            println!("{}", summary.markdown);
            println!(
                "wrote {} ({} clips, {} frames, {} files not used) in {:.1} s",
                out.display(),
                summary.clips,
                summary.frames,
                summary.failures,
                summary.seconds
            );
            Ok(())
        }
        DatasetCommand::Matching { data, out } => {
            let started = web_time::Instant::now();
            let db = dataset::matching::build_only(&data, &out)?;
            println!(
                "wrote {} ({} frames of {} clips, {:.1} MB) in {:.1} s",
                out.join("matching.bin").display(),
                db.len(),
                db.clips.len(),
                std::fs::metadata(out.join("matching.bin")).map_or(0, |m| m.len()) as f64 / 1e6,
                started.elapsed().as_secs_f64()
            );
            Ok(())
        }
    }
}
