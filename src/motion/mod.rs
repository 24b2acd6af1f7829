//! Motion: source clips imported from mocap files, in one common form.
//!
//! Every importer converts at import to METRES, Y UP, right-handed, and yields a [`SourceClip`]: the
//! file's own skeleton ([`SourceSkeleton`]: joints, parents first, rest offsets, end sites) and per-frame
//! local translations and rotations, with world_j = world_parent * T(translation_j) * R(rotation_j).
//!
//! - [`bvh`]: any BVH (Bandai-Namco: centimetres, detected).
//! - [`amc`]: Acclaim ASF + AMC (HDM05, CMU): one joint per bone, at the bone's start.
//! - [`deepmimic`]: DeepMimic motion JSON for its humanoid3d character.
//! - [`bvh_export`]: any clip back to BVH (centimetres); [`canonical::to_source`] makes a canonical
//!   clip one.
//! - [`gltf_export`] / [`gltf_import`]: a canonical clip as an animated skinned GLB, and its poses back.
//! - [`load`]: any of them by extension, the ASF found beside an AMC.

pub mod amc;
pub mod bvh;
pub mod bvh_export;
pub mod canonical;
pub mod clip;
pub mod deepmimic;
pub mod derive;
pub mod error;
pub mod feet;
pub mod gltf_export;
pub mod gltf_import;
pub mod ik;
pub mod inertialize;
pub mod label;
pub mod load;
pub mod matching;
pub mod resample;
pub mod retarget;
pub mod rigs;
pub mod source;
pub mod stops;

pub use amc::{load_amc, load_amc_with_fps, parse_amc, parse_asf};
pub use bvh::{load_bvh, load_bvh_with_scale, parse_bvh};
pub use bvh_export::write_bvh;
pub use canonical::to_source;
pub use deepmimic::{load_deepmimic, parse_deepmimic};
pub use error::MotionError;
pub use gltf_export::{GlbExportError, MovedObject, SkinMaterial, clip_to_glb, clip_to_glb_moving, clips_to_glb};
pub use gltf_import::{GlbImportError, glb_to_poses};
pub use load::{FileBytes, LoadOptions, load_bytes, load_source};
pub use source::{SourceClip, SourceFormat, SourceJoint, SourceSkeleton};

/// 0 to 1 with zero slope at both ends, for `x` clamped to 0-1: the ease of every blend in time.
pub fn smoothstep(x: f32) -> f32 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}
