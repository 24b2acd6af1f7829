//! The Path Refiner over the matching base (supplement 1.2's Path Refiner, as a residual CVAE): the
//! planned route is cut into the motion stage's pieces ([`motion::pieces`]), and each piece's
//! 60 samples become the trajectory a person walks along it, sampled from the network's latent. The
//! motion-matching walker then walks the refined route on real clips: the body motion stays real,
//! and samples of one plan walk different, natural paths (the paper's diversity).
//!
//! A refined point may leave the walkable floor only where the planned one already did (a route's
//! last stretch onto a seat). Each piece decodes [`DRAWS`] latents and walks the first whose whole
//! residual keeps it walkable: a draw from the prior given that the floor allows it. Where none
//! does (a corridor as wide as a body), the first draw that fits at half of its residual is taken,
//! then at a quarter, then the plan itself. Shrinking first, as before, made every piece beside
//! furniture timid (on the default scene a quarter of all pieces).

use glam::Vec3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::motion;
use super::networks::{self, Networks};
use crate::nn::NnError;
use crate::scene::WalkableGrid;

/// Shares of a piece's residual tried in turn until its points stay walkable.
const SHARES: [f32; 3] = [1.0, 0.5, 0.25];

/// Latents decoded per piece, in one batch, for the walkable one to be found among them.
const DRAWS: usize = 6;

/// `route` refined piece by piece with latents drawn from `seed`; the planned route itself when it
/// is too short to walk (under a tenth of a piece).
pub fn refine(networks: &Networks, grid: &WalkableGrid, route: &[Vec3], seed: u64) -> Result<Vec<Vec3>, NnError> {
    if route.len() < 2 || super::path::length(route) < 0.1 * motion::PIECE_LENGTH {
        return Ok(route.to_vec());
    }
    let bounds = motion::pieces(route);
    let planned: Vec<Vec<(Vec3, f32)>> =
        bounds.iter().map(|&(s0, s1)| motion::piece_path(route, s0, s1, None)).collect();
    let starts: Vec<(Vec3, f32)> = bounds
        .iter()
        .map(|&(s0, _)| {
            let (p, d) = super::path::at_length(route, s0);
            (p, d.x.atan2(d.z))
        })
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let zs: Vec<_> = (0..bounds.len() * DRAWS).map(|_| networks::latent(&mut rng)).collect();
    let refined = networks.refine_paths(&each_draw(&planned), &each_draw(&starts), &zs)?;
    let mut out = vec![route[0]];
    for (plan, draws) in planned.iter().zip(refined.chunks(DRAWS)) {
        let (walked, k) = fitting_draw(grid, plan, draws);
        out.extend(plan.iter().zip(walked).map(|((p, _), w)| p.lerp(*w, k)));
    }
    // The anchor's approach point exactly (the last sample is it up to rounding).
    if let (Some(last), Some(end)) = (out.last_mut(), route.last()) {
        *last = *end;
    }
    Ok(out)
}

/// The first of a piece's `draws` whose whole residual over `plan` stays on the floor where the plan
/// is (with share 1), else the first that does at the largest of [`SHARES`] that any does, else the
/// plan (share 0).
fn fitting_draw<'a>(grid: &WalkableGrid, plan: &[(Vec3, f32)], draws: &'a [Vec<Vec3>]) -> (&'a [Vec3], f32) {
    let fits = |walked: &[Vec3], k: f32| {
        plan.iter().zip(walked).all(|((p, _), w)| !grid.is_walkable(*p) || grid.is_walkable(p.lerp(*w, k)))
    };
    SHARES
        .into_iter()
        .find_map(|k| draws.iter().find(|w| fits(w, k)).map(|w| (w.as_slice(), k)))
        .unwrap_or((&draws[0], 0.0))
}

/// Each of `v` [`DRAWS`] times in a row: the batch of every piece's draws.
fn each_draw<T: Clone>(v: &[T]) -> Vec<T> {
    v.iter().flat_map(|x| std::iter::repeat_n(x.clone(), DRAWS)).collect()
}

