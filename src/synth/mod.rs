//! The paper's pipeline, one stage per file: steps (the action program), anchor, path, and the
//! optimiser they share.

pub mod anchor;
pub mod crowd;
pub mod lbfgs;
pub mod mapper;
pub mod networks;
pub mod path;
pub mod program;
pub mod refine;
pub mod samples;
pub mod steps;
