//! Scenes: triangle meshes in a Y-up metre frame, grouped into named objects.
//!
//! Everything in a [`Scene`] is already in world space (node transforms and the unit / up-axis fix
//! applied), so analysis, rendering and the GPU kernels never see glTF conventions.

pub mod accel;
pub mod affordance;
pub mod analysis;
pub mod bps;
#[cfg(not(target_arch = "wasm32"))]
pub mod compose;
#[cfg(not(target_arch = "wasm32"))]
pub mod corpus;
pub mod error;
pub mod export;
pub(crate) mod glb_write;
pub mod import;
pub mod labels;
pub mod moved;
mod names;
pub mod points;
pub mod procedural;
#[cfg(not(target_arch = "wasm32"))]
pub mod scan;
pub mod sdf;
pub mod sdf_bake;
pub mod sdf_sample;
pub mod segment;
pub mod surfaces;
#[cfg(test)]
pub(crate) mod test_meshes;
mod texture;
pub mod units;
pub mod walkable;

pub use analysis::{AnalysisOptions, SceneAnalysis, analyse};
pub use error::SceneError;
pub use names::tokens as name_words;
pub use sdf::SdfGrid;
pub use walkable::WalkableGrid;

use glam::Vec3;
use serde::Serialize;

/// One triangle mesh with one base colour, in world space (Y up, metres).
#[derive(Clone, Debug, Default)]
pub struct Mesh {
    pub positions: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    /// Triangle list; always indexed (non-indexed input gets 0..n).
    pub indices: Vec<u32>,
    /// Linear RGBA base colour.
    pub color: [f32; 4],
}

impl Mesh {
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    pub fn triangles(&self) -> impl Iterator<Item = [Vec3; 3]> + '_ {
        self.indices
            .chunks_exact(3)
            .map(|t| [self.positions[t[0] as usize], self.positions[t[1] as usize], self.positions[t[2] as usize]])
    }

    pub fn bounds(&self) -> Aabb {
        Aabb::from_points(self.positions.iter().copied())
    }

    /// Flat per-vertex normals from the faces, area weighted; used when a file carries none.
    pub fn compute_normals(&mut self) {
        let mut n = vec![Vec3::ZERO; self.positions.len()];
        for t in self.indices.chunks_exact(3) {
            let [a, b, c] = [t[0] as usize, t[1] as usize, t[2] as usize];
            let face = (self.positions[b] - self.positions[a]).cross(self.positions[c] - self.positions[a]);
            for i in [a, b, c] {
                n[i] += face;
            }
        }
        self.normals = n.into_iter().map(|v| v.normalize_or(Vec3::Y)).collect();
    }
}

/// Axis-aligned box in the scene frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Aabb {
    pub min: Vec3,
    pub max: Vec3,
}

impl Aabb {
    pub const EMPTY: Aabb = Aabb { min: Vec3::splat(f32::INFINITY), max: Vec3::splat(f32::NEG_INFINITY) };

    pub fn from_points(points: impl IntoIterator<Item = Vec3>) -> Aabb {
        points.into_iter().fold(Aabb::EMPTY, |b, p| Aabb { min: b.min.min(p), max: b.max.max(p) })
    }

    pub fn union(self, o: Aabb) -> Aabb {
        Aabb { min: self.min.min(o.min), max: self.max.max(o.max) }
    }

    pub fn is_empty(&self) -> bool {
        self.min.cmpgt(self.max).any()
    }

    pub fn size(&self) -> Vec3 {
        if self.is_empty() { Vec3::ZERO } else { self.max - self.min }
    }

    pub fn center(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }

    pub fn contains(&self, p: Vec3) -> bool {
        p.cmpge(self.min).all() && p.cmple(self.max).all()
    }

    /// Moved by `by`.
    pub fn translated(self, by: Vec3) -> Aabb {
        Aabb { min: self.min + by, max: self.max + by }
    }
}

/// What an object is, by name or by shape.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Category {
    Floor,
    Wall,
    Door,
    Window,
    Sofa,
    Armchair,
    Chair,
    Stool,
    Bed,
    Table,
    Desk,
    Shelf,
    Lamp,
    Other,
}

impl Category {
    pub const ALL: [Category; 14] = [
        Category::Floor,
        Category::Wall,
        Category::Door,
        Category::Window,
        Category::Sofa,
        Category::Armchair,
        Category::Chair,
        Category::Stool,
        Category::Bed,
        Category::Table,
        Category::Desk,
        Category::Shelf,
        Category::Lamp,
        Category::Other,
    ];
}

/// A named group of meshes: one piece of furniture, a wall, the floor.
#[derive(Clone, Debug)]
pub struct SceneObject {
    /// Unique within the scene (`sofa_1`, `bed`); programs refer to objects by it.
    pub name: String,
    /// Category from the node name; analysis may refine it from shape when the name says nothing.
    pub name_category: Option<Category>,
    pub meshes: Vec<Mesh>,
}

impl SceneObject {
    pub fn bounds(&self) -> Aabb {
        self.meshes.iter().fold(Aabb::EMPTY, |b, m| b.union(m.bounds()))
    }

    pub fn triangle_count(&self) -> usize {
        self.meshes.iter().map(Mesh::triangle_count).sum()
    }
}

/// A whole scene in the Y-up metre frame, with how it got there.
#[derive(Clone, Debug)]
pub struct Scene {
    pub name: String,
    pub objects: Vec<SceneObject>,
    /// The unit and up-axis assumption applied at import (identity for generated rooms).
    pub frame: units::FrameFix,
}

impl Scene {
    pub fn bounds(&self) -> Aabb {
        self.objects.iter().fold(Aabb::EMPTY, |b, o| b.union(o.bounds()))
    }

    pub fn triangle_count(&self) -> usize {
        self.objects.iter().map(SceneObject::triangle_count).sum()
    }

    pub fn object(&self, name: &str) -> Option<&SceneObject> {
        self.objects.iter().find(|o| o.name == name)
    }

    /// The scene turned by `angle` (radians, counter-clockwise seen from above, as [`glam::Quat::from_rotation_y`])
    /// about the vertical line through its bounds' centre: the same room standing at another angle to
    /// the world's axes.
    pub fn turned_about_y(self, angle: f32) -> Scene {
        let pivot = self.bounds().center() * Vec3::new(1.0, 0.0, 1.0);
        self.transformed(glam::Quat::from_rotation_y(angle), pivot, 1.0)
    }

    /// Every vertex `p` moved to `about + rotation * (p - about) * scale`, its normals turned with it.
    pub fn transformed(mut self, rotation: glam::Quat, about: Vec3, scale: f32) -> Scene {
        for m in self.objects.iter_mut().flat_map(|o| o.meshes.iter_mut()) {
            m.positions.iter_mut().for_each(|p| *p = about + rotation * (*p - about) * scale);
            m.normals.iter_mut().for_each(|n| *n = rotation * *n);
        }
        self
    }

    /// All triangles with the index of the object they belong to.
    pub fn triangles(&self) -> impl Iterator<Item = ([Vec3; 3], usize)> + '_ {
        self.objects
            .iter()
            .enumerate()
            .flat_map(|(i, o)| o.meshes.iter().flat_map(move |m| m.triangles().map(move |t| (t, i))))
    }
}
