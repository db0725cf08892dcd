//! Partitioned damped BFGS: one small dense quasi-Newton matrix per block of variables,
//! each learning the curvature of its block's share of the Lagrangian (Griewank & Toint's
//! partitioned updates; Powell's damping keeps every block positive definite).

#[derive(Debug, Clone)]
pub struct BlockBfgs {
    pub vars: Vec<usize>,
    /// Row-major `vars.len()²`.
    pub b: Vec<f64>,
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
            initialised: false,
        }
    }

    /// The update for the block's step `s` and gradient change `y` (both over `vars`).
    pub fn update(&mut self, s: &[f64], y: &[f64]) {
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
            // Scale the initial matrix to the curvature seen along the first step.
            let yy: f64 = y.iter().map(|v| v * v).sum();
            if sy > 1e-12 * ss.sqrt() * yy.sqrt() && yy > 0.0 {
                let gamma = yy / sy;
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
        if sr <= 1e-16 {
            return;
        }
        for i in 0..n {
            for j in 0..n {
                self.b[i * n + j] += r[i] * r[j] / sr - bs[i] * bs[j] / sbs;
            }
        }
    }
}
