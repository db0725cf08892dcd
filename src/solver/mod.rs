//! Sequential convex programming for the motion NLP (METHOD.md §8): a trust-region
//! filter SQP (Fletcher, Leyffer & Toint) whose convex QP subproblems, with elastic
//! slacks on the violated rows, are solved by Clarabel.
//!
//! Why this globalisation: the elastic subproblem is feasible at every iterate, however
//! inconsistent the linearised constraints (the paper's zero initial guess is far from
//! feasible), and the trust region bounds the step where a linearisation of sin/cos
//! kinematics stops being trustworthy. Steps are accepted by a filter of (violation,
//! cost) pairs rather than by an ℓ1 merit: with the merit, the penalty had to exceed
//! the multipliers (10²-10⁴ here), and the constraints' curvature times that penalty
//! then rejected every step longer than ~1e-5, so feasible iterates crawled (walk
//! stopped at a cost 1.7× that of the filter's after the same iterations). The penalty
//! survives only as the QP's weight on its slacks, raised by a steering rule (only when
//! a feasibility-first QP in the same region shows the step left reachable violation
//! behind; see `steer_up`). The model Hessian is the cost's
//! Gauss-Newton matrix plus a partitioned damped BFGS approximation of the
//! constraints' curvature (one small block per interval): a cost-only model converges
//! only linearly.
//!
//! Tolerances (on constraints scaled by their units, see [`Nlp::row_scale`]):
//! converged when the largest scaled violation is at most `feasibility_tol`, the QP
//! predicts a cost change of at most `optimality_tol · (1 + |f|)` (or a step under
//! 1e-10), the scaled stationarity residual
//! `‖∇f + Jᵀλ + ν‖∞ / max(1, ‖∇f‖∞, ‖Jᵀλ‖∞)` is at most `stationarity_tol` (1e-6) and
//! every multiplier times its row's or bound's slack is at most `complementarity_tol`
//! (1e-8, in the scaled cost's unit). The multipliers are the step QP's (ν: its bound
//! rows' where the bound, not the region, is the tighter); when those fail the test at
//! a point that is otherwise settled, the point's least-squares multipliers under the
//! complementarity caps are tried (`kkt`).

mod augment;
pub mod bfgs;
mod convexity;
mod csc;
mod curvature;
mod eqp;
mod filter;
mod kkt;
mod newton;
pub mod qp;
mod restart;
mod restore;
mod screen;
mod steering;
mod subproblem;

use bfgs::BlockBfgs;
pub use curvature::CURVATURE_WINDOW;
use curvature::*;
use filter::*;
use newton::*;
use qp::Qp;
pub use restart::{solve, MAX_RESTARTS, RESTART_AFTER};
use restore::*;
use screen::*;
use std::ops::Range;
use std::time::Instant;
use steering::*;
use subproblem::*;

/// An evaluation of the NLP at one point.
#[derive(Debug, Clone, Default)]
pub struct NlpEval {
    pub f: f64,
    pub grad: Vec<f64>,
    /// Constraint values: `≤ 0` (inequalities) or `= 0` (equalities), unscaled.
    pub g: Vec<f64>,
    pub jac: Vec<(usize, usize, f64)>,
    /// Upper-triangular model Hessian of `f` (Gauss-Newton), if the NLP has one.
    pub hess: Vec<(usize, usize, f64)>,
}

pub trait Nlp {
    fn n(&self) -> usize;
    fn m(&self) -> usize;
    fn lower(&self) -> &[f64];
    fn upper(&self) -> &[f64];
    fn is_equality(&self, row: usize) -> bool;
    /// A typical magnitude of row `row` in its unit; rows are divided by it.
    fn row_scale(&self, _row: usize) -> f64 {
        1.0
    }
    /// Whether `hess` models all of `f`'s curvature (else BFGS learns it too).
    fn has_cost_hessian(&self) -> bool;
    /// Blocks of rows with the variables they depend on, for the partitioned update.
    fn blocks(&self) -> Vec<(Vec<usize>, Range<usize>)> {
        vec![((0..self.n()).collect(), 0..self.m())]
    }
    fn eval(&self, x: &[f64], derivatives: bool) -> NlpEval;
    /// For each entry of `blocks()`, its share of the Lagrangian's curvature as a
    /// row-major matrix over its variables: `Σ_{r ∈ rows} w[r] ∇²g_r` plus a share of the
    /// cost's curvature (`hess` or better), the shares summing to the whole. When the NLP can
    /// compute these (and has a cost Hessian), the solver models the Lagrangian by their
    /// positive semidefinite parts, in place of `hess` and of BFGS.
    fn lagrangian_hessians(&self, _x: &[f64], _w: &[f64]) -> Option<Vec<Vec<f64>>> {
        None
    }
    /// [`Nlp::lagrangian_hessians`] of the blocks `which` (indices into `blocks()`) only,
    /// in that order: late in a solve most blocks' variables and weights stand still,
    /// and an NLP that can evaluate a block alone saves the others' cost.
    fn lagrangian_hessians_of(
        &self,
        x: &[f64],
        w: &[f64],
        which: &[usize],
    ) -> Option<Vec<Vec<f64>>> {
        let mut all = self.lagrangian_hessians(x, w)?;
        Some(which.iter().map(|&k| std::mem::take(&mut all[k])).collect())
    }
    /// The row whose gradient is `row`'s negated on every variable but one they share
    /// (the other side of a two-sided band, both held by one epigraph variable), if
    /// any: when both are active only the difference of their multipliers is
    /// determined (see [`net_opposed`]).
    fn opposed_row(&self, _row: usize) -> Option<usize> {
        None
    }
    /// A name for row `row`'s family, for reporting infeasibility.
    fn row_family(&self, _row: usize) -> String {
        "constraint".into()
    }
    /// A full name for row `row`, for traces.
    fn row_label(&self, row: usize) -> String {
        self.row_family(row)
    }
    /// The length of variable `i` that counts as one unit of trust-region radius (the
    /// region is `|dᵢ| ≤ radius · scaleᵢ`).
    fn variable_scale(&self, _i: usize) -> f64 {
        1.0
    }
    /// A name for variable `i`, for traces.
    fn variable_label(&self, i: usize) -> String {
        format!("x[{i}]")
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    Converged,
    Infeasible,
    IterationLimit,
    Failed,
}

impl Status {
    pub fn name(self) -> &'static str {
        match self {
            Status::Converged => "converged",
            Status::Infeasible => "infeasible",
            Status::IterationLimit => "iteration_limit",
            Status::Failed => "failed",
        }
    }
}

