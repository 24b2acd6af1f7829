//! Meshes for the scene module's unit tests.

use glam::Vec3;

use super::units::FrameFix;
use super::{Mesh, Scene, SceneObject};

/// A closed box, wound counter-clockwise seen from outside.
pub fn boxed(min: Vec3, max: Vec3) -> Mesh {
    let c = |i: usize| {
        Vec3::new(
            if i & 1 == 0 { min.x } else { max.x },
            if i & 2 == 0 { min.y } else { max.y },
            if i & 4 == 0 { min.z } else { max.z },
        )
    };
    let positions: Vec<Vec3> = (0..8).map(c).collect();
    let faces =
        [0, 1, 3, 0, 3, 2, 4, 6, 7, 4, 7, 5, 0, 4, 5, 0, 5, 1, 2, 3, 7, 2, 7, 6, 0, 2, 6, 0, 6, 4, 1, 5, 7, 1, 7, 3];
    // As glTF fronts are.
    let centre = (min + max) * 0.5;
    let indices = faces
        .chunks_exact(3)
        .flat_map(|t| {
            let [a, b, d] = [0, 1, 2].map(|k| positions[t[k] as usize]);
            let outward = (b - a).cross(d - a).dot(a + b + d - centre * 3.0) > 0.0;
            if outward { [t[0], t[1], t[2]] } else { [t[0], t[2], t[1]] }
        })
        .collect();
    Mesh { positions, indices, ..Default::default() }
}

/// One mesh of all `parts`.
pub fn joined(parts: &[Mesh]) -> Mesh {
    let mut m = Mesh::default();
    for p in parts {
        let base = m.positions.len() as u32;
        m.positions.extend(&p.positions);
        m.indices.extend(p.indices.iter().map(|i| i + base));
    }
    m
}

/// A closed room's shell around the interior `-half..half` (x, z): a 10 cm floor slab under the
/// interior and the walls, and four walls `height` tall and 10 cm thick outside the interior.
pub fn closed_room(half: [f32; 2], height: f32) -> Vec<Mesh> {
    let ([x, z], t) = (half, 0.1);
    vec![
        boxed(Vec3::new(-x - t, -0.1, -z - t), Vec3::new(x + t, 0.0, z + t)),
        boxed(Vec3::new(-x - t, 0.0, -z - t), Vec3::new(x + t, height, -z)),
        boxed(Vec3::new(-x - t, 0.0, z), Vec3::new(x + t, height, z + t)),
        boxed(Vec3::new(-x - t, 0.0, -z), Vec3::new(-x, height, z)),
        boxed(Vec3::new(x, 0.0, -z), Vec3::new(x + t, height, z)),
    ]
}

/// A scene of one object per mesh.
pub fn scene_of(parts: Vec<Mesh>) -> Scene {
    let objects = parts.into_iter().map(|m| SceneObject { name: "p".into(), name_category: None, meshes: vec![m] });
    Scene { name: "test".into(), objects: objects.collect(), frame: FrameFix::identity() }
}
