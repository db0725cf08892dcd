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

/// Whether the rows, linearised in the QP that `feasibility` builds
/// ([`certificate_qp`], in a region of the initial size), cannot be met better than by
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

/// The infeasibility certificate's problem at `cur`: the least linearised violation in a
/// region of `radius`, with no cost (an LP but for the model's diagonal), every row in
/// reach. The step QP at the penalty's ceiling weighs its slacks 1e9 against a cost of
/// order 1: on climb in case 1 with α = 1 (session 37) Clarabel stopped at its iteration
/// limit on every such QP (100-134 s each) and no certificate ever came.
#[allow(clippy::too_many_arguments)]
pub(super) fn certificate_qp<N: Nlp>(
    nlp: &N,
    cur: &Point,
    eq: &[bool],
    scale: &[f64],
    (lo, hi): (&[f64], &[f64]),
    radius: f64,
    tolerated: f64,
) -> (Qp, RowMap) {
    let bare = Point {
        x: cur.x.clone(),
        gs: cur.gs.clone(),
        ev: NlpEval {
            f: 0.0,
            grad: vec![0.0; cur.x.len()],
            g: Vec::new(),
            jac: cur.ev.jac.clone(),
            hess: Vec::new(),
        },
    };
    let all = vec![false; cur.gs.len()];
    build_qp(
        nlp,
        &bare,
        &[],
        eq,
        scale,
        lo,
        hi,
        radius,
        1.0,
        radius,
        &all,
        None,
        tolerated,
    )
}

/// The share of the violation decrease reachable in the region that the step must
/// achieve before the penalty stays put.
pub(super) const STEER_FRACTION: f64 = 0.3;
