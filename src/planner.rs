//! Planning: build the problem, choose an initial guess, solve, verify densely.

use crate::model::scenario::Curvature;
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
    /// The plan file the solve started from instead of `init`, if any.
    pub warm_start: Option<String>,
    pub solve: SolveResult,
    pub verification: Verification,
}

impl PlanResult {
    pub fn status(&self) -> Status {
        self.solve.status
    }
}

/// Plans `sc` from the initial guess `init`, or from the parameters of the plan file
/// `warm`, a log or plan file (which must have been planned with the same phases and
/// spline settings). Past `deadline` the solver stops (see `Settings::deadline`).
pub fn plan(
    sc: Scenario,
    init: Init,
    warm: Option<&std::path::Path>,
    deadline: Option<std::time::Instant>,
    progress: impl FnMut(&Iteration) -> bool,
) -> crate::error::Result<PlanResult> {
    let problem = Problem::new(sc)?;
    let warm = warm
        .map(|path| WarmStart::load(&problem, path))
        .transpose()?;
    plan_problem(problem, init, warm, deadline, progress)
}

/// A saved plan's parameters to start a solve from, checked against the problem.
pub struct WarmStart {
    /// The file they came from, as given.
    pub file: String,
    pub parameters: Vec<f64>,
}

impl WarmStart {
    /// The parameters of the log or plan file at `path`, which must fit `problem`
    /// (the same phases, degree and continuity).
    pub fn load(problem: &Problem, path: &std::path::Path) -> crate::error::Result<WarmStart> {
        let (pf, _) = crate::log::read::load_plan(path)?;
        Self::of(problem, path, pf)
    }

    /// As [`WarmStart::load`], from a plan already read from `path`.
    pub fn of(
        problem: &Problem,
        path: &std::path::Path,
        pf: PlanFile,
    ) -> crate::error::Result<WarmStart> {
        let file = path.display().to_string();
        let n = problem.n_params();
        if pf.parameters.len() != n {
            return Err(crate::error::Error::input(
                &file,
                "parameters",
                format!(
                    "has {} values, but this scenario with these planner settings has {n} \
                     parameters (same phases, degree and continuity needed)",
                    pf.parameters.len()
                ),
            ));
        }
        Ok(WarmStart {
            file,
            parameters: pf.parameters,
        })
    }
}

/// Plans an already built problem from `init` or, when given, a warm start.
pub fn plan_problem(
    problem: Problem,
    init: Init,
    warm: Option<WarmStart>,
    deadline: Option<std::time::Instant>,
    progress: impl FnMut(&Iteration) -> bool,
) -> crate::error::Result<PlanResult> {
    let (x0, warm_start) = match warm {
        None => (problem.initial_guess(init), None),
        Some(w) => (w.parameters, Some(w.file)),
    };
    let settings = Settings {
        max_iterations: problem.sc.planner.max_iterations,
        curvature_window: match problem.sc.planner.curvature {
            Curvature::Learned => None,
            Curvature::Computed => Some(0),
            Curvature::Auto => Some(solver::CURVATURE_WINDOW),
        },
        deadline,
        ..Default::default()
    };
    let reference = problem.cost_reference();
    let mut solve = solver::solve(&problem, &problem.variables(&x0), &settings, progress);
    // The plan is P; the epigraph variables follow from it.
    solve.x.truncate(problem.n_params());
    // Back to N² m² s from the solver's scaled cost.
    solve.cost *= reference;
    for it in &mut solve.history {
        it.cost *= reference;
    }
    let verification = problem.verify(&solve.x, VERIFY_SAMPLES);
    Ok(PlanResult {
        problem,
        init,
        warm_start,
        solve,
        verification,
    })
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

impl PlanFile {
    /// Reads a plan file and rebuilds its scenario exactly (from the stored texts, never
    /// from the files on disk, which may have changed since).
    pub fn load(path: &std::path::Path) -> crate::error::Result<(PlanFile, Scenario)> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| crate::error::Error::input(&file, "", format!("cannot read file: {e}")))?;
        PlanFile::from_json(&file, &text)
    }

    /// A plan from its JSON text (`file` names it in errors).
    pub fn from_json(file: &str, text: &str) -> crate::error::Result<(PlanFile, Scenario)> {
        let file = file.to_string();
        let pf: PlanFile = serde_json::from_str(text).map_err(|e| {
            crate::error::Error::Input(crate::error::InputError {
                file: file.clone(),
                location: Some((e.line(), e.column())),
                path: String::new(),
                message: format!("not a multicontact plan file: {e}"),
            })
        })?;
        if pf.format != PLAN_FORMAT {
            return Err(crate::error::Error::input(
                &file,
                "format",
                format!("expected '{PLAN_FORMAT}', got '{}'", pf.format),
            ));
        }
        if pf.parameters.iter().any(|v| !v.is_finite()) {
            return Err(crate::error::Error::input(
                &file,
                "parameters",
                "holds a non-finite number",
            ));
        }
        let sc_path = std::path::PathBuf::from(&pf.scenario_file);
        let robot_path = sc_path
            .parent()
            .unwrap_or_else(|| std::path::Path::new("."))
            .join(&pf.robot_file);
        let sc = Scenario::from_texts(
            &sc_path,
            &pf.scenario_text,
            &robot_path,
            &pf.robot_text,
            Some(&pf.planner),
        )?;
        Ok((pf, sc))
    }
}
