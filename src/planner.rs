//! Planning: build the problem, choose an initial guess, solve, verify densely.

use crate::model::scenario::{Convexify, Curvature, ExactInstant};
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
    /// The exchange steps taken after the first convergence (see `plan_problem`).
    pub refinements: Vec<Refinement>,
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
    let problem = match &warm {
        Some(w) => w.problem_for(problem)?,
        None => problem,
    };
    plan_problem(problem, init, warm, deadline, progress)
}

/// A saved plan's parameters to start a solve from, checked against the problem.
pub struct WarmStart {
    /// The file they came from, as given.
    pub file: String,
    pub parameters: Vec<f64>,
    /// The plan's exact instants (`planner.exact_instants`), if it was refined.
    pub instants: Vec<ExactInstant>,
}

impl WarmStart {
    /// The parameters of the log or plan file at `path`, carried to `problem`
    /// (`ParamMap::carry`): the same phases, stances, degree and continuity, any
    /// force-weight case.
    pub fn load(problem: &Problem, path: &std::path::Path) -> crate::error::Result<WarmStart> {
        let (pf, planned) = crate::log::read::load_plan(path)?;
        Self::of(problem, path, pf, &planned)
    }

    /// `problem` with the plan's exact instants, if it was refined and the scenario
    /// names none of its own: a warm start then solves the problem its plan was
    /// refined to, and converges where the plan did.
    pub fn problem_for(&self, problem: Problem) -> crate::error::Result<Problem> {
        if self.instants.is_empty() || !problem.sc.planner.exact_instants.is_empty() {
            return Ok(problem);
        }
        let mut sc = problem.sc;
        let fits = |e: &&ExactInstant| {
            sc.phases
                .get(e.phase)
                .is_some_and(|p| e.interval < p.intervals)
        };
        sc.planner.exact_instants = self.instants.iter().filter(fits).copied().collect();
        Problem::new(sc)
    }

    /// As [`WarmStart::load`], from a plan already read from `path` (its scenario
    /// `planned` as rebuilt from the file).
    pub fn of(
        problem: &Problem,
        path: &std::path::Path,
        pf: PlanFile,
        planned: &Scenario,
    ) -> crate::error::Result<WarmStart> {
        let file = path.display().to_string();
        let source = crate::trajectory::params::ParamMap::new(planned);
        pf.check_parameter_count(&file, source.len())?;
        let parameters = problem
            .map
            .carry(&source, &pf.parameters)
            .map_err(|why| crate::error::Error::input(&file, "parameters", why))?;
        Ok(WarmStart {
            file,
            instants: pf.planner.exact_instants.unwrap_or_default(),
            parameters,
        })
    }
}

/// Plans an already built problem from `init` or, when given, a warm start. A plan
/// that converges with an inequality violated densely between its rows (above
/// `DENSE_TOLERANCE` at the verifier's samples) is refined: the local maxima of the
/// violated functions become exact rows (`Problem::exceedances`) and the problem is
/// solved again from the plan, up to `MAX_REFINEMENTS` times within the iteration
/// budget. This is the exchange step of semi-infinite programming: the Taylor rows'
/// remainder is an estimate, and where a function changes faster than the estimate
/// sees (forces near a touchdown) the dense samples are the only witness.
pub fn plan_problem(
    problem: Problem,
    init: Init,
    warm: Option<WarmStart>,
    deadline: Option<std::time::Instant>,
    progress: impl FnMut(&Iteration) -> bool,
) -> crate::error::Result<PlanResult> {
    plan_refined(problem, init, warm, deadline, DENSE_TOLERANCE, progress)
}

