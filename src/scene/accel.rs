//! A BVH over every scene triangle (obvhs) for ray casts and closest-point queries.
//!
//! obvhs has no closest-point query, so [`SceneBvh::closest`] is a branch-and-bound over its nodes:
//! visit the nearer child first and skip any node whose box is farther than the best hit so far.
//! The build calls obvhs' PLOC builder, reinsertion and collapse steps directly rather than
//! `build_bvh2_from_tris`, which reads the clock and panics on wasm32, and gives PLOC a box with a
//! margin (see [`SceneBvh::from_triangles`]).

use glam::{Vec3, Vec3A};
use obvhs::{
    BvhBuildParams,
    aabb::Aabb,
    bvh2::{Bvh2, leaf_collapser::collapse, node::Bvh2Node, reinsertion::ReinsertionOptimizer},
    ploc::PlocBuilder,
    ray::{Ray, RayHit},
    triangle::Triangle,
};

use super::Scene;

pub struct SceneBvh {
    bvh: Bvh2,
    /// Triangles in BVH leaf order.
    tris: Vec<Triangle>,
    /// Object index of each triangle, same order.
    object_of: Vec<u32>,
}

#[derive(Clone, Copy, Debug)]
pub struct Hit {
    pub t: f32,
    pub point: Vec3,
    /// Unit geometric normal, facing the ray origin.
    pub normal: Vec3,
    /// Unit normal by the triangle's winding (glTF: counter-clockwise is the front), unflipped.
    pub winding_normal: Vec3,
    pub object: usize,
}

#[derive(Clone, Copy, Debug)]
pub struct Closest {
    pub point: Vec3,
    pub distance: f32,
    pub object: usize,
}

impl SceneBvh {
    pub fn build(scene: &Scene) -> SceneBvh {
        let (tris, objects): (Vec<_>, Vec<_>) = scene.triangles().unzip();
        SceneBvh::from_triangles(&tris, &objects)
    }

    pub fn from_triangles(tris: &[[Vec3; 3]], objects: &[usize]) -> SceneBvh {
        let tris: Vec<Triangle> =
            tris.iter().map(|t| Triangle { v0: t[0].into(), v1: t[1].into(), v2: t[2].into() }).collect();
        if tris.is_empty() {
            return SceneBvh { bvh: Bvh2::default(), tris, object_of: Vec::new() };
        }
        let p = BvhBuildParams::medium_build();
        let mut builder = PlocBuilder::with_capacity(tris.len());
        let mut bvh = Bvh2::default();
        bvh.reset_for_reuse(tris.len(), Some((0..tris.len() as u32).collect()));
        builder.current_nodes = tris.iter().zip(0..).map(|(t, i)| Bvh2Node::new(t.aabb(), 1, i)).collect();
        let mut total = Aabb::empty();
        for n in &builder.current_nodes {
            total.extend(n.aabb().min);
            total.extend(n.aabb().max);
        }
        // obvhs quantises a centre at the box's far side (1.0) to 2^21, which wraps to 0 in its 21-bit
        // Morton codes: a room's outer wall on the far side then sorts among the near wall's faces,
        // leaves span the room, and a closest-point query opens thousands of nodes (a 240k-triangle
        // scan took 24 s to bake instead of 1). A margin keeps every centre below 1.
        let margin = total.diagonal() * 1e-3 + Vec3A::splat(1e-4);
        let total = Aabb::new(total.min - margin, total.max + margin);
        // Medium's search distance.
        builder.build_ploc_from_leaves::<14, false>(&mut bvh, total, p.sort_precision, p.search_depth_threshold);
        let mut reinsertion = ReinsertionOptimizer::default();
        reinsertion.run(&mut bvh, p.reinsertion_batch_ratio, None);
        collapse(&mut bvh, p.max_prims_per_leaf.clamp(1, 255), p.collapse_traversal_cost);
        reinsertion.run(&mut bvh, p.reinsertion_batch_ratio * p.post_collapse_reinsertion_batch_ratio_multiplier, None);
        let order = &bvh.primitive_indices;
        let object_of = order.iter().map(|&i| objects[i as usize] as u32).collect();
        let tris = order.iter().map(|&i| tris[i as usize]).collect();
        SceneBvh { bvh, tris, object_of }
    }

    pub fn triangle_count(&self) -> usize {
        self.tris.len()
    }

    /// Nearest hit along `dir` (need not be unit) within `max_t` (in units of |dir|... normalised inside).
    pub fn ray_cast(&self, origin: Vec3, dir: Vec3, max_t: f32) -> Option<Hit> {
        if self.tris.is_empty() {
            return None;
        }
        let d = dir.normalize();
        let ray = Ray::new(origin.into(), d.into(), 0.0, max_t);
        let mut hit = RayHit::none();
        if !self.bvh.ray_traverse(ray, &mut hit, |r, i| self.tris[i].intersect(r)) {
            return None;
        }
        let i = hit.primitive_id as usize;
        let winding_normal: Vec3 = self.tris[i].compute_normal().into();
        let normal = if winding_normal.dot(d) > 0.0 { -winding_normal } else { winding_normal };
        Some(Hit { t: hit.t, point: origin + d * hit.t, normal, winding_normal, object: self.object_of[i] as usize })
    }

