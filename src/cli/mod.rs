//! The command line (DESIGN.md, "Command line"): parsing, dispatch, exit codes.

mod check;
mod inspect;
mod output;
pub mod plan;
mod replay_report;
mod reproduce;
mod simulate;
mod validate;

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
    /// Exits 2 when a file is invalid or a phase has no such posture. Warns when a phase
    /// on a single stance body would have to turn the base through an angle at which no
    /// posture clears the surfaces, both ways round, to join its neighbours' postures: no
    /// plan can then exist (docs/cartwheel.md).
    Check(CheckArgs),
    /// Plan a scenario's motion and verify it densely.
    ///
    /// Builds the optimal control problem (joint B-splines per phase, base and contact
    /// forces computed from the joints, continuous constraints over whole intervals),
    /// solves it by sequential convex programming on Clarabel, checks the result at
    /// 201 instants per interval and writes the plan (scenario texts, settings, P).
    /// Flags override the scenario's `[planner]` fields. Exits 1 when the planner does not
    /// converge (the plan is still written).
    Plan(PlanArgs),
    /// Replay a saved plan open-loop in Rapier 2D and measure drift, slip and margins.
    ///
    /// The robot starts in the plan's exact state and receives the plan's joint torques
    /// at every step, with no feedback (unless --tracking pd). Replays the whole motion
    /// (time to divergence, fitted growth rate, against the model's linearised rate),
    /// then windows of --segment seconds and every phase, each restarted from the plan's
    /// exact state (the plan's consistency with physics).
    Simulate(SimulateArgs),
    /// Plan, replay and judge each scenario against validation/thresholds.toml.
    ///
    /// Exits 0 when every scenario's plan converged and every threshold is met, 1 when
    /// one is not (all scenarios are still run and reported), 2 on bad input.
    Validate(ValidateArgs),
    /// What a log holds: topics with schemas and message counts, time range, settings,
    /// the plan's status and the validation summary and verdict. Given a plan file
    /// (`plan -o NAME.json`), its scenario, settings, status and cost, and the dense
    /// verifier's largest violation per constraint family.
    ///
    /// Exits 2 for a file that is not MCAP, is truncated (saying how many messages are
    /// recoverable) or is not a multicontact log, and for a plan file that does not load.
    Inspect(InspectArgs),
    /// Run the paper's experiments on our robots and write a Markdown report beside
    /// the paper's figures.
    ///
    /// Tables I and II (base as variables / computed, no cost, N_eq 0-3), the grid
    /// transcription, forces as variables, Table III (cases 1-3, no cost) and Table IV
    /// (the full problem, plus the open-loop replay's drift and margin). Every run has a
    /// wall-clock budget; the full set fits in 30 minutes at the default.
    Reproduce(ReproduceArgs),
}

#[derive(clap::Args, Debug)]
pub struct ReproduceArgs {
    /// Which table (all: every one)
    #[arg(long, value_enum, default_value = "all")]
    pub table: crate::reproduce::Table,
    /// Only these motions (comma-separated: cartwheel, climb, walk)
    #[arg(long = "motion", value_delimiter = ',')]
    pub motions: Option<Vec<String>>,
    /// Wall-clock budget per run (s)
    #[arg(long, default_value_t = 24.0)]
    pub budget: f64,
    /// Directory of the benchmark scenarios
    #[arg(long, default_value = "scenarios")]
    pub scenarios: PathBuf,
    /// The Markdown report
    #[arg(short, long, default_value = "docs/REPRODUCTION.md")]
    pub output: PathBuf,
    #[command(flatten)]
    pub out: OutputArgs,
}