#[derive(Debug, Clone)]
pub struct Settings {
    pub max_iterations: usize,
    pub feasibility_tol: f64,
    pub optimality_tol: f64,
    pub stationarity_tol: f64,
    pub complementarity_tol: f64,
    pub initial_radius: f64,
    pub max_radius: f64,
    pub initial_penalty: f64,
    pub max_penalty: f64,
    /// Second-order corrections per rejected trial step (see `solve`).
    pub max_corrections: usize,
    /// Iterations over which a cost decrease below [`CURVATURE_STALL`] switches the
    /// blocks from BFGS to the NLP's computed curvature (0: computed from the first
    /// accepted step; None: BFGS throughout; see [`CURVATURE_WINDOW`]).
    pub curvature_window: Option<usize>,
    /// Whether computed blocks are convexified along their held rows' normals before
    /// clipping (see `augment`).
    pub augment_curvature: bool,
    /// Whether the computed blocks enter the model whole, their sum made definite by
    /// [`convexity::floor_negative_pivots`], rather than each block's semidefinite part
    /// (the planner's `convexify = "sum"`).
    pub convexify_sum: bool,
    /// Whether step QPs leave out the rows and bounds far from binding (see
    /// [`SCREEN`]); the solution is the same either way.
    pub screen: bool,
    /// A wall-clock limit (`reproduce`'s budget). Past it no QP is started, one running
    /// is cut short, and the solve stops with `Status::Failed` as when `progress` stops
    /// it, without the final restoration.
    pub deadline: Option<Instant>,
    /// Whether, with the computed curvature, each step first tries the Newton step on
    /// the step QP's active set with the unclipped curvature (see `eqp`;
    /// `MULTICONTACT_NEWTON=0` or `=1` overrides it). On by default since session 19:
    /// with its second-order correction, cold `step` converges in 184 iterations
    /// against 297 (223 s against 341 s). On walk it was refused at almost every
    /// iteration until session 20 made its repair consistent (dependent remainder
    /// rows); a cold walk then converged in 226 iterations with 35 Newton steps
    /// accepted, 50 rejected and none refused (README, sessions 19-21).
    pub active_set_newton: bool,
    /// Whether a rejected Newton step on the active set is corrected to second order
    /// on its rows and tried again (see `eqp::Newton::correction`).
    pub newton_correction: bool,
    /// The multiple of the current violation (or of `feasibility_tol`, if larger) to
    /// which a Newton step on the active set may raise it (see [`NEWTON_BAND`]; 1: no
    /// increase above the tolerance).
    pub newton_band: f64,
    /// The scaled violation the final point is projected down to (see `restore`;
    /// not after a deadline): convergence asks `feasibility_tol` of the rows scaled by
    /// their units, which on the walker allows 6e-5 N of friction (scale m g, 590 N),
    /// and converged `step` left 5.4e-6 N; a plan is to hold its inequalities to 1e-6
    /// in their own units.
    pub polish_tol: f64,
    /// Iterations on the computed curvature without the best stationarity halving
    /// after which the solve restarts from its current point (see `restart`; None:
    /// never).
    pub restart_after: Option<usize>,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            max_iterations: 1000,
            feasibility_tol: 1e-7,
            optimality_tol: 1e-10,
            stationarity_tol: 1e-6,
            complementarity_tol: 1e-8,
            initial_radius: 0.5,
            max_radius: 10.0,
            initial_penalty: 10.0,
            max_penalty: 1e9,
            max_corrections: 3,
            curvature_window: None,
            augment_curvature: true,
            convexify_sum: false,
            screen: true,
            deadline: None,
            active_set_newton: true,
            newton_correction: true,
            newton_band: NEWTON_BAND,
            polish_tol: 1e-10,
            restart_after: Some(RESTART_AFTER),
        }
    }
}

/// One iteration, for progress display and logs.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Iteration {
    pub iteration: usize,
    pub cost: f64,
    /// Largest scaled constraint violation.
    pub violation: f64,
    /// ‖step‖∞ of the accepted step (0 when rejected).
    pub step: f64,
    pub radius: f64,
    pub penalty: f64,
    pub merit: f64,
    pub accepted: bool,
    pub seconds: f64,
    /// Inequality rows of the step's last QP (bounds and region rows included).
    pub qp_rows: usize,
}

#[derive(Debug, Clone)]
pub struct SolveResult {
    pub x: Vec<f64>,
    pub status: Status,
    pub iterations: usize,
    pub cost: f64,
    pub violation: f64,
    pub seconds: f64,
    /// Families still violated (infeasible or not converged).
    pub violated: Vec<String>,
    pub history: Vec<Iteration>,
    /// Non-zeros of the constraint Jacobian at the final point.
    pub jacobian_nonzeros: usize,
    /// Whether `Settings::deadline` stopped the solve.
    pub timed_out: bool,
    /// How often the solve restarted after stalling (see `restart`).
    pub restarts: usize,
}

struct Point {
    x: Vec<f64>,
    ev: NlpEval,
    /// Scaled constraint values.
    gs: Vec<f64>,
}

/// How far row `i` (scaled value `g`) is from holding.
fn row_violation<N: Nlp>(nlp: &N, i: usize, g: f64) -> f64 {
    if nlp.is_equality(i) {
        g.abs()
    } else {
        g.max(0.0)
    }
}

fn violation<N: Nlp>(nlp: &N, gs: &[f64]) -> f64 {
    gs.iter()
        .enumerate()
        .map(|(i, &g)| row_violation(nlp, i, g))
        .fold(0.0, f64::max)
}

fn penalty_sum<N: Nlp>(nlp: &N, gs: &[f64]) -> f64 {
    gs.iter()
        .enumerate()
        .map(|(i, &g)| row_violation(nlp, i, g))
        .sum()
}

/// Why a solve stopped early to be restarted (see `restart`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Stall {
    /// The best stationarity on the computed curvature did not halve in
    /// `Settings::restart_after` iterations.
    Stationarity,
    /// [`QP_FAILURES_BEFORE_RESTART`] step QPs in a row failed at one point.
    QpFailures,
}

/// Step QPs failing in a row at one point (each quartering the region) before the solve
/// restarts, while it may (`Settings::restart_after` set).
const QP_FAILURES_BEFORE_RESTART: usize = 6;

