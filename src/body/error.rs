//! Why a GLB (or its body points) is not a usable canonical body.

use thiserror::Error;

#[derive(Debug, Error)]
pub enum BodyError {
    #[error("the body file is not a readable GLB: {0}")]
    Parse(String),

    #[error("the body GLB has no node with a skinned mesh (a mesh and a skin on one node)")]
    NoSkinnedMesh,

    #[error("the body skin has {found} joints; the canonical body has {expected} (the cmu_mb rig)")]
    JointCount { found: usize, expected: usize },

    #[error(
        "body skin joint {index} is named {found:?}, expected {expected:?} (canonical order: see body::JOINT_NAMES)"
    )]
    JointName { index: usize, found: String, expected: &'static str },

    #[error("body joint {joint}'s parent is {found}, expected {expected}")]
    JointParent { joint: &'static str, found: String, expected: String },

    #[error("body joint {joint} {reason}; the canonical rest frames are world-aligned translations")]
    RestFrame { joint: &'static str, reason: String },

    #[error("the body mesh lacks {0}")]
    MissingAttribute(&'static str),

    #[error("the body mesh has {found} {attribute} values for {expected} vertices")]
    AttributeCount { attribute: &'static str, found: usize, expected: usize },

    #[error("the body mesh is not an indexed triangle list: {0}")]
    Topology(String),

    #[error("body vertex {vertex} is weighted to joint {joint}, beyond the {count} joints")]
    JointIndex { vertex: usize, joint: u32, count: usize },

    #[error("body vertex {vertex}'s skin weights sum to {sum}, not 1")]
    Weights { vertex: usize, sum: f32 },

    #[error("the body points do not fit the body mesh: {0}")]
    Points(String),
}
