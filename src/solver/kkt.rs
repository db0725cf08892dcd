//! The KKT measures of an iterate: stationarity and complementarity with the step QP's
//! multipliers (`qp_residuals`), and the test of a point by its best multipliers: is
//! there a (λ, ν) that makes the scaled Lagrangian's gradient vanish to tolerance while
//! every multiplier times its row's slack stays within the complementarity tolerance?
//!
//! Why not only the step's QP multipliers: near a solution they carry the model's
//! `H d` and the interior-point solve's inaccuracy. On the balance fixture, restarted
//! from its own converged plan, Clarabel left the QP's objective at 2.6e-11 where d = 0
//! gives 0 (the cost is 6e-4 in its unit, below the solve's absolute gap tolerance), and
//! the 3e-6 step that came with it read as a stationarity of 1.9e-5. The least-squares
//! multipliers judge the point itself.

use super::qp::{Qp, QpSolution};
use super::{trace, Nlp, Point, RowMap};
use clarabel::solver::SolverStatus;

/// Rows and bounds farther than this from holding as equalities carry no multiplier
/// here: their bound `tol / slack` would be below 1e-4 anyway.
const NEAR: f64 = 1e-4;

/// The weight of the residual in the least-squares QP's objective.
const LSQ_WEIGHT: f64 = 1e6;

/// The point's data in the scaled NLP.
pub struct KktPoint<'a> {
    pub x: &'a [f64],
    pub grad: &'a [f64],
    /// Scaled Jacobian triplets (row, column, value).
    pub jac: &'a [(usize, usize, f64)],
    /// Scaled constraint values (`≤ 0` or `= 0`).
    pub g: &'a [f64],
    pub equality: &'a [bool],
    pub lower: &'a [f64],
    pub upper: &'a [f64],
}

/// `‖∇f + Jᵀλ + ν‖∞ / max(1, ‖∇f‖∞, ‖Jᵀλ‖∞)` at the least-squares multipliers
/// constrained by `0 ≤ λᵢ · slackᵢ ≤ complementarity_tol` (and likewise for the
/// bounds), or `None` when the small QP fails.
pub fn least_squares_stationarity(p: &KktPoint, complementarity_tol: f64) -> Option<f64> {
    let n = p.x.len();
    // Columns: r (n), then one λ per row kept, then one ν per bound kept.
    let mut cols: Vec<Col> = Vec::new();
    let mut by_row = vec![usize::MAX; p.g.len()];
    for (row, &g) in p.g.iter().enumerate() {
        if p.equality[row] {
            by_row[row] = cols.len();
            cols.push(Col::Row { row, cap: None });
        } else if g >= -NEAR {
            let slack = (-g).max(0.0);
            by_row[row] = cols.len();
            cols.push(Col::Row {
                row,
                cap: (slack > 0.0).then(|| complementarity_tol / slack),
            });
        }
    }
    for i in 0..n {
        for (sign, dist) in [(1.0, p.upper[i] - p.x[i]), (-1.0, p.x[i] - p.lower[i])] {
            if dist <= NEAR {
                let dist = dist.max(0.0);
                cols.push(Col::Bound {
                    var: i,
                    sign,
                    cap: (dist > 0.0).then(|| complementarity_tol / dist),
                });
            }
        }
    }
    let nv = n + cols.len();
    let mut qp = Qp {
        n: nv,
        q: vec![0.0; nv],
        ..Default::default()
    };
    // ½ W ‖r‖²: at W = 1 a residual of 1e-5 was an objective of 5e-11, inside Clarabel's
    // absolute gap tolerance (1e-10), so the solve stopped at 1.8e-5 on a converged
    // balance plan whose QP multipliers read 7.5e-7. The weight puts the residuals the
    // test must tell apart (1e-6) well above the tolerance.
    for i in 0..n {
        qp.p.push((i, i, LSQ_WEIGHT));
    }
    // r − Jᵀλ − Σ sign ν = ∇f
    for i in 0..n {
        qp.eq.push((i, i, 1.0));
    }
    qp.b_eq = p.grad.to_vec();
    for &(row, c, v) in p.jac {
        let k = by_row[row];
        if k != usize::MAX {
            qp.eq.push((c, n + k, -v));
        }
    }
    let mut nrow = 0;
    for (k, col) in cols.iter().enumerate() {
        let (free, cap) = match *col {
            Col::Row { row, cap } => (p.equality[row], cap),
            Col::Bound { var, sign, cap } => {
                qp.eq.push((var, n + k, -sign));
                (false, cap)
            }
        };
        if free {
            continue;
        }
        qp.ineq.push((nrow, n + k, -1.0));
        qp.b_in.push(0.0);
        nrow += 1;
        if let Some(cap) = cap {
            qp.ineq.push((nrow, n + k, 1.0));
            qp.b_in.push(cap);
            nrow += 1;
        }
    }
    let sol = qp.solve();
    if !matches!(
        sol.status,
        SolverStatus::Solved | SolverStatus::AlmostSolved
    ) {
        return None;
    }
    // The residual of the multipliers found, recomputed from them (not the QP's r).
    let mut jl = vec![0.0; n];
    for &(row, c, v) in p.jac {
        let k = by_row[row];
        if k != usize::MAX {
            jl[c] += v * sol.x[n + k];
        }
    }
    let mut r: Vec<f64> = (0..n).map(|i| p.grad[i] + jl[i]).collect();
    for (k, col) in cols.iter().enumerate() {
        if let Col::Bound { var, sign, .. } = *col {
            r[var] += sign * sol.x[n + k];
        }
    }
    if trace() {
        let wi = (0..n)
            .max_by(|&a, &b| r[a].abs().total_cmp(&r[b].abs()))
            .unwrap_or(0);
        eprintln!(
            "  least-squares worst: x[{wi}] = {:.3e} residual {:.2e} (grad {:.2e}, Jᵀλ {:.2e}; bounds {:.3e}..{:.3e})",
            p.x[wi], r[wi], p.grad[wi], jl[wi], p.lower[wi], p.upper[wi]
        );
    }
    Some(relative_residual(&r, p.grad, &jl))
}

