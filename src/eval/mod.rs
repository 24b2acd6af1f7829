//! Metrics and reports (DESIGN.md, "Metrics").

pub mod metrics;
pub mod report;
