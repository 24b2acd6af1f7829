//! A scene with one object moved along the floor (a chair pulled out from its table), and its analysis
//! made from the one before: only what the move can change is made again, in milliseconds where a
//! whole analysis takes half a second.

use glam::{UVec3, Vec2, Vec3};

use super::{
    Aabb, Scene, SceneAnalysis, SdfGrid,
    accel::SceneBvh,
    affordance::ObjectInfo,
    analysis::FloorSource,
    sdf_bake,
    walkable::{self, WalkableGrid},
};

/// How far from the object's old and new boxes the distance field is made again (m). Everything the
/// body asks of the field (penetration, contact, the walkable radius, hand and head clearance) is
/// within this of a surface; farther out the kept values are still at least this.
pub const EXACT_WITHIN: f32 = 0.5;

impl Scene {
    /// The scene with object `object`'s meshes moved by `offset`.
    pub fn with_object_moved(&self, object: usize, offset: Vec3) -> Scene {
        let mut scene = self.clone();
        for p in scene.objects[object].meshes.iter_mut().flat_map(|m| m.positions.iter_mut()) {
            *p += offset;
        }
        scene
    }
}

impl SceneAnalysis {
    /// The analysis of `moved`, which is this analysis's scene with object `object` moved by `offset`
    /// along the floor ([`Scene::with_object_moved`]):
    /// - the BVH built again (a millisecond);
    /// - the distance field made again over the voxels within [`EXACT_WITHIN`] of the object's old or
    ///   new box, kept elsewhere: where the true value is under [`EXACT_WITHIN`] the nearest surface is
    ///   no farther than that, so a kept voxel's nearest surface was not the moved object;
    /// - the walkable cells made again over the same region;
    /// - the moved object's box and surfaces moved with it (the user's corrections stay);
    /// - the Neural Mapper's and the Place Refiner's scene contexts not carried: a moved scene plans
    ///   its routes on the neural map of the scene as it was.
    pub fn with_object_moved(&self, moved: &Scene, object: usize, offset: Vec3) -> SceneAnalysis {
        let t0 = web_time::Instant::now();
        let (triangles, objects): (Vec<[Vec3; 3]>, Vec<usize>) = moved.triangles().unzip();
        let bvh = SceneBvh::from_triangles(&triangles, &objects);
        let old = self.objects[object].bounds;
        let new = old.translated(offset);
        let region = grown(old.union(new), EXACT_WITHIN);
        let solid_floor = (self.floor.source == FloorSource::Detected).then_some(self.floor.height);
        let sdf = rebaked(&self.sdf, &bvh, &triangles, region, solid_floor);
        let walkable = rewalked(&self.walkable, &sdf, &bvh, self, region);
        let mut infos = self.objects.clone();
        infos[object] = translated(&infos[object], offset);
        SceneAnalysis {
            bvh,
            sdf,
            floor: self.floor,
            walkable,
            objects: infos,
            warnings: self.warnings.clone(),
            timings: vec![("object moved", t0.elapsed().as_secs_f64())],
            map_contexts: Default::default(),
            surface_cloud: Default::default(),
            options: self.options.clone(),
        }
    }
}

/// The scene as it stands at each frame of one character's motion: as analysed, then as each object
/// a pull moved leaves it (`synth::pull`).
#[derive(Clone)]
pub struct Timeline<'a> {
    first: &'a SceneAnalysis,
    /// (first frame, the scene from then on), in order.
    after: Vec<(usize, &'a SceneAnalysis)>,
}

impl<'a> Timeline<'a> {
    pub fn new(first: &'a SceneAnalysis, after: Vec<(usize, &'a SceneAnalysis)>) -> Timeline<'a> {
        Timeline { first, after }
    }

    /// Nothing moves.
    pub fn still(first: &'a SceneAnalysis) -> Timeline<'a> {
        Timeline { first, after: Vec::new() }
    }

    pub fn at(&self, frame: usize) -> &'a SceneAnalysis {
        self.after.iter().rev().find(|(from, _)| frame >= *from).map_or(self.first, |(_, a)| a)
    }
}

fn grown(b: Aabb, by: f32) -> Aabb {
    Aabb { min: b.min - Vec3::splat(by), max: b.max + Vec3::splat(by) }
}