/// Solves `nlp` from `x0`; `progress` sees every iteration (and may stop the solve by
/// returning false). Also says whether it stopped early to be restarted, and why (see
/// `Settings::restart_after`), in which case the point is returned unpolished.
///
/// `accepted_x` holds the latest accepted point throughout, for the caller to recover a
/// solve that panics (see `restart::solve`).
fn solve_once<N: Nlp>(
    nlp: &N,
    x0: &[f64],
    st: &Settings,
    accepted_x: &mut Vec<f64>,
    mut progress: impl FnMut(&Iteration) -> bool,
) -> (SolveResult, Option<Stall>) {
    let start = Instant::now();
    let n = nlp.n();
    let m = nlp.m();
    let (lo, hi) = (nlp.lower().to_vec(), nlp.upper().to_vec());
    let scale: Vec<f64> = (0..m).map(|i| 1.0 / nlp.row_scale(i)).collect();
    let eq: Vec<bool> = (0..m).map(|i| nlp.is_equality(i)).collect();
    let at = |x: Vec<f64>, deriv: bool| -> Point {
        let ev = nlp.eval(&x, deriv);
        let gs = ev.g.iter().zip(&scale).map(|(g, s)| g * s).collect();
        Point { x, ev, gs }
    };
    let x0: Vec<f64> = x0
        .iter()
        .enumerate()
        .map(|(i, v)| v.clamp(lo[i], hi[i]))
        .collect();
    let mut cur = at(x0, true);
    accepted_x.clone_from(&cur.x);
    // Each block starts at 1e-3 × identity: at 1e-4 the empty model underestimated the
    // constraints' curvature, so a warm start from a converged balance plan took
    // rejected steps of 3e-6 and 28 iterations to confirm it (5 at 1e-3; the cold
    // solve 36 → 18; 58 at 1e-2).
    // `MULTICONTACT_NO_NET` keeps the QP's own multipliers, for comparing runs.
    let opposed: Vec<Option<usize>> = if std::env::var_os("MULTICONTACT_NO_NET").is_some() {
        vec![None; m]
    } else {
        (0..m).map(|r| nlp.opposed_row(r)).collect()
    };
    let mut blocks: Vec<(BlockBfgs, Range<usize>)> = nlp
        .blocks()
        .into_iter()
        .map(|(vars, rows)| (BlockBfgs::new(vars, 1e-3), rows))
        .collect();
    // The blocks' own locals (an augmented block grows beyond them).
    let locals: Vec<Vec<usize>> = blocks.iter().map(|(b, _)| b.vars.clone()).collect();
    let learn_cost = !nlp.has_cost_hessian();
    let mut radius = st.initial_radius;
    let mut mu = st.initial_penalty;
    let mut history = Vec::new();
    let mut status = Status::IterationLimit;
    let mut iterations = 0;
    let finite = |p: &Point| p.ev.f.is_finite() && p.gs.iter().all(|g| g.is_finite());
    if !finite(&cur) {
        return (finish(nlp, cur, Status::Failed, 0, start, history), None);
    }
    use clarabel::solver::SolverStatus as S;
    let mut stalled = 0;
    let mut last_step = st.initial_radius;
    // The last iteration in which a step QP's screen left out a row or bound that its
    // step violated (see SCREEN): for STICKY iterations after that it starts in.
    let mut missed_at = vec![usize::MAX; m];
    let mut bound_missed_at = vec![usize::MAX; 2 * n];
    // `MULTICONTACT_NO_SCREEN` turns the screen off too, for comparing runs.
    let mut screen_paused_until =
        if !st.screen || std::env::var_os("MULTICONTACT_NO_SCREEN").is_some() {
            usize::MAX
        } else {
            0
        };
    let recent = |at: &[usize], it: usize| -> Vec<bool> {
        at.iter()
            .map(|&a| a != usize::MAX && it - a <= STICKY)
            .collect()
    };
    let mut qp_tol = LOOSE_QP_TOL;
    // The settings the next step QP starts at (see `qp::Rung`).
    let mut qp_rung = qp::Rung::Tight;
    // Whether the blocks hold the computed curvature (see CURVATURE_WINDOW) rather
    // than BFGS's.
    let mut computed_curvature = false;
    // Where each block's computed curvature was last evaluated (see CurvatureAt);
    // `MULTICONTACT_NO_CURVATURE_REUSE` evaluates every block at every step, for
    // comparing runs.
    let block_rows: Vec<Range<usize>> = blocks.iter().map(|(_, r)| r.clone()).collect();
    let mut curvature_at = CurvatureAt::new(blocks.len());
    // The floored pivots' correction (see `convexity`), carried as the point's own
    // Hessian, which the computed blocks otherwise leave empty.
    let mut correction: Vec<(usize, usize, f64)> = Vec::new();
    let convexify = |blocks: &mut [(BlockBfgs, Range<usize>)], correction: &mut Vec<_>| {
        let t = Instant::now();
        match convexity::floor_negative_pivots(blocks, n) {
            Some(m) => {
                if trace() {
                    eprintln!(
                        "  curvature: the sum's {} negative pivots floored at 0, {} entries ({:.0} ms)",
                        m.negative_pivots,
                        m.correction.len(),
                        t.elapsed().as_secs_f64() * 1e3
                    );
                }
                *correction = m.correction;
            }
            None => correction.clear(),
        }
    };
    let reuse_curvature = std::env::var_os("MULTICONTACT_NO_CURVATURE_REUSE").is_none();
    // The filter: (violation, cost) pairs no later iterate may be dominated by.
    let mut filter: Vec<(f64, f64)> = Vec::new();
    let mut theta_max = 10.0 * penalty_sum(nlp, &cur.gs).max(1.0);
    // The last infeasibility certificate's point and verdict (see `linearly_infeasible`).
    let mut certified: Option<(Vec<f64>, bool)> = None;
    if st.curvature_window == Some(0) && !learn_cost {
        // Computed from the start (a warm start's refinement): the first model is the
        // cost's own curvature, since no multipliers are known yet. With the blocks'
        // initial 1e-3 × identity, the first step from a walk plan whose rows held to
        // 8e-6 broke them by 0.6.
        let all: Vec<usize> = (0..blocks.len()).collect();
        if let Some(hs) = nlp.lagrangian_hessians_of(&cur.x, &vec![0.0; m], &all) {
            let held = st.augment_curvature.then(|| held_rows(&cur, &eq, &scale));
            set_computed(&mut blocks, &all, &hs, &locals, held.as_ref());
            cur.ev.hess.clear();
            if st.convexify_sum {
                convexify(&mut blocks, &mut correction);
                cur.ev.hess = correction.clone();
            }
            computed_curvature = true;
        }
    }
    let late = || st.deadline.is_some_and(|d| Instant::now() >= d);
    // `MULTICONTACT_TOLERATED=SHARE` overrides TOLERATED, for comparing runs.
    let tolerated = std::env::var("MULTICONTACT_TOLERATED")
        .ok()
        .and_then(|v| v.parse::<f64>().ok())
        .unwrap_or(TOLERATED)
        * st.feasibility_tol;
    // The infeasibility certificate at a point (see `linearly_infeasible`), once per point:
    // at the ceiling without one, the rejected steps that follow share it.
    let certify = |cur: &Point, certified: &mut Option<(Vec<f64>, bool)>| -> bool {
        if let Some((x, verdict)) = certified.as_ref() {
            if *x == cur.x {
                return *verdict;
            }
        }
        let verdict = linearly_infeasible(penalty_sum(nlp, &cur.gs), || {
            certificate_qp(
                nlp,
                cur,
                &eq,
                &scale,
                (&lo, &hi),
                st.initial_radius,
                tolerated,
            )
        });
        *certified = Some((cur.x.clone(), verdict));
        verdict
    };
    let mut timed_out = false;
    // The best stationarity on the computed curvature, and when it last halved.
    let (mut best_stationarity, mut best_at) = (f64::INFINITY, 0);
    let mut stuck: Option<Stall> = None;
    // Step QPs failed in a row at the current point.
    let mut qp_failures = 0;
    // How far the Newton step on the active set may reach, in lengths of the QP's step.
    let mut newton_reach = NEWTON_REACH_START;
    // The last Newton step's shift, where the next one's search starts (see
    // `eqp::least_shift`).
    let mut shift_hint = 0.0;
    // `MULTICONTACT_NEWTON=0` / `=1` turns the Newton step off or on, for comparing runs.
    let newton_on = match std::env::var("MULTICONTACT_NEWTON").as_deref() {
        Ok("0") => false,
        Ok(_) => true,
        Err(_) => st.active_set_newton,
    };
    for it in 0..st.max_iterations {
        if late() {
            timed_out = true;
            status = Status::Failed;
            break;
        }
        iterations = it + 1;
        let viol = violation(nlp, &cur.gs);
        let merit = cur.ev.f + mu * penalty_sum(nlp, &cur.gs);
        // ---- the elastic trust-region QP in (d, t, s⁺, s⁻)
        let t_build = Instant::now();
        // Rows far from active are left out of the QP (at radius 2 all 14 000 of walk's
        // were in, and a solve took 4 s); the reach is a few times the last step, and any
        // row left out that the step's linearisation violates is put back and re-solved.
        // Rows are also screened by their value (see SCREEN); the rows and bounds the
        // last iteration's steps violated start in, since active sets change slowly.
        let reach = radius.min((4.0 * last_step).max(1e-3));
        let mut forced = recent(&missed_at, it);
        let mut screen = Screen {
            bounds: recent(&bound_missed_at, it),
        };
        let (started, started_bounds) = (forced.clone(), screen.bounds.clone());
        let mut screened = it >= screen_paused_until;
        // The step QP at this point and region, with the rows `forced` and `screen` let in.
        let step_qp = |forced: &[bool], screen: Option<&Screen>| {
            build_qp(
                nlp, &cur, &blocks, &eq, &scale, &lo, &hi, radius, mu, reach, forced, screen,
                tolerated,
            )
        };
        let (mut qp, mut map) = step_qp(&forced, screened.then_some(&screen));
        let t_solve = Instant::now();
        let mut sol = qp.solve_from(qp_tol, st.deadline, qp_rung);
        qp_rung = qp_rung.next(&sol);
        let mut solves = 1;
        // Unscreened, a QP is re-solved at most three times (rows beyond the reach);
        // screened, until the screen holds or is dropped, and then once unscreened.
        let mut max_solves = if screened { MAX_SCREENED_SOLVES + 1 } else { 4 };
        while solves < max_solves && matches!(sol.status, S::Solved | S::AlmostSolved) && !late() {
            let d = &sol.x[..n];
            let mut missed = missed_rows(&cur, &map, d, &scale, &eq, &mut forced);
            if screened {
                missed += missed_bounds(
                    &cur,
                    &map,
                    d,
                    (&lo, &hi),
                    |i| radius * nlp.variable_scale(i),
                    &mut screen,
                );
            }
            if missed == 0 {
                break;
            }
            // A screen that keeps missing many rows is dropped for this QP and paused,
            // leaving the rows by reach as before the screen (see `drops_screen`).
            // Fewer misses are re-solved screened: on a cold walk a screened solve took
            // 1.2 s and an unscreened one 13 s, and dropping the screen at the second
            // miss left 87 of the first 136 QPs unscreened.
            if screened && drops_screen(solves, missed) {
                screened = false;
                screen_paused_until = it.saturating_add(SCREEN_PAUSE);
                max_solves = solves + 1;
            }
            if trace() {
                eprintln!(
                    "  {missed} rows left out were violated by the step; re-solving{}",
                    if screened { "" } else { " unscreened" }
                );
            }
            (qp, map) = step_qp(&forced, screened.then_some(&screen));
            sol = qp.solve_from(qp_tol, st.deadline, qp_rung);
            qp_rung = qp_rung.next(&sol);
            solves += 1;
        }
        let qp_rows = qp.b_in.len();
        for (r, at) in missed_at.iter_mut().enumerate() {
            if forced[r] && !started[r] {
                *at = it;
            }
        }
        for (k, at) in bound_missed_at.iter_mut().enumerate() {
            if screen.bounds[k] && !started_bounds[k] {
                *at = it;
            }
        }
        if trace() {
            eprintln!(
                "  qp: {} vars, {} eq, {} ineq rows, {} P nnz; build {:.0} ms, {solves} solves {:.0} ms, {} ip iterations, {:?}{}, attained {:.0e}",
                qp.n,
                qp.b_eq.len(),
                qp.b_in.len(),
                qp.p.len(),
                (t_solve - t_build).as_secs_f64() * 1e3,
                t_solve.elapsed().as_secs_f64() * 1e3,
                sol.iterations,
                sol.status,
                match (sol.first_status, sol.rung) {
                    (Some(s), r) => format!(" (retried after {s:?}, {})", r.name()),
                    (None, qp::Rung::Tight) => String::new(),
                    (None, r) => format!(" ({})", r.name()),
                },
                sol.attained
            );
        }
        if !matches!(sol.status, S::Solved | S::AlmostSolved) {
            if trace() {
                eprintln!(
                    "  qp failed: {:?} at radius {radius:.1e}, penalty {mu:.1e}",
                    sol.status
                );
            }
            // At the penalty's ceiling the failing QP is a feasibility problem that the
            // weight 1e9 has made ill-conditioned: whether the rows can be met at all is
            // asked of the certificate's own, cost-free problem, once per point.
            if mu >= st.max_penalty
                && violation(nlp, &cur.gs) > st.feasibility_tol
                && certify(&cur, &mut certified)
            {
                status = Status::Infeasible;
                break;
            }
            radius *= 0.25;
            qp_failures += 1;
            // Failing again and again at one point is the model's doing more often than
            // the rows': on cartwheel case 2, cold, every step QP from iteration 583 on
            // failed within 3 interior-point iterations (the robust retry too) while the
            // region shrank to 1e-12, at a point whose QP had solved one iteration
            // before. A restart's fresh model is the way on, while restarts remain.
            if qp_failures >= QP_FAILURES_BEFORE_RESTART
                && st.restart_after.is_some()
                && it + 1 < st.max_iterations
            {
                stuck = Some(Stall::QpFailures);
                iterations = it;
                break;
            }
            if radius < 1e-12 {
                status = Status::Failed;
                break;
            }
            continue;
        }
        qp_failures = 0;
        let d = &sol.x[..n];
        let step = scaled_step(nlp, d);
        // Multipliers of the scaled rows.
        let mut lam = vec![0.0; m];
        for (k, &row) in map.rows.iter().enumerate() {
            lam[row] = if eq[row] {
                sol.z_eq[map.eq_pos[k]]
            } else {
                sol.z_in[map.in_pos[k]]
            };
        }
        // The largest multiplier of a row the QP met (an elastic row's multiplier is the
        // penalty itself and says nothing about the row), for the penalty rules with a
        // two-sided band's pair taken by its difference, which is all the QP fixes.
        // The curvature weights keep the QP's multipliers and their own clip: a pair's
        // curvature is its difference's either way, and netting them there only moved
        // walk's case 3 onto a slower path (361 iterations instead of 254).
        let lam_net = net_opposed(&lam, &opposed, 0.99 * mu);
        let largest_met = |of: &[f64]| {
            map.rows
                .iter()
                .filter(|&&r| lam[r].abs() < 0.99 * mu)
                .map(|&r| (of[r].abs(), r))
                .fold((0.0f64, usize::MAX), |a, b| if b.0 > a.0 { b } else { a })
        };
        let (lam_sat, sat_row) = largest_met(&lam_net);
        let lam_clip = largest_met(&lam).0;
        let pred = model_cost_reduction(&cur, &qp, &sol.x, n, &blocks, &scale);
        // The KKT measures of the scaled NLP at the current point.
        let bounds = kkt::bound_multipliers(nlp, &cur, &map, &sol, &lo, &hi, radius);
        let (mut stationarity, mut complementarity) =
            kkt::qp_residuals(nlp, &cur, &lam, &bounds, &map, &scale, &eq);
        let settled = settled(st, viol, pred, step, &cur.ev);
        if settled
            && (stationarity > st.stationarity_tol || complementarity > st.complementarity_tol)
        {
            // The step's multipliers may carry the model's H d and the QP's round-off:
            // ask whether any multipliers make the point a KKT point (see `kkt`).
            let scaled_jac: Vec<_> = cur
                .ev
                .jac
                .iter()
                .map(|&(r, c, v)| (r, c, v * scale[r]))
                .collect();
            let point = kkt::KktPoint {
                x: &cur.x,
                grad: &cur.ev.grad,
                jac: &scaled_jac,
                g: &cur.gs,
                equality: &eq,
                lower: &lo,
                upper: &hi,
            };
            if let Some(s) = kkt::least_squares_stationarity(&point, st.complementarity_tol) {
                if trace() {
                    eprintln!("  least-squares multipliers: stationarity {s:.2e}");
                }
                if s <= st.stationarity_tol {
                    (stationarity, complementarity) = (s, 0.0);
                }
            }
        }
        let model_size = pred.abs() + mu * map.slack_sum(&sol.x);
        // Loosened at most tenfold per iteration: late on walk the stationarity jumped
        // between 5e-4 and 9e-2 from one iteration to the next.
        let next_qp_tol = qp_tolerance(stationarity.max(viol), pred, model_size).min(10.0 * qp_tol);
        if trace() && computed_curvature {
            let (mut model, mut raw) = (0.0, 0.0);
            for (b, _) in &blocks {
                let (m, r) = b.curvature_along(d);
                model += m;
                raw += r.unwrap_or(m);
            }
            // The point's own Hessian: empty, or the floored pivots' correction.
            for &(i, j, v) in &cur.ev.hess {
                model += if i == j {
                    v * d[i] * d[i]
                } else {
                    2.0 * v * d[i] * d[j]
                };
            }
            eprintln!("  curvature along d: model {model:.3e} unclipped {raw:.3e}");
        }
        if trace() {
            eprintln!("it {it} viol {viol:.2e} pred {pred:.2e} step {step:.2e} stat {stationarity:.2e} compl {complementarity:.2e} f {} mu {mu:.1e} radius {radius:.1e} qp tol {qp_tol:.0e}", cur.ev.f);
        }
        qp_tol = next_qp_tol;
        let converged = settled
            && stationarity <= st.stationarity_tol
            && complementarity <= st.complementarity_tol;
        if converged {
            status = Status::Converged;
            let rec = record(it, &cur, viol, 0.0, radius, mu, merit, true, start);
            progress(&rec);
            history.push(rec);
            break;
        }
        // Not converged here: a stall restarts the solve (see `restart`).
        if computed_curvature {
            if stationarity < 0.5 * best_stationarity {
                (best_stationarity, best_at) = (stationarity, it);
            }
            // Not on the last iteration: the restart would have none left, and the
            // point would go unpolished.
            if st.restart_after.is_some_and(|w| it - best_at >= w) && it + 1 < st.max_iterations {
                stuck = Some(Stall::Stationarity);
                // This iteration takes no step: the restart's first one does.
                iterations = it;
                break;
            }
        }
        let theta = filter_violation(penalty_sum(nlp, &cur.gs));
        let dq = model_cost_reduction(&cur, &qp, &sol.x, n, &blocks, &scale);
        let slack = map.slack_sum(&sol.x);
        // Filter switching rule (Fletcher, Leyffer & Toint): a step that promises a cost
        // decrease large against the violation is judged on the cost (f-type); otherwise
        // it is a feasibility step (h-type) and its start joins the filter.
        // Judged against the decrease `dq` its model predicted.
        let judge_by = |t: &Point, dq: f64| -> Option<(f64, f64)> {
            let f_type = dq > 0.0 && dq >= SWITCH_KAPPA * theta * theta;
            if !finite(t) {
                return None;
            }
            let th = filter_violation(penalty_sum(nlp, &t.gs));
            // From a feasible point, a feasibility step may raise the cost only by about
            // what its model predicted: a violation of 1e-14 falling to 0 let a step raise
            // the cost by 9e-9 (predicted 6e-12), and a warm start from a converged
            // plan wandered off it.
            // And one that leaves the violation where it was may not raise the cost at all:
            // at θ = 0 the filter's `th ≤ (1 − γ)·0` holds for any step that stays at 0,
            // and from a refined balance plan a step whose model predicted a rise of
            // 2.3e-9 raised the cost 1.3e-8 with the violation at 0 before and after
            // (two iterations to come back).
            let feasible = theta <= st.feasibility_tol;
            let rise = t.ev.f - cur.ev.f;
            let allowance = if th < theta {
                10.0 * (-dq).max(0.0)
            } else {
                0.0
            };
            let ok = th <= theta_max
                && acceptable(&filter, (th, t.ev.f))
                && acceptable(&[(theta, cur.ev.f)], (th, t.ev.f))
                && (!f_type || cur.ev.f - t.ev.f >= SIGMA * dq)
                && (f_type || !feasible || rise <= allowance + 1e-12 * (1.0 + cur.ev.f.abs()));
            ok.then_some((th, cur.ev.f - t.ev.f))
        };
        let f_type = dq > 0.0 && dq >= SWITCH_KAPPA * theta * theta;
        let judge = |t: &Point| judge_by(t, dq);
        let mut step = step;
        let wanted = newton_on && computed_curvature;
        if wanted && slack > st.feasibility_tol && trace() {
            eprintln!("  newton on the active set: skipped, slack {slack:.2e}");
        }
        let t_newton = Instant::now();
        let unclipped = (wanted && slack <= st.feasibility_tol).then(|| {
            let h = model_hessian(&cur, &blocks, n, true);
            let metric: Vec<f64> = (0..qp.n)
                .map(|i| {
                    if i < n {
                        nlp.variable_scale(i).powi(-2)
                    } else {
                        0.0
                    }
                })
                .collect();
            (h, metric)
        });
        let newton = unclipped
            .as_ref()
            .and_then(|(h, metric)| {
                eqp::active_set_step(&qp, h, &sol, metric, shift_hint)
                    .inspect_err(|why| {
                        if trace() {
                            eprintln!(
                                "  newton on the active set: refused after {:.0} ms, {why:?}",
                                t_newton.elapsed().as_secs_f64() * 1e3
                            );
                        }
                    })
                    .ok()
            })
            .and_then(|(mut newton, alpha, active)| {
                let curvature = unclipped.as_ref()?;
                let (de, shift) = (std::mem::take(&mut newton.x), newton.shift);
                shift_hint = shift;
                // Along the segment from the QP's step to Newton's, as far as the bounds
                // and the region allow.
                let reach = radius.min(newton_reach * step.max(1e-12));
                let alpha_box = box_ratio(&cur, (&lo, &hi), d, &de, |i| {
                    reach * nlp.variable_scale(i)
                });
                // Not worth an evaluation when the QP's step is all that is left of it.
                if alpha * alpha_box < 1e-3 {
                    if trace() {
                        eprintln!("  newton on the active set: shift {shift:.1e}, cut back to the QP's step (rows {alpha:.1e}, box {alpha_box:.1e})");
                    }
                    return None;
                }
                let de: Vec<f64> =
                    (0..n).map(|i| d[i] + alpha_box * (de[i] - d[i])).collect();
                let t = at(
                    (0..n).map(|i| (cur.x[i] + de[i]).clamp(lo[i], hi[i])).collect(),
                    false,
                );
                // Judged by the filter, and allowed to trade violation for cost only
                // within a band (see [`NEWTON_BAND`]).
                let holds = |t: &Point| {
                    violation(nlp, &t.gs)
                        <= st.newton_band * violation(nlp, &cur.gs).max(st.feasibility_tol)
                };
                // Against the decrease the unclipped model predicts for this step, not
                // the QP's: with the rows' curvature in it, that is the cost's change
                // along the rows, which a corrected step follows. Against the QP's
                // prediction every corrected step was refused on a curved row (its
                // cost then falls by λ·(what the correction restores) less than
                // the uncorrected step's).
                let predicted = |de: &[f64]| newton_decrease(&cur.ev.grad, &curvature.0, de);
                let mut verdict = judge_by(&t, predicted(&de)).filter(|_| holds(&t));
                let mut t = t;
                let mut de = de;
                if verdict.is_none() && finite(&t) && st.newton_correction {
                    if let Some((dc, tc)) = newton_correction(
                        nlp, &cur, &t, &qp, &map, &active, &mut newton, &scale, (&lo, &hi), &at,
                    ) {
                        let vc = judge_by(&tc, predicted(&dc)).filter(|_| holds(&tc));
                        if trace() {
                            eprintln!(
                                "  newton correction: violation {:.3e} -> {:.3e}, cost change {:.3e}: {}",
                                violation(nlp, &t.gs),
                                violation(nlp, &tc.gs),
                                tc.ev.f - cur.ev.f,
                                if vc.is_some() { "accepted" } else { "rejected" }
                            );
                        }
                        if vc.is_some() {
                            (t, de, verdict) = (tc, dc, vc);
                        }
                    }
                }
                if trace() {
                    let mut diff: Vec<(usize, f64)> = (0..n)
                        .map(|i| (i, (de[i] - d[i]) / nlp.variable_scale(i)))
                        .collect();
                    diff.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
                    for &(i, v) in diff.iter().take(3) {
                        eprintln!("    {v:+.2e} {}", nlp.variable_label(i));
                    }
                    eprintln!(
                        "  newton on the active set: shift {shift:.1e}, {:.2e} long (QP {step:.2e}), along {alpha:.2} (rows) {alpha_box:.2} (box), {:.0} ms; cost change {:.3e}, violation {:.3e}: {}",
                        scaled_step(nlp, &de),
                        t_newton.elapsed().as_secs_f64() * 1e3,
                        t.ev.f - cur.ev.f,
                        violation(nlp, &t.gs),
                        if verdict.is_some() { "accepted" } else { "rejected" }
                    );
                }
                // The Newton step's own region, as a multiple of the QP's step: the
                // unclipped model holds over a shorter reach than the region the QP's
                // stiffer one earned (on `step`, Newton steps 50× the QP's broke rows
                // by 0.5).
                let len = scaled_step(nlp, &de);
                newton_reach = if verdict.is_some() {
                    (2.0 * newton_reach).min(NEWTON_REACH_MAX)
                } else {
                    (0.25 * len / step.max(1e-300)).max(NEWTON_REACH_MIN)
                };
                verdict.map(|v| (t, v, len))
            });
        let (mut trial, mut verdict) = match newton {
            Some((t, v, len)) => {
                step = len;
                (t, Some(v))
            }
            None => {
                let trial_x: Vec<f64> = (0..n)
                    .map(|i| (cur.x[i] + d[i]).clamp(lo[i], hi[i]))
                    .collect();
                let trial = at(trial_x, false);
                if trace() {
                    trace_split(nlp, &cur, &trial, &qp, &sol.x, mu, computed_curvature);
                }
                let verdict = judge(&trial);
                (trial, verdict)
            }
        };
        if verdict.is_none() && finite(&trial) && penalty_sum(nlp, &trial.gs) > theta && !late() {
            // Second-order correction: the linearisation missed the constraints'
            // curvature along d (the Maratos effect). Project x + d back onto the
            // linearised constraints with the smallest step p: g(x+d) + J(x) p ≤ 0 (= 0),
            // min ½‖p‖². A re-solve of the step's own QP with shifted constants (Nocedal
            // & Wright §18.3) re-optimised the cost as well: confined to the region it
            // removed only 3-5× of the violation on walk, and with a larger region it
            // took a longer step instead.
            //
            // The correction is repeated from its own result while each removes most of
            // what is left: late on walk one correction took a boundary row's 0.37 to
            // 1.1e-2, still above the filter's ceiling, so every step twice the last was
            // rejected and the region stayed at 1e-3. The repeats linearise at their own
            // point (a Newton projection; one evaluation with derivatives, a tenth of a
            // QP): on the same Jacobian (a chord iteration) late walk corrections went
            // 3.5e-4 → 4.9e-5 → 3.1e-5 and the step was still rejected.
            //
            // With the computed curvature (near a solution) the first correction is that
            // re-solve after all ([`shifted`]): the model is then the Lagrangian's, and
            // the projection, blind to the cost, repaired a one-step walk's friction rows
            // (1.8e-5 → 3.8e-6) at a cost rise 25 times the step's predicted decrease, so
            // the step was rejected and the region stayed at 1e-5. Warm-started from
            // the same plan, 60 iterations ended at a cost of 0.17787 (scaled) with the
            // region at 5e-4, against 0.17819 and 8e-6 with the projection.
            let mut base = trial;
            for k in 0..st.max_corrections {
                let reoptimise = computed_curvature && k == 0;
                let proj_point = if reoptimise {
                    shifted(&cur, &base, d, &scale)
                } else if k == 0 {
                    projection(&base, &cur.ev.jac)
                } else {
                    let here = at(base.x.clone(), true);
                    projection(&here, &here.ev.jac)
                };
                // Only the rows active or violated at the trial point: the projection is
                // short, and a row it breaks that was left out is put back and the QP
                // re-solved (as for the step). With the step's reach, each correction
                // was a QP of the step's size, and walk spent more time on its 379
                // corrections than on its 250 steps.
                let mut soc_forced = forced.clone();
                // The re-optimising correction is a step QP at the shifted point, with
                // the step's reach: screened like it (unscreened, walk's were QPs of
                // 17 000 rows at up to 6 s each, session 26).
                let mut soc_screen = Screen {
                    bounds: screen.bounds.clone(),
                };
                let solve_soc = |soc_forced: &[bool], soc_screen: &Screen| {
                    let (qp2, map2) = build_qp(
                        nlp,
                        &proj_point,
                        if reoptimise { &blocks } else { &[] },
                        &eq,
                        &scale,
                        &lo,
                        &hi,
                        radius,
                        mu,
                        if reoptimise {
                            reach
                        } else {
                            SOC_REACH.min(reach)
                        },
                        soc_forced,
                        (reoptimise && screened).then_some(soc_screen),
                        tolerated,
                    );
                    (qp2.solve_from(qp_tol, st.deadline, qp_rung), map2)
                };
                let soc_clock = Instant::now();
                let (mut sol2, mut map2) = solve_soc(&soc_forced, &soc_screen);
                let mut soc_solves = 1;
                for _ in 0..3 {
                    if !matches!(sol2.status, S::Solved | S::AlmostSolved) {
                        break;
                    }
                    let d2 = &sol2.x[..n];
                    let mut missed =
                        missed_rows(&proj_point, &map2, d2, &scale, &eq, &mut soc_forced);
                    if reoptimise && screened {
                        missed += missed_bounds(
                            &proj_point,
                            &map2,
                            d2,
                            (&lo, &hi),
                            |i| radius * nlp.variable_scale(i),
                            &mut soc_screen,
                        );
                    }
                    if missed == 0 {
                        break;
                    }
                    (sol2, map2) = solve_soc(&soc_forced, &soc_screen);
                    soc_solves += 1;
                }
                let soc_ms = soc_clock.elapsed().as_secs_f64() * 1e3;
                if !matches!(sol2.status, S::Solved | S::AlmostSolved) {
                    if trace() {
                        eprintln!(
                            "  soc qp: {:?} ({soc_solves} solves {soc_ms:.0} ms)",
                            sol2.status
                        );
                    }
                    break;
                }
                let from = if reoptimise { &cur.x } else { &base.x };
                let x2: Vec<f64> = (0..n)
                    .map(|i| (from[i] + sol2.x[i]).clamp(lo[i], hi[i]))
                    .collect();
                let t2 = at(x2, false);
                let (before, after) = (penalty_sum(nlp, &base.gs), penalty_sum(nlp, &t2.gs));
                if trace() {
                    eprintln!(
                        "  soc: violation {before:.3e} -> {after:.3e}, cost change {:.3e}; {soc_solves} solves {soc_ms:.0} ms",
                        t2.ev.f - cur.ev.f
                    );
                }
                if let Some(v) = judge(&t2) {
                    let dx: Vec<f64> = (0..n).map(|i| t2.x[i] - cur.x[i]).collect();
                    step = scaled_step(nlp, &dx);
                    base = t2;
                    verdict = Some(v);
                    break;
                }
                if !finite(&t2) || after > CORRECTION_RATE * before {
                    break;
                }
                base = t2;
            }
            trial = base;
        }
        let accepted = verdict.is_some();
        if let Some((th_new, actual)) = verdict {
            // The violation's ceiling comes down with the iterates (to ten times the
            // violation just reached, never below THETA_FLOOR): with the initial ceiling
            // kept, walk's iterates traded violation for cost until rows were off by 2.5
            // units, since every step that lowers the cost passes the filter.
            theta_max = theta_max.min((10.0 * th_new).max(THETA_FLOOR));
            if !f_type {
                add_to_filter(&mut filter, (theta, cur.ev.f));
            }
            // How well the model predicted what the step was judged on.
            let rho = if f_type {
                actual / dq
            } else {
                (theta - th_new) / (theta - slack).max(1e-300)
            };
            let t_eval = Instant::now();
            let mut next = at(trial.x, true);
            if trace() {
                eprintln!(
                    "  {} step, rho {rho:.2}; eval with derivatives {:.0} ms",
                    if f_type { "f-type" } else { "h-type" },
                    t_eval.elapsed().as_secs_f64() * 1e3
                );
            }
            // An elastic row's multiplier is the penalty itself (up to 1e9), not a
            // curvature weight: clipped to the largest multiplier of a row the QP met.
            // Unclipped, walk's BFGS blocks grew to 1e8 × the cost's curvature and the
            // steps shrank to 1e-9.
            let lam_b: Vec<f64> = lam.iter().map(|l| l.clamp(-lam_clip, lam_clip)).collect();
            let t_curv = Instant::now();
            if let Some(window) = st
                .curvature_window
                .filter(|&w| !computed_curvature && !learn_cost && history.len() >= w)
            {
                computed_curvature = match window {
                    0 => true,
                    w => {
                        let before = history[history.len() - w].cost;
                        before - next.ev.f < CURVATURE_STALL * before.abs().max(1e-12)
                    }
                };
                if trace() && computed_curvature {
                    eprintln!("  curvature: computed from iteration {it} on (window {window})");
                }
            }
            let w: Vec<f64> = lam_b.iter().zip(&scale).map(|(l, s)| l * s).collect();
            if computed_curvature {
                let why = if reuse_curvature {
                    curvature_at.stale(nlp, (&locals, &block_rows), &next.x, &w, it)
                } else {
                    (0..blocks.len()).map(|k| (k, Stale::New)).collect()
                };
                let stale: Vec<usize> = why.iter().map(|s| s.0).collect();
                let hs = if stale.is_empty() {
                    Some(Vec::new())
                } else {
                    nlp.lagrangian_hessians_of(&next.x, &w, &stale)
                };
                match hs {
                    Some(hs) => {
                        if trace() {
                            eprintln!(
                            "  curvature: computed {} of {} blocks in {:.0} ms (the oldest kept from iteration {}; new {}, aged {}, moved {}, reweighted {})",
                            stale.len(),
                            blocks.len(),
                            t_curv.elapsed().as_secs_f64() * 1e3,
                            curvature_at.oldest(),
                            why.iter().filter(|s| s.1 == Stale::New).count(),
                            why.iter().filter(|s| s.1 == Stale::Aged).count(),
                            why.iter().filter(|s| s.1 == Stale::Moved).count(),
                            why.iter().filter(|s| s.1 == Stale::Reweighted).count(),
                        );
                        }
                        if !stale.is_empty() {
                            let held = st.augment_curvature.then(|| held_rows(&next, &eq, &scale));
                            set_computed(&mut blocks, &stale, &hs, &locals, held.as_ref());
                            curvature_at.record(&stale, (&locals, &block_rows), &next.x, &w, it);
                            if st.convexify_sum {
                                convexify(&mut blocks, &mut correction);
                            }
                        }
                        // The blocks carry the cost's model now: clipping each block's sum,
                        // not the constraints' part alone, keeps the cost's curvature where
                        // it offsets the constraints' negative curvature.
                        next.ev.hess.clear();
                        next.ev.hess.extend_from_slice(&correction);
                    }
                    // An NLP that cannot compute its curvature keeps learning it.
                    None => update_bfgs(nlp, &mut blocks, &cur, &next, &lam_b, &scale, learn_cost),
                }
            } else {
                update_bfgs(nlp, &mut blocks, &cur, &next, &lam_b, &scale, learn_cost);
            }
            if rho > 0.5 && step > 0.5 * radius {
                radius = (2.0 * radius).min(st.max_radius);
            }
            cur = next;
            accepted_x.clone_from(&cur.x);
            stalled = 0;
            last_step = step;
        } else {
            radius *= 0.25;
            stalled += 1;
        }
        // The penalty only weighs the QP's elastic slacks (acceptance is the filter's):
        // it must stay above the multipliers of the rows the step satisfies, or the QP
        // trades those rows for cost. It is raised tenfold when the QP leaves more than
        // half the violation.
        if accepted && slack <= st.feasibility_tol && lam_sat > mu / 1.5 {
            mu = (2.0 * lam_sat).min(10.0 * mu).min(st.max_penalty);
            if trace() {
                eprintln!(
                    "  penalty {mu:.2e} after {} (multiplier {lam_sat:.2e})",
                    nlp.row_label(sat_row)
                );
            }
        }
        let cur_viol = violation(nlp, &cur.gs);
        if slack <= st.feasibility_tol && lam_sat < mu / 20.0 {
            // The QP met every linearised row with multipliers far below the penalty,
            // which then only worsens its conditioning (at 1e6 most solves needed the
            // robust retry).
            mu = (4.0 * lam_sat).max(mu / 10.0).max(st.initial_penalty);
        }
        // The QP at the penalty's ceiling: a feasibility problem, for the steering rule.
        let feasibility_qp = |radius: f64, reach: f64, forced: &[bool]| {
            build_qp(
                nlp,
                &cur,
                &blocks,
                &eq,
                &scale,
                &lo,
                &hi,
                radius,
                st.max_penalty,
                reach,
                forced,
                None,
                tolerated,
            )
        };
        if cur_viol > st.feasibility_tol
            && slack > st.feasibility_tol
            && slack > 0.5 * theta
            && mu < st.max_penalty
            && !late()
            && steer_up(theta, slack, || feasibility_qp(radius, reach, &forced))
        {
            let raised = (10.0 * mu).min(st.max_penalty);
            // A stronger penalty changes the model, so the region may grow again; at the
            // ceiling, regrowing it would only repeat the rejected steps forever.
            if raised > mu && radius < 1e-3 {
                radius = 1e-3;
            }
            mu = raised;
        }
        let mut rec = record(
            it,
            &cur,
            violation(nlp, &cur.gs),
            if accepted { step } else { 0.0 },
            radius,
            mu,
            cur.ev.f + mu * penalty_sum(nlp, &cur.gs),
            accepted,
            start,
        );
        rec.qp_rows = qp_rows;
        let go_on = progress(&rec);
        history.push(rec);
        if !go_on {
            status = Status::Failed;
            break;
        }
        let stopped = radius < 1e-10 || stalled > 30;
        // At the penalty's ceiling the QP is a feasibility problem; when it finds no
        // decrease of the violation at all, the linearisation may have none to offer.
        let no_decrease = mu >= st.max_penalty
            && violation(nlp, &cur.gs) > st.feasibility_tol
            && theta - slack < 1e-9 * (1.0 + theta);
        if stopped || no_decrease {
            // No step is accepted any more, or none lowers the violation in the current
            // region. That is a verdict of infeasibility only with the penalty at its
            // ceiling and a certificate: the linearised rows cannot be met much better in
            // a region of the initial size either. Without it the method has failed to
            // progress: a one-step walk stalled with a closure row 8e-6 m off, the
            // penalty at its ceiling and the region at 6e-5, where the feasibility QP in
            // the initial region removed 90 % of the violation (the dense verifier found
            // every family within its tolerance).
            let check = violation(nlp, &cur.gs) > st.feasibility_tol && mu >= st.max_penalty;
            let infeasible = check && certify(&cur, &mut certified);
            if infeasible {
                status = Status::Infeasible;
                break;
            }
            if stopped {
                status = Status::Failed;
                break;
            }
        }
    }
    if violation(nlp, &cur.gs) > st.polish_tol && !timed_out && stuck.is_none() {
        // Projected onto the constraints, so that the plan a user gets holds its rows
        // whenever a nearby point does: stopped short of a KKT point, the filter lets
        // iterates run slightly infeasible; converged, they hold to `feasibility_tol`
        // scaled, which is not 1e-6 in every family's units. At a converged point the
        // projection's steps are of the order of the violation, so the multipliers and
        // the cost stay what the convergence test accepted.
        cur = restore(nlp, cur, &at, &eq, &scale, &lo, &hi, st.polish_tol);
    }
    let mut result = finish(nlp, cur, status, iterations, start, history);
    result.timed_out = timed_out;
    (result, stuck)
}

