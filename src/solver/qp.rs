//! The convex subproblem, assembled in sparse form and solved by Clarabel.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use std::time::Instant;

/// One matrix entry: (row, column, value).
type Entry = (usize, usize, f64);

/// `min ½ xᵀPx + qᵀx` s.t. equality rows `A_eq x = b_eq`, inequality rows `A_in x ≤ b_in`.
#[derive(Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct Qp {
    pub n: usize,
    /// Upper-triangular entries of P (i ≤ j); repeated entries add up.
    pub p: Vec<(usize, usize, f64)>,
    pub q: Vec<f64>,
    pub eq: Vec<(usize, usize, f64)>,
    pub b_eq: Vec<f64>,
    pub ineq: Vec<(usize, usize, f64)>,
    pub b_in: Vec<f64>,
    /// What each equality row, inequality row and variable is, for studying a dumped QP
    /// offline; filled only when a dump is asked for (see [`Qp::dump`] and
    /// [`dumping`]).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub eq_labels: Vec<String>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub in_labels: Vec<String>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub var_labels: Vec<String>,
}

/// Whether QPs are being dumped (`MULTICONTACT_QP_DUMP` or `MULTICONTACT_QP_DUMP_ALL`),
/// so that their builder labels rows and variables.
pub fn dumping() -> bool {
    std::env::var_os("MULTICONTACT_QP_DUMP").is_some()
        || std::env::var_os("MULTICONTACT_QP_DUMP_ALL").is_some()
}

pub struct QpSolution {
    pub x: Vec<f64>,
    /// Multipliers: equality rows, then inequality rows (≥ 0).
    pub z_eq: Vec<f64>,
    pub z_in: Vec<f64>,
    pub status: SolverStatus,
    /// Interior-point iterations (every attempt's when a retry was needed).
    pub iterations: u32,
    /// The first attempt's status when a retry was needed.
    pub first_status: Option<SolverStatus>,
    /// Retries made: 0, 1 or 2 (see [`Rung`]).
    pub retries: u32,
    /// The settings of the attempt whose result this is.
    pub rung: Rung,
    /// The tolerance the result meets by Clarabel's own test (see [`attained`]): below
    /// the asked one when `Solved`, above it when `AlmostSolved`.
    pub attained: f64,
}

/// The tolerance of [`Qp::solve`]: the SQP reads its convergence off these multipliers.
pub const TIGHT_TOL: f64 = 1e-10;

impl Qp {
    /// Solved to [`TIGHT_TOL`].
    pub fn solve(&self) -> QpSolution {
        self.solve_to(TIGHT_TOL)
    }

    /// Solved to Clarabel's gap and feasibility tolerances `tol` (see [`settings_at`]);
    /// when that fails, again with [`regularised_settings`], then [`robust_settings`].
    pub fn solve_to(&self, tol: f64) -> QpSolution {
        self.solve_by(tol, None)
    }

    /// As [`Qp::solve_to`], cut short at `deadline` (status `MaxTime`, no retry): one
    /// of cartwheel's first QPs takes 3-11 s, so a budget checked only between QPs was
    /// overrun severalfold.
    pub fn solve_by(&self, tol: f64, deadline: Option<Instant>) -> QpSolution {
        self.solve_from(tol, deadline, Rung::Tight)
    }

    /// As [`Qp::solve_by`], the first attempt at the settings `first` (see [`Rung`]).
    pub fn solve_from(&self, tol: f64, deadline: Option<Instant>, first: Rung) -> QpSolution {
        let n = self.n;
        let m_eq = self.b_eq.len();
        let (p, a, b, cones) = self.clarabel_data();
        let attempt = |rung: Rung| {
            let mut s = rung.settings(tol);
            if let Some(d) = deadline {
                s.time_limit = d.saturating_duration_since(Instant::now()).as_secs_f64();
            }
            let mut sol = solve_with(&p, &self.q, &a, &b, &cones, s, m_eq, n);
            sol.rung = rung;
            sol
        };
        let mut sol = attempt(first);
        let mut iterations = sol.iterations;
        let first_status = sol.status;
        let mut retries = 0;
        for &rung in first.retries() {
            if ok(sol.status) || sol.status == SolverStatus::MaxTime {
                break;
            }
            sol = attempt(rung);
            iterations += sol.iterations;
            retries += 1;
        }
        // For studying the QPs offline (`examples/qp_settings.rs`): `_both` when every
        // attempt failed.
        let what = match (retries, ok(sol.status)) {
            (0, true) => Some(("MULTICONTACT_QP_DUMP_ALL", "solved")),
            (0, false) => None,
            (_, true) if sol.rung == Rung::Robust => Some(("MULTICONTACT_QP_DUMP", "retried")),
            (_, true) => Some(("MULTICONTACT_QP_DUMP", "regularised")),
            (_, false) => Some(("MULTICONTACT_QP_DUMP", "both")),
        };
        if let Some((var, what)) = what {
            self.dump(var, what);
        }
        sol.iterations = iterations;
        if retries > 0 {
            sol.first_status = Some(first_status);
        }
        sol.retries = retries;
        sol
    }
}