#[cfg(test)]
mod tests {
    use glam::Vec2;

    use super::*;

    /// 10 m x 10 m of open floor around the origin, 10 cm cells.
    fn open_floor() -> WalkableGrid {
        let n = 100;
        WalkableGrid {
            origin: Vec2::splat(-5.0),
            cell: 0.1,
            width: n,
            depth: n,
            floor_height: 0.0,
            supported: vec![true; n * n],
            walkable: vec![true; n * n],
        }
    }

    fn networks() -> Networks {
        Networks::load(crate::nn::Backend::Builtin).expect("models/ loads")
    }

    #[test]
    fn a_refined_route_starts_and_ends_where_planned_and_samples_differ() {
        let nets = networks();
        let grid = open_floor();
        let route = vec![Vec3::ZERO, Vec3::new(0.0, 0.0, 4.0), Vec3::new(3.0, 0.0, 4.0)];
        let a = refine(&nets, &grid, &route, 1).unwrap();
        let b = refine(&nets, &grid, &route, 2).unwrap();
        assert_eq!(a.first(), route.first());
        assert_eq!(a.last(), route.last());
        // Same seed, same path.
        assert_eq!(a, refine(&nets, &grid, &route, 1).unwrap());
        let apart = a.iter().zip(&b).map(|(p, q)| p.distance(*q)).fold(0.0, f32::max);
        assert!(apart > 0.02, "two samples of one plan walk the same path (at most {apart} m apart)");
        // Each refined point stays near the planned piece (a residual, not a new route).
        let planned_len = crate::synth::path::length(&route);
        let len = crate::synth::path::length(&a);
        assert!((len - planned_len).abs() < 0.3 * planned_len, "planned {planned_len} m, refined {len} m");
    }

    #[test]
    fn a_refined_route_keeps_off_unwalkable_floor() {
        let nets = networks();
        // A corridor one cell (10 cm) wide around x = 0: any residual leaves it.
        let mut grid = open_floor();
        for j in 0..grid.depth {
            for i in 0..grid.width {
                let c = grid.cell_center(i, j);
                let k = grid.index(i, j);
                grid.walkable[k] = c.x.abs() < 0.06;
            }
        }
        let route = vec![Vec3::new(0.0, 0.0, -4.0), Vec3::new(0.0, 0.0, 4.0)];
        for seed in 0..4 {
            let r = refine(&nets, &grid, &route, seed).unwrap();
            assert!(r.iter().all(|p| grid.is_walkable(*p)), "seed {seed}: a refined point left the corridor");
        }
    }

    #[test]
    fn a_piece_walks_the_first_draw_that_fits_whole_before_shrinking_any() {
        let grid = open_floor();
        let plan: Vec<(Vec3, f32)> = (1..=60).map(|k| (Vec3::new(0.0, 0.0, k as f32 / 30.0), 0.0)).collect();
        let strayed = |x: f32| plan.iter().map(|(p, _)| *p + Vec3::new(x, 0.0, 0.0)).collect::<Vec<_>>();
        // The floor ends at x = 5 m: the first two draws leave it, the third fits.
        let draws = [strayed(6.0), strayed(5.5), strayed(1.0)];
        let (walked, share) = fitting_draw(&grid, &plan, &draws);
        assert_eq!((walked, share), (draws[2].as_slice(), 1.0));
        // With none fitting whole, the largest share any fits at (12 m fits at a quarter, 8 m at half).
        let draws = [strayed(12.0), strayed(8.0)];
        let (walked, share) = fitting_draw(&grid, &plan, &draws);
        assert_eq!((walked, share), (draws[1].as_slice(), 0.5));
        let (_, share) = fitting_draw(&grid, &plan, &[strayed(40.0)]);
        assert_eq!(share, 0.0, "nothing fits: the plan");
    }
}
