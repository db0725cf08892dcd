//! From continuous functions to rows (METHOD.md §7).
//!
//! On an interval of half-width `w` in normalised time, a function's Taylor series at
//! the centre, `g(σ) = Σ c_k σ^k`, is rescaled to `u = σ / w ∈ [−1, 1]`:
//! `ĉ_k = c_k w^k`. Then
//! - an inequality `g ≤ 0` becomes the `K + 1` rows `b_i + r ≤ 0`, where `b_i` are the
//!   Bernstein coefficients of the order-K polynomial on `[−1, 1]` (which bound it from
//!   above: the polynomial is their convex combination) and `r` is an auxiliary variable
//!   (one per function and interval) held above the remainder estimate
//!   `R = √2 (|ĉ_{K+1}| + 2|ĉ_{K+2}|)` by the four smooth rows
//!   `√2 (±ĉ_{K+1} ± 2ĉ_{K+2}) − r ≤ 0`. `|ĉ_{K+1}| + 2|ĉ_{K+2}|` is the neglected tail
//!   at the interval's ends if the coefficients after K + 1 decay at least
//!   geometrically with ratio 1/2; they do not always, hence the factor. `R` is an
//!   **estimate** of the truncation error, not a rigorous bound, and the dense verifier
//!   measures what it misses. On smooth random motions the next term alone missed
//!   torque maxima by up to 3e-4 N m, the next two by 0.012 N m (torques there swing by
//!   150 N m within one interval: the force distribution's series converge slowly),
//!   and `|ĉ_{K+1}| + 2|ĉ_{K+2}|` by 6e-5 N m (walk, `taylor_models_bound_the_dense_samples`);
//!   `R` missed that too (by 4e-5 N m): `r` also has a floor of 3e-4 of the function's
//!   unit (`REMAINDER_FLOOR`), as the smoothed norm that was the rows' remainder until
//!   session 8 had, and with it no maximum is missed. The epigraph variable is there because `R` has kinks: written into the rows
//!   directly (as `√2 ‖(ĉ_{K+1}, 2ĉ_{K+2})‖` smoothed over ε, until session 8) its
//!   curvature near zero is 1/ε, and on walk those rows were half of the rows that
//!   set the trust region. With `r`, every row is smooth and the corner is the QP's;
//!   Beside those rows, the function's exact value at the interval's end (and at the
//!   phase's start, on its first interval) is a row too (`Problem::new`): the model is
//!   weakest at the ends, and phase boundaries are where forces change fastest. Where a
//!   converged plan still exceeds a bound between the rows (the estimate missed a
//!   force that changes by hundreds of newtons in an interval's last tenth, as
//!   `examples/remainder_check` shows on the committed plans), the planner adds the
//!   exact value at that local maximum as a row and solves again (`planner`, the
//!   exchange step of semi-infinite programming);
//! - an equality `h = 0` becomes `ĉ_0 … ĉ_{N_eq} = 0` (the paper's definition).
//!
//! How many rows: the B-spline adds `degree − continuity` new coefficients per joint on
//! each interval, and a closure residual (a function of the joints) has that freedom per
//! interval in each of its directions. More equality rows than that over-determine the
//! interval: a polynomial motion meets them only by barely moving, the linearised rows
//! become nearly dependent (singular values 1e-5 to 1e-8 of the largest) and the solver
//! stalls at closure residuals of millimetres. This kept every benchmark from converging
//! with degree 5 and the value at each interval's end as a fifth row (5 rows against 3
//! coefficients), and a square count (degree 7, 5 against 5) was just as ill-conditioned.
//! Hence degree 7 by default and `N_eq + 1 = 4` rows per interval: one coefficient to
//! spare. Where a body arrives or leaves, the adjacent interval's rows are expanded at
//! that boundary rather than at its centre (`Anchor` in `problem`), so that they are the
//! boundary's conditions instead of adding to them. The spare coefficients would let the residual
//! grow between the centres (8 mm, as the optimiser spends them on the cost), so the
//! closure family also bounds the residual over the whole interval as an inequality
//! (`|h| ≤ closure_tolerance`, Bernstein rows as above): a band does not over-determine.

use crate::scalar::{Scalar, Taylor};

/// `B[i][k]`: the weight of `ĉ_k` in the `i`-th Bernstein coefficient of
/// `Σ_{k≤K} ĉ_k u^k` on `u ∈ [−1, 1]`. Row-major `(K + 1)²`.
pub fn bernstein_matrix(order: usize) -> Vec<f64> {
    let n = order + 1;
    let binom = |a: usize, b: usize| -> f64 {
        if b > a {
            return 0.0;
        }
        (0..b).fold(1.0, |acc, i| acc * (a - i) as f64 / (i + 1) as f64)
    };
    // u = 2v − 1: monomial coefficients in v, a_j = Σ_k ĉ_k C(k, j) 2^j (−1)^{k−j}.
    let mut to_v = vec![0.0; n * n]; // [j][k]
    for k in 0..n {
        for j in 0..=k {
            let sign = if (k - j) % 2 == 0 { 1.0 } else { -1.0 };
            to_v[j * n + k] = binom(k, j) * 2f64.powi(j as i32) * sign;
        }
    }
    // b_i = Σ_{j≤i} C(i, j) / C(K, j) a_j
    let mut out = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..=i {
            let w = binom(i, j) / binom(order, j);
            for k in 0..n {
                out[i * n + k] += w * to_v[j * n + k];
            }
        }
    }
    out
}

/// The inequality's coefficients on one interval, rescaled to `u ∈ [−1, 1]`.
fn rescaled<S: Scalar, const N: usize>(g: &Taylor<S, N>, half_width: f64) -> [S; N] {
    let mut scaled = [S::zero(); N];
    let mut w = 1.0;
    for k in 0..N {
        scaled[k] = g.c[k] * w;
        w *= half_width;
    }
    scaled
}

