//! Users' own characters: any rigged humanoid glTF / GLB drives the motion.
//!
//! - [`Rig`]: the file's skin joints and skinned meshes at rest, with their materials' colours.
//! - [`JointMap`]: which rig joint is which canonical joint, from the names and checked by geometry;
//!   the user may correct it.
//! - [`fit`]: the planner's [`BodyModel`] for the rig (canonical joints, the rig's proportions and
//!   mesh, its own body points), so anchors, collision and contact use this character's body.
//! - [`drive`]: a pose of that body on the rig's own joints, for export ([`export`]).

mod drive;
pub mod export;
mod fit;
pub mod mapping;
mod points;
pub mod rig;

pub use mapping::JointMap;
pub use rig::Rig;

use crate::body::BodyModel;

#[derive(Debug, thiserror::Error)]
pub enum CharacterError {
    #[error("not a valid glTF file: {0}")]
    Parse(String),
    #[error("the file has no skinned mesh: a character is a mesh skinned to a skeleton")]
    NoSkinnedMesh,
    #[error("{0}")]
    Rig(String),
    #[error("the skeleton does not map onto a humanoid: {0}")]
    Mapping(String),
    #[error("reading the character {path}: {source}")]
    Read { path: String, source: std::io::Error },
}

/// A user's character: the rig as loaded, its joint mapping, and the fitted body the planner and
/// the renderer use.
pub struct Character {
    pub name: String,
    pub rig: Rig,
    pub map: JointMap,
    /// The canonical skeleton at the rig's proportions with the rig's mesh ([`fit`]).
    pub body: BodyModel,
    /// Per vertex of `body`, its material's base colour (linear RGB).
    pub colors: Vec<[f32; 3]>,
    fitted: fit::Fitted,
}

impl std::fmt::Debug for Character {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Character").field("name", &self.name).field("joints", &self.rig.joints.len()).finish()
    }
}

impl Character {
    /// Loads a rigged humanoid and maps its skeleton automatically.
    pub fn from_glb(name: &str, bytes: &[u8]) -> Result<Character, CharacterError> {
        let rig = Rig::from_glb(bytes)?;
        if rig.joints.iter().filter(|j| j.parent.is_none()).count() != 1 {
            return Err(CharacterError::Rig(
                "the skin's joints form more than one tree; a character has one root".into(),
            ));
        }
        let map = JointMap::guess(&rig);
        Character::new(name, rig, map)
    }

    /// Loads a character file, named after its stem.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn from_file(path: &std::path::Path) -> Result<Character, CharacterError> {
        let bytes =
            std::fs::read(path).map_err(|source| CharacterError::Read { path: path.display().to_string(), source })?;
        let name = path.file_stem().map_or_else(|| "character".into(), |s| s.to_string_lossy().into_owned());
        Character::from_glb(&name, &bytes)
    }

    /// The character with `map` (a user's correction) instead of its own.
    pub fn remapped(&self, map: JointMap) -> Result<Character, CharacterError> {
        Character::new(&self.name, self.rig.clone(), map)
    }

    fn new(name: &str, rig: Rig, map: JointMap) -> Result<Character, CharacterError> {
        map.check(&rig).map_err(CharacterError::Mapping)?;
        let fitted = fit::fit(&rig, &map);
        let body = fitted.body.clone();
        let mut colors = vec![[1.0; 3]; body.positions.len()];
        for m in &rig.materials {
            for &i in &rig.indices[m.indices.clone()] {
                colors[i as usize] = [m.color[0], m.color[1], m.color[2]];
            }
        }
        Ok(Character { name: name.to_owned(), rig, map, body, colors, fitted })
    }

    /// Standing height (m): the top of the rest mesh over its soles.
    pub fn height(&self) -> f32 {
        let ys = self.body.positions.iter().map(|p| p[1]);
        ys.clone().fold(f32::NEG_INFINITY, f32::max) - ys.fold(f32::INFINITY, f32::min)
    }

    /// The rig's own skinned body (its joints, weights and file rest pose, world-aligned in the
    /// canonical frame): what [`Character::rig_pose`] poses and [`export`] writes.
    pub fn rig_body(&self) -> BodyModel {
        let f = &self.fitted;
        BodyModel {
            skeleton: self.rig_skeleton(),
            positions: f.rest_mesh.iter().map(|p| p.to_array()).collect(),
            normals: f.rest_normals.iter().map(|p| p.to_array()).collect(),
            joints: self.rig.vertex_joints.clone(),
            weights: self.rig.weights.clone(),
            indices: self.rig.indices.clone(),
            points: crate::body::BodyPoints { parts: Vec::new(), vertices: Vec::new(), labels: Vec::new() },
        }
    }
}

#[cfg(test)]
mod tests;