/// `max |dᵢ| / scaleᵢ`: a step's length in units of the trust region.
fn scaled_step<N: Nlp>(nlp: &N, d: &[f64]) -> f64 {
    d.iter()
        .enumerate()
        .fold(0.0f64, |a, (i, v)| a.max(v.abs() / nlp.variable_scale(i)))
}

/// The step's QP data at `cur` with the rows' constants shifted so that their
/// linearisation holds their values at the trial point `cur + d` (Nocedal & Wright
/// §18.3): solved from `cur`, it gives the step the model would have taken had it known
/// the rows' curvature along `d`, a second-order correction that re-optimises the model
/// (see the corrections in [`solve`]).
fn shifted(cur: &Point, trial: &Point, d: &[f64], scale: &[f64]) -> Point {
    let mut gs = trial.gs.clone();
    for &(r, c, v) in &cur.ev.jac {
        gs[r] -= v * scale[r] * d[c];
    }
    Point {
        x: cur.x.clone(),
        ev: cur.ev.clone(),
        gs,
    }
}

#[allow(clippy::too_many_arguments)]
fn record(
    it: usize,
    p: &Point,
    violation: f64,
    step: f64,
    radius: f64,
    penalty: f64,
    merit: f64,
    accepted: bool,
    start: Instant,
) -> Iteration {
    Iteration {
        iteration: it,
        cost: p.ev.f,
        violation,
        step,
        radius,
        penalty,
        merit,
        accepted,
        seconds: start.elapsed().as_secs_f64(),
        qp_rows: 0,
    }
}