/// The settings a QP is solved at, in the order they are tried: [`settings_at`] the
/// asked tolerance, then [`regularised_settings`], then [`robust_settings`]. Started at
/// `Regularised` (because the last QP needed it), the tight settings are tried second.
///
/// With the computed curvature most step QPs fail at the tight settings and solve at
/// the regularised ones: on cartwheel_near (session 41) 287 of 545 cold step QPs and
/// 379 of 608 warm ones ended in `NumericalError` first, each after 9-37 interior-point
/// iterations (0.26-1.1 s on dumped ones, against 0.9-1.4 s for the solve that
/// followed), while on those where the tight settings solve the regularised ones solve
/// in as many iterations to the same tolerance.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Rung {
    #[default]
    Tight,
    Regularised,
    Robust,
}

impl Rung {
    pub fn settings(self, tol: f64) -> DefaultSettings<f64> {
        match self {
            Rung::Tight => settings_at(tol),
            Rung::Regularised => regularised_settings(tol),
            Rung::Robust => robust_settings(),
        }
    }

    /// The settings tried after this first one failed, in order.
    fn retries(self) -> &'static [Rung] {
        match self {
            Rung::Tight => &[Rung::Regularised, Rung::Robust],
            Rung::Regularised => &[Rung::Tight, Rung::Robust],
            Rung::Robust => &[],
        }
    }

    /// Where the next QP of a sequence starts, after one that ended `sol`: at the
    /// settings that solved it (the robust retry's loose tolerances never first), else
    /// where this one started.
    pub fn next(self, sol: &QpSolution) -> Rung {
        match (ok(sol.status), sol.rung) {
            (true, Rung::Robust) => Rung::Regularised,
            (true, r) => r,
            (false, _) => self,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Rung::Tight => "tight",
            Rung::Regularised => "regularised",
            Rung::Robust => "robust",
        }
    }
}

/// P, A, b and the cones, as Clarabel takes them.
pub type ClarabelData = (
    CscMatrix<f64>,
    CscMatrix<f64>,
    Vec<f64>,
    Vec<SupportedConeT<f64>>,
);

impl Qp {
    /// The QP in Clarabel's form: P (upper triangle), A (equality rows, then inequality
    /// rows), b, and the cones (zero, then nonnegative).
    pub fn clarabel_data(
        &self,
    ) -> (
        CscMatrix<f64>,
        CscMatrix<f64>,
        Vec<f64>,
        Vec<SupportedConeT<f64>>,
    ) {
        let n = self.n;
        let m_eq = self.b_eq.len();
        let m_in = self.b_in.len();
        let triplets = |parts: &[(&[Entry], usize)]| {
            let (mut i, mut j, mut v) = (Vec::new(), Vec::new(), Vec::new());
            for &(entries, offset) in parts {
                for &(r, c, x) in entries {
                    i.push(r + offset);
                    j.push(c);
                    v.push(x);
                }
            }
            (i, j, v)
        };
        debug_assert!(
            self.p.iter().all(|e| e.0 <= e.1),
            "P must be upper triangular"
        );
        let (pi, pj, pv) = triplets(&[(&self.p, 0)]);
        let p = super::csc::from_triplets(n, n, &pi, &pj, &pv);
        let (ai, aj, av) = triplets(&[(&self.eq, 0), (&self.ineq, m_eq)]);
        let a = super::csc::from_triplets(m_eq + m_in, n, &ai, &aj, &av);
        let mut b = self.b_eq.clone();
        b.extend_from_slice(&self.b_in);
        let mut cones = Vec::new();
        if m_eq > 0 {
            cones.push(SupportedConeT::ZeroConeT(m_eq));
        }
        if m_in > 0 {
            cones.push(SupportedConeT::NonnegativeConeT(m_in));
        }
        (p, a, b, cones)
    }
}

