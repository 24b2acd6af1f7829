//! Analysis of the default scene: floor, walkable area, affordances, SDF against the exact BVH
//! distance, and the BPS feature against exact nearest-surface distances.

use std::sync::{Arc, OnceLock};

use glam::Vec3;
use scenewalk::{
    scene::bps::{self, BasisPoints},
    scene::{self, Category, Scene, SceneAnalysis, affordance::Affordance, analysis::FloorSource},
};

fn default_analysis() -> &'static (Arc<Scene>, SceneAnalysis) {
    static A: OnceLock<(Arc<Scene>, SceneAnalysis)> = OnceLock::new();
    A.get_or_init(|| {
        let s = Arc::new(scene::procedural::default_scene());
        let a = scene::analyse(s.clone(), Default::default(), |_| {}, || false).expect("analysis");
        (s, a)
    })
}

#[test]
fn floor_and_walkable_area() {
    let (_, a) = default_analysis();
    assert_eq!(a.floor.source, FloorSource::Detected);
    assert!(a.floor.height.abs() < 0.01, "floor at {}", a.floor.height);
    let f = a.walkable.walkable_fraction();
    assert!((0.3..0.95).contains(&f), "walkable fraction {f}");
    // Nobody walks through the middle of a bed or a sofa.
    for o in a.objects.iter().filter(|o| matches!(o.category, Category::Bed | Category::Sofa)) {
        assert!(!a.walkable.is_walkable(o.bounds.center()), "{} centre is walkable", o.name);
    }
}

#[test]
fn furniture_affordances_from_geometry() {
    let (_, a) = default_analysis();
    let has = |c: Category, aff: Affordance| {
        a.objects.iter().filter(|o| o.category == c).all(|o| o.affordances.contains(&aff))
    };
    assert!(has(Category::Sofa, Affordance::Sit));
    assert!(has(Category::Chair, Affordance::Sit));
    assert!(has(Category::Bed, Affordance::Lie));
    assert!(has(Category::Table, Affordance::Touch));
    assert!(has(Category::Floor, Affordance::StandOn));
    assert!(a.objects.iter().any(|o| o.category == Category::Bed), "default scene has a bed");
}

#[test]
fn affordances_do_not_need_names() {
    let (s, _) = default_analysis();
    let mut anonymous = (**s).clone();
    for (i, o) in anonymous.objects.iter_mut().enumerate() {
        o.name = format!("mesh_{i}");
        o.name_category = None;
    }
    let anon = Arc::new(anonymous);
    let a = scene::analyse(anon, Default::default(), |_| {}, || false).expect("analysis");
    let (_, named) = default_analysis();
    for (o, n) in a.objects.iter().zip(&named.objects) {
        if matches!(n.category, Category::Bed | Category::Sofa | Category::Chair) {
            assert_eq!(o.affordances, n.affordances, "{} lost affordances without its name", n.name);
            assert!(
                matches!(o.category, Category::Bed | Category::Sofa | Category::Chair),
                "{} classified as {:?} from shape",
                n.name,
                o.category
            );
        }
    }
}

#[test]
fn sdf_matches_exact_distance_and_sign() {
    let (s, a) = default_analysis();
    let b = s.bounds();
    let mut worst = 0.0f32;
    let mut rng = 12345u64;
    let mut next = || {
        rng = rng.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (rng >> 40) as f32 / (1u64 << 24) as f32
    };
    for _ in 0..2000 {
        let p = Vec3::new(b.min.x + next() * b.size().x, 0.05 + next() * 2.4, b.min.z + next() * b.size().z);
        let exact = a.bvh.closest(p, 2.0).map_or(2.0, |c| c.distance).min(p.y - a.floor.height);
        let got = a.sdf.sample(p).abs();
        worst = worst.max((got - exact).abs());
    }
    // Trilinear interpolation of an exact field errs by at most ~half a voxel diagonal near ridges.
    assert!(worst <= a.sdf.voxel * 0.9, "worst |sdf| error {worst} m at voxel {}", a.sdf.voxel);
    // Inside the mattress and the sofa's seat cushion the field is negative.
    for o in a.objects.iter().filter(|o| matches!(o.category, Category::Bed)) {
        let seat = o.surfaces.iter().max_by(|x, y| x.area.total_cmp(&y.area)).expect("bed surface");
        assert!(a.sdf.sample(seat.center - Vec3::Y * 0.1) < 0.0, "inside {} is not negative", o.name);
    }
}