/// A solve that ended without its loop's own verdict (a panic inside it) as failed at
/// `x`, its latest accepted point.
fn failed_at<N: Nlp>(
    nlp: &N,
    x: Vec<f64>,
    iterations: usize,
    history: Vec<Iteration>,
) -> SolveResult {
    let ev = nlp.eval(&x, true);
    let gs = (0..nlp.m()).map(|i| ev.g[i] / nlp.row_scale(i)).collect();
    finish(
        nlp,
        Point { x, ev, gs },
        Status::Failed,
        iterations,
        Instant::now(),
        history,
    )
}

fn finish<N: Nlp>(
    nlp: &N,
    cur: Point,
    status: Status,
    iterations: usize,
    start: Instant,
    history: Vec<Iteration>,
) -> SolveResult {
    let viol = violation(nlp, &cur.gs);
    let mut violated: Vec<String> = Vec::new();
    if status != Status::Converged {
        for (i, &g) in cur.gs.iter().enumerate() {
            if row_violation(nlp, i, g) > 1e-6 {
                let f = nlp.row_family(i);
                if !violated.contains(&f) {
                    violated.push(f);
                }
            }
        }
    }
    SolveResult {
        jacobian_nonzeros: cur.ev.jac.len(),
        cost: cur.ev.f,
        violation: viol,
        x: cur.x,
        status,
        iterations,
        seconds: start.elapsed().as_secs_f64(),
        violated,
        history,
        timed_out: false,
        restarts: 0,
    }
}

