// Recurrences over series coefficients and matrix rows read best with explicit indices.
#![allow(clippy::needless_range_loop)]

//! multicontact: dynamic multi-contact motions for planar robots, planned by optimal
//! control and proved or disproved by open-loop replay in physics.

pub mod cli;
pub mod error;
pub mod log;
pub mod metrics;
pub mod model;
pub mod planner;
pub mod problem;
pub mod reproduce;
pub mod scalar;
pub mod sim;
pub mod solver;
pub mod trajectory;