/// The first solve's settings: tighter than the defaults, because the SQP reads its
/// convergence off these multipliers. Until session 7 about half of walk's QPs from its
/// 75th iteration on ended in a numerical error here and were solved again with
/// [`robust_settings`]: an indefinite quasi-Newton block (see `bfgs`), not the settings.
/// The retry's 1e-7 here instead made the multipliers too inaccurate for the
/// stationarity test (the balance fixture stalled at 1.3e-3).
pub fn tight_settings() -> DefaultSettings<f64> {
    settings_at(TIGHT_TOL)
}

/// The first solve's settings at gap and feasibility tolerance `tol` (its KKT-ratio
/// tolerance 100 × `tol`, at most Clarabel's default 1e-6). On walk's first QP the
/// tolerance is most of the cost: 56 interior-point iterations at 1e-10, 36 at 1e-6,
/// and 92 against 40 on its second, whose last 50 only took the gap from 1e-6 to 1e-10
/// (`examples/qp_settings.rs`).
pub fn settings_at(tol: f64) -> DefaultSettings<f64> {
    DefaultSettings::<f64> {
        verbose: false,
        max_iter: 200,
        tol_gap_abs: tol,
        tol_gap_rel: tol,
        tol_feas: tol,
        tol_ktratio: (100.0 * tol).min(1e-6),
        ..Default::default()
    }
}

/// The first retry's settings: the first solve's tolerances at five times Clarabel's
/// static regularisation. With the computed curvature (P's eigenvalues from 1e-8 to
/// 2e8 on walk) nearly every first solve failed in its first factorisation; at 5e-8
/// those of walk case 1 solve at the tight tolerances, in fewer iterations than the
/// robust retry (41 against 57) and closer to the optimum (the robust retry's 1e-7
/// moves one's objective by 1 %; `examples/qp_settings.rs`, README, session 24).
pub fn regularised_settings(tol: f64) -> DefaultSettings<f64> {
    DefaultSettings::<f64> {
        static_regularization_constant: 5e-8,
        ..settings_at(tol)
    }
}

/// The last retry's settings: a solve that failed at the tight tolerances (nearly dependent
/// rows, BFGS blocks spanning many decades) usually succeeds at Clarabel's default
/// tolerances with a stronger static regularisation.
pub fn robust_settings() -> DefaultSettings<f64> {
    DefaultSettings::<f64> {
        verbose: false,
        max_iter: 400,
        static_regularization_constant: 1e-7,
        iterative_refinement_max_iter: 20,
        ..Default::default()
    }
}

impl Qp {
    /// Writes this QP as `DIR/qp_K_{what}.json` when the environment variable `var`
    /// names a directory DIR (K counts the dumps of this process).
    fn dump(&self, var: &str, what: &str) {
        let Some(dir) = std::env::var_os(var) else {
            return;
        };
        static COUNT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let k = COUNT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let path = std::path::Path::new(&dir).join(format!("qp_{k}_{what}.json"));
        if let Ok(f) = std::fs::File::create(path) {
            let _ = serde_json::to_writer(std::io::BufWriter::new(f), self);
        }
    }
}

fn ok(s: SolverStatus) -> bool {
    matches!(s, SolverStatus::Solved | SolverStatus::AlmostSolved)
}

#[allow(clippy::too_many_arguments)]
fn solve_with(
    p: &CscMatrix<f64>,
    q: &[f64],
    a: &CscMatrix<f64>,
    b: &[f64],
    cones: &[SupportedConeT<f64>],
    settings: DefaultSettings<f64>,
    m_eq: usize,
    n: usize,
) -> QpSolution {
    let mut solver = match DefaultSolver::new(p, q, a, b, cones, settings) {
        Ok(s) => s,
        Err(_) => {
            return QpSolution {
                x: vec![0.0; n],
                z_eq: vec![0.0; m_eq],
                z_in: vec![0.0; b.len() - m_eq],
                status: SolverStatus::NumericalError,
                iterations: 0,
                first_status: None,
                retries: 0,
                rung: Rung::Tight,
                attained: f64::INFINITY,
            };
        }
    };
    solver.solve();
    let sol = &solver.solution;
    QpSolution {
        x: sol.x.clone(),
        z_eq: sol.z[..m_eq].to_vec(),
        z_in: sol.z[m_eq..].to_vec(),
        status: sol.status,
        iterations: sol.iterations,
        first_status: None,
        retries: 0,
        rung: Rung::Tight,
        attained: attained(&solver.info),
    }
}

/// The smallest tolerance a result meets by Clarabel's test for `Solved` (the gap,
/// absolute or relative, and both residuals within it; the KKT ratio aside).
pub fn attained(info: &clarabel::solver::DefaultInfo<f64>) -> f64 {
    info.gap_abs
        .min(info.gap_rel)
        .max(info.res_primal)
        .max(info.res_dual)
}