/// `sdf` with its voxels in `region` baked again from `triangles` (`bvh` over them), on the same
/// lattice: the sign's scan lines are the whole grid's, so a voxel gets the votes a full bake gives it.
fn rebaked(sdf: &SdfGrid, bvh: &SceneBvh, triangles: &[[Vec3; 3]], region: Aabb, floor: Option<f32>) -> SdfGrid {
    let last = sdf.dims - UVec3::ONE;
    let lo = ((region.min - sdf.origin) / sdf.voxel).floor().max(Vec3::ZERO).as_uvec3().min(last);
    let hi = ((region.max - sdf.origin) / sdf.voxel).ceil().max(Vec3::ZERO).as_uvec3().min(last);
    let mut part = sdf_bake::empty_grid(Vec3::ZERO, Vec3::ZERO, sdf.voxel);
    part.origin = sdf.voxel_center(lo.x, lo.y, lo.z);
    part.dims = hi - lo + UVec3::ONE;
    part.values = vec![sdf_bake::TRUNCATION; (part.dims.x * part.dims.y * part.dims.z) as usize];
    let votes = sdf_bake::inside_votes(&part, triangles);
    let distances = sdf_bake::distance_slab(&part, bvh, 0, part.dims.z);
    let mut out = sdf.clone();
    for z in 0..part.dims.z {
        for y in 0..part.dims.y {
            for x in 0..part.dims.x {
                let k = part.index(x, y, z);
                let value = sdf_bake::signed(&part, k, distances[k], votes[k], floor);
                let at = out.index(lo.x + x, lo.y + y, lo.z + z);
                out.values[at] = value;
            }
        }
    }
    out
}

/// `grid` with the cells over `region` (and a voxel round it: a cell reads the field that far) made
/// again against the moved scene.
fn rewalked(grid: &WalkableGrid, sdf: &SdfGrid, bvh: &SceneBvh, before: &SceneAnalysis, region: Aabb) -> WalkableGrid {
    let real = before.floor.source == FloorSource::Detected;
    let (min, max) = (Vec2::new(region.min.x, region.min.z), Vec2::new(region.max.x, region.max.z));
    let near = |k: usize| {
        let c = grid.cell_center(k % grid.width, k / grid.width);
        let c = Vec2::new(c.x, c.z);
        c.cmpge(min - Vec2::splat(sdf.voxel)).all() && c.cmple(max + Vec2::splat(sdf.voxel)).all()
    };
    let mut out = grid.clone();
    for k in (0..grid.walkable.len()).filter(|&k| near(k)) {
        (out.supported[k], out.walkable[k]) = walkable::cell_state(grid, k, sdf, bvh, real, &before.options.walkable);
    }
    out
}

/// An object's box and surfaces moved by `offset` along the floor.
fn translated(info: &ObjectInfo, offset: Vec3) -> ObjectInfo {
    let flat = Vec2::new(offset.x, offset.z);
    let mut info = info.clone();
    info.bounds = info.bounds.translated(offset);
    for s in &mut info.surfaces {
        s.center += offset;
        s.rect.center += flat;
    }
    info
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use super::*;
    use crate::scene::{AnalysisOptions, procedural};

    /// The default scene's `chair_1` pulled 0.4 m out from its table: the analysis made from the one
    /// before is the full analysis of the moved scene wherever the body reads it.
    #[test]
    fn a_moved_object_s_analysis_is_the_full_analysis_of_the_moved_scene() {
        let scene = procedural::default_scene();
        let before = crate::synth::limbs::tests::default_analysis();
        let chair = scene.objects.iter().position(|o| o.name == "chair_1").expect("the default scene's chair_1");
        let offset = Vec3::new(0.0, 0.0, 0.4);
        let moved = scene.with_object_moved(chair, offset);
        let made = before.with_object_moved(&moved, chair, offset);
        let full = crate::scene::analyse(Arc::new(moved), AnalysisOptions::default(), |_| {}, || false).unwrap();
        let changed = made.sdf.values.iter().zip(&before.sdf.values).filter(|(a, b)| (*a - *b).abs() > 1e-3).count();
        assert!(changed > 1000, "the move changed the field ({changed} voxels)");
        let within = EXACT_WITHIN - made.sdf.voxel;
        let wrong = made
            .sdf
            .values
            .iter()
            .zip(&full.sdf.values)
            .filter(|(a, b)| if b.abs() < within { (*a - *b).abs() > 1e-4 } else { a.abs() < within })
            .count();
        assert_eq!(wrong, 0, "voxels unlike the full analysis's");
        assert_eq!(made.walkable.walkable, full.walkable.walkable);
        assert_eq!(made.walkable.supported, full.walkable.supported);
        let (a, b) = (&made.objects[chair], &full.objects[chair]);
        assert!((a.bounds.min - b.bounds.min).length() < 1e-4 && (a.bounds.max - b.bounds.max).length() < 1e-4);
        let seat = |o: &ObjectInfo| o.surfaces.iter().map(|s| s.center).fold(Vec3::ZERO, |m, c| m + c);
        assert!((seat(a) - seat(b)).length() < 0.02, "the surfaces moved with the chair");
    }
}