/// `‖r‖∞ / max(1, ‖∇f‖∞, ‖Jᵀλ‖∞)`: relative to the larger of the two terms that must
/// cancel, since their sum can be no more accurate than the multipliers times the
/// Jacobian (with degree-7 splines entries reach 1e3-1e4, and a converged balance plan
/// read 1e-5 against ∇f alone).
fn relative_residual(r: &[f64], grad: &[f64], jl: &[f64]) -> f64 {
    let inf = |v: &[f64]| v.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    inf(r) / inf(grad).max(inf(jl)).max(1.0)
}

/// The QP's multipliers of the variable bounds, `(ν, distance)` per variable: ν > 0
/// pushes against the upper bound, ν < 0 against the lower, and `distance` is how far
/// the point is from that bound. A row the trust region made tighter than the bound
/// gives no multiplier: the region is the method's, not the NLP's.
pub(super) fn bound_multipliers<N: Nlp>(
    nlp: &N,
    cur: &Point,
    map: &RowMap,
    sol: &QpSolution,
    lo: &[f64],
    hi: &[f64],
    radius: f64,
) -> Vec<(f64, f64)> {
    let n = nlp.n();
    // A bound row the QP's screen left out did not bind: its multiplier is zero.
    let z = |pos: usize| {
        if pos == usize::MAX {
            0.0
        } else {
            sol.z_in[pos]
        }
    };
    (0..n)
        .map(|i| {
            let r = radius * nlp.variable_scale(i);
            let (up, dn) = (hi[i] - cur.x[i], cur.x[i] - lo[i]);
            let pos = map.bound_pos[i];
            let zu = if up <= r { z(pos[0]) } else { 0.0 };
            let zd = if dn <= r { z(pos[1]) } else { 0.0 };
            if zu >= zd {
                (zu - zd, up.max(0.0))
            } else {
                (zu - zd, dn.max(0.0))
            }
        })
        .collect()
}

/// `(stationarity, complementarity)` of the scaled KKT system with the QP's
/// multipliers: `‖∇f + Jᵀλ + ν‖∞ / max(1, ‖∇f‖∞, ‖Jᵀλ‖∞)` and the largest product of
/// a multiplier with its row's (or bound's) slack.
///
/// Why the bounds' multipliers come from the QP: the interior-point solve leaves a
/// bound the point nearly touches with a small multiplier and a small slack. The
/// balance fixture's knee came to within 2e-6 rad of its limit, where the bound row
/// carried 1.8e-6 (a product of 3.6e-12); counting a bound only when the point was
/// on it to 1e-9 read that as a stationarity of 1.8e-6, and the iterates crept towards
/// the limit by 2e-10 per iteration for 200 iterations. Complementarity is the test
/// that tells such a point from one the bound does not explain.
pub(super) fn qp_residuals<N: Nlp>(
    nlp: &N,
    cur: &Point,
    lam: &[f64],
    bounds: &[(f64, f64)],
    map: &RowMap,
    scale: &[f64],
    eq: &[bool],
) -> (f64, f64) {
    let n = nlp.n();
    let mut r = cur.ev.grad.clone();
    let mut jl = vec![0.0; n];
    for &(row, c, v) in &cur.ev.jac {
        jl[c] += lam[row] * v * scale[row];
    }
    for i in 0..n {
        r[i] += jl[i] + bounds[i].0;
    }
    if trace() {
        let wi = (0..n)
            .max_by(|&a, &b| r[a].abs().total_cmp(&r[b].abs()))
            .unwrap_or(0);
        let wv = r.get(wi).map_or(0.0, |v| v.abs());
        eprintln!(
            "  stat: worst {} residual {wv:.2e} (grad {:.2e}, Jᵀλ {:.2e}, bound ν {:.2e} at {:.2e})",
            nlp.variable_label(wi),
            cur.ev.grad[wi],
            jl[wi],
            bounds[wi].0,
            bounds[wi].1
        );
    }
    let stationarity = relative_residual(&r, &cur.ev.grad, &jl);
    let rows = map
        .rows
        .iter()
        .filter(|&&row| !eq[row])
        .map(|&row| (lam[row] * cur.gs[row].min(0.0)).abs());
    let complementarity = bounds
        .iter()
        .map(|&(nu, dist)| (nu * dist).abs())
        .chain(rows)
        .fold(0.0f64, f64::max);
    (stationarity, complementarity)
}

