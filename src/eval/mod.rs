//! Metrics and reports (DESIGN.md, "Metrics").

pub mod metrics;