/// The multipliers with each active pair of opposed rows ([`Nlp::opposed_row`]) reduced
/// to its net: `(λa, λb)` becomes `(max(λa − λb, 0), max(λb − λa, 0))`. The pair's
/// gradients are opposite except along the variable they share, so the Lagrangian's
/// curvature and its gradient on the other variables see only `λa − λb`; the sum is
/// whatever the shared variable's bounds take, and a box bound's multiplier is free.
/// Interior-point solves return such a pair at the centre of its range, which grows
/// with the penalty that caps it: on the cartwheel's case 3, cold, a feasible point's
/// right-hand closure band pair (both sides active, the remainder variable at the
/// whole band) made `λ_sat` follow the penalty from 8.8e3 to 2.2e8 in 30 iterations.
///
/// Only pairs the QP met and holds on both sides are netted: multipliers under `cap`
/// (an elastic row's multiplier is the penalty, not the row's; far from feasible both
/// sides of a band can be violated at once, while its remainder variable exceeds the
/// band) and the smaller at least [`BOTH_SIDES`] of the larger (an inactive side's is
/// the interior point's round-off, 1e-8 or so).
fn net_opposed(lam: &[f64], opposed: &[Option<usize>], cap: f64) -> Vec<f64> {
    lam.iter()
        .enumerate()
        .map(|(a, &la)| match opposed[a] {
            Some(b) if both_sides_hold(la, lam[b], cap) => (la - lam[b]).max(0.0),
            _ => la,
        })
        .collect()
}