enum Col {
    /// The multiplier of constraint row `row`, at most `cap` (inequalities).
    Row { row: usize, cap: Option<f64> },
    /// The multiplier of variable `var`'s upper (`sign` 1) or lower (−1) bound.
    Bound {
        var: usize,
        sign: f64,
        cap: Option<f64>,
    },
}

#[cfg(test)]
mod tests {
    use super::*;

    /// min (x − 2)² subject to x ≤ 1, at a point `gap` below the bound: ∇f = −2 there,
    /// and only the bound's multiplier (2) can cancel it.
    fn at_gap(gap: f64) -> Option<f64> {
        let x = [1.0 - gap];
        let grad = [2.0 * (x[0] - 2.0)];
        let p = KktPoint {
            x: &x,
            grad: &grad,
            jac: &[],
            g: &[],
            equality: &[],
            lower: &[-10.0],
            upper: &[1.0],
        };
        least_squares_stationarity(&p, 1e-8)
    }

    #[test]
    fn a_bound_explains_the_gradient_only_within_the_complementarity_tolerance() {
        // On the bound, and 2e-9 off it (multiplier 2 times gap 4e-9 < 1e-8): stationary.
        assert!(at_gap(0.0).unwrap() < 1e-8, "{:?}", at_gap(0.0));
        assert!(at_gap(2e-9).unwrap() < 1e-6, "{:?}", at_gap(2e-9));
        // 1e-5 off it the multiplier may be at most 1e-3: the gradient stays.
        let far = at_gap(1e-5).unwrap();
        assert!((far - 1.0).abs() < 1e-3, "{far}");
    }

    #[test]
    fn residuals_far_below_the_qp_tolerance_are_resolved() {
        // 40 variables, each gradient component 1e-3 explained by its own active row
        // up to a residual of 3e-6 on one of them (the row's sign forbids the rest):
        // the test must read 3e-6, not the 1e-5 a gap tolerance of 1e-10 allows.
        let n = 40;
        let x = vec![0.0; n];
        let mut grad: Vec<f64> = (0..n)
            .map(|i| -1e-3 * (1.0 + i as f64 / n as f64))
            .collect();
        grad[7] = 3e-6;
        let jac: Vec<(usize, usize, f64)> = (0..n).map(|i| (i, i, 1.0)).collect();
        let g = vec![0.0; n];
        let equality = vec![false; n];
        let (lower, upper) = (vec![-10.0; n], vec![10.0; n]);
        let p = KktPoint {
            x: &x,
            grad: &grad,
            jac: &jac,
            g: &g,
            equality: &equality,
            lower: &lower,
            upper: &upper,
        };
        let s = least_squares_stationarity(&p, 1e-8).unwrap();
        assert!((s - 3e-6).abs() < 1e-8, "{s}");
        let mut stationary = grad.clone();
        stationary[7] = -1e-3;
        let p = KktPoint {
            grad: &stationary,
            ..p
        };
        let s = least_squares_stationarity(&p, 1e-8).unwrap();
        assert!(s < 1e-8, "{s}");
    }

    #[test]
    fn an_inequality_row_multiplier_must_have_the_right_sign() {
        // min x subject to −x ≤ 0 (row), at x = 0: ∇f = 1, row gradient −1, λ = 1 ≥ 0.
        let x = [0.0];
        let ok = KktPoint {
            x: &x,
            grad: &[1.0],
            jac: &[(0, 0, -1.0)],
            g: &[0.0],
            equality: &[false],
            lower: &[-10.0],
            upper: &[10.0],
        };
        assert!(least_squares_stationarity(&ok, 1e-8).unwrap() < 1e-8);
        // max x there instead (∇f = −1) would need λ = −1: not a KKT point.
        let wrong = KktPoint {
            grad: &[-1.0],
            ..ok
        };
        assert!(least_squares_stationarity(&wrong, 1e-8).unwrap() > 0.99);
    }
}
