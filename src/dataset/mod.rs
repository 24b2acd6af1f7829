//! The training dataset: every used mocap clip retargeted onto the canonical body, labelled, split and
//! written as NumPy arrays, plus the scene-interaction samples (`scenewalk dataset build`).

pub mod library;
pub mod matching;
pub mod npy;
pub mod pairs;
pub mod reference;
pub mod sources;
pub mod write;

use std::path::PathBuf;

use crate::body::BodyModel;

#[derive(Debug, thiserror::Error)]
pub enum DatasetError {
    #[error(
        "no motion data in {0}: expected the bandai-namco, hdm05 and deepmimic folders of ../shared/data (pass --data DIR)"
    )]
    NoData(PathBuf),
    #[error("could not write the dataset to {path}: {source}")]
    Write { path: PathBuf, source: std::io::Error },
}

#[derive(Clone, Debug)]
pub struct BuildOptions {
    /// The `../shared/data` folder, read in place.
    pub data: PathBuf,
    pub out: PathBuf,
    /// At most this many files per (dataset, content), for quick builds and tests.
    pub per_kind: Option<usize>,
    pub interaction: interaction::InteractionOptions,
}

/// What a build wrote.
#[derive(Clone, Debug)]
pub struct BuildSummary {
    pub clips: usize,
    pub frames: usize,
    pub failures: usize,
    pub seconds: f32,
    pub markdown: String,
    pub interaction: interaction::InteractionSummary,
    pub pairs: pairs::PairsSummary,
}

/// Builds the motion part of the dataset into `opts.out`; `progress` hears each stage.
pub fn build(opts: &BuildOptions, mut progress: impl FnMut(&str)) -> Result<BuildSummary, DatasetError> {
    let started = web_time::Instant::now();
    let files = sources::catalogue(&opts.data, opts.per_kind);
    if files.is_empty() {
        return Err(DatasetError::NoData(opts.data.clone()));
    }
    let write_err = |source| DatasetError::Write { path: opts.out.clone(), source };
    std::fs::create_dir_all(&opts.out).map_err(write_err)?;
    progress(&format!("importing, retargeting and labelling {} files", files.len()));
    let model = BodyModel::canonical();
    let (entries, failures) = library::build(model, &files);
    progress(&format!("writing {} clips", entries.len()));
    let frames = write::write_motion(&opts.out, &model.skeleton, &entries).map_err(write_err)?;
    progress("building the motion-matching database");
    let db = matching::write(&opts.out, model, &entries).map_err(write_err)?;
    progress("walking the Motion Synthesizer's pairs on the database");
    let pairs = pairs::write(&opts.out.join("pairs"), &model.skeleton, &db, &entries).map_err(write_err)?;
    progress(&format!("populating {} rooms", opts.interaction.rooms));
    let inter = interaction::build(&opts.out.join("interaction"), model, &entries, &opts.interaction, &mut progress)
        .map_err(write_err)?;
    let seconds = started.elapsed().as_secs_f32();
    let (json, mut markdown) = write::summary(&entries, &failures, seconds);
    markdown.push_str(&format!(
        "\n## Scene-interaction samples\n\n{} procedural rooms; placed poses {:?}; {} walking trajectories ({} frames, \
         {:.1}% of frames with a body point deeper than 3 cm in the scene); {} 60-frame pieces with BPS features; {:.1} s.\n",
        inter.rooms,
        inter.placements,
        inter.trajectories,
        inter.trajectory_frames,
        inter.mean_colliding_fraction * 100.0,
        inter.pieces,
        inter.seconds
    ));
    markdown.push_str(&format!(
        "\n## Motion Synthesizer pairs\n\n{} train and {} val walking windows walked again on the database without \
         their own clip (`pairs/`); {:.1} s.\n",
        pairs.train, pairs.val, pairs.seconds
    ));
    markdown.push_str(&format!(
        "\n## Motion-matching database\n\n{} frames of {} clips in `matching.bin` (copy it and `matching.json` into `models/`).\n",
        db.len(),
        db.clips.len()
    ));
    write::write_json(&opts.out.join("summary.json"), &json).map_err(write_err)?;
    crate::atomic::write(opts.out.join("summary.md"), &markdown).map_err(write_err)?;
    Ok(BuildSummary {
        clips: entries.len(),
        frames,
        failures: failures.len(),
        seconds,
        markdown,
        interaction: inter,
        pairs,
    })
}
pub mod interaction;