/// The smaller multiplier of an opposed pair that [`net_opposed`] takes for both sides
/// held, relative to the larger: a degenerate pair's two are alike (85 and 83 in
/// `tests::a_filled_bands_pair_does_not_drive_the_penalty`), an active row's inactive
/// partner's are 1e-6 of it and less.
const BOTH_SIDES: f64 = 1e-2;

fn both_sides_hold(la: f64, lb: f64, cap: f64) -> bool {
    let (small, large) = (la.abs().min(lb.abs()), la.abs().max(lb.abs()));
    large < cap && small >= BOTH_SIDES * large && small > 0.0
}

/// Whether the point is feasible and the step's model has nothing left to gain: the
/// QP predicts a cost change of at most `optimality_tol · (1 + |f|)`, or its step is
/// negligible. Without a cost (the paper's Tables I-III) every feasible point is optimal
/// (λ = 0 makes it a KKT point), and what the model "predicts" is only its curvature
/// along steps the rows leave free: walk without a cost (Table II, `N_eq` 3) reached
/// feasibility at iteration 23 and then took seven more steps of 2e-2 along the
/// feasible set at predicted changes of 1e-9.
fn settled(st: &Settings, viol: f64, pred: f64, step: f64, ev: &NlpEval) -> bool {
    let cost_free = ev.f == 0.0 && ev.grad.iter().all(|&g| g == 0.0);
    viol <= st.feasibility_tol
        && (cost_free || pred.abs() <= st.optimality_tol * (1.0 + ev.f.abs()) || step <= 1e-10)
}

