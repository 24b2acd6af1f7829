//! Real clips to hold generated motion against: the val split's Bandai-Namco walking clips (never
//! trained on), retargeted onto the canonical body like the dataset's.

use std::path::Path;

use super::library;
use super::sources::{self, Split};
use crate::body::BodyModel;
use crate::motion::clip::Clip;
use crate::motion::label::Content;

/// Up to `count` val walking clips under `root` (`../shared/data`), spread over the styles in the
/// catalogue's order; empty when the data is not there.
pub fn val_walks(model: &BodyModel, root: &Path, count: usize) -> Vec<Clip> {
    let files: Vec<_> = sources::catalogue(root, None)
        .into_iter()
        .filter(|f| f.split == Split::Val && f.content == Content::Walk && f.dataset.starts_with("bandai"))
        .collect();
    let stride = (files.len() / count.max(1)).max(1);
    let chosen: Vec<_> = files.iter().step_by(stride).take(count).collect();
    crate::par::map(&chosen, |f| library::import(model, f).ok()).into_iter().flatten().map(|e| e.clip).collect()
}
