//! What the viewport draws over the scene for the programs: start spots, the selected step's anchor
//! candidates (coloured by strategy S's weight, the chosen one ringed), the chosen anchors, the
//! neural map (heat by how sure it is of a direction, arrows along the likeliest one), the planned
//! routes, and the painted regions to avoid.

use glam::{Vec2, Vec3};

use super::avoid::AvoidMask;
use super::takes::Take;
use crate::render::Overlay;
use crate::scene::SceneAnalysis;
use crate::synth::anchor::Anchor;

/// Heights above the floor per layer: each layer's translucency composes over the one below.
const MAP_LIFT: f32 = 0.006;
const MASK_LIFT: f32 = 0.008;
const ROUTE_LIFT: f32 = 0.015;
const MARK_LIFT: f32 = 0.02;
const AVOID_COLOR: [f32; 4] = [0.85, 0.05, 0.05, 0.38];
const CHOSEN_COLOR: [f32; 4] = [1.0, 0.45, 0.0, 1.0];

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct OverlayToggles {
    pub candidates: bool,
    pub anchors: bool,
    pub map: bool,
    pub routes: bool,
}

impl Default for OverlayToggles {
    fn default() -> Self {
        OverlayToggles { candidates: true, anchors: true, map: false, routes: true }
    }
}

pub struct OverlayInput<'a> {
    pub analysis: &'a SceneAnalysis,
    pub take: Option<&'a Take>,
    /// Per character: colour (linear RGB) and start spot.
    pub characters: &'a [([f32; 3], Vec3)],
    pub selected: usize,
    /// Index of the selected step in the selected character's program.
    pub step: Option<usize>,
    pub toggles: OverlayToggles,
    pub mask: &'a AvoidMask,
}

fn rgba(c: [f32; 3], a: f32) -> [f32; 4] {
    [c[0], c[1], c[2], a]
}

/// Blue (0) through green and yellow to red (1).
pub fn heat(t: f32) -> [f32; 3] {
    let t = t.clamp(0.0, 1.0);
    let stops = [[0.05, 0.15, 0.75], [0.05, 0.65, 0.35], [0.95, 0.85, 0.1], [0.9, 0.1, 0.05]];
    let f = t * (stops.len() - 1) as f32;
    let k = (f.floor() as usize).min(stops.len() - 2);
    let w = f - k as f32;
    std::array::from_fn(|i| stops[k][i] * (1.0 - w) + stops[k + 1][i] * w)
}

/// The top of whatever is under `p` (a seat under a seated pelvis, the floor under feet), within
/// `depth` below it; the floor when nothing is.
fn surface_under(analysis: &SceneAnalysis, p: Vec3, depth: f32) -> f32 {
    analysis.bvh.ray_cast(p, Vec3::NEG_Y, depth).map_or(analysis.floor.height, |h| h.point.y)
}

/// A heading about +Y as a floor direction (x, z): the way the body faces.
fn facing(heading: f32) -> Vec2 {
    Vec2::new(heading.sin(), heading.cos())
}

pub fn build(inp: &OverlayInput<'_>) -> Overlay {
    let mut o = Overlay::default();
    let floor = inp.analysis.floor.height;
    let results = |c: usize| inp.take.and_then(|t| t.characters.get(c)).and_then(|c| c.done()).map(|d| &d.result);
    if inp.toggles.map
        && let Some(map) = results(inp.selected).map(|r| &r.plan.map)
    {
        let arrows = map.arrows(floor + MAP_LIFT);
        let (lo, hi) = arrows.iter().fold((f32::INFINITY, 0.0f32), |(lo, hi), a| (lo.min(a.2), hi.max(a.2)));
        let half = map.cell * 0.5;
        for (centre, dir, peak) in &arrows {
            let t = if hi > lo { (peak - lo) / (hi - lo) } else { 0.5 };
            let c = Vec2::new(centre.x, centre.z);
            o.quad_xz(c - Vec2::splat(half * 0.95), c + Vec2::splat(half * 0.95), centre.y, rgba(heat(t), 0.45));
            o.arrow(*centre - Vec3::new(dir.x, 0.0, dir.y) * half * 0.7, *dir, map.cell * 0.7, [0.05, 0.05, 0.05, 0.8]);
        }
    }
    // Over the heat map: where not to go reads first.
    mask(&mut o, inp.analysis, inp.mask);
    for (c, (color, spot)) in inp.characters.iter().enumerate() {
        o.ring(Vec3::new(spot.x, floor + MARK_LIFT, spot.z), 0.3, rgba(*color, 1.0));
        let Some(r) = results(c) else { continue };
        if inp.toggles.routes {
            for route in &r.routes {
                let lifted: Vec<Vec3> = route.iter().map(|p| Vec3::new(p.x, floor + ROUTE_LIFT, p.z)).collect();
                o.ribbon(&lifted, 0.045, rgba(*color, 0.9));
            }
        }
        if inp.toggles.anchors {
            // Where each was taken: a sit on a chair pulled out is marked where the chair went.
            for (_, pose) in r.anchor_poses() {
                let y = surface_under(inp.analysis, pose.root, 2.0) + MARK_LIFT;
                let at = Vec3::new(pose.root.x, y, pose.root.z);
                o.ring(at, 0.18, rgba(*color, 1.0));
                o.ring(at, 0.16, rgba(*color, 1.0));
                o.arrow(at, facing(pose.heading()), 0.3, rgba(*color, 1.0));
            }
        }
    }
    if inp.toggles.candidates
        && let (Some(r), Some(step)) = (results(inp.selected), inp.step)
        && let Some((_, a)) = r.anchors().iter().find(|(i, _)| *i == step)
    {
        candidates(&mut o, inp.analysis, a);
    }
    o
}