    /// Closest point on any triangle within `max_dist` of `p`.
    pub fn closest(&self, p: Vec3, max_dist: f32) -> Option<Closest> {
        let nodes = &self.bvh.nodes;
        if nodes.is_empty() {
            return None;
        }
        let pa = Vec3A::from(p);
        let box_dist2 = |i: u32| {
            let b = nodes[i as usize].aabb();
            let d = (b.min - pa).max(pa - b.max).max(Vec3A::ZERO);
            d.length_squared()
        };
        let mut best2 = max_dist * max_dist;
        let mut best: Option<(Vec3, usize)> = None;
        let mut stack: Vec<u32> = Vec::with_capacity(64);
        stack.push(0);
        while let Some(i) = stack.pop() {
            if box_dist2(i) > best2 {
                continue;
            }
            let node = &nodes[i as usize];
            if node.is_leaf() {
                for t in node.first_index..node.first_index + node.prim_count {
                    let tri = &self.tris[t as usize];
                    let q = closest_on_triangle(pa, tri.v0, tri.v1, tri.v2);
                    let d2 = (q - pa).length_squared();
                    if d2 <= best2 {
                        best2 = d2;
                        best = Some((q.into(), self.object_of[t as usize] as usize));
                    }
                }
            } else {
                let (l, r) = (node.first_index, node.first_index + 1);
                let (dl, dr) = (box_dist2(l), box_dist2(r));
                // Push the farther child first so the nearer one is visited next.
                let (near, far) = if dl < dr { ((l, dl), (r, dr)) } else { ((r, dr), (l, dl)) };
                for (child, d2) in [far, near] {
                    if d2 <= best2 {
                        stack.push(child);
                    }
                }
            }
        }
        best.map(|(point, object)| Closest { point, distance: best2.sqrt(), object })
    }
}

/// Closest point on triangle abc to p (Ericson, Real-Time Collision Detection, 5.1.5).
pub fn closest_on_triangle(p: Vec3A, a: Vec3A, b: Vec3A, c: Vec3A) -> Vec3A {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denom = 1.0 / (va + vb + vc);
    a + ab * (vb * denom) + ac * (vc * denom)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn random_soup(n: usize, seed: u64) -> Vec<[Vec3; 3]> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut v = || Vec3::new(rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0));
        (0..n)
            .map(|_| {
                let c = v();
                [c, c + v() * 0.2, c + v() * 0.2]
            })
            .collect()
    }

    #[test]
    fn closest_matches_brute_force() {
        let soup = random_soup(500, 1);
        let bvh = SceneBvh::from_triangles(&soup, &vec![0; soup.len()]);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
        for _ in 0..300 {
            let p = Vec3::new(rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0));
            let brute = soup
                .iter()
                .map(|t| {
                    (closest_on_triangle(p.into(), t[0].into(), t[1].into(), t[2].into()) - Vec3A::from(p)).length()
                })
                .fold(f32::MAX, f32::min);
            let got = bvh.closest(p, 100.0).expect("a hit").distance;
            assert!((got - brute).abs() < 1e-5, "{got} vs {brute}");
        }
    }

    #[test]
    fn bounded_query_misses_far_triangles() {
        let tri = [[Vec3::ZERO, Vec3::X, Vec3::Z]];
        let bvh = SceneBvh::from_triangles(&tri, &[0]);
        assert!(bvh.closest(Vec3::new(0.2, 1.0, 0.2), 0.5).is_none());
        let c = bvh.closest(Vec3::new(0.2, 1.0, 0.2), 2.0).expect("hit");
        assert!((c.distance - 1.0).abs() < 1e-6);
    }

    #[test]
    fn ray_hits_the_floor_with_an_upward_normal() {
        let floor = [[Vec3::new(-1.0, 0.0, -1.0), Vec3::new(-1.0, 0.0, 1.0), Vec3::new(1.0, 0.0, 0.0)]];
        let bvh = SceneBvh::from_triangles(&floor, &[3]);
        let h = bvh.ray_cast(Vec3::new(0.0, 2.0, 0.0), -Vec3::Y, 10.0).expect("hit");
        assert!((h.t - 2.0).abs() < 1e-6 && h.object == 3 && h.normal.y > 0.99);
        assert!(bvh.ray_cast(Vec3::new(0.0, 2.0, 0.0), Vec3::Y, 10.0).is_none());
    }
}
