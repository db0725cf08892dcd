//! Partitioned damped BFGS: one small dense quasi-Newton matrix per block of variables,
//! each learning the curvature of its block's share of the Lagrangian (Griewank & Toint's
//! partitioned updates; Powell's damping keeps every block positive definite).

/// A step teaches curvature only when `sᵀy` exceeds this fraction of `|s||y|`: below it
/// the curvature along s is round-off against the gradient change.
const MIN_CURVATURE: f64 = 1e-8;

#[derive(Debug, Clone)]
pub struct BlockBfgs {
    pub vars: Vec<usize>,
    /// Row-major `vars.len()²`.
    pub b: Vec<f64>,
    /// The computed matrix `b` was made from, before clipping (for the Newton step on
    /// the active set, see `eqp`, and tracing).
    pub raw: Option<Vec<f64>>,
    /// Rows whose `½ σᵣ (aᵣ·d + cᵣ)²` is inside `b` (see `augment`), with their σᵣ.
    pub augmented: Vec<(usize, f64)>,
    /// Whether the model is `raw` whole rather than `b`: set for all computed blocks at
    /// once, when their sum is made definite as a whole (see `convexity`).
    pub whole: bool,
    initialised: bool,
}

impl BlockBfgs {
    pub fn new(vars: Vec<usize>, initial: f64) -> Self {
        let n = vars.len();
        let mut b = vec![0.0; n * n];
        for i in 0..n {
            b[i * n + i] = initial;
        }
        BlockBfgs {
            vars,
            b,
            raw: None,
            augmented: Vec::new(),
            whole: false,
            initialised: false,
        }
    }

    /// Replaces the learned matrix by the positive semidefinite part of a computed one
    /// (row-major, symmetric): its eigenvalues clipped at zero. A matrix with a non-finite
    /// entry is ignored. The region bounds the step along the directions of negative
    /// curvature this drops.
    pub fn set_semidefinite_part(&mut self, h: &[f64]) {
        let n = self.vars.len();
        assert_eq!(h.len(), n * n);
        if n == 0 || h.iter().any(|v| !v.is_finite()) {
            return;
        }
        let eig = nalgebra::SymmetricEigen::new(nalgebra::DMatrix::from_row_slice(n, n, h));
        let clipped =
            nalgebra::DVector::from_iterator(n, eig.eigenvalues.iter().map(|&l| l.max(0.0)));
        let v = &eig.eigenvectors;
        let b = v * nalgebra::DMatrix::from_diagonal(&clipped) * v.transpose();
        for i in 0..n {
            for j in 0..n {
                self.b[i * n + j] = 0.5 * (b[(i, j)] + b[(j, i)]);
            }
        }
        self.raw = Some(h.to_vec());
        self.whole = false;
        self.initialised = true;
    }

    /// The model's own matrix (row-major over `vars`): `raw` when kept whole, else `b`.
    pub fn model(&self) -> &[f64] {
        match &self.raw {
            Some(raw) if self.whole => raw,
            _ => &self.b,
        }
    }

    /// Takes a computed block over new `vars` (the locals, then columns its augmented
    /// rows touch): its semidefinite part.
    pub fn set_augmented(&mut self, a: super::augment::Augmented) {
        let n = a.vars.len();
        self.vars = a.vars;
        self.b = vec![0.0; n * n];
        self.augmented = a.rows;
        self.set_semidefinite_part(&a.matrix);
    }

    /// `sᵀBs` and, when the block was computed, `sᵀHs` with the unclipped matrix, for
    /// a step `s` over the whole variable vector.
    pub fn curvature_along(&self, d: &[f64]) -> (f64, Option<f64>) {
        let n = self.vars.len();
        let form = |m: &[f64]| {
            let mut q = 0.0;
            for i in 0..n {
                for j in 0..n {
                    q += d[self.vars[i]] * m[i * n + j] * d[self.vars[j]];
                }
            }
            q
        };
        (form(self.model()), self.raw.as_deref().map(form))
    }

    /// The update for the block's step `s` and gradient change `y` (both over `vars`).
    pub fn update(&mut self, s: &[f64], y: &[f64]) {
        // A learned matrix is its own model.
        self.whole = false;
        let n = self.vars.len();
        let ss: f64 = s.iter().map(|v| v * v).sum();
        if ss < 1e-20 {
            return;
        }
        let mut bs = vec![0.0; n];
        for i in 0..n {
            bs[i] = (0..n).map(|j| self.b[i * n + j] * s[j]).sum();
        }
        let sy: f64 = s.iter().zip(y).map(|(a, b)| a * b).sum();
        if !self.initialised {
            // Scale the initial matrix to the curvature seen along the first step, sᵀy/sᵀs
            // (a Rayleigh quotient of the true curvature). The usual yᵀy/sᵀy is at least
            // that and estimates the largest eigenvalue instead: on walk with epigraph
            // variables its stiff blocks made every step predict ~2/3 of what it achieved
            // (ρ ≈ 1.5 at a region of 8) and the cost fell 1 % per iteration.
            let yy: f64 = y.iter().map(|v| v * v).sum();
            // The same curvature test as the update's: at 1e-12 the balance fixture's
            // first step with epigraph variables (session 8) had sᵀy = 5.7e-15 against
            // |s||y| = 2.4e-3, and γ = 4.5e10 froze a knee control point for good.
            if sy > MIN_CURVATURE * ss.sqrt() * yy.sqrt() {
                let gamma = sy / ss;
                for i in 0..n {
                    for j in 0..n {
                        self.b[i * n + j] = if i == j { gamma } else { 0.0 };
                    }
                }
                for i in 0..n {
                    bs[i] = gamma * s[i];
                }
                self.initialised = true;
            }
        }
        let sbs: f64 = s.iter().zip(&bs).map(|(a, b)| a * b).sum();
        if sbs <= 0.0 {
            return;
        }
        // Powell damping: r = θ y + (1 − θ) B s with sᵀr ≥ 0.2 sᵀBs.
        let theta = if sy >= 0.2 * sbs {
            1.0
        } else {
            0.8 * sbs / (sbs - sy)
        };
        let r: Vec<f64> = (0..n)
            .map(|i| theta * y[i] + (1.0 - theta) * bs[i])
            .collect();
        let sr: f64 = s.iter().zip(&r).map(|(a, b)| a * b).sum();
        let rr: f64 = r.iter().map(|v| v * v).sum();
        if sr <= MIN_CURVATURE * (ss * rr).sqrt() {
            return;
        }
        let old = self.b.clone();
        for i in 0..n {
            for j in 0..n {
                self.b[i * n + j] += r[i] * r[j] / sr - bs[i] * bs[j] / sbs;
            }
        }
        // Damping keeps the block positive definite only in exact arithmetic: on walk a
        // block whose entries had grown to 1e11 turned indefinite (a diagonal of
        // −2.3e12), and from then on every QP's P was, so Clarabel failed on most of
        // them and finally on every region size. An update that loses definiteness is
        // refused.
        if !positive_definite(&self.b, n) {
            self.b = old;
        }
    }
}

