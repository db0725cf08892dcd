//! The command line (DESIGN.md, "Command line"): parsing, dispatch, exit codes.

mod check;
mod output;

use crate::error::Error;
use clap::{Parser, Subcommand};
use std::path::PathBuf;

#[derive(Parser, Debug)]
#[command(
    name = "multicontact",
    version,
    about = "Plan dynamic multi-contact motions for planar robots and prove them in physics",
    long_about = "Plan dynamic multi-contact motions for planar robots and prove them in physics.\n\n\
        Exit codes: 0 success; 1 a verdict against the run; 2 bad input or usage; 3 an internal error."
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Validate scenario and robot files and solve a static posture for every phase.
    ///
    /// Loads each scenario and its robot, checks everything a file can get wrong, and
    /// for each phase solves a posture (base computed from the stances) that meets all
    /// of its stances within the joint bounds with the other bodies above the surfaces.
    /// Exits 2 when a file is invalid or a phase has no such posture.
    Check(CheckArgs),
}

#[derive(clap::Args, Debug)]
pub struct CheckArgs {
    /// Scenario files (TOML), e.g. scenarios/walk.toml
    #[arg(required = true, value_name = "SCENARIO")]
    pub scenarios: Vec<PathBuf>,
    #[command(flatten)]
    pub out: OutputArgs,
}

#[derive(clap::Args, Debug, Clone)]
pub struct OutputArgs {
    /// Write a machine-readable JSON summary to FILE ('-' for stdout)
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Print nothing but errors
    #[arg(long, short)]
    pub quiet: bool,
}

/// Runs a parsed command; the error carries its exit code.
pub fn run(cli: Cli) -> Result<i32, Error> {
    match cli.command {
        Command::Check(args) => check::run(&args),
    }
}
