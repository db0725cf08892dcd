//! The run's log: one MCAP file per run with every topic of DESIGN.md, and reading it
//! back.

pub mod read;
pub mod record;
pub mod topics;
pub mod writer;
