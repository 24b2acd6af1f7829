//! The canonical body (see DESIGN.md, "The canonical body"): the CC0 MakeHuman base mesh skinned to
//! the 31-joint CMU MotionBuilder rig, in metres, Y up, facing +Z, the character's left on +X, feet on
//! y = 0, with world-aligned rest frames. `assets/body/` holds it; `tools/convert_body.py` makes it.
//!
//! - [`Skeleton`]: hierarchy, rest offsets, forward kinematics, skin matrices.
//! - [`Pose`]: root position plus local rotations; [`rot6d`] is the networks' rotation format.
//! - [`BodyModel`]: the skinned rest mesh and its [`BodyPoints`]; [`skin_cpu`] poses it.

mod error;
mod joints;
mod load;
mod model;
mod points;
mod pose;
pub mod pose_scoring;
pub mod rot6d;
mod skeleton;
mod skin;

pub use error::BodyError;
pub use joints::{ARM_JOINTS, JOINT_COUNT, JOINT_NAMES, JOINT_PARENTS, Joint, NET_JOINTS};
pub use model::BodyModel;
pub use points::{BodyPart, BodyPoints, PART_COUNT, PART_NAMES};
pub use pose::{Pose, turn_from};
pub use skeleton::Skeleton;
pub(crate) use skin::skin_vertex;
pub use skin::{SkinnedVertex, skin_characters, skin_cpu};
