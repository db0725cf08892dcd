//! The penalty's steering rule and the infeasibility test: both compare what a step
//! removes of the linearised violation with what a feasibility-first QP in the same
//! region can remove.

use super::*;

/// Whether the penalty must rise (the steering rule of Byrd, Nocedal & Waltz, 2008):
/// only when a feasibility-first QP in the same region (`feasibility`, built with the
/// penalty at its ceiling) removes much more of the linearised violation `theta` than
/// the step did (it left `slack`). When the region itself is what limits the step, a
/// larger penalty only ruins the QP's conditioning: warm-started from a plan whose
/// touch-down rows were new, walk's penalty rose tenfold per iteration to 1e9 while
/// every step stayed on the region's boundary. When the linearisation offers no
/// decrease at all, the penalty goes up too, so that infeasibility can be declared.
pub(super) fn steer_up(theta: f64, slack: f64, feasibility: impl FnOnce() -> (Qp, RowMap)) -> bool {
    let Some(best) = least_violation(feasibility) else {
        return true;
    };
    let best = best.min(slack);
    let reachable = theta - best;
    if trace() {
        eprintln!("  steer: step leaves {slack:.3e} of {theta:.3e}, feasibility QP {best:.3e}");
    }
    reachable <= 1e-6 * (1.0 + theta) || theta - slack < STEER_FRACTION * reachable
}

/// Whether the rows, linearised in the QP that `feasibility` builds (at the penalty's
/// ceiling, in a region of the initial size), cannot be met better than by
/// [`INFEASIBLE_REDUCTION`] of their violation `theta`: at a stationary point of the
/// violation the linearisation offers no decrease in any region.
pub(super) fn linearly_infeasible(theta: f64, feasibility: impl FnOnce() -> (Qp, RowMap)) -> bool {
    let Some(best) = least_violation(feasibility) else {
        // No certificate either way.
        return false;
    };
    if trace() {
        eprintln!("  infeasibility check: violation {theta:.3e}, linearised best {best:.3e}");
    }
    theta - best < INFEASIBLE_REDUCTION * theta
}

/// The linearised violation (the sum of the elastic slacks) left by the QP that
/// `feasibility` builds, or nothing when Clarabel did not solve it.
fn least_violation(feasibility: impl FnOnce() -> (Qp, RowMap)) -> Option<f64> {
    let (qp, map) = feasibility();
    let sol = qp.solve();
    matches!(
        sol.status,
        clarabel::solver::SolverStatus::Solved | clarabel::solver::SolverStatus::AlmostSolved
    )
    .then(|| map.slack_sum(&sol.x))
}

/// See [`linearly_infeasible`].
pub(super) const INFEASIBLE_REDUCTION: f64 = 0.1;

/// The share of the violation decrease reachable in the region that the step must
/// achieve before the penalty stays put.
pub(super) const STEER_FRACTION: f64 = 0.3;
