//! The nearest database frame to a query among a candidate set: brute force over the normalised
//! features with an early exit once a frame's partial distance passes the best so far. At the
//! database's size (about 20k frames x 27 features) that is well under a millisecond natively, so
//! no acceleration structure is needed (see `benches/matching.rs`).

use super::features::ANKLE_POSITIONS;
use super::{FEATURE_DIM, MatchingDb};
use crate::motion::clip::Action;

/// The frames a search may land on.
#[derive(Clone, Debug)]
pub struct Candidates {
    frames: Vec<u32>,
}

impl Candidates {
    /// Searchable frames labelled one of `labels` whose clip passes `clip_ok`.
    pub fn new(db: &MatchingDb, labels: &[Action], clip_ok: impl Fn(&super::DbClip) -> bool) -> Candidates {
        let frames = (0..db.len())
            .filter(|&t| labels.contains(&db.labels[t]) && db.searchable(t) && clip_ok(db.clip_of(t)))
            .map(|t| t as u32)
            .collect();
        Candidates { frames }
    }

    pub fn len(&self) -> usize {
        self.frames.len()
    }

    pub fn is_empty(&self) -> bool {
        self.frames.is_empty()
    }

    pub fn frames(&self) -> impl Iterator<Item = usize> + '_ {
        self.frames.iter().map(|&f| f as usize)
    }

    /// The candidate nearest `query` (normalised) and its squared distance; `None` when empty.
    pub fn nearest(&self, db: &MatchingDb, query: &[f32; FEATURE_DIM]) -> Option<(usize, f32)> {
        self.nearest_gated(db, query, f32::INFINITY)
    }

    /// [`Candidates::nearest`] among the frames whose ankle positions are within `ankle_gate`
    /// (squared, normalised) of the query's: a frame that matches the route but not the feet.
    pub fn nearest_gated(&self, db: &MatchingDb, query: &[f32; FEATURE_DIM], ankle_gate: f32) -> Option<(usize, f32)> {
        let mut best: Option<(usize, f32)> = None;
        for &f in &self.frames {
            let row = db.features(f as usize);
            if ankle_gate.is_finite() {
                let ankles: f32 = ANKLE_POSITIONS.map(|i| (row[i] - query[i]) * (row[i] - query[i])).sum();
                if ankles > ankle_gate {
                    continue;
                }
            }
            let limit = best.map_or(f32::INFINITY, |b| b.1);
            let mut d = 0.0;
            for (a, b) in row.iter().zip(query) {
                d += (a - b) * (a - b);
                if d >= limit {
                    break;
                }
            }
            if d < limit {
                best = Some((f as usize, d));
            }
        }
        best
    }
}

/// Squared distance of `frame`'s features to `query`.
pub fn cost(db: &MatchingDb, frame: usize, query: &[f32; FEATURE_DIM]) -> f32 {
    db.features(frame).iter().zip(query).map(|(a, b)| (a - b) * (a - b)).sum()
}
