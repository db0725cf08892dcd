//! What a replay is judged by: per-step drift, slip and margins, and their summaries.

pub mod linearised;
pub mod step;
pub mod summary;
pub mod thresholds;
