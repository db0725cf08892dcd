//! Clamped uniform B-splines on a phase's normalised time `s ∈ [0, 1]`, with knot spans
//! exactly the phase's intervals.
//!
//! Interior knots have multiplicity `r = d − continuity`, so the spline is
//! `C^continuity` across intervals and every interval adds `r` control points of freedom
//! (with `r = 1`, the classic maximally smooth spline). On interval `i` the spline is one
//! polynomial of degree `d` in `s`, set by the `d + 1` control points starting at
//! [`BSpline::first_control`]`(i) = i·r`. Everything the problem needs is the map from those control
//! points to the polynomial's Taylor coefficients at a point (`taylor_matrix`), so the
//! same code serves interval centres, grid points, quadrature nodes and phase ends.

#[derive(Debug, Clone, PartialEq)]
pub struct BSpline {
    pub degree: usize,
    pub intervals: usize,
    /// Multiplicity of the interior knots.
    pub multiplicity: usize,
    /// Clamped knot vector: `degree + 1` zeros, the interior knots `i/m`, `degree + 1` ones.
    pub knots: Vec<f64>,
}

impl BSpline {
    /// A spline of `degree` on `intervals` equal spans, `C^continuity` at their joins.
    pub fn new(degree: usize, intervals: usize, continuity: usize) -> Self {
        assert!(degree >= 1 && intervals >= 1 && continuity < degree);
        let multiplicity = degree - continuity;
        let mut knots = vec![0.0; degree + 1];
        for i in 1..intervals {
            knots.extend(std::iter::repeat_n(
                i as f64 / intervals as f64,
                multiplicity,
            ));
        }
        knots.extend(std::iter::repeat_n(1.0, degree + 1));
        BSpline {
            degree,
            intervals,
            multiplicity,
            knots,
        }
    }

    pub fn n_control(&self) -> usize {
        self.degree + 1 + (self.intervals - 1) * self.multiplicity
    }

    /// The first of the `degree + 1` control points that shape interval `i`.
    pub fn first_control(&self, i: usize) -> usize {
        i * self.multiplicity
    }

    /// The interval holding `s` (the last one for `s = 1`).
    pub fn interval_of(&self, s: f64) -> usize {
        ((s * self.intervals as f64).floor() as isize).clamp(0, self.intervals as isize - 1)
            as usize
    }

    /// Interval `i` as `[s₀, s₁]`.
    pub fn interval_bounds(&self, i: usize) -> (f64, f64) {
        let m = self.intervals as f64;
        (i as f64 / m, (i + 1) as f64 / m)
    }

    /// `T[c][k]`: the `k`-th Taylor coefficient at `s` (in powers of `s − s₀`) of the
    /// basis function of local control point `c` (global `first_control(interval) + c`), on the
    /// polynomial piece of `interval`. `(degree + 1)²` entries, row-major by `c`.
    pub fn taylor_matrix(&self, interval: usize, s: f64) -> Vec<f64> {
        let p = self.degree;
        // knots[span] <= s < knots[span + 1] on this piece: the last copy of its left knot.
        let span = p + interval * self.multiplicity;
        let ders = basis_derivatives(&self.knots, span, s, p, p);
        let mut t = vec![0.0; (p + 1) * (p + 1)];
        let mut fact = 1.0;
        for k in 0..=p {
            if k > 0 {
                fact *= k as f64;
            }
            for c in 0..=p {
                t[c * (p + 1) + k] = ders[k][c] / fact;
            }
        }
        t
    }

    /// Control points of the first derivative (in `s`) as combinations of the
    /// spline's: `Q_i = d (P_{i+1} − P_i) / (U_{i+d+1} − U_{i+1})`. The derivative lies
    /// in the convex hull of the `Q_i`, which gives sound linear bounds on it.
    pub fn derivative_weights(&self) -> Vec<(usize, f64)> {
        let p = self.degree as f64;
        (0..self.n_control() - 1)
            .map(|i| {
                let du = self.knots[i + self.degree + 1] - self.knots[i + 1];
                (i, if du > 0.0 { p / du } else { 0.0 })
            })
            .collect()
    }
}

