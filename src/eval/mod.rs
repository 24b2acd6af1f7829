//! Metrics and reports (DESIGN.md, "Metrics").

pub mod judge;
pub mod metrics;
pub mod report;