/// [`plan_problem`] with the refinement's trigger `tolerance` (in each family's unit)
/// given: below zero it also adds rows where a function comes within `−tolerance` of
/// its bound between the rows, which the tests use to exercise the exchange on motions
/// whose dense check is clean.
pub fn plan_refined(
    problem: Problem,
    init: Init,
    warm: Option<WarmStart>,
    deadline: Option<std::time::Instant>,
    tolerance: f64,
    mut progress: impl FnMut(&Iteration) -> bool,
) -> crate::error::Result<PlanResult> {
    let (x0, warm_start) = match warm {
        None => (problem.initial_guess(init), None),
        Some(w) => (w.parameters, Some(w.file)),
    };
    let mut problem = problem;
    let budget = problem.sc.planner.max_iterations;
    let curvature = problem.sc.planner.curvature;
    let mut solve = solve_once(
        &problem,
        &x0,
        budget,
        match curvature {
            Curvature::Learned => None,
            Curvature::Computed => Some(0),
            Curvature::Auto => Some(solver::CURVATURE_WINDOW),
        },
        deadline,
        &mut progress,
    );
    let mut verification = problem.verify(&solve.x, VERIFY_SAMPLES);
    let mut refinements = Vec::new();
    while solve.status == Status::Converged
        && verification.max_inequality() > tolerance
        && refinements.len() < MAX_REFINEMENTS
        && solve.iterations < budget
    {
        let found = problem.exceedances(&solve.x, VERIFY_SAMPLES, tolerance);
        if found.is_empty() {
            break;
        }
        refinements.push(Refinement {
            instants: found.clone(),
            dense_violation: verification.max_inequality(),
            after_iterations: solve.iterations,
        });
        let mut sc = problem.sc.clone();
        sc.planner.exact_instants.extend(found);
        problem = Problem::new(sc)?;
        // From a converged plan the computed curvature is the better model at once
        // (as for any warm start), unless the user asked for BFGS throughout.
        let window = (curvature != Curvature::Learned).then_some(0);
        let (offset, seconds) = (solve.iterations, solve.seconds);
        let more = solve_once(
            &problem,
            &solve.x,
            budget - solve.iterations,
            window,
            deadline,
            &mut |it: &Iteration| {
                let mut it = it.clone();
                it.iteration += offset;
                it.seconds += seconds;
                progress(&it)
            },
        );
        solve = joined(solve, more);
        verification = problem.verify(&solve.x, VERIFY_SAMPLES);
    }
    Ok(PlanResult {
        problem,
        init,
        warm_start,
        solve,
        verification,
        refinements,
    })
}

/// Dense violation (in each family's own unit) above which a converged plan is refined.
pub const DENSE_TOLERANCE: f64 = 1e-6;

/// How many times a converged plan is refined at most.
pub const MAX_REFINEMENTS: usize = 3;

/// One exchange step of `plan_problem`.
#[derive(Debug, Clone, Serialize)]
pub struct Refinement {
    /// The exact instants added.
    pub instants: Vec<ExactInstant>,
    /// The dense verifier's largest inequality violation before them (own units).
    pub dense_violation: f64,
    /// Iterations spent before this refinement.
    pub after_iterations: usize,
}

/// One solve from the motion `x0` (P), its result in P and N² m² s.
fn solve_once(
    problem: &Problem,
    x0: &[f64],
    max_iterations: usize,
    curvature_window: Option<usize>,
    deadline: Option<std::time::Instant>,
    progress: impl FnMut(&Iteration) -> bool,
) -> SolveResult {
    let settings = Settings {
        max_iterations,
        curvature_window,
        deadline,
        convexify_sum: problem.sc.planner.convexify == Convexify::Sum,
        ..Default::default()
    };
    let reference = problem.cost_reference();
    let mut solve = solver::solve(problem, &problem.variables(x0), &settings, progress);
    // The plan is P; the epigraph variables follow from it.
    solve.x.truncate(problem.n_params());
    // Back to N² m² s from the solver's scaled cost.
    solve.cost *= reference;
    for it in &mut solve.history {
        it.cost *= reference;
    }
    solve
}

/// A refinement's solve after the solves before it: one history, counts summed.
fn joined(before: SolveResult, after: SolveResult) -> SolveResult {
    let offset = before.iterations;
    let seconds = before.seconds;
    let mut history = before.history;
    history.extend(after.history.into_iter().map(|mut it| {
        it.iteration += offset;
        it.seconds += seconds;
        it
    }));
    SolveResult {
        iterations: before.iterations + after.iterations,
        seconds: before.seconds + after.seconds,
        restarts: before.restarts + after.restarts,
        history,
        ..after
    }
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

    /// An error naming `file` unless P has `n` values, the parameter count of the plan's
    /// own scenario and settings (a hand-edited or foreign file may not).
    pub fn check_parameter_count(&self, file: &str, n: usize) -> crate::error::Result<()> {
        if self.parameters.len() == n {
            return Ok(());
        }
        Err(crate::error::Error::input(
            file,
            "parameters",
            format!(
                "has {} values, but its own scenario and settings have {n} parameters",
                self.parameters.len()
            ),
        ))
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
        // The stored texts' errors name the files they came from, which may have changed
        // or gone since: the plan file and its field come first.
        let robot_name = robot_path.display().to_string();
        let sc = Scenario::from_texts(
            &sc_path,
            &pf.scenario_text,
            &robot_path,
            &pf.robot_text,
            Some(&pf.planner),
        )
        .map_err(|e| match e {
            crate::error::Error::Input(inner) => {
                let field = if inner.file == robot_name {
                    "robot_text"
                } else {
                    "scenario_text"
                };
                crate::error::Error::input(&file, field, inner.to_string())
            }
            other => other,
        })?;
        Ok((pf, sc))
    }
}
