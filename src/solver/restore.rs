//! The final projection onto the constraints: repeated smallest steps onto their
//! linearisation.

use super::*;

/// The QP data whose solution is the smallest step from `p` onto the rows linearised
/// with `jac`: zero cost gradient, identity Hessian.
pub(super) fn projection(p: &Point, jac: &[(usize, usize, f64)]) -> Point {
    let n = p.x.len();
    Point {
        x: p.x.clone(),
        ev: NlpEval {
            f: 0.0,
            grad: vec![0.0; n],
            g: Vec::new(),
            jac: jac.to_vec(),
            hess: (0..n).map(|i| (i, i, 1.0)).collect(),
        },
        gs: p.gs.clone(),
    }
}

/// Newton projection onto the constraints from `cur`: repeated smallest steps onto their
/// linearisation (min ½‖p‖² s.t. g + J p ≤ 0 / = 0), kept while the violation falls,
/// until it is at most `target`.
#[allow(clippy::too_many_arguments)]
pub(super) fn restore<N: Nlp>(
    nlp: &N,
    mut cur: Point,
    at: &impl Fn(Vec<f64>, bool) -> Point,
    eq: &[bool],
    scale: &[f64],
    lo: &[f64],
    hi: &[f64],
    target: f64,
) -> Point {
    let n = nlp.n();
    let none = vec![false; eq.len()];
    // Nearly dependent rows make the smallest exact step long and its linearisation
    // wrong (from walk's 4e-5 a radius of 0.1 went to 1.5e-2): the region starts small
    // and shrinks tenfold until the violation falls.
    let mut radius = 1e-3;
    let mut slow = 0;
    for _ in 0..20 {
        let before = violation(nlp, &cur.gs);
        if before <= target || radius < 1e-9 {
            break;
        }
        // Solved for p / v, v the violation: p is of the order of v, so ½‖p‖² is of
        // v², far under the QP's tolerance when v is 1e-8 (it moved HS71's converged
        // point by 4e-6 and its cost by 1e-4). In units of v every quantity is of
        // order 1 and the minimiser is the same; weighting ½‖p‖² by 1/v² instead
        // made Clarabel report the QP dual infeasible.
        let v = before.max(1e-12);
        let mut proj = projection(&cur, &cur.ev.jac);
        for x in proj.x.iter_mut().chain(proj.gs.iter_mut()) {
            *x /= v;
        }
        let (lo_v, hi_v): (Vec<f64>, Vec<f64>) =
            lo.iter().zip(hi).map(|(l, h)| (l / v, h / v)).unzip();
        let (qp, _) = build_qp(
            nlp,
            &proj,
            &[],
            eq,
            scale,
            &lo_v,
            &hi_v,
            radius / v,
            1e6,
            radius / v,
            &none,
            None,
            0.0,
        );
        let sol = qp.solve();
        if !matches!(
            sol.status,
            clarabel::solver::SolverStatus::Solved | clarabel::solver::SolverStatus::AlmostSolved
        ) {
            if trace() {
                eprintln!("  restore (radius {radius:.0e}): QP {:?}", sol.status);
            }
            break;
        }
        let x: Vec<f64> = (0..n)
            .map(|i| (cur.x[i] + v * sol.x[i]).clamp(lo[i], hi[i]))
            .collect();
        let next = at(x, true);
        let after = violation(nlp, &next.gs);
        if trace() {
            eprintln!(
                "  restore (radius {radius:.0e}): violation {before:.3e} -> {after:.3e}, cost {:.6}; QP {:?} after {} ip iterations",
                next.ev.f, sol.status, sol.iterations
            );
        }
        if after < before {
            cur = next;
            if after > 0.9 * before {
                slow += 1;
                if slow >= 3 {
                    break;
                }
            }
        } else {
            radius *= 0.1;
        }
    }
    cur
}
