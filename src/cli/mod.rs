//! The command line (DESIGN.md, "Command line"): parsing, dispatch, exit codes.

mod check;
mod output;
pub mod plan;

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
    /// Plan a scenario's motion and verify it densely.
    ///
    /// Builds the optimal control problem (joint B-splines per phase, base and contact
    /// forces computed from the joints, continuous constraints over whole intervals),
    /// solves it by sequential convex programming on Clarabel, checks the result at
    /// 201 instants per interval and writes the plan (scenario texts, settings, P).
    /// Flags override the scenario's [planner] fields. Exits 1 when the planner does not
    /// converge (the plan is still written).
    Plan(PlanArgs),
}

#[derive(clap::Args, Debug)]
pub struct PlanArgs {
    /// Scenario file (TOML)
    #[arg(value_name = "SCENARIO")]
    pub scenario: PathBuf,
    /// Where to write the plan (JSON; default out/NAME.plan.json)
    #[arg(short, long, value_name = "PLAN")]
    pub output: Option<PathBuf>,
    /// Initial guess: the paper's all-zero one, or per-phase static postures
    #[arg(long, value_enum, default_value = "posture")]
    pub init: crate::problem::init::Init,
    /// Force weights: 1 uniform, 2 per body, 3 per point
    #[arg(long, value_parser = clap::value_parser!(u8).range(1..=3))]
    pub case: Option<u8>,
    #[arg(long, value_enum)]
    pub transcription: Option<crate::model::scenario::Transcription>,
    #[arg(long)]
    pub taylor_order: Option<usize>,
    #[arg(long)]
    pub grid_points: Option<usize>,
    #[arg(long)]
    pub equality_order: Option<usize>,
    #[arg(long, value_enum)]
    pub base: Option<crate::model::scenario::BaseMode>,
    #[arg(long, value_enum)]
    pub forces: Option<crate::model::scenario::ForceMode>,
    #[arg(long, value_enum)]
    pub cost: Option<crate::model::scenario::CostMode>,
    #[arg(long)]
    pub max_iterations: Option<usize>,
    /// B-spline degree of the joint trajectories
    #[arg(long)]
    pub degree: Option<usize>,
    /// Continuity C^k of the joint B-splines across intervals
    #[arg(long)]
    pub continuity: Option<usize>,
    #[command(flatten)]
    pub out: OutputArgs,
}

impl PlanArgs {
    pub fn overrides(&self) -> crate::model::scenario::PlannerFile {
        crate::model::scenario::PlannerFile {
            case: self.case,
            transcription: self.transcription,
            taylor_order: self.taylor_order,
            grid_points: self.grid_points,
            equality_order: self.equality_order,
            base: self.base,
            forces: self.forces,
            cost: self.cost,
            max_iterations: self.max_iterations,
            degree: self.degree,
            continuity: self.continuity,
            ..Default::default()
        }
    }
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
        Command::Plan(args) => plan::run(&args),
    }
}

static INTERRUPTED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Whether the user asked to stop (Ctrl-C): long work checks it and finishes cleanly.
pub fn interrupted() -> bool {
    INTERRUPTED.load(std::sync::atomic::Ordering::Relaxed)
}

/// The first Ctrl-C asks long work to stop and still write its results; a second one
/// exits at once.
pub fn install_interrupt_handler() {
    let _ = ctrlc::set_handler(|| {
        if INTERRUPTED.swap(true, std::sync::atomic::Ordering::Relaxed) {
            std::process::exit(130);
        }
        eprintln!("interrupted: finishing the current iteration and writing results (Ctrl-C again to quit)");
    });
}
