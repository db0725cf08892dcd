#![allow(clippy::needless_range_loop)]
//! Integration tests: one binary, so a release build links it once.

mod bad_input;
mod check_cli;
mod derivatives;
mod log;
mod physics;
mod plan_cli;
mod problem;
mod refine;
mod replay;
mod util;