/// Values and derivatives up to `n` of the `p + 1` non-zero basis functions on `span`
/// at `u` (Piegl & Tiller, The NURBS Book, algorithm A2.3).
fn basis_derivatives(u_knots: &[f64], span: usize, u: f64, p: usize, n: usize) -> Vec<Vec<f64>> {
    let mut ndu = vec![vec![0.0; p + 1]; p + 1];
    let mut left = vec![0.0; p + 1];
    let mut right = vec![0.0; p + 1];
    ndu[0][0] = 1.0;
    for j in 1..=p {
        left[j] = u - u_knots[span + 1 - j];
        right[j] = u_knots[span + j] - u;
        let mut saved = 0.0;
        for r in 0..j {
            ndu[j][r] = right[r + 1] + left[j - r];
            let temp = ndu[r][j - 1] / ndu[j][r];
            ndu[r][j] = saved + right[r + 1] * temp;
            saved = left[j - r] * temp;
        }
        ndu[j][j] = saved;
    }
    let mut ders = vec![vec![0.0; p + 1]; n + 1];
    for j in 0..=p {
        ders[0][j] = ndu[j][p];
    }
    let mut a = vec![vec![0.0; p + 1]; 2];
    for r in 0..=p {
        let (mut s1, mut s2) = (0usize, 1usize);
        a[0][0] = 1.0;
        for k in 1..=n {
            let mut d = 0.0;
            let rk = r as isize - k as isize;
            let pk = p - k;
            if r >= k {
                a[s2][0] = a[s1][0] / ndu[pk + 1][rk as usize];
                d = a[s2][0] * ndu[rk as usize][pk];
            }
            let j1 = if rk >= -1 { 1 } else { (-rk) as usize };
            let j2 = if (r as isize - 1) <= pk as isize {
                k - 1
            } else {
                p - r
            };
            for j in j1..=j2 {
                let idx = (rk + j as isize) as usize;
                a[s2][j] = (a[s1][j] - a[s1][j - 1]) / ndu[pk + 1][idx];
                d += a[s2][j] * ndu[idx][pk];
            }
            if r <= pk {
                a[s2][k] = -a[s1][k - 1] / ndu[pk + 1][r];
                d += a[s2][k] * ndu[r][pk];
            }
            ders[k][r] = d;
            std::mem::swap(&mut s1, &mut s2);
        }
    }
    let mut f = p as f64;
    for k in 1..=n {
        for j in 0..=p {
            ders[k][j] *= f;
        }
        f *= (p - k) as f64;
    }
    ders
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Direct Cox–de Boor evaluation of basis function `i` of degree `p`.
    fn basis(knots: &[f64], i: usize, p: usize, u: f64) -> f64 {
        if p == 0 {
            let last = knots[i + 1] == 1.0 && u == 1.0 && knots[i] < 1.0;
            return if (knots[i] <= u && u < knots[i + 1]) || last {
                1.0
            } else {
                0.0
            };
        }
        let mut v = 0.0;
        let d1 = knots[i + p] - knots[i];
        if d1 > 0.0 {
            v += (u - knots[i]) / d1 * basis(knots, i, p - 1, u);
        }
        let d2 = knots[i + p + 1] - knots[i + 1];
        if d2 > 0.0 {
            v += (knots[i + p + 1] - u) / d2 * basis(knots, i + 1, p - 1, u);
        }
        v
    }

    #[test]
    fn taylor_matrix_reproduces_cox_de_boor() {
        for (deg, m, cont) in [
            (3, 4, 2),
            (4, 3, 3),
            (5, 1, 2),
            (2, 6, 1),
            (5, 4, 2),
            (4, 3, 1),
        ] {
            let b = BSpline::new(deg, m, cont);
            assert_eq!(b.knots.len(), b.n_control() + deg + 1);
            for i in 0..m {
                let (s0, s1) = b.interval_bounds(i);
                let c = 0.5 * (s0 + s1);
                let t = b.taylor_matrix(i, c);
                for frac in [0.0, 0.3, 0.99] {
                    let s = s0 + frac * (s1 - s0);
                    for local in 0..=deg {
                        let poly: f64 = (0..=deg)
                            .map(|k| t[local * (deg + 1) + k] * (s - c).powi(k as i32))
                            .sum();
                        let direct = basis(&b.knots, b.first_control(i) + local, deg, s);
                        assert!(
                            (poly - direct).abs() < 1e-12,
                            "deg {deg} m {m} i {i} c {local}: {poly} vs {direct}"
                        );
                    }
                }
                // Partition of unity: the constant terms sum to one.
                let sum: f64 = (0..=deg).map(|l| t[l * (deg + 1)]).sum();
                assert!((sum - 1.0).abs() < 1e-12);
            }
        }
    }
}
