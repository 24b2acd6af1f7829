//! The paper's pipeline, one stage per file (grows with the pipeline issue).

pub mod path;
