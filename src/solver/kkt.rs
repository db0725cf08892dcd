//! The KKT test of a point by its best multipliers: is there a (λ, ν) that makes the
//! scaled Lagrangian's gradient vanish to tolerance while every multiplier times its
//! row's slack stays within the complementarity tolerance?
//!
//! Why not only the step's QP multipliers: near a solution they carry the model's
//! `H d` and the interior-point solve's inaccuracy. On the balance fixture, restarted
//! from its own converged plan, Clarabel left the QP's objective at 2.6e-11 where d = 0
//! gives 0 (the cost is 6e-4 in its unit, below the solve's absolute gap tolerance), and
//! the 3e-6 step that came with it read as a stationarity of 1.9e-5. The least-squares
//! multipliers judge the point itself.

use super::qp::Qp;
use clarabel::solver::SolverStatus;

/// Rows and bounds farther than this from holding as equalities carry no multiplier
/// here: their bound `tol / slack` would be below 1e-4 anyway.
const NEAR: f64 = 1e-4;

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
    for i in 0..n {
        qp.p.push((i, i, 1.0));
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
    let gmax = p.grad.iter().fold(1.0f64, |a, v| a.max(v.abs()));
    let jmax = jl.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    Some(r.iter().fold(0.0f64, |a, v| a.max(v.abs())) / gmax.max(jmax))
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