/// Whether the symmetric `n × n` row-major `a` has a Cholesky factor whose pivots are
/// all above 1e-14 of its largest diagonal entry.
fn positive_definite(a: &[f64], n: usize) -> bool {
    let dmax = (0..n).map(|i| a[i * n + i]).fold(0.0f64, f64::max);
    if dmax.is_nan() || dmax <= 0.0 || dmax.is_infinite() {
        return false;
    }
    let mut l = vec![0.0; n * n];
    for j in 0..n {
        let mut d = a[j * n + j];
        for k in 0..j {
            d -= l[j * n + k] * l[j * n + k];
        }
        if d.is_nan() || d <= 1e-14 * dmax {
            return false;
        }
        let d = d.sqrt();
        l[j * n + j] = d;
        for i in j + 1..n {
            let mut v = a[i * n + j];
            for k in 0..j {
                v -= l[i * n + k] * l[j * n + k];
            }
            l[i * n + j] = v / d;
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn definiteness_is_judged_by_cholesky() {
        assert!(positive_definite(&[2.0, 1.0, 1.0, 2.0], 2));
        assert!(!positive_definite(&[1.0, 2.0, 2.0, 1.0], 2));
        assert!(!positive_definite(&[1.0, 0.0, 0.0, -1e-3], 2));
        assert!(!positive_definite(&[f64::NAN, 0.0, 0.0, 1.0], 2));
    }

    #[test]
    fn a_first_step_without_curvature_does_not_scale_the_block() {
        // y nearly orthogonal to s (sᵀy = 1e-10 |s||y|): round-off, not curvature, so it
        // must not set the block's scale.
        let mut b = BlockBfgs::new(vec![0, 1], 1e-3);
        b.update(&[1.0, 0.0], &[1e-10, 1.0]);
        // Powell's damping still updates it, with r = 0.8 y + 0.2 B₀s and sᵀr = 0.2 sᵀB₀s
        // = 2e-4: nothing above |r|² / sᵀr ≈ 3.2e3 (the scaling took it to 1e10).
        let bound = 0.8f64.powi(2) / (0.2 * 1e-3) + 1.0;
        assert!(b.b.iter().all(|v| v.abs() <= bound), "{:?}", b.b);
        // A step with curvature then scales it.
        b.update(&[1.0, 0.0], &[2.0, 0.0]);
        assert!((b.b[0] - 2.0).abs() < 1e-12, "{:?}", b.b);
    }

    #[test]
    fn updates_at_wildly_different_scales_leave_the_block_definite() {
        // Steps along one direction with curvature 1e12, along the other 1e-3, and
        // nearly parallel steps in between: the round-off regime of walk's blocks.
        let mut b = BlockBfgs::new(vec![0, 1], 1e-3);
        let h = [1e12, 0.0, 0.0, 1e-3];
        for k in 0..200 {
            let a = (k as f64 * 0.37).sin();
            let s = [1e-6 * a, 1.0 + 1e-9 * a];
            let y = [h[0] * s[0] + h[1] * s[1], h[2] * s[0] + h[3] * s[1]];
            b.update(&s, &y);
            assert!(positive_definite(&b.b, 2), "after update {k}: {:?}", b.b);
        }
    }

    #[test]
    fn the_semidefinite_part_clips_negative_curvature_only() {
        // Eigenvalues 3 and -1 along (1, 1)/√2 and (1, -1)/√2.
        let mut b = BlockBfgs::new(vec![4, 7], 1e-3);
        b.set_semidefinite_part(&[1.0, 2.0, 2.0, 1.0]);
        for (got, want) in b.b.iter().zip([1.5, 1.5, 1.5, 1.5]) {
            assert!((got - want).abs() < 1e-12, "{:?}", b.b);
        }
        // A positive definite matrix is kept; a non-finite one ignored.
        b.set_semidefinite_part(&[2.0, 0.5, 0.5, 1.0]);
        assert!(b
            .b
            .iter()
            .zip([2.0, 0.5, 0.5, 1.0])
            .all(|(g, w)| (g - w).abs() < 1e-12));
        b.set_semidefinite_part(&[f64::NAN, 0.0, 0.0, 1.0]);
        assert!(b
            .b
            .iter()
            .zip([2.0, 0.5, 0.5, 1.0])
            .all(|(g, w)| (g - w).abs() < 1e-12));
    }
}
