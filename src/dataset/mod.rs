//! The training dataset: every used mocap clip retargeted onto the canonical body, labelled, split and
//! written as NumPy arrays, plus the scene-interaction samples (`scenewalk dataset build`).

pub mod npy;
pub mod sources;
pub mod library;
pub mod write;

use std::path::PathBuf;

use crate::body::BodyModel;

#[derive(Debug, thiserror::Error)]
pub enum DatasetError {
    #[error("no motion data in {0}: expected the bandai-namco, hdm05 and deepmimic folders of ../shared/data (pass --data DIR)")]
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
}

/// What a build wrote.
#[derive(Clone, Debug)]
pub struct BuildSummary {
    pub clips: usize,
    pub frames: usize,
    pub failures: usize,
    pub seconds: f32,
    pub markdown: String,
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
    let seconds = started.elapsed().as_secs_f32();
    let (json, markdown) = write::summary(&entries, &failures, seconds);
    write::write_json(&opts.out.join("summary.json"), &json).map_err(write_err)?;
    std::fs::write(opts.out.join("summary.md"), &markdown).map_err(write_err)?;
    Ok(BuildSummary { clips: entries.len(), frames, failures: failures.len(), seconds, markdown })
}