/// The painted cells, one translucent quad per run of a grid row.
fn mask(o: &mut Overlay, analysis: &SceneAnalysis, mask: &AvoidMask) {
    let g = &analysis.walkable;
    if mask.cells().len() != g.walkable.len() {
        return;
    }
    let half = g.cell * 0.5;
    for (j, i0, i1) in mask.runs() {
        let (a, b) = (g.cell_center(i0, j), g.cell_center(i1, j));
        o.quad_xz(
            Vec2::new(a.x - half, a.z - half),
            Vec2::new(b.x + half, b.z + half),
            g.floor_height + MASK_LIFT,
            AVOID_COLOR,
        );
    }
}

/// One disc per candidate position (its headings share it), coloured by the best weight there; the
/// chosen candidate ringed with its heading.
fn candidates(o: &mut Overlay, analysis: &SceneAnalysis, a: &Anchor) {
    let Some(chosen) = a.candidates.get(a.chosen) else { return };
    // All candidates place the same pose: the chosen one tells how high its root is over the placement.
    let root_over = a.pose.root.y - chosen.translation[1];
    let max = a.candidates.iter().map(|c| c.weight).fold(0.0f32, f32::max);
    let mut spots: Vec<([f32; 3], f32)> = Vec::new();
    for c in &a.candidates {
        match spots
            .iter_mut()
            .find(|(t, _)| (t[0] - c.translation[0]).abs() < 1e-4 && (t[2] - c.translation[2]).abs() < 1e-4)
        {
            Some(s) => s.1 = s.1.max(c.weight),
            None => spots.push((c.translation, c.weight)),
        }
    }
    let at = |t: [f32; 3]| {
        let root = Vec3::new(t[0], t[1] + root_over + 0.05, t[2]);
        Vec3::new(t[0], surface_under(analysis, root, 2.5) + MARK_LIFT, t[2])
    };
    for (t, w) in &spots {
        let p = at(*t);
        if *w > 0.0 && max > 0.0 {
            o.disc(p, 0.035, rgba(heat(w / max), 0.95));
        } else {
            // Ruled out (collides or misses contact): small and faint.
            o.disc(p, 0.02, [0.3, 0.3, 0.3, 0.5]);
        }
    }
    let p = at(chosen.translation);
    o.disc(p, 0.06, CHOSEN_COLOR);
    o.ring(p, 0.1, CHOSEN_COLOR);
    o.arrow(p, facing(chosen.heading), 0.25, CHOSEN_COLOR);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heat_runs_from_blue_to_red_and_clamps() {
        let cold = heat(0.0);
        let hot = heat(1.0);
        assert!(cold[2] > cold[0] && hot[0] > hot[2]);
        assert_eq!(heat(-3.0), cold);
        assert_eq!(heat(7.0), hot);
        assert!(heat(0.5).iter().all(|c| (0.0..=1.0).contains(c)));
    }

    #[test]
    fn painted_cells_and_start_spots_are_drawn_on_the_floor() {
        let scene = std::sync::Arc::new(crate::scene::procedural::default_scene());
        let analysis = crate::scene::analyse(scene, Default::default(), |_| {}, || false).expect("analysis");
        let mut m = AvoidMask::default();
        let spot = analysis.walkable.open_spot_near(Vec3::ZERO, 1.0).expect("a spot");
        m.paint(&analysis.walkable, spot, 0.3, true);
        let characters = [([0.2, 0.3, 0.6], spot)];
        let inp = OverlayInput {
            analysis: &analysis,
            take: None,
            characters: &characters,
            selected: 0,
            step: Some(0),
            toggles: OverlayToggles { candidates: true, anchors: true, map: true, routes: true },
            mask: &m,
        };
        let o = build(&inp);
        // Two triangles per run of painted cells, and the start ring.
        assert_eq!(o.triangles.len(), m.runs().len() * 6);
        assert!(!o.lines.is_empty());
        let floor = analysis.floor.height;
        assert!(o.triangles.iter().chain(&o.lines).all(|v| (v.position[1] - floor).abs() < 0.05));
    }
}
