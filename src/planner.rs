//! Planning: build the problem, choose an initial guess, solve, verify densely.

use crate::model::Scenario;
use crate::problem::init::Init;
use crate::problem::verify::Verification;
use crate::problem::Problem;
use crate::solver::{self, Iteration, Settings, SolveResult, Status};
use serde::{Deserialize, Serialize};

/// Samples per interval of the dense verification.
pub const VERIFY_SAMPLES: usize = 201;

pub struct PlanResult {
    pub problem: Problem,
    pub init: Init,
    pub solve: SolveResult,
    pub verification: Verification,
    pub jacobian_nonzeros: usize,
}

impl PlanResult {
    pub fn status(&self) -> Status {
        self.solve.status
    }
}

pub fn plan(sc: Scenario, init: Init, progress: impl FnMut(&Iteration) -> bool) -> crate::error::Result<PlanResult> {
    let problem = Problem::new(sc)?;
    let x0 = problem.initial_guess(init);
    let settings = Settings { max_iterations: problem.sc.planner.max_iterations, ..Default::default() };
    let nnz = {
        let ev = problem.evaluate(&x0, true);
        ev.jacobian.len()
    };
    let reference = problem.cost_reference();
    let mut solve = solver::solve(&problem, &x0, &settings, progress);
    // Back to N² m² s from the solver's scaled cost.
    solve.cost *= reference;
    for it in &mut solve.history {
        it.cost *= reference;
    }
    let verification = problem.verify(&solve.x, VERIFY_SAMPLES);
    Ok(PlanResult { problem, init, solve, verification, jacobian_nonzeros: nnz })
}

/// Everything needed to rebuild a plan exactly: the file texts, the resolved settings
/// and P. Written as JSON until plans live in MCAP logs.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PlanFile {
    pub format: String,
    pub scenario: String,
    pub scenario_file: String,
    pub scenario_text: String,
    /// The robot path as the scenario names it (relative to the scenario).
    pub robot_file: String,
    pub robot_text: String,
    /// The `[planner]` fields in force (file values with command-line overrides applied).
    pub planner: crate::model::scenario::PlannerFile,
    pub status: String,
    pub parameters: Vec<f64>,
}

pub const PLAN_FORMAT: &str = "multicontact-plan/1";
