//! Why a scene could not be loaded, analysed or written; each message names the file and what to do.

use thiserror::Error;

#[derive(Debug, Error)]
pub enum SceneError {
    #[error("could not read {file}: {reason}")]
    Io { file: String, reason: String },
    #[error("{file} is not a valid glTF/GLB file: {reason}")]
    Parse { file: String, reason: String },
    #[error(
        "{file} contains no triangle meshes: nothing to walk in (export the scene's meshes, not only cameras or lights)"
    )]
    NoMeshes { file: String },
    #[error("{file} is too large: {triangles} triangles (limit {limit}); decimate it or split the scene")]
    TooLarge { file: String, triangles: usize, limit: usize },
    #[error("{file}: {reason}")]
    InvalidGeometry { file: String, reason: String },
    #[error(
        "scene '{scene}' has no floor: no large upward-facing surface was found below the objects; add a floor plane or choose the up axis by hand"
    )]
    NoFloor { scene: String },
    #[error("scene '{scene}' is empty: it has no triangles")]
    Empty { scene: String },
    #[error("analysis of '{scene}' was cancelled")]
    Cancelled { scene: String },
    #[error("could not write glTF: {reason}")]
    Export { reason: String },
}