/// The Bernstein rows of an inequality on one interval (`order + 1` of them) into `out`,
/// without the remainder (the rows add its epigraph variable, see the module).
pub fn bernstein_rows<S: Scalar, const N: usize>(
    g: &Taylor<S, N>,
    half_width: f64,
    order: usize,
    bern: &[f64],
    out: &mut Vec<S>,
) {
    let n = order + 1;
    let scaled = rescaled(g, half_width);
    for i in 0..n {
        let mut b = S::zero();
        for k in 0..n {
            let c = bern[i * n + k];
            if c != 0.0 {
                b += scaled[k] * c;
            }
        }
        out.push(b);
    }
}

/// Rows per inequality function that hold its remainder's epigraph variable.
pub const REMAINDER_ROWS: usize = 4;

/// `√2 (±ĉ_{K+1} ± 2ĉ_{K+2})` (the four sign pairs) into `out`: the largest is the
/// remainder estimate `√2 (|ĉ_{K+1}| + 2|ĉ_{K+2}|)`, so `row − r ≤ 0` for all four holds
/// `r` above it.
pub fn remainder_rows<S: Scalar, const N: usize>(
    g: &Taylor<S, N>,
    half_width: f64,
    order: usize,
    out: &mut Vec<S>,
) {
    let scaled = rescaled(g, half_width);
    let a = if order + 1 < N {
        scaled[order + 1] * std::f64::consts::SQRT_2
    } else {
        S::zero()
    };
    let b = if order + 2 < N {
        scaled[order + 2] * (2.0 * std::f64::consts::SQRT_2)
    } else {
        S::zero()
    };
    for (sa, sb) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
        out.push(a * sa + b * sb);
    }
}

/// The rows of an equality on one interval: its first `order + 1` coefficients.
pub fn equality_rows<S: Scalar, const N: usize>(
    h: &Taylor<S, N>,
    half_width: f64,
    order: usize,
    out: &mut Vec<S>,
) {
    let mut w = 1.0;
    for k in 0..=order.min(N - 1) {
        out.push(h.c[k] * w);
        w *= half_width;
    }
}

/// Gauss-Legendre nodes and weights on [−1, 1], 6 points (exact to degree 11).
pub const GAUSS_LEGENDRE: [(f64, f64); 6] = [
    (-0.932_469_514_203_152, 0.171_324_492_379_170_3),
    (-0.661_209_386_466_264_5, 0.360_761_573_048_138_6),
    (-0.238_619_186_083_196_9, 0.467_913_934_572_691_1),
    (0.238_619_186_083_196_9, 0.467_913_934_572_691_1),
    (0.661_209_386_466_264_5, 0.360_761_573_048_138_6),
    (0.932_469_514_203_152, 0.171_324_492_379_170_3),
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bernstein_coefficients_bound_the_polynomial_and_match_its_ends() {
        let order = 6;
        let bern = bernstein_matrix(order);
        let c = [0.3, -1.2, 0.5, 2.0, -0.7, 0.1, 0.4];
        let p = |u: f64| {
            c.iter()
                .enumerate()
                .map(|(k, ck)| ck * u.powi(k as i32))
                .sum::<f64>()
        };
        let g = Taylor::<f64, 8>::from_coeffs([c[0], c[1], c[2], c[3], c[4], c[5], c[6], 0.0]);
        let mut rows = Vec::new();
        bernstein_rows(&g, 1.0, order, &bern, &mut rows);
        let max = (0..=2000)
            .map(|i| p(-1.0 + i as f64 / 1000.0))
            .fold(f64::MIN, f64::max);
        let bmax = rows.iter().cloned().fold(f64::MIN, f64::max);
        assert!(bmax >= max - 1e-12, "{bmax} < {max}");
        assert!((rows[0] - p(-1.0)).abs() < 1e-12);
        assert!((rows[order] - p(1.0)).abs() < 1e-12);
    }

    #[test]
    fn the_largest_remainder_row_is_the_remainder_estimate() {
        let order = 3;
        let half = 0.5;
        let mut c = [0.0; 8];
        c[4] = -0.8; // ĉ₄ = −0.8 · 0.5⁴
        c[5] = 0.6; // ĉ₅ = 0.6 · 0.5⁵
        let g = Taylor::<f64, 8>::from_coeffs(c);
        let mut rows = Vec::new();
        remainder_rows(&g, half, order, &mut rows);
        assert_eq!(rows.len(), REMAINDER_ROWS);
        let expect = std::f64::consts::SQRT_2 * (0.8 * half.powi(4) + 2.0 * 0.6 * half.powi(5));
        let max = rows.iter().cloned().fold(f64::MIN, f64::max);
        assert!((max - expect).abs() < 1e-15, "{max} against {expect}");
        // At least the smooth norm the rows had until session 8, √2 ‖(ĉ₄, 2ĉ₅)‖.
        let norm = (2.0 * ((0.8 * half.powi(4)).powi(2) + (1.2 * half.powi(5)).powi(2))).sqrt();
        assert!(max >= norm, "{max} below {norm}");
        // Each sign pair is smooth: the rows are linear in the coefficients.
        assert!((rows[0] + rows[3]).abs() < 1e-15 && (rows[1] + rows[2]).abs() < 1e-15);
    }

    #[test]
    fn gauss_legendre_integrates_degree_eleven() {
        let f = |x: f64| x.powi(10) + 3.0 * x.powi(11) - x.powi(2);
        let q: f64 = GAUSS_LEGENDRE.iter().map(|(x, w)| w * f(*x)).sum();
        assert!((q - (2.0 / 11.0 - 2.0 / 3.0)).abs() < 1e-13);
    }
}