#[derive(clap::Args, Debug)]
pub struct InspectArgs {
    /// A log written by plan, simulate or validate, or a plan file written by plan -o NAME.json
    #[arg(value_name = "LOG")]
    pub log: PathBuf,
    #[command(flatten)]
    pub out: OutputArgs,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum TrackingMode {
    /// Planned torques plus joint PD on the planned joint trajectory
    Pd,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ContactStart {
    /// Warm-start the contact solve from the plan's forces on each stance body
    Plan,
    /// Start from zero impulses
    Cold,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum CoriolisMode {
    /// At the step's start velocity: plain symplectic Euler (vendored Rapier's switch)
    Explicit,
    /// Rapier's stock linearly implicit form, its own approximation of ∂c/∂v
    Implicit,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum StickingMode {
    /// Each sticking point's displacement over the step held at zero to second order
    Displacement,
    /// Each sticking point's velocity held at zero (stock Rapier): it creeps by h²/2
    /// times its velocity-product acceleration per step
    Velocity,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum FeedForwardMode {
    /// The plan's torque at each step's start
    Sampled,
    /// Inverse dynamics at each plan sample with the engine's velocity and the
    /// acceleration its discrete update must produce (and the start velocity to match)
    Consistent,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum StartVelocity {
    /// q̇(t₀) − dt/2·q̈(t₀): where a symplectic-Euler engine's velocity lives
    HalfStep,
    /// q̇(t₀) as planned
    Exact,
}

#[derive(clap::Args, Debug, Clone)]
pub struct ReplayArgs {
    /// Fixed step (s)
    #[arg(long, default_value_t = crate::sim::world::WorldSettings::default().dt)]
    pub dt: f64,
    /// Rapier solver iterations per step (num_solver_iterations, its substeps); with a
    /// fixed step, more substeps drifted more on every benchmark plan measured
    #[arg(long, default_value_t = crate::sim::world::WorldSettings::default().substeps)]
    pub substeps: usize,
    /// Projected Gauss-Seidel sweeps per substep of the contact and joint solve
    /// (Rapier's num_internal_pgs_iterations; Rapier's default of 1 lets a loaded foot
    /// slide by millimetres)
    #[arg(long, value_name = "N", default_value_t = crate::sim::world::WorldSettings::default().pgs_iterations)]
    pub pgs_iterations: usize,
    /// Leave friction out of Rapier's penetration-correction pass (its default; the
    /// replay's is to solve it there too, so that pass cannot slide a stance foot)
    #[arg(long)]
    pub no_bias_friction: bool,
    /// Natural frequency (Hz) of contacts with the surfaces, 0 for rigid ones (the
    /// default: Rapier's soft contacts let a loaded robot sag in every step, 5.9e-6 rad
    /// on exact statics at 1 kHz); a soft contact's penetration ∝ 1/f², at most
    /// substeps/dt, beyond which the contact solve rings
    #[arg(long, default_value_t = crate::sim::world::WorldSettings::default().contact_frequency)]
    pub contact_frequency: f64,
    /// Window length (s) of the segment replays
    #[arg(long, value_name = "SECONDS", default_value_t = crate::sim::replays::ReplayPlan::default().segment)]
    pub segment: f64,
    /// Skip the per-phase segment replays
    #[arg(long)]
    pub no_phases: bool,
    /// Base drift (m) at which the whole-motion replay counts as diverged
    #[arg(long, default_value_t = crate::metrics::summary::Divergence::default().position)]
    pub divergence_position: f64,
    /// Base angle drift (rad) at which the whole-motion replay counts as diverged
    #[arg(long, default_value_t = crate::metrics::summary::Divergence::default().angle)]
    pub divergence_angle: f64,
    /// Initial velocity of every replay (with --feed-forward sampled)
    #[arg(long, value_enum, default_value = "half-step")]
    pub start_velocity: StartVelocity,
    /// Torque of each step: still open-loop either way (a function of the plan alone).
    /// The ideal-engine yardstick beside every window is computed with `sampled` only
    #[arg(long, value_enum, default_value = "consistent")]
    pub feed_forward: FeedForwardMode,
    /// The multibody's velocity-product (Coriolis, centrifugal) forces in Rapier's
    /// velocity update: explicit (the default) or Rapier's stock implicit form, which
    /// added up to 0.3 rad/s² of spurious joint acceleration at 3 rad/s and made walk's
    /// joint drift 44 mrad
    #[arg(long, value_enum, default_value = "explicit")]
    pub coriolis: CoriolisMode,
    /// What Rapier's friction rows hold for a point in sticking contact: its
    /// displacement over the step (the default: the engine's state alone gives the
    /// velocity that cancels its second-order creep) or, as stock Rapier, its velocity,
    /// which let the cartwheel's hand creep 0.66 mm in 0.2 s at 1 ms
    #[arg(long, value_enum, default_value = "displacement")]
    pub sticking: StickingMode,
    /// What every replay's first contact solve starts from: the plan's forces at its
    /// start (split over the points Rapier finds), or zero impulses, a fresh Rapier
    /// world's, which can settle on a contact branch the plan does not take
    #[arg(long, value_enum, default_value = "plan")]
    pub contact_start: ContactStart,
    /// Add feedback (never the default; reported as such)
    #[arg(long, value_enum)]
    pub tracking: Option<TrackingMode>,
    /// PD stiffness (N m/rad) with --tracking pd
    #[arg(long, default_value_t = 200.0)]
    pub kp: f64,
    /// PD damping (N m s/rad) with --tracking pd
    #[arg(long, default_value_t = 10.0)]
    pub kd: f64,
    /// Worker threads for the replays (0: one per core); the results do not depend on it
    #[arg(long, value_name = "N", default_value_t = crate::sim::replays::ReplayPlan::default().threads)]
    pub threads: usize,
}

impl ReplayArgs {
    /// The settings as recorded in a log.
    pub fn describe(&self) -> serde_json::Value {
        serde_json::json!({"dt": self.dt, "substeps": self.substeps,
            "pgs_iterations": self.pgs_iterations, "bias_friction": !self.no_bias_friction,
            "contact_frequency": self.contact_frequency, "segment": self.segment,
            "phases": !self.no_phases, "divergence_position": self.divergence_position,
            "divergence_angle": self.divergence_angle,
            "start_velocity": format!("{:?}", self.start_velocity),
            "feed_forward": format!("{:?}", self.feed_forward),
            "coriolis": format!("{:?}", self.coriolis),
            "sticking": format!("{:?}", self.sticking),
            "contact_start": format!("{:?}", self.contact_start),
            "tracking": self.tracking.map_or("none".to_string(), |_| format!("pd kp={} kd={}", self.kp, self.kd))})
    }

    pub fn plan(&self) -> Result<crate::sim::replays::ReplayPlan, Error> {
        let positive = |name: &str, v: f64| -> Result<(), Error> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(Error::Usage(format!(
                    "--{name} must be a positive number, got {v}"
                )))
            }
        };
        positive("dt", self.dt)?;
        if !(self.contact_frequency.is_finite() && self.contact_frequency >= 0.0) {
            return Err(Error::Usage(format!(
                "--contact-frequency must be 0 (rigid) or a positive number of Hz, got {}",
                self.contact_frequency
            )));
        }
        positive("segment", self.segment)?;
        positive("divergence-position", self.divergence_position)?;
        positive("divergence-angle", self.divergence_angle)?;
        if self.dt > 0.05 {
            return Err(Error::Usage(format!(
                "--dt {} is too coarse for a replay (at most 0.05 s)",
                self.dt
            )));
        }
        if self.substeps == 0 {
            return Err(Error::Usage("--substeps must be at least 1".into()));
        }
        if self.pgs_iterations == 0 {
            return Err(Error::Usage("--pgs-iterations must be at least 1".into()));
        }
        let stiffest = self.substeps as f64 / self.dt;
        if self.contact_frequency > stiffest * (1.0 + 1e-9) {
            return Err(Error::Usage(format!(
                "--contact-frequency {} Hz is stiffer than {} substeps of {} s resolve (at most {stiffest} Hz)",
                self.contact_frequency, self.substeps, self.dt
            )));
        }
        if !(self.kp.is_finite() && self.kd.is_finite() && self.kp >= 0.0 && self.kd >= 0.0) {
            return Err(Error::Usage(
                "--kp and --kd must be non-negative numbers".into(),
            ));
        }
        use crate::sim::replay::{ReplaySettings, Tracking};
        use crate::sim::world::WorldSettings;
        Ok(crate::sim::replays::ReplayPlan {
            settings: ReplaySettings {
                world: WorldSettings {
                    dt: self.dt,
                    substeps: self.substeps,
                    pgs_iterations: self.pgs_iterations,
                    bias_friction: !self.no_bias_friction,
                    contact_frequency: self.contact_frequency,
                    implicit_coriolis: self.coriolis == CoriolisMode::Implicit,
                    hold_sticking: self.sticking == StickingMode::Displacement,
                    fixed_base: false,
                },
                half_step_velocity: self.start_velocity == StartVelocity::HalfStep,
                feed_forward: match self.feed_forward {
                    FeedForwardMode::Sampled => crate::sim::feedforward::FeedForward::Sampled,
                    FeedForwardMode::Consistent => crate::sim::feedforward::FeedForward::Consistent,
                },
                seed_contacts: self.contact_start == ContactStart::Plan,
                tracking: self.tracking.map(|_| Tracking {
                    kp: self.kp,
                    kd: self.kd,
                }),
                ..Default::default()
            },
            segment: self.segment,
            divergence: crate::metrics::summary::Divergence {
                position: self.divergence_position,
                angle: self.divergence_angle,
            },
            phases: !self.no_phases,
            threads: self.threads,
        })
    }
}

#[derive(clap::Args, Debug, Clone)]
pub struct LogArgs {
    /// Rate (Hz) at which the plan is sampled into the log
    #[arg(long, value_name = "HZ", default_value_t = 1000.0)]
    pub sample_rate: f64,
    /// Rate (Hz) of the Foxglove /scene messages
    #[arg(long, value_name = "HZ", default_value_t = 50.0)]
    pub scene_rate: f64,
}

impl LogArgs {
    pub fn check(&self) -> Result<(), Error> {
        for (name, v) in [
            ("sample-rate", self.sample_rate),
            ("scene-rate", self.scene_rate),
        ] {
            if !(v.is_finite() && v > 0.0 && v <= 1e5) {
                return Err(Error::Usage(format!(
                    "--{name} must be in (0, 100000] Hz, got {v}"
                )));
            }
        }
        Ok(())
    }
}

#[derive(clap::Args, Debug)]
pub struct SimulateArgs {
    /// A log written by `plan` or `validate` (or a JSON plan file)
    #[arg(value_name = "LOG")]
    pub plan: PathBuf,
    /// Where to write this run's log (default out/NAME.sim.mcap)
    #[arg(short, long, value_name = "LOG")]
    pub output: Option<PathBuf>,
    #[command(flatten)]
    pub log: LogArgs,
    #[command(flatten)]
    pub replay: ReplayArgs,
    #[command(flatten)]
    pub out: OutputArgs,
}

#[derive(clap::Args, Debug)]
pub struct ValidateArgs {
    /// Scenario files (TOML)
    #[arg(required = true, value_name = "SCENARIO")]
    pub scenarios: Vec<PathBuf>,
    /// Directory for the logs (one NAME.mcap per scenario)
    #[arg(short, long, value_name = "DIR", default_value = "out")]
    pub output: PathBuf,
    #[command(flatten)]
    pub log: LogArgs,
    /// Thresholds file
    #[arg(
        long,
        value_name = "FILE",
        default_value = "validation/thresholds.toml"
    )]
    pub thresholds: PathBuf,
    /// Write JUnit XML (one test case per scenario and metric) to FILE
    #[arg(long, value_name = "FILE")]
    pub junit: Option<PathBuf>,
    /// Initial guess of the planner
    #[arg(long, value_enum, default_value = "posture")]
    pub init: crate::problem::init::Init,
    /// Start the solve of the scenario a saved plan was planned for (matched by the
    /// scenario's name) from that plan instead of --init: a log of `plan` or `validate`
    /// (an earlier run's `-o` directory holds one per scenario) or a plan file. From its
    /// own converged plan walk re-plans in about 20 s against 10-15 minutes cold; the
    /// plan is still solved to convergence under the current code. Repeat for several
    /// scenarios
    #[arg(long, value_name = "LOG|PLAN.json")]
    pub warm_start: Vec<PathBuf>,
    /// Override the scenarios' planner iteration limit
    #[arg(long)]
    pub max_iterations: Option<usize>,
    #[command(flatten)]
    pub replay: ReplayArgs,
    #[command(flatten)]
    pub out: OutputArgs,
}

/// A progress line on stderr (terminal only) for the replays.
pub(crate) fn progress_line(quiet: bool) -> impl FnMut(&str, usize, usize) {
    use std::io::IsTerminal;
    let tty = !quiet && std::io::stderr().is_terminal();
    move |what: &str, done: usize, total: usize| {
        if tty {
            eprint!("\r  replay {done}/{total} ({what})\x1b[K");
            if done == total {
                eprintln!();
            }
        }
    }
}

#[derive(clap::Args, Debug)]
pub struct PlanArgs {
    /// Scenario file (TOML)
    #[arg(value_name = "SCENARIO")]
    pub scenario: PathBuf,
    /// Where to write the log (MCAP; default out/NAME.mcap); a path ending in .json
    /// writes the bare plan file instead
    #[arg(short, long, value_name = "LOG")]
    pub output: Option<PathBuf>,
    #[command(flatten)]
    pub log: LogArgs,
    /// Initial guess: the paper's all-zero one, or per-phase static postures
    #[arg(long, value_enum, default_value = "posture")]
    pub init: crate::problem::init::Init,
    /// Start from a saved plan's parameters instead of --init: a log written by `plan` or
    /// `validate`, or a plan file written with `-o NAME.json`, of the same scenario with
    /// the same degree and continuity. The plan may be of another --case: its force
    /// weights are carried over (exactly from a coarser case, averaged from a finer
    /// one), so a case-3 plan starts case 2 of the same motion
    #[arg(long, value_name = "LOG|PLAN.json", conflicts_with = "init")]
    pub warm_start: Option<PathBuf>,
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
    /// Band on the closure residual over every interval, m and rad (0: off)
    #[arg(long, value_name = "TOL", allow_negative_numbers = true)]
    pub closure_tolerance: Option<f64>,
    /// The Lagrangian's curvature model: learned (BFGS), computed per block from the
    /// first step (best to refine a warm start), or auto (BFGS until the cost stalls,
    /// then computed; the default)
    #[arg(long, value_enum)]
    pub curvature: Option<crate::model::scenario::Curvature>,
    /// Where the closure rows beside a touchdown or lift-off are expanded: centre (the
    /// paper's rows, with the boundary's rows for the body; the default) or boundary
    /// (there, implying those rows; better conditioned, but walk's QPs then need
    /// Clarabel's robust retry)
    #[arg(long, value_enum)]
    pub closure_anchor: Option<crate::model::scenario::ClosureAnchor>,
    /// The least planned friction margin m in [0, 1): the plan keeps |f_t| ≤ (1 − m) μ f_n
    /// at every stance point, so the replayed forces may err by that share of the cone
    /// before a foot slips (default 0, the paper's cone)
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    pub friction_margin: Option<f64>,
    /// Units of the phase boundaries' velocity and acceleration rows: si (rad/s, rad/s²;
    /// the default) or spline (what a control point makes of them in the shortest
    /// phase: their Jacobian entries then match the position rows'; climb's)
    #[arg(long, value_enum)]
    pub boundary_units: Option<crate::model::scenario::BoundaryUnits>,
    /// How the computed curvature becomes the QP's convex model: blocks (each block's
    /// semidefinite part; the default) or sum (the blocks whole, their sum made
    /// semidefinite where it is not: lower costs on climb and walk, but more iterations
    /// on walk; docs/planner.md, session 36)
    #[arg(long, value_enum)]
    pub convexify: Option<crate::model::scenario::Convexify>,
    /// How far the trust region lets each remainder's epigraph variable move per unit of
    /// radius, in its function's units (default 1; cartwheel_near's case 1 converged
    /// cold at 100 and lagged at 1; docs/planner.md, session 40)
    #[arg(long, value_name = "UNITS", allow_negative_numbers = true)]
    pub remainder_trust: Option<f64>,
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
            closure_tolerance: self.closure_tolerance,
            curvature: self.curvature,
            closure_anchor: self.closure_anchor,
            friction_margin: self.friction_margin,
            boundary_units: self.boundary_units,
            convexify: self.convexify,
            remainder_trust: self.remainder_trust,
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
        Command::Simulate(args) => simulate::run(&args),
        Command::Validate(args) => validate::run(&args),
        Command::Inspect(args) => inspect::run(&args),
        Command::Reproduce(args) => reproduce::run(&args),
    }
}

static INTERRUPTED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// How a run ended, for its log's `/summary`.
pub(crate) fn ended() -> &'static str {
    if interrupted() {
        "interrupted"
    } else {
        "finished"
    }
}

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