/// The reach of a second-order correction's QP (see `solve`): rows within this of
/// holding at the trial point, per unit of their Jacobian's ℓ1 norm.
const SOC_REACH: f64 = 1e-6;
/// A further second-order correction is tried only while the last one left at most this
/// share of the violation it started from.
const CORRECTION_RATE: f64 = 0.25;

/// Where a trial step's model failed: the cost's change against its quadratic model
/// (gradient plus the cost's own Hessian), and the penalty's against its linearisation.
fn trace_split<N: Nlp>(
    nlp: &N,
    cur: &Point,
    trial: &Point,
    qp: &Qp,
    x: &[f64],
    mu: f64,
    computed: bool,
) {
    let n = nlp.n();
    let lin: f64 = (0..n).map(|k| cur.ev.grad[k] * x[k]).sum();
    let mut quad = 0.0;
    for &(i, j, v) in &cur.ev.hess {
        let w = if i == j { 0.5 } else { 1.0 };
        quad += w * v * x[i] * x[j];
    }
    let mut model_quad = 0.0;
    for &(i, j, v) in &qp.p {
        if i < n && j < n {
            let w = if i == j { 0.5 } else { 1.0 };
            model_quad += w * v * x[i] * x[j];
        }
    }
    let slacks: f64 = x[n..].iter().sum();
    let pen_now = penalty_sum(nlp, &cur.gs);
    let pen_trial = penalty_sum(nlp, &trial.gs);
    let (mut worst, mut worst_row) = (0.0f64, 0);
    for (r, (&a, &b)) in cur.gs.iter().zip(&trial.gs).enumerate() {
        let v = row_violation(nlp, r, b) - row_violation(nlp, r, a);
        if v > worst {
            (worst, worst_row) = (v, r);
        }
    }
    let longest = (0..n).fold(0, |a, i| if x[i].abs() > x[a].abs() { i } else { a });
    eprintln!(
        "  split: longest {} {:+.2e}; Δf {:.3e} model {:.3e} (lin {:.3e}, cost quad {:.3e}, model quad {:.3e}); \
         μΔpen {:.3e} model {:.3e}; worst row {} +{:.2e}",
        nlp.variable_label(longest),
        x[longest],
        trial.ev.f - cur.ev.f,
        // With computed curvature the cost's own Hessian is inside the blocks.
        if computed {
            lin + model_quad
        } else {
            lin + quad
        },
        lin,
        quad,
        model_quad,
        mu * (pen_trial - pen_now),
        mu * (slacks - pen_now),
        nlp.row_label(worst_row),
        worst
    );
}

#[cfg(test)]
mod tests;

/// `MULTICONTACT_TRACE=1` prints each iteration's QP size, timings and KKT measures.
fn trace() -> bool {
    static ON: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *ON.get_or_init(|| std::env::var_os("MULTICONTACT_TRACE").is_some())
}