/// BPS from the SDF grid vs exact nearest-surface distances through the BVH: they agree within about
/// one voxel (the grid's trilinear error), which is what the Neural Mapper sees. Basis points beyond
/// the grid (a cube at the room's edge reaches a metre outside it) get the bound at the grid's edge
/// (`SdfGrid::sample`), not the distance to an endless floor: they are left out.
#[test]
fn bps_from_sdf_is_close_to_exact_nearest_distance() {
    let (_, a) = default_analysis();
    let basis = BasisPoints::new(7, 2000);
    // Query centres 1 m above walkable cells, as the Neural Mapper uses them.
    let walkable: Vec<usize> = (0..a.walkable.walkable.len()).filter(|&k| a.walkable.walkable[k]).collect();
    let centres: Vec<Vec3> = [1, 2, 3]
        .iter()
        .map(|q| walkable[walkable.len() * q / 4])
        .map(|k| a.walkable.cell_center(k % a.walkable.width, k / a.walkable.width) + Vec3::Y)
        .collect();
    let feats = bps::cpu(&a.sdf, &basis, &centres);
    let (mut sum, mut compared) = (0.0, 0usize);
    let mut worst = 0.0f32;
    for (c, centre) in centres.iter().enumerate() {
        for (k, b) in basis.points().iter().enumerate() {
            let w = bps::world_point(*centre, *b);
            if w != w.clamp(a.sdf.origin, a.sdf.max_corner()) {
                continue;
            }
            compared += 1;
            // Below the floor everything is solid ground (see sdf_bake): the distance is the depth.
            let h = a.floor.height;
            let exact = if w.y < h { h - w.y } else { a.bvh.closest(w, 2.0).map_or(2.0, |c| c.distance).min(w.y - h) };
            let err = (feats[c * basis.len() + k] * bps::BPS_SCALE - exact).abs();
            sum += err;
            worst = worst.max(err);
        }
    }
    assert!(compared * 4 >= centres.len() * basis.len() * 3, "only {compared} basis points in the grid");
    let mean = sum / compared as f32;
    assert!(mean < a.sdf.voxel * 0.25, "mean BPS error {mean} m");
    assert!(worst < a.sdf.voxel * 1.5, "worst BPS error {worst} m");
}

/// Every chair and sofa seat has a front, and it points away from the backrest: 30 cm up, just behind
/// the seat is the backrest (or within 10 cm of it); 10 cm up in front of it, where the thighs go, is
/// open air (higher up a dining chair's front meets the table).
#[test]
fn seat_fronts_point_away_from_the_backrest() {
    let (_, a) = default_analysis();
    let mut checked = 0;
    for o in a.objects.iter().filter(|o| matches!(o.category, Category::Chair | Category::Sofa)) {
        let seats = o.surfaces.iter().filter(|s| s.kind == scene::affordance::SurfaceKind::Seat);
        for s in seats {
            let front = s.front.unwrap_or_else(|| panic!("{}: a backed seat without a front", o.name));
            let depth =
                (front.dot(s.rect.axis).abs() * s.rect.size.x + front.dot(s.rect.across()).abs() * s.rect.size.y) / 2.0;
            let at = |k: f32, up: f32| {
                let q = glam::Vec2::new(s.center.x, s.center.z) + front * k;
                a.sdf.sample(Vec3::new(q.x, s.height + up, q.y))
            };
            let (behind, ahead) = (at(-(depth + 0.08), 0.3), at(depth + 0.15, 0.1));
            assert!(behind < 0.1, "{}: nothing behind the seat ({behind:.2} m)", o.name);
            assert!(ahead > 0.1, "{}: something in front of the seat ({ahead:.2} m)", o.name);
            checked += 1;
        }
    }
    assert!(checked >= 3, "{checked} seats checked");
}

/// Rooms people load stand at any angle to the world's axes (`scene compose --turn`): the analysis of a
/// turned room finds the same seats and beds, their surfaces turned with the room.
#[test]
fn a_room_turned_to_the_world_axes_has_its_surfaces_turned_with_it() {
    use scene::affordance::SurfaceKind;
    let spec = scene::procedural::RoomSpec { layout: scene::procedural::Layout::Bedroom, seed: 3 };
    let angle = 0.5_f32;
    let analyse = |s: Scene| scene::analyse(Arc::new(s), Default::default(), |_| {}, || false).expect("analysis");
    let (straight, turned) = (
        analyse(scene::procedural::generate(&spec)),
        analyse(scene::procedural::generate(&spec).turned_about_y(angle)),
    );
    let lying = |a: &SceneAnalysis| {
        let s = a.objects.iter().flat_map(|o| &o.surfaces).find(|s| s.kind == SurfaceKind::Lying).expect("a bed");
        (s.rect.axis, s.rect.size, s.height)
    };
    let ((axis0, size0, h0), (axis1, size1, h1)) = (lying(&straight), lying(&turned));
    // The long axis, either way along it, turned by the room's angle (seen from above, +Y up).
    let want = glam::Quat::from_rotation_y(angle) * Vec3::new(axis0.x, 0.0, axis0.y);
    let along = (want.x * axis1.x + want.z * axis1.y).abs();
    assert!(along > 0.99, "bed axis {axis1} against {want} turned ({along:.3})");
    assert!((size1 - size0).abs().max_element() < 0.1, "bed {size1} against {size0}");
    assert!((h1 - h0).abs() < 0.02, "bed height {h1} against {h0}");
    let seats =
        |a: &SceneAnalysis| a.objects.iter().flat_map(|o| &o.surfaces).filter(|s| s.kind == SurfaceKind::Seat).count();
    assert_eq!(seats(&turned), seats(&straight));
    let f = turned.walkable.walkable_fraction() / straight.walkable.walkable_fraction();
    assert!((0.9..1.1).contains(&f), "walkable area {f:.2} of the straight room's");
}
