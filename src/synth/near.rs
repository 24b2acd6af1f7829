//! Which objects are near others, as a person means it in "the chair by the window" or "sit at the
//! desk": the floor a body walks from one to the other, plus the gap between them seen from above.
//! Walking keeps a room's own furniture together (a chair behind the bedroom's wall is a door's walk
//! away); the gap orders pieces that share the same floor in front of them (the sofa under the window
//! before the chair a metre along its wall).

use glam::Vec2;

use crate::scene::SceneAnalysis;
use crate::scene::affordance::ObjectInfo;

/// How far out from an object's box (m) the floor counts as in front of it, tried in turn until some
/// walkable floor is: a window over a sofa has its floor beyond the sofa.
const APPROACH: [f32; 3] = [0.5, 1.0, 2.0];

/// What walking between two objects that cannot be walked between counts (m): more than any walk in
/// a house, so they come after every reachable one.
const UNREACHABLE: f32 = 100.0;

/// Objects whose nearness is within this of the nearest's (m) are as near: the chairs round a table.
const TIE: f32 = 0.3;

/// Farthest a piece is from an object to be beside it (m, walking plus gap): a chair at a desk is at
/// 0, a dining chair 1.3 m across open floor from a window about 1.7, a sofa across the room 4 or more.
const BESIDE: f32 = 2.0;

/// Of `candidates`, the ones nearest any of `landmarks` ([`TIE`]); in the candidates' order.
pub fn nearest(analysis: &SceneAnalysis, candidates: &[usize], landmarks: &[usize]) -> Vec<usize> {
    let score = nearness(analysis, candidates, landmarks);
    tied(candidates, &score, score.iter().copied().fold(f32::INFINITY, f32::min))
}

/// Of `candidates`, the nearest ones that stand beside one of `landmarks` ([`BESIDE`]); where none
/// does, `Err` with the nearest and how far it is (m, walking plus gap). Empty for no candidates.
pub fn beside(analysis: &SceneAnalysis, candidates: &[usize], landmarks: &[usize]) -> Result<Vec<usize>, (usize, f32)> {
    let score = nearness(analysis, candidates, landmarks);
    let Some((at, best)) = score.iter().copied().enumerate().min_by(|a, b| a.1.total_cmp(&b.1)) else {
        return Ok(Vec::new());
    };
    if best > BESIDE {
        return Err((candidates[at], best));
    }
    Ok(tied(candidates, &score, best))
}

/// The candidates whose `score` is within [`TIE`] of `best`.
fn tied(candidates: &[usize], score: &[f32], best: f32) -> Vec<usize> {
    candidates.iter().zip(score).filter(|&(_, &s)| s <= best + TIE).map(|(&c, _)| c).collect()
}

/// Per candidate, how near it is to the nearest of `landmarks` (m): the walk between the floor in
/// front of each ([`approach`]; [`UNREACHABLE`] where none) plus the gap between their boxes.
fn nearness(analysis: &SceneAnalysis, candidates: &[usize], landmarks: &[usize]) -> Vec<f32> {
    let objects = &analysis.objects;
    let sources: Vec<usize> = landmarks.iter().flat_map(|&l| approach(analysis, &objects[l])).collect();
    let walked = analysis.walkable.walking_distances(&sources);
    candidates
        .iter()
        .map(|&c| {
            let walk = approach(analysis, &objects[c]).iter().map(|&k| walked[k]).fold(f32::INFINITY, f32::min);
            let gap = landmarks.iter().map(|&l| gap(&objects[c], &objects[l])).fold(f32::INFINITY, f32::min);
            walk.min(UNREACHABLE) + gap
        })
        .collect()
}

/// The walkable cells in front of an object: within the first of [`APPROACH`] that has any.
fn approach(analysis: &SceneAnalysis, o: &ObjectInfo) -> Vec<usize> {
    let grid = &analysis.walkable;
    let (lo, hi) = (Vec2::new(o.bounds.min.x, o.bounds.min.z), Vec2::new(o.bounds.max.x, o.bounds.max.z));
    APPROACH
        .iter()
        .map(|&r| {
            (0..grid.walkable.len())
                .filter(|&k| {
                    let c = grid.cell_center(k % grid.width, k / grid.width);
                    let p = Vec2::new(c.x, c.z);
                    grid.walkable[k] && p.clamp(lo, hi).distance(p) <= r
                })
                .collect::<Vec<usize>>()
        })
        .find(|cells| !cells.is_empty())
        .unwrap_or_default()
}

/// The gap between two objects' boxes seen from above (m); 0 where they overlap.
fn gap(a: &ObjectInfo, b: &ObjectInfo) -> f32 {
    let d = |lo_a: f32, hi_a: f32, lo_b: f32, hi_b: f32| (lo_b - hi_a).max(lo_a - hi_b).max(0.0);
    Vec2::new(
        d(a.bounds.min.x, a.bounds.max.x, b.bounds.min.x, b.bounds.max.x),
        d(a.bounds.min.z, a.bounds.max.z, b.bounds.min.z, b.bounds.max.z),
    )
    .length()
}
