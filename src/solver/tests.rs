//! The solver on small NLPs with known answers.

use super::*;

/// Hock-Schittkowski problem 71.
struct Hs71 {
    lo: Vec<f64>,
    hi: Vec<f64>,
}

/// HS71's minimiser.
const HS71_OPTIMUM: [f64; 4] = [1.0, 4.742_999_64, 3.821_149_98, 1.379_408_29];

/// That the solve converged, naming where it stopped if not.
fn assert_converged(r: &SolveResult) {
    assert_eq!(
        r.status,
        Status::Converged,
        "after {} iterations at {:?}",
        r.iterations,
        r.x
    );
    // A converged point is projected onto its rows (`Settings::polish_tol`).
    assert!(
        r.violation <= Settings::default().polish_tol,
        "violation {:.3e} at a converged point",
        r.violation
    );
}

/// That the solve converged to HS71's minimiser (to 1e-5 in each coordinate).
fn assert_at_hs71_optimum(r: &SolveResult) {
    assert_converged(r);
    for (i, (x, want)) in r.x.iter().zip(HS71_OPTIMUM).enumerate() {
        assert!((x - want).abs() < 1e-5, "x[{i}] = {x} vs {want}");
    }
}

impl Hs71 {
    /// The problem's own bounds, 1 ≤ xᵢ ≤ 5.
    fn standard() -> Self {
        Hs71 {
            lo: vec![1.0; 4],
            hi: vec![5.0; 4],
        }
    }
}

impl Nlp for Hs71 {
    fn n(&self) -> usize {
        4
    }
    fn m(&self) -> usize {
        2
    }
    fn lower(&self) -> &[f64] {
        &self.lo
    }
    fn upper(&self) -> &[f64] {
        &self.hi
    }
    fn is_equality(&self, row: usize) -> bool {
        row == 1
    }
    fn has_cost_hessian(&self) -> bool {
        false
    }
    fn eval(&self, x: &[f64], _: bool) -> NlpEval {
        let f = x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2];
        let grad = vec![
            x[3] * (2.0 * x[0] + x[1] + x[2]),
            x[0] * x[3],
            x[0] * x[3] + 1.0,
            x[0] * (x[0] + x[1] + x[2]),
        ];
        // 25 − x1x2x3x4 ≤ 0;  Σx² − 40 = 0
        let g = vec![
            25.0 - x[0] * x[1] * x[2] * x[3],
            x.iter().map(|v| v * v).sum::<f64>() - 40.0,
        ];
        let p = x[0] * x[1] * x[2] * x[3];
        let mut jac = Vec::new();
        for i in 0..4 {
            jac.push((0, i, -p / x[i]));
            jac.push((1, i, 2.0 * x[i]));
        }
        NlpEval {
            f,
            grad,
            g,
            jac,
            hess: Vec::new(),
        }
    }
}

#[test]
fn hock_schittkowski_71() {
    let nlp = Hs71::standard();
    let st = Settings {
        max_iterations: 200,
        ..Default::default()
    };
    let r = solve(&nlp, &[1.0, 5.0, 5.0, 1.0], &st, |_| true);
    assert_at_hs71_optimum(&r);
    assert!((r.cost - 17.014_017_3).abs() < 1e-6, "f = {}", r.cost);
    assert!(r.iterations < 60, "{} iterations", r.iterations);
}

/// HS71 with its cost's curvature modelled (the semidefinite part of its Hessian) and
/// the whole Lagrangian's computed.
struct Hs71Computed(Hs71);

impl Nlp for Hs71Computed {
    fn n(&self) -> usize {
        4
    }
    fn m(&self) -> usize {
        2
    }
    fn lower(&self) -> &[f64] {
        &self.0.lo
    }
    fn upper(&self) -> &[f64] {
        &self.0.hi
    }
    fn is_equality(&self, row: usize) -> bool {
        row == 1
    }
    fn has_cost_hessian(&self) -> bool {
        true
    }
    fn eval(&self, x: &[f64], d: bool) -> NlpEval {
        // The QP needs a convex model: the cost Hessian's semidefinite part.
        let mut ev = self.0.eval(x, d);
        let h = Self::cost_hessian(x);
        let mut part = BlockBfgs::new((0..4).collect(), 0.0);
        part.set_semidefinite_part(&h.iter().flatten().copied().collect::<Vec<_>>());
        for i in 0..4 {
            for j in i..4 {
                ev.hess.push((i, j, part.b[i * 4 + j]));
            }
        }
        ev
    }
    fn lagrangian_hessians(&self, x: &[f64], w: &[f64]) -> Option<Vec<Vec<f64>>> {
        let mut h = Self::cost_hessian(x);
        for i in 0..4 {
            for j in 0..4 {
                // −∂²(x₁x₂x₃x₄) and 2 I.
                let prod: f64 = (0..4).filter(|&k| k != i && k != j).map(|k| x[k]).product();
                if i != j {
                    h[i][j] -= w[0] * prod;
                } else {
                    h[i][j] += 2.0 * w[1];
                }
            }
        }
        Some(vec![h.iter().flatten().copied().collect()])
    }
}

impl Hs71Computed {
    fn cost_hessian(x: &[f64]) -> [[f64; 4]; 4] {
        // f = x₁x₄(x₁ + x₂ + x₃) + x₃
        let mut h = [[0.0; 4]; 4];
        h[0][0] = 2.0 * x[3];
        h[0][1] = x[3];
        h[0][2] = x[3];
        h[0][3] = 2.0 * x[0] + x[1] + x[2];
        h[1][3] = x[0];
        h[2][3] = x[0];
        for i in 0..4 {
            for j in 0..i {
                h[i][j] = h[j][i];
            }
        }
        h
    }
}

#[test]
fn computed_curvature_solves_hock_schittkowski_71() {
    let nlp = Hs71Computed(Hs71::standard());
    let run = |window: Option<usize>| {
        let st = Settings {
            max_iterations: 200,
            curvature_window: window,
            ..Default::default()
        };
        solve(&nlp, &[1.0, 5.0, 5.0, 1.0], &st, |_| true)
    };
    let computed = run(Some(0));
    assert_at_hs71_optimum(&computed);
    // With the whole curvature known from the first step on, fewer iterations than
    // BFGS.
    let learned = run(None);
    assert_eq!(learned.status, Status::Converged);
    assert!(
        computed.iterations < learned.iterations,
        "computed {} against learned {}",
        computed.iterations,
        learned.iterations
    );
}

/// `min x² + y² − 2k xy` on `x = 1`, whose minimum is y = k: the Lagrangian's curvature
/// has the eigenvalues 2 ± 2k, and with the negative one clipped (no augmentation, no
/// Newton step) the model's curvature along y is 1 + k against the reduced 2, so each
/// step removes only 2/(1 + k) of y's error: a stall, as the clipped curvature made one
/// on the cartwheel (see `restart`).
struct StiffSaddle(f64);

impl Nlp for StiffSaddle {
    fn n(&self) -> usize {
        2
    }
    fn m(&self) -> usize {
        1
    }
    fn lower(&self) -> &[f64] {
        &[-100.0; 2]
    }
    fn upper(&self) -> &[f64] {
        &[100.0; 2]
    }
    fn is_equality(&self, _: usize) -> bool {
        true
    }
    fn has_cost_hessian(&self) -> bool {
        true
    }
    fn blocks(&self) -> Vec<(Vec<usize>, Range<usize>)> {
        vec![(vec![0, 1], 0..1)]
    }
    fn eval(&self, v: &[f64], _: bool) -> NlpEval {
        let (x, y, k) = (v[0], v[1], self.0);
        NlpEval {
            f: x * x + y * y - 2.0 * k * x * y,
            grad: vec![2.0 * x - 2.0 * k * y, 2.0 * y - 2.0 * k * x],
            g: vec![x - 1.0],
            jac: vec![(0, 0, 1.0)],
            hess: vec![],
        }
    }
    fn lagrangian_hessians(&self, _: &[f64], _: &[f64]) -> Option<Vec<Vec<f64>>> {
        let k = self.0;
        Some(vec![vec![2.0, -2.0 * k, -2.0 * k, 2.0]])
    }
}

/// A stalled solve restarts (at most `MAX_RESTARTS` times), still converges, and reads
/// as one solve: its iterations numbered and timed on across restarts, in the history
/// and in what `progress` sees. With restarts off it never restarts.
#[test]
fn a_stalled_solve_restarts_and_reads_as_one_solve() {
    let run = |restart_after: Option<usize>| {
        let st = Settings {
            max_iterations: 1000,
            curvature_window: Some(0),
            initial_radius: 50.0,
            max_radius: 100.0,
            augment_curvature: false,
            active_set_newton: false,
            restart_after,
            ..Default::default()
        };
        let mut seen = Vec::new();
        let r = solve(&StiffSaddle(30.0), &[1.0, 0.0], &st, |it| {
            seen.push((it.iteration, it.seconds));
            true
        });
        assert_converged(&r);
        assert!((r.x[1] - 30.0).abs() < 1e-3, "{:?}", r.x);
        (r, seen)
    };
    let (plain, _) = run(None);
    assert_eq!(plain.restarts, 0);
    // Each step removes 2/31 of the error: the stationarity halves only every 10
    // iterations, so with a window of 5 the solve restarts as often as it may.
    let (r, seen) = run(Some(5));
    assert_eq!(
        r.restarts, MAX_RESTARTS,
        "after {} iterations",
        r.iterations
    );
    assert_eq!(r.history.len(), r.iterations);
    assert_eq!(seen.len(), r.iterations);
    for (k, (h, s)) in r.history.iter().zip(&seen).enumerate() {
        assert_eq!(h.iteration, k, "history numbered across restarts");
        assert_eq!(s.0, k, "progress numbered across restarts");
    }
    assert!(
        seen.windows(2).all(|w| w[1].1 >= w[0].1),
        "time runs on across restarts: {seen:?}"
    );
}

/// min |A x − b|² s.t. x₀ + x₁ + x₂ = 1, x ≥ 0 (a Gauss-Newton cost, exact Hessian).
struct Cls;

impl Cls {
    const A: [[f64; 3]; 4] = [
        [1.0, 2.0, 0.0],
        [0.0, 1.0, 1.0],
        [1.0, 0.0, 3.0],
        [2.0, 1.0, 1.0],
    ];
    const B: [f64; 4] = [1.0, 2.0, 0.5, 3.0];
}

impl Nlp for Cls {
    fn n(&self) -> usize {
        3
    }
    fn m(&self) -> usize {
        1
    }
    fn lower(&self) -> &[f64] {
        &[0.0; 3]
    }
    fn upper(&self) -> &[f64] {
        &[10.0; 3]
    }
    fn is_equality(&self, _: usize) -> bool {
        true
    }
    fn has_cost_hessian(&self) -> bool {
        true
    }
    fn eval(&self, x: &[f64], _: bool) -> NlpEval {
        let r: Vec<f64> = (0..4)
            .map(|i| (0..3).map(|j| Self::A[i][j] * x[j]).sum::<f64>() - Self::B[i])
            .collect();
        let f = r.iter().map(|v| v * v).sum();
        let grad = (0..3)
            .map(|j| (0..4).map(|i| 2.0 * Self::A[i][j] * r[i]).sum())
            .collect();
        let mut hess = Vec::new();
        for a in 0..3 {
            for b in a..3 {
                hess.push((
                    a,
                    b,
                    (0..4).map(|i| 2.0 * Self::A[i][a] * Self::A[i][b]).sum(),
                ));
            }
        }
        NlpEval {
            f,
            grad,
            g: vec![x[0] + x[1] + x[2] - 1.0],
            jac: vec![(0, 0, 1.0), (0, 1, 1.0), (0, 2, 1.0)],
            hess,
        }
    }
}

#[test]
fn constrained_least_squares() {
    let r = solve(&Cls, &[0.0, 0.0, 0.0], &Settings::default(), |_| true);
    assert_converged(&r);
    // The KKT solution computed by hand elimination: x₂ = 1 − x₀ − x₁, active x ≥ 0 checked
    // by an independent dense search below.
    let f = |x: [f64; 3]| -> f64 {
        (0..4)
            .map(|i| ((0..3).map(|j| Cls::A[i][j] * x[j]).sum::<f64>() - Cls::B[i]).powi(2))
            .sum()
    };
    let mut best = (f64::MAX, [0.0; 3]);
    let k = 400;
    for a in 0..=k {
        for b in 0..=(k - a) {
            let x = [
                a as f64 / k as f64,
                b as f64 / k as f64,
                (k - a - b) as f64 / k as f64,
            ];
            let v = f(x);
            if v < best.0 {
                best = (v, x);
            }
        }
    }
    assert!(r.cost <= best.0 + 1e-9, "{} vs grid {}", r.cost, best.0);
    assert!((r.cost - best.0).abs() < 1e-3);
    assert!((r.x.iter().sum::<f64>() - 1.0).abs() < 1e-8);
    assert!(r.x.iter().all(|&v| v >= -1e-9));
}

/// [`Cls`] whose `bad`-th evaluation with derivatives hands the solver a cost Hessian
/// of NaN: every QP at that point fails, as a model gone bad does.
struct Poisoned {
    calls: std::cell::Cell<usize>,
    bad: usize,
}

impl Nlp for Poisoned {
    fn n(&self) -> usize {
        Cls.n()
    }
    fn m(&self) -> usize {
        Cls.m()
    }
    fn lower(&self) -> &[f64] {
        &[0.0; 3]
    }
    fn upper(&self) -> &[f64] {
        &[10.0; 3]
    }
    fn is_equality(&self, _: usize) -> bool {
        true
    }
    fn has_cost_hessian(&self) -> bool {
        true
    }
    fn eval(&self, x: &[f64], derivatives: bool) -> NlpEval {
        let mut ev = Cls.eval(x, derivatives);
        if derivatives {
            self.calls.set(self.calls.get() + 1);
            if self.calls.get() == self.bad {
                ev.hess.iter_mut().for_each(|h| h.2 = f64::NAN);
            }
        }
        ev
    }
}

/// Step QPs that fail again and again at one point restart the solve (a fresh
/// evaluation and model), which then converges; with restarts off the region collapses
/// and the solve fails.
#[test]
fn failing_qps_restart_the_solve() {
    let run = |restart_after: Option<usize>| {
        let nlp = Poisoned {
            calls: std::cell::Cell::new(0),
            bad: 2,
        };
        let st = Settings {
            restart_after,
            ..Default::default()
        };
        solve(&nlp, &[0.0, 0.0, 0.0], &st, |_| true)
    };
    let off = run(None);
    assert_eq!(off.status, Status::Failed, "{:?}", off.status);
    assert_eq!(off.restarts, 0);
    let on = run(Some(RESTART_AFTER));
    assert_converged(&on);
    assert_eq!(on.restarts, 1);
    let fresh = solve(&Cls, &[0.0, 0.0, 0.0], &Settings::default(), |_| true);
    assert!(
        (on.cost - fresh.cost).abs() < 1e-9,
        "{} against {}",
        on.cost,
        fresh.cost
    );
}

/// x² ≤ −1 cannot hold.
struct Impossible;

impl Nlp for Impossible {
    fn n(&self) -> usize {
        2
    }
    fn m(&self) -> usize {
        2
    }
    fn lower(&self) -> &[f64] {
        &[-10.0; 2]
    }
    fn upper(&self) -> &[f64] {
        &[10.0; 2]
    }
    fn is_equality(&self, row: usize) -> bool {
        row == 1
    }
    fn has_cost_hessian(&self) -> bool {
        true
    }
    fn eval(&self, x: &[f64], _: bool) -> NlpEval {
        NlpEval {
            f: x[0] * x[0] + x[1] * x[1],
            grad: vec![2.0 * x[0], 2.0 * x[1]],
            g: vec![x[0] * x[0] + 1.0, x[1] - 3.0],
            jac: vec![(0, 0, 2.0 * x[0]), (1, 1, 1.0)],
            hess: vec![(0, 0, 2.0), (1, 1, 2.0)],
        }
    }
    fn row_family(&self, row: usize) -> String {
        ["impossible", "line"][row].into()
    }
}

#[test]
fn infeasible_problem_is_reported() {
    let r = solve(&Impossible, &[1.0, 0.0], &Settings::default(), |_| true);
    assert_eq!(r.status, Status::Infeasible, "{:?}", r.status);
    assert_eq!(r.violated, vec!["impossible".to_string()]);
    // The feasible part is still met.
    assert!((r.x[1] - 3.0).abs() < 1e-6);
}

/// `min x²` s.t. `x ≥ 10`, from 0: feasibility is far away in units of the trust region.
struct FarConstraint;

impl Nlp for FarConstraint {
    fn n(&self) -> usize {
        1
    }
    fn m(&self) -> usize {
        1
    }
    fn lower(&self) -> &[f64] {
        &[-100.0]
    }
    fn upper(&self) -> &[f64] {
        &[100.0]
    }
    fn is_equality(&self, _: usize) -> bool {
        false
    }
    fn has_cost_hessian(&self) -> bool {
        true
    }
    fn eval(&self, x: &[f64], _: bool) -> NlpEval {
        NlpEval {
            f: x[0] * x[0],
            grad: vec![2.0 * x[0]],
            g: vec![10.0 - x[0]],
            jac: vec![(0, 0, -1.0)],
            hess: vec![(0, 0, 2.0)],
        }
    }
}

#[test]
fn the_penalty_stays_low_while_the_region_limits_the_step() {
    // The multiplier at the optimum is 20: the penalty needs to pass it, no more. Raised
    // whenever the QP left most of the violation (every step here, while the region is
    // what limits it), it reached 1e4 here (and 1e9 on walk).
    let r = solve(&FarConstraint, &[0.0], &Settings::default(), |_| true);
    assert_eq!(r.status, Status::Converged, "{:?}", r.status);
    assert!((r.x[0] - 10.0).abs() < 1e-6, "{}", r.x[0]);
    let top = r.history.iter().map(|h| h.penalty).fold(0.0, f64::max);
    assert!(top <= 1e3, "penalty reached {top:.1e}");
}

/// `min (x₁ − 3)² + 1e-4 x₂²` s.t. `x₂ = 100 x₁²`, from the origin: the path to the
/// optimum (1, 100) runs along a parabola whose linearisation is off by `100 d₁²` after
/// a step `d`, as walk's acceleration-continuity rows are along a phase duration.
struct Parabola;

impl Nlp for Parabola {
    fn n(&self) -> usize {
        2
    }
    fn m(&self) -> usize {
        1
    }
    fn lower(&self) -> &[f64] {
        &[-100.0, -100.0]
    }
    fn upper(&self) -> &[f64] {
        &[100.0, 100.0]
    }
    fn is_equality(&self, _: usize) -> bool {
        true
    }
    fn has_cost_hessian(&self) -> bool {
        true
    }
    fn eval(&self, x: &[f64], _: bool) -> NlpEval {
        NlpEval {
            f: (x[0] - 3.0).powi(2) + 1e-4 * x[1] * x[1],
            grad: vec![2.0 * (x[0] - 3.0), 2e-4 * x[1]],
            g: vec![x[1] - 100.0 * x[0] * x[0]],
            jac: vec![(0, 0, -200.0 * x[0]), (0, 1, 1.0)],
            hess: vec![(0, 0, 2.0), (1, 1, 2e-4)],
        }
    }
}

#[test]
fn repeated_corrections_let_the_region_grow_along_a_curved_constraint() {
    let run = |k: usize| {
        let st = Settings {
            max_corrections: k,
            ..Default::default()
        };
        solve(&Parabola, &[0.0, 0.0], &st, |_| true)
    };
    let (one, three) = (run(1), run(3));
    eprintln!(
        "iterations: one correction {}, three {}",
        one.iterations, three.iterations
    );
    for r in [&one, &three] {
        assert_eq!(r.status, Status::Converged, "{:?}", r.status);
        // Stationarity is converged to 1e-6 relative to ∇f's components (up to 4 here)
        // along a constraint of slope 200: x₁ to a few 1e-6, x₂ to 200 times that.
        assert!(
            (r.x[0] - 1.0).abs() < 1e-5 && (r.x[1] - 100.0).abs() < 2e-3,
            "{:?}",
            r.x
        );
    }
    // 67 iterations with one correction per trial step and 34 with up to three while
    // the BFGS blocks started at yᵀy/sᵀy; 29 and 29 since they start at the curvature
    // along the first step (session 8), which no longer overshoots along the parabola.
    assert!(
        three.iterations <= one.iterations && three.iterations <= 34,
        "{} iterations with three corrections, {} with one",
        three.iterations,
        one.iterations
    );
}

/// `min (x − 10)² + (y − 10)²` with y's trust region a tenth of x's.
struct Scaled;

impl Nlp for Scaled {
    fn n(&self) -> usize {
        2
    }
    fn m(&self) -> usize {
        1
    }
    fn lower(&self) -> &[f64] {
        &[-100.0, -100.0]
    }
    fn upper(&self) -> &[f64] {
        &[100.0, 100.0]
    }
    fn is_equality(&self, _: usize) -> bool {
        false
    }
    fn has_cost_hessian(&self) -> bool {
        true
    }
    fn variable_scale(&self, i: usize) -> f64 {
        [1.0, 0.1][i]
    }
    fn eval(&self, x: &[f64], _: bool) -> NlpEval {
        NlpEval {
            f: (x[0] - 10.0).powi(2) + (x[1] - 10.0).powi(2),
            grad: vec![2.0 * (x[0] - 10.0), 2.0 * (x[1] - 10.0)],
            // x + y ≤ 100: never active, so the region alone bounds the steps.
            g: vec![x[0] + x[1] - 100.0],
            jac: vec![(0, 0, 1.0), (0, 1, 1.0)],
            hess: vec![(0, 0, 2.0), (1, 1, 2.0)],
        }
    }
}

#[test]
fn the_trust_region_is_scaled_per_variable() {
    let st = Settings {
        max_iterations: 1,
        ..Default::default()
    };
    let r = solve(&Scaled, &[0.0, 0.0], &st, |_| true);
    let radius = st.initial_radius;
    assert!((r.x[0] - radius).abs() < 1e-6, "{:?}", r.x);
    assert!((r.x[1] - 0.1 * radius).abs() < 1e-6, "{:?}", r.x);
    let r = solve(&Scaled, &[0.0, 0.0], &Settings::default(), |_| true);
    assert_eq!(r.status, Status::Converged);
    assert!(
        (r.x[0] - 10.0).abs() < 1e-6 && (r.x[1] - 10.0).abs() < 1e-6,
        "{:?}",
        r.x
    );
}

#[test]
fn step_qps_are_solved_tightly_only_near_a_solution() {
    // Far from a KKT point (walk's first iterations: stationarity 3e-2, violation 7,
    // a predicted decrease of 0.25 on a model of size 1e2) the loose tolerance.
    assert_eq!(qp_tolerance(7.0, 0.25, 1e2), LOOSE_QP_TOL);
    // Near one, a thousandth of the KKT measure...
    let t = qp_tolerance(1e-5, 1.0, 1.0);
    assert!((t - 1e-8).abs() < 1e-20, "{t:e}");
    // ... or less when the predicted decrease is small against the model: a gap of
    // 1e-6 relative on a model of size 1e2 would be as large as the prediction.
    let t = qp_tolerance(1e-1, 1e-4, 1e2);
    assert!(t <= 1e-2 * 1e-4 / 1e2, "{t:e}");
    // Never below the tight tolerance, and tight when a measure is undefined.
    assert_eq!(qp_tolerance(0.0, 0.0, 1.0), qp::TIGHT_TOL);
    assert_eq!(qp_tolerance(f64::NAN, f64::NAN, 1.0), qp::TIGHT_TOL);
}

/// A point of `nlp` as the solver holds it (rows scaled by their units).
fn point_of<N: Nlp>(nlp: &N, x: &[f64]) -> Point {
    let ev = nlp.eval(x, true);
    let gs = (0..nlp.m()).map(|i| ev.g[i] / nlp.row_scale(i)).collect();
    Point {
        x: x.to_vec(),
        ev,
        gs,
    }
}

fn certifies_infeasibility<N: Nlp>(nlp: &N, x: &[f64]) -> bool {
    let m = nlp.m();
    let eq: Vec<bool> = (0..m).map(|i| nlp.is_equality(i)).collect();
    let scale: Vec<f64> = (0..m).map(|i| 1.0 / nlp.row_scale(i)).collect();
    let st = Settings::default();
    let p = point_of(nlp, x);
    linearly_infeasible(penalty_sum(nlp, &p.gs), || {
        let r = st.initial_radius;
        build_qp(
            nlp,
            &p,
            &[],
            &eq,
            &scale,
            nlp.lower(),
            nlp.upper(),
            r,
            st.max_penalty,
            r,
            &vec![false; m],
            None,
            0.0,
        )
    })
}

#[test]
fn infeasibility_needs_a_linearisation_that_cannot_do_better() {
    // At the violation's minimum of x² ≤ −1 no step lowers it, in any region.
    assert!(certifies_infeasibility(&Impossible, &[0.0, 3.0]));
    // HS71 from its usual start breaks its equality by 12 (and its inequality holds);
    // the linearised rows can be met within the initial region, so a solver stuck
    // there has failed, not found the problem infeasible.
    let hs = Hs71::standard();
    assert!(violation(&hs, &point_of(&hs, &[1.0, 5.0, 5.0, 1.0]).gs) > 1.0);
    assert!(!certifies_infeasibility(&hs, &[1.0, 5.0, 5.0, 1.0]));
    // The same for a violation as small as the one a stalled one-step walk was left
    // with (8e-6 on a closure row).
    let mut x = HS71_OPTIMUM;
    x[3] += 1e-6;
    let v = violation(&hs, &point_of(&hs, &x).gs);
    assert!(v > 1e-6 && v < 1e-4, "{v}");
    assert!(!certifies_infeasibility(&hs, &x));
}

/// `min 100 |x − (2, 2)|²` on the unit circle: a stiff cost beside a curved row, whose
/// curvature (the cost's too) only the computed blocks carry.
struct StiffCircle;

impl Nlp for StiffCircle {
    fn n(&self) -> usize {
        2
    }
    fn m(&self) -> usize {
        1
    }
    fn lower(&self) -> &[f64] {
        &[-10.0; 2]
    }
    fn upper(&self) -> &[f64] {
        &[10.0; 2]
    }
    fn is_equality(&self, _: usize) -> bool {
        true
    }
    fn has_cost_hessian(&self) -> bool {
        true
    }
    fn blocks(&self) -> Vec<(Vec<usize>, Range<usize>)> {
        vec![(vec![0, 1], 0..1)]
    }
    fn eval(&self, x: &[f64], _: bool) -> NlpEval {
        NlpEval {
            f: 100.0 * ((x[0] - 2.0).powi(2) + (x[1] - 2.0).powi(2)),
            grad: vec![200.0 * (x[0] - 2.0), 200.0 * (x[1] - 2.0)],
            g: vec![x[0] * x[0] + x[1] * x[1] - 1.0],
            jac: vec![(0, 0, 2.0 * x[0]), (0, 1, 2.0 * x[1])],
            // The cost's curvature only in the computed blocks.
            hess: vec![],
        }
    }
    fn lagrangian_hessians(&self, _: &[f64], w: &[f64]) -> Option<Vec<Vec<f64>>> {
        let d = 200.0 + 2.0 * w[0];
        Some(vec![vec![d, 0.0, 0.0, d]])
    }
}

#[test]
fn computed_curvature_starts_from_the_cost_curvature() {
    // A warm start just off the optimum: the first model must already hold the cost's
    // curvature. With the blocks' initial 1e-3 × identity it has none, and the first
    // steps are the region's, not Newton's.
    let a = std::f64::consts::FRAC_PI_4 + 1e-3;
    let x0 = [a.cos(), a.sin()];
    let st = Settings {
        max_iterations: 50,
        curvature_window: Some(0),
        ..Default::default()
    };
    let r = solve(&StiffCircle, &x0, &st, |_| true);
    assert_eq!(r.status, Status::Converged, "{:?}", r.x);
    let s = std::f64::consts::FRAC_1_SQRT_2;
    assert!(
        (r.x[0] - s).abs() < 1e-6 && (r.x[1] - s).abs() < 1e-6,
        "{:?}",
        r.x
    );
    // 7 iterations; 11 from the identity (rejected steps until the region fits).
    assert!(r.iterations < 10, "{} iterations", r.iterations);
}

/// `min 0.1 (x − 5)² − 10 y + (z − 1)²` s.t. `y ≤ 0` and `x + y + z² = 1`, with the
/// Lagrangian's curvature computed (one block, the cost's only there). A step along z
/// leaves the equality by `d_z²`; repairing it through y moves y off its active bound,
/// which costs 10 per unit, through x almost nothing.
struct ActiveRepair;

impl Nlp for ActiveRepair {
    fn n(&self) -> usize {
        3
    }
    fn m(&self) -> usize {
        2
    }
    fn lower(&self) -> &[f64] {
        &[-10.0; 3]
    }
    fn upper(&self) -> &[f64] {
        &[10.0; 3]
    }
    fn is_equality(&self, row: usize) -> bool {
        row == 1
    }
    fn has_cost_hessian(&self) -> bool {
        true
    }
    fn blocks(&self) -> Vec<(Vec<usize>, Range<usize>)> {
        vec![(vec![0, 1, 2], 0..2)]
    }
    fn eval(&self, v: &[f64], _: bool) -> NlpEval {
        let (x, y, z) = (v[0], v[1], v[2]);
        NlpEval {
            f: 0.1 * (x - 5.0).powi(2) - 10.0 * y + (z - 1.0).powi(2),
            grad: vec![0.2 * (x - 5.0), -10.0, 2.0 * (z - 1.0)],
            g: vec![y, x + y + z * z - 1.0],
            jac: vec![(0, 1, 1.0), (1, 0, 1.0), (1, 1, 1.0), (1, 2, 2.0 * z)],
            hess: vec![],
        }
    }
    fn lagrangian_hessians(&self, _: &[f64], w: &[f64]) -> Option<Vec<Vec<f64>>> {
        let mut h = vec![0.0; 9];
        h[0] = 0.2;
        h[8] = 2.0 + 2.0 * w[1];
        Some(vec![h])
    }
}

#[test]
fn a_reoptimising_correction_keeps_the_active_rows_the_model_keeps() {
    // From (0.75, 0, 0.5), on both rows, the step (its QP's, in a region of 0.05) moves
    // z by 0.05 and x back by as much, and leaves the equality by 2.5e-3. The
    // projection, shortest, takes a third of the repair from y and so pays 10 per unit
    // of it: the cost rises by about twice the step's predicted decrease. The re-solved
    // step keeps y on its bound, as the model does, and the cost still falls.
    let nlp = ActiveRepair;
    let xc = [0.75, 0.0, 0.5];
    let mut cur = point_of(&nlp, &xc);
    let mut block = BlockBfgs::new(vec![0, 1, 2], 0.0);
    block.set_semidefinite_part(&nlp.lagrangian_hessians(&xc, &[0.0, 0.0]).unwrap()[0]);
    cur.ev.hess.clear();
    let blocks = vec![(block, 0..2)];
    let (eq, scale, forced) = (vec![false, true], vec![1.0, 1.0], vec![false, false]);
    let solve_at = |from: &Point, blocks: &[(BlockBfgs, Range<usize>)]| {
        let (qp, _) = build_qp(
            &nlp,
            from,
            blocks,
            &eq,
            &scale,
            nlp.lower(),
            nlp.upper(),
            0.05,
            1e3,
            0.05,
            &forced,
            None,
            0.0,
        );
        let sol = qp.solve();
        assert!(matches!(sol.status, clarabel::solver::SolverStatus::Solved));
        let x: Vec<f64> = (0..3).map(|i| from.x[i] + sol.x[i]).collect();
        (sol.x[..3].to_vec(), point_of(&nlp, &x))
    };
    let (d, trial) = solve_at(&cur, &blocks);
    assert!(
        (d[2] - 0.05).abs() < 1e-6 && d[1].abs() < 1e-6,
        "step {d:?}"
    );
    assert!(
        (trial.gs[1] - 2.5e-3).abs() < 1e-5,
        "row {:.3e}",
        trial.gs[1]
    );
    let (_, projected) = solve_at(&projection(&trial, &cur.ev.jac), &[]);
    let (_, reoptimised) = solve_at(&shifted(&cur, &trial, &d, &scale), &blocks);
    for p in [&projected, &reoptimised] {
        assert!(p.gs[1].abs() < 0.1 * trial.gs[1], "left {:.2e}", p.gs[1]);
        assert!(p.gs[0] < 1e-9, "bound row {:.2e}", p.gs[0]);
    }
    assert!(
        projected.ev.f > cur.ev.f,
        "projected {} from {}",
        projected.ev.f,
        cur.ev.f
    );
    assert!(
        reoptimised.ev.f < cur.ev.f,
        "re-optimised {} from {}",
        reoptimised.ev.f,
        cur.ev.f
    );
}

/// `min x² + y² − 4xy` on `x = 1` (`TiltedSaddle::Equality`): the Lagrangian's
/// curvature is indefinite (−2 along (1, 1)), the reduced one (along y, the row's null
/// space) is 2, and the minimum is y = 2. Clipping the block's negative eigenvalue makes
/// the model's curvature along y 3, so the steps fall short by a third each time; moved
/// onto the row's normal first, the negative curvature costs the null space nothing.
///
/// `TiltedSaddle::Inequality { c: 0.0 }` is `min x² + y² − 4xy + 8x` on `x ≥ 1`, which
/// the augmentation leaves alone (only equalities are held): at (1, 2) the row binds with
/// multiplier 2, and the curvatures are as above. With `c` the row is curved,
/// `x ≥ 1 + c (y − 2)²`: the minimum stays (1, 2) with multiplier 2, the Lagrangian's
/// curvature is [[2, −4], [−4, 2 + 4c]] and the reduced curvature 2 + 4c.
#[derive(Clone, Copy)]
enum TiltedSaddle {
    Equality,
    Inequality { c: f64 },
}

impl Nlp for TiltedSaddle {
    fn n(&self) -> usize {
        2
    }
    fn m(&self) -> usize {
        1
    }
    fn lower(&self) -> &[f64] {
        &[-10.0; 2]
    }
    fn upper(&self) -> &[f64] {
        &[10.0; 2]
    }
    fn is_equality(&self, _: usize) -> bool {
        matches!(self, TiltedSaddle::Equality)
    }
    fn has_cost_hessian(&self) -> bool {
        true
    }
    fn blocks(&self) -> Vec<(Vec<usize>, Range<usize>)> {
        vec![(vec![0, 1], 0..1)]
    }
    fn eval(&self, v: &[f64], _: bool) -> NlpEval {
        let (x, y) = (v[0], v[1]);
        let (g, jac, tilt) = match *self {
            TiltedSaddle::Equality => (x - 1.0, vec![(0, 0, 1.0)], 0.0),
            TiltedSaddle::Inequality { c } => {
                // The straight row (c = 0) depends on x alone.
                let mut jac = vec![(0, 0, -1.0)];
                if c != 0.0 {
                    jac.push((0, 1, 2.0 * c * (y - 2.0)));
                }
                (1.0 + c * (y - 2.0).powi(2) - x, jac, 8.0)
            }
        };
        NlpEval {
            f: x * x + y * y - 4.0 * x * y + tilt * x,
            grad: vec![2.0 * x - 4.0 * y + tilt, 2.0 * y - 4.0 * x],
            g: vec![g],
            jac,
            hess: vec![],
        }
    }
    fn lagrangian_hessians(&self, _: &[f64], w: &[f64]) -> Option<Vec<Vec<f64>>> {
        let c = match *self {
            TiltedSaddle::Equality => 0.0,
            TiltedSaddle::Inequality { c } => c,
        };
        Some(vec![vec![2.0, -4.0, -4.0, 2.0 + 2.0 * c * w[0]]])
    }
}

#[test]
fn negative_curvature_along_a_held_row_does_not_stiffen_its_null_space() {
    let solve_with = |augment: bool| {
        let r = solve_saddle(TiltedSaddle::Equality, &[1.0, 0.0], |st| {
            st.augment_curvature = augment;
            // The augmentation alone (the Newton step on the active set would take the
            // clipped model's place).
            st.active_set_newton = false;
        });
        r.iterations
    };
    let (augmented, clipped) = (solve_with(true), solve_with(false));
    // Newton's step lands on the minimum; the clipped model converges linearly (rate ⅓):
    // 2 iterations against 14.
    assert!(augmented <= 3, "{augmented} iterations augmented");
    assert!(
        clipped >= 3 * augmented,
        "{clipped} clipped against {augmented}"
    );
}

/// `p` solved from `x0` on the computed curvature from the first step, with Newton steps
/// on the active set and `settings` applied: that it converged to (1, 2), the minimum of
/// every [`TiltedSaddle`] (stationarity 1e-6 relative to 1 + |f| = 4 lets y be off by
/// 2e-6).
fn solve_saddle(p: TiltedSaddle, x0: &[f64], settings: impl FnOnce(&mut Settings)) -> SolveResult {
    let mut st = Settings {
        max_iterations: 100,
        curvature_window: Some(0),
        initial_radius: 5.0,
        active_set_newton: true,
        ..Default::default()
    };
    settings(&mut st);
    let r = solve(&p, x0, &st, |_| true);
    assert_eq!(r.status, Status::Converged, "{:?}", r.x);
    let off = (r.x[0] - 1.0).abs().max((r.x[1] - 2.0).abs());
    assert!(off < 3e-6, "{:?} after {}", r.x, r.iterations);
    r
}

#[test]
fn the_newton_step_on_the_active_set_uses_the_unclipped_curvature() {
    let solve_with = |newton: bool| {
        let p = TiltedSaddle::Inequality { c: 0.0 };
        solve_saddle(p, &[1.0, 0.0], |st| st.active_set_newton = newton).iterations
    };
    let (newton, clipped) = (solve_with(true), solve_with(false));
    assert!(newton <= 3, "{newton} iterations with the Newton step");
    assert!(clipped >= 3 * newton, "{clipped} clipped against {newton}");
}

#[test]
fn a_newton_step_that_breaks_a_curved_row_is_corrected_and_taken() {
    // On the row, 0.002 short of the minimum along it: the Newton step along the row's
    // tangent breaks it by c · 0.002² · 2 (the first step's multiplier is still 0, so it
    // overshoots twofold), far above the tolerance of 1e-7 (and its band).
    let solve_with = |correction: bool| {
        let p = TiltedSaddle::Inequality { c: 0.5 };
        let r = solve_saddle(p, &[1.000_002, 1.998], |st| {
            st.newton_correction = correction
        });
        r.history.iter().map(|h| h.violation).fold(0.0, f64::max)
    };
    // Corrected, every Newton step is taken and every iterate stays on the row;
    // uncorrected, the first is refused for the violation it makes, and the QP's step
    // (which the filter lets trade violation for cost) leaves the row by 3.6e-6.
    let (corrected, uncorrected) = (solve_with(true), solve_with(false));
    assert!(
        corrected <= 1e-7,
        "corrected: violation up to {corrected:.2e}"
    );
    assert!(
        uncorrected > 1e-6,
        "uncorrected: violation up to {uncorrected:.2e}"
    );
}

#[test]
fn a_newton_step_that_breaks_a_row_within_the_band_is_taken() {
    // As in the test above with a tenth of the row's curvature: the first Newton step
    // (2.2e-3 long) breaks the row by 2.4e-7, over twice the tolerance.
    let solve_with = |band: f64| {
        let p = TiltedSaddle::Inequality { c: 0.05 };
        let r = solve_saddle(p, &[1.000_000_2, 1.998], |st| {
            st.newton_correction = false;
            st.newton_band = band;
        });
        assert!(r.history.len() >= 2);
        r.history
    };
    let tol = Settings::default().feasibility_tol;
    let (banded, strict) = (solve_with(NEWTON_BAND), solve_with(1.0));
    // In the band the Newton step is taken, and the violation it leaves is within it.
    assert!(
        banded[0].violation > tol && banded[0].violation <= NEWTON_BAND * tol,
        "violation {:.2e} after the first step",
        banded[0].violation
    );
    // Refused without it, the QP's step on the stiffer clipped model is taken instead,
    // and it falls short: the next step has further to go.
    assert!(
        banded[0].step > 1.4 * strict[0].step,
        "first steps {:.2e} against {:.2e}",
        banded[0].step,
        strict[0].step
    );
    assert!(
        banded[1].step < 0.5 * strict[1].step,
        "second steps {:.2e} against {:.2e}",
        banded[1].step,
        strict[1].step
    );
}

/// min Σ (xᵢ − 2)² with −10 ≤ x ≤ 10 (x₂, x₃ ≤ 1), x₀ + x₁ ≤ 1.5 and `far` rows that
/// never come near binding: the optimum is (0.75, 0.75, 1, 1), on two upper bounds and
/// one row that start 1 and 1.5 from binding, beyond the step QPs' screen.
struct FarRows {
    far: usize,
    lo: Vec<f64>,
    hi: Vec<f64>,
}

impl Nlp for FarRows {
    fn n(&self) -> usize {
        4
    }
    fn m(&self) -> usize {
        1 + self.far
    }
    fn lower(&self) -> &[f64] {
        &self.lo
    }
    fn upper(&self) -> &[f64] {
        &self.hi
    }
    fn is_equality(&self, _: usize) -> bool {
        false
    }
    fn has_cost_hessian(&self) -> bool {
        false
    }
    fn eval(&self, x: &[f64], _: bool) -> NlpEval {
        let f = x.iter().map(|v| (v - 2.0) * (v - 2.0)).sum();
        let grad = x.iter().map(|v| 2.0 * (v - 2.0)).collect();
        let mut g = vec![x[0] + x[1] - 1.5];
        let mut jac = vec![(0, 0, 1.0), (0, 1, 1.0)];
        for k in 0..self.far {
            // Within the rows' reach of the first steps, but −0.3 or less for x ≥ 0.
            let a: Vec<f64> = (0..4).map(|i| -((k * 4 + i) as f64).sin().abs()).collect();
            g.push(a.iter().zip(x).map(|(a, x)| a * x).sum::<f64>() - 0.3);
            jac.extend((0..4).map(|i| (1 + k, i, a[i])));
        }
        NlpEval {
            f,
            grad,
            g,
            jac,
            hess: Vec::new(),
        }
    }
}

#[test]
fn screened_step_qps_reach_the_unscreened_solution_with_fewer_rows() {
    let nlp = FarRows {
        far: 200,
        lo: vec![-10.0; 4],
        hi: vec![10.0, 10.0, 1.0, 1.0],
    };
    let run = |screen: bool| {
        let st = Settings {
            max_iterations: 100,
            screen,
            ..Default::default()
        };
        solve(&nlp, &[0.0; 4], &st, |_| true)
    };
    let (on, off) = (run(true), run(false));
    for r in [&on, &off] {
        assert_converged(r);
        let want = [0.75, 0.75, 1.0, 1.0];
        for i in 0..4 {
            assert!((r.x[i] - want[i]).abs() < 1e-6, "{:?}", r.x);
        }
        // The region holds every step although its rows start far outside the screen:
        // the first step, from a model of 1e-3 × identity, would otherwise go to the
        // bounds 10 away (trial points are clamped to the bounds, not to the region).
        for h in &r.history {
            assert!(
                h.step <= h.radius * (1.0 + 1e-9),
                "step {} radius {}",
                h.step,
                h.radius
            );
        }
    }
    // Unscreened, the first step QPs hold the far rows (their reach covers the region)
    // and 8 bound rows; screened, the far rows stay out, and the row and bounds the
    // first step crosses are put back.
    let rows = |r: &SolveResult| r.history.iter().map(|h| h.qp_rows).max().unwrap();
    assert!(
        rows(&off) >= 208,
        "unscreened QPs had up to {} rows",
        rows(&off)
    );
    assert!(rows(&on) < 20, "screened QPs had up to {} rows", rows(&on));
}

#[test]
fn a_deadline_stops_the_solve_without_restoring() {
    let nlp = Hs71::standard();
    // Σx² = 52 at the start: the equality is 12 off, so an unstopped solve would move.
    let x0 = [1.0, 5.0, 5.0, 1.0];
    let past = Settings {
        deadline: Some(Instant::now()),
        ..Default::default()
    };
    let r = solve(&nlp, &x0, &past, |_| true);
    assert!(r.timed_out);
    assert_eq!(r.status, Status::Failed);
    assert_eq!(r.iterations, 0);
    // The final restoration is skipped too: it is several QPs on a large problem.
    assert_eq!(r.x, x0.to_vec());
    let later = Settings {
        deadline: Some(Instant::now() + std::time::Duration::from_secs(3600)),
        max_iterations: 200,
        ..Default::default()
    };
    let r = solve(&nlp, &x0, &later, |_| true);
    assert!(!r.timed_out);
    assert_at_hs71_optimum(&r);
}

/// min ½‖x‖² − x₀ s.t. x₀ + x₁ ≤ 0.5: x = (0.75, −0.25).
fn small_qp() -> Qp {
    Qp {
        n: 2,
        p: vec![(0, 0, 1.0), (1, 1, 1.0)],
        q: vec![-1.0, 0.0],
        ineq: vec![(0, 0, 1.0), (0, 1, 1.0)],
        b_in: vec![0.5],
        ..Default::default()
    }
}

#[test]
fn a_qp_past_its_deadline_stops_without_a_retry() {
    let qp = small_qp();
    let sol = qp.solve_by(1e-9, Some(Instant::now()));
    assert_eq!(sol.status, clarabel::solver::SolverStatus::MaxTime);
    assert_eq!(sol.first_status, None, "a stopped solve is not retried");
    let sol = qp.solve_by(
        1e-9,
        Some(Instant::now() + std::time::Duration::from_secs(60)),
    );
    assert_eq!(sol.status, clarabel::solver::SolverStatus::Solved);
    assert!(
        (sol.x[0] - 0.75).abs() < 1e-6 && (sol.x[1] + 0.25).abs() < 1e-6,
        "{:?}",
        sol.x
    );
}

/// A QP started at the regularised settings is solved there, and a sequence of QPs
/// starts where the last one was solved; one that fails every rung (an infeasible one)
/// is tried at all three, the robust settings last, and leaves the start where it was.
#[test]
fn qps_start_at_the_settings_that_solved_the_last_one() {
    use clarabel::solver::SolverStatus;
    use qp::{QpSolution, Rung};
    let qp = small_qp();
    let sol = qp.solve_from(1e-9, None, Rung::Regularised);
    assert_eq!(sol.status, SolverStatus::Solved);
    assert_eq!(
        (sol.rung, sol.retries, sol.first_status),
        (Rung::Regularised, 0, None)
    );
    assert!((sol.x[0] - 0.75).abs() < 1e-6 && (sol.x[1] + 0.25).abs() < 1e-6);
    assert_eq!(Rung::Tight.next(&sol), Rung::Regularised);
    let tight = qp.solve_by(1e-9, None);
    assert_eq!((tight.rung, tight.retries), (Rung::Tight, 0));
    assert_eq!(Rung::Regularised.next(&tight), Rung::Tight);
    // x₀ ≤ −1 and −x₀ ≤ 0: no point.
    let infeasible = Qp {
        n: 1,
        p: vec![(0, 0, 1.0)],
        q: vec![0.0],
        ineq: vec![(0, 0, 1.0), (1, 0, -1.0)],
        b_in: vec![-1.0, 0.0],
        ..Default::default()
    };
    for start in [Rung::Tight, Rung::Regularised] {
        let sol = infeasible.solve_from(1e-9, None, start);
        assert_eq!(sol.status, SolverStatus::PrimalInfeasible);
        assert_eq!((sol.rung, sol.retries), (Rung::Robust, 2), "from {start:?}");
        assert_eq!(sol.first_status, Some(SolverStatus::PrimalInfeasible));
        assert_eq!(start.next(&sol), start);
    }
    // The robust retry's loose tolerances are never a first attempt.
    let robust = QpSolution {
        rung: Rung::Robust,
        ..qp.solve_by(1e-9, None)
    };
    assert_eq!(Rung::Tight.next(&robust), Rung::Regularised);
}

#[test]
fn step_qps_ask_rows_within_the_tolerated_residual_only_not_to_worsen() {
    let nlp = Hs71::standard();
    let x = [1.0, 4.7, 3.8, 1.4];
    let (eq, scale) = (vec![false, true], vec![1.0, 1.0]);
    let qp_at = |gs: [f64; 2], tolerated: f64| {
        let mut p = point_of(&nlp, &x);
        p.gs = gs.to_vec();
        build_qp(
            &nlp,
            &p,
            &[],
            &eq,
            &scale,
            nlp.lower(),
            nlp.upper(),
            0.5,
            10.0,
            0.5,
            &[false, false],
            None,
            tolerated,
        )
        .0
    };
    // Inside the tolerated 1e-8: no elastic slack, and the linearised rows are to hold
    // where they are (J d ≤ 0, J d = 0).
    let qp = qp_at([4e-9, -3e-9], 1e-8);
    assert_eq!(qp.n, 4, "no slacks");
    assert_eq!((qp.b_in[0], qp.b_eq[0]), (0.0, 0.0));
    // Beyond it, only the excess is asked for, through slacks.
    let qp = qp_at([5e-8, 2e-8], 1e-8);
    assert_eq!(
        qp.n,
        4 + 1 + 2,
        "t for the inequality, s⁺ and s⁻ for the equality"
    );
    assert!((qp.b_in[0] + 4e-8).abs() < 1e-20, "{}", qp.b_in[0]);
    assert!((qp.b_eq[0] + 1e-8).abs() < 1e-20, "{}", qp.b_eq[0]);
    // With nothing tolerated, every violation is to be removed.
    let qp = qp_at([4e-9, -3e-9], 0.0);
    assert_eq!(qp.n, 4 + 1 + 2);
    assert_eq!((qp.b_in[0], qp.b_eq[0]), (-4e-9, 3e-9));
    // A row that holds is unchanged by the tolerance.
    let qp = qp_at([-0.3, 0.0], 1e-8);
    assert_eq!((qp.n, qp.b_in[0], qp.b_eq[0]), (4, 0.3, 0.0));
}

#[test]
fn a_blocks_computed_curvature_is_kept_only_while_its_variables_and_weights_barely_move() {
    let nlp = Hs71::standard();
    // Two blocks: variables 0-1 with row 0, variables 2-3 with row 1.
    let locals = [vec![0, 1], vec![2, 3]];
    let rows = [0..1, 1..2];
    let parts = (&locals[..], &rows[..]);
    let x = vec![1.0, 4.7, 3.8, 1.4];
    let w = vec![0.5, 0.0];
    let mut at = CurvatureAt::new(2);
    assert_eq!(
        at.stale(&nlp, parts, &x, &w, 10),
        [(0, Stale::New), (1, Stale::New)],
        "never evaluated"
    );
    at.record(&[0, 1], parts, &x, &w, 10);
    assert!(at.stale(&nlp, parts, &x, &w, 11).is_empty());
    assert!(at
        .stale(&nlp, parts, &x, &w, 10 + CURVATURE_KEPT_FOR)
        .is_empty());
    assert_eq!(
        at.stale(&nlp, parts, &x, &w, 11 + CURVATURE_KEPT_FOR),
        [(0, Stale::Aged), (1, Stale::Aged)],
        "too old"
    );
    let mut moved = x.clone();
    moved[2] += 2.0 * CURVATURE_MOVE;
    assert_eq!(
        at.stale(&nlp, parts, &moved, &w, 11),
        [(1, Stale::Moved)],
        "only the block whose variable moved"
    );
    moved[2] = x[2] + 0.5 * CURVATURE_MOVE;
    assert!(at.stale(&nlp, parts, &moved, &w, 11).is_empty());
    // A weight's change is judged against itself (and a little of the largest).
    assert!(at.stale(&nlp, parts, &x, &[0.54, 1e-5], 11).is_empty());
    assert_eq!(
        at.stale(&nlp, parts, &x, &[0.6, 0.0], 11),
        [(0, Stale::Reweighted)],
        "a weight changed by a fifth"
    );
    assert_eq!(
        at.stale(&nlp, parts, &x, &[0.5, 1e-3], 11),
        [(1, Stale::Reweighted)],
        "a row took a weight"
    );
    // Evaluated again, a block is judged from its new point.
    at.record(&[1], parts, &moved, &w, 12);
    assert_eq!(at.oldest(), 10);
    assert_eq!(
        at.stale(&nlp, parts, &moved, &w, 11 + CURVATURE_KEPT_FOR),
        [(0, Stale::Aged)]
    );
}

/// HS71 with computed curvature, counting the evaluations of the curvature.
struct CountingHs71(Hs71Computed, std::cell::Cell<usize>);

impl Nlp for CountingHs71 {
    fn n(&self) -> usize {
        self.0.n()
    }
    fn m(&self) -> usize {
        self.0.m()
    }
    fn lower(&self) -> &[f64] {
        self.0.lower()
    }
    fn upper(&self) -> &[f64] {
        self.0.upper()
    }
    fn is_equality(&self, row: usize) -> bool {
        self.0.is_equality(row)
    }
    fn has_cost_hessian(&self) -> bool {
        self.0.has_cost_hessian()
    }
    fn eval(&self, x: &[f64], d: bool) -> NlpEval {
        self.0.eval(x, d)
    }
    fn lagrangian_hessians(&self, x: &[f64], w: &[f64]) -> Option<Vec<Vec<f64>>> {
        self.1.set(self.1.get() + 1);
        self.0.lagrangian_hessians(x, w)
    }
}

#[test]
fn kept_curvature_still_converges_to_the_same_point() {
    let nlp = CountingHs71(Hs71Computed(Hs71::standard()), std::cell::Cell::new(0));
    let st = Settings {
        max_iterations: 200,
        curvature_window: Some(0),
        ..Default::default()
    };
    let r = solve(&nlp, &[1.0, 5.0, 5.0, 1.0], &st, |_| true);
    assert_at_hs71_optimum(&r);
    // The first model, then one per accepted step unless kept (the history's last
    // entry is the converged point, not a step): fewer here, since the last steps of a
    // converging solve barely move.
    let steps = r.history.iter().filter(|h| h.accepted).count() - 1;
    assert!(
        nlp.1.get() < 1 + steps,
        "{} evaluations for {steps} accepted steps",
        nlp.1.get()
    );
}

#[test]
fn a_screen_that_misses_few_rows_is_kept_and_one_that_misses_many_dropped() {
    use super::screen::{drops_screen, MANY_MISSED, MAX_SCREENED_SOLVES};
    // Walk's iteration 95 of session 25 (17, 1, 1 rows missed): kept through the third.
    assert!(!drops_screen(1, 17) && !drops_screen(2, 1) && !drops_screen(3, 1));
    // Walk's first QP (3 009, 679, 940) and cartwheel's (3 443, 1 164, 199): dropped at
    // the third, not before.
    assert!(!drops_screen(1, 3009) && !drops_screen(2, 679) && drops_screen(3, 940));
    assert!(drops_screen(3, 199) && !drops_screen(3, MANY_MISSED));
    // However few it misses, the screen goes after its last screened solve.
    assert!(!drops_screen(MAX_SCREENED_SOLVES - 1, 1) && drops_screen(MAX_SCREENED_SOLVES, 1));
}

/// `min x² + (y − 5)²` on `x = 1`, its curvature along y split over two blocks, −1 and
/// +3 (as a phase's intervals share its variables): each block clipped alone models 3
/// against the true 2, and every step leaves a third of y's error; with the sum made
/// definite as a whole (`convexify_sum`) the model is exact and one step lands.
struct SplitCurvature;

impl Nlp for SplitCurvature {
    fn n(&self) -> usize {
        2
    }
    fn m(&self) -> usize {
        1
    }
    fn lower(&self) -> &[f64] {
        &[-100.0; 2]
    }
    fn upper(&self) -> &[f64] {
        &[100.0; 2]
    }
    fn is_equality(&self, _: usize) -> bool {
        true
    }
    fn has_cost_hessian(&self) -> bool {
        true
    }
    fn blocks(&self) -> Vec<(Vec<usize>, Range<usize>)> {
        vec![(vec![0, 1], 0..1), (vec![1], 1..1)]
    }
    fn eval(&self, v: &[f64], _: bool) -> NlpEval {
        let (x, y) = (v[0], v[1]);
        NlpEval {
            f: x * x + (y - 5.0).powi(2),
            grad: vec![2.0 * x, 2.0 * (y - 5.0)],
            g: vec![x - 1.0],
            jac: vec![(0, 0, 1.0)],
            hess: vec![],
        }
    }
    fn lagrangian_hessians(&self, _: &[f64], _: &[f64]) -> Option<Vec<Vec<f64>>> {
        Some(vec![vec![2.0, 0.0, 0.0, -1.0], vec![3.0]])
    }
}

#[test]
fn a_definite_sum_of_indefinite_blocks_is_modelled_whole() {
    let run = |convexify_sum: bool| {
        let st = Settings {
            max_iterations: 200,
            curvature_window: Some(0),
            initial_radius: 50.0,
            max_radius: 100.0,
            augment_curvature: false,
            active_set_newton: false,
            restart_after: None,
            convexify_sum,
            ..Default::default()
        };
        let r = solve(&SplitCurvature, &[1.0, 0.0], &st, |_| true);
        assert_converged(&r);
        assert!((r.x[1] - 5.0).abs() < 1e-6, "{:?}", r.x);
        r.iterations
    };
    let (blocks, sum) = (run(false), run(true));
    assert!(sum <= 3, "whole: {sum} iterations");
    assert!(
        blocks > sum + 3,
        "clipped per block: {blocks} against {sum}"
    );
}

/// `x + 1 ≤ 0` and `1 − 2x ≤ 0`, under a steep cost `10⁴ x`: from x = 0 the rows are
/// violated by 2 in all, and in the region |x| ≤ 0.5 their linearisation can be met to
/// 1.5 (at x = 0.5), a quarter less, so the point is no certificate of infeasibility.
struct SteepContradiction;

impl Nlp for SteepContradiction {
    fn n(&self) -> usize {
        1
    }
    fn m(&self) -> usize {
        2
    }
    fn lower(&self) -> &[f64] {
        &[-10.0]
    }
    fn upper(&self) -> &[f64] {
        &[10.0]
    }
    fn is_equality(&self, _row: usize) -> bool {
        false
    }
    fn has_cost_hessian(&self) -> bool {
        true
    }
    fn eval(&self, x: &[f64], _: bool) -> NlpEval {
        NlpEval {
            f: 1e4 * x[0],
            grad: vec![1e4],
            g: vec![x[0] + 1.0, 1.0 - 2.0 * x[0]],
            jac: vec![(0, 0, 1.0), (1, 0, -2.0)],
            hess: Vec::new(),
        }
    }
}

#[test]
fn the_infeasibility_certificate_ignores_the_cost() {
    let nlp = SteepContradiction;
    let x = vec![0.0];
    let ev = nlp.eval(&x, true);
    let cur = Point {
        x,
        gs: ev.g.clone(),
        ev,
    };
    let (eq, scale) = (vec![false; 2], vec![1.0; 2]);
    let (lo, hi) = (nlp.lower().to_vec(), nlp.upper().to_vec());
    let theta = penalty_sum(&nlp, &cur.gs);
    assert!((theta - 2.0).abs() < 1e-12);
    let certificate = || certificate_qp(&nlp, &cur, &eq, &scale, (&lo, &hi), 0.5, 0.0);
    assert!(!linearly_infeasible(theta, certificate));
    // The step QP at a penalty below the cost's slope trades the rows for the cost: at
    // x = −0.5 they are 2.5 off, more than at the point, which read as infeasible.
    let penalised = || {
        subproblem::build_qp(
            &nlp,
            &cur,
            &[],
            &eq,
            &scale,
            &lo,
            &hi,
            0.5,
            1e3,
            0.5,
            &[false; 2],
            None,
            0.0,
        )
    };
    assert!(linearly_infeasible(theta, penalised));
}

/// A feasible point of a problem without a cost is settled whatever the model predicts
/// along the feasible set; with a cost the same prediction keeps it going.
#[test]
fn a_feasible_point_without_a_cost_is_settled() {
    let st = Settings::default();
    let free = NlpEval {
        f: -0.0,
        grad: vec![0.0; 3],
        ..Default::default()
    };
    assert!(settled(&st, 1e-8, -1.5e-9, 2.8e-2, &free));
    assert!(!settled(&st, 1e-5, 0.0, 0.0, &free), "infeasible");
    let costly = NlpEval {
        f: 0.5,
        grad: vec![0.0, 1e-3, 0.0],
        ..Default::default()
    };
    assert!(!settled(&st, 1e-8, -1.5e-9, 2.8e-2, &costly));
    assert!(settled(&st, 1e-8, -1e-10, 2.8e-2, &costly));
    assert!(
        settled(&st, 1e-8, -1.5e-9, 1e-11, &costly),
        "a negligible step"
    );
}

/// `min (x − 1)² + (y − 200)²` s.t. `|x| ≤ b − r` with `r ≥ b` a bound (a closure band
/// whose remainder variable has taken all of it and is held there, as by the trust
/// region's box): both sides of the band bind at the solution `x = 0`, `r = b`, with
/// multipliers fixed only in their difference (2), for the 20-odd iterations the trust
/// region takes `y` to its target.
struct FilledBand;

const FILLED_BAND: f64 = 5e-3;

impl Nlp for FilledBand {
    fn n(&self) -> usize {
        3
    }
    fn m(&self) -> usize {
        2
    }
    fn lower(&self) -> &[f64] {
        &[-10.0, FILLED_BAND, -1e3]
    }
    fn upper(&self) -> &[f64] {
        &[10.0, f64::INFINITY, 1e3]
    }
    fn is_equality(&self, _: usize) -> bool {
        false
    }
    fn has_cost_hessian(&self) -> bool {
        true
    }
    fn opposed_row(&self, row: usize) -> Option<usize> {
        Some(1 - row)
    }
    fn eval(&self, x: &[f64], _: bool) -> NlpEval {
        let b = FILLED_BAND;
        NlpEval {
            f: (x[0] - 1.0).powi(2) + (x[2] - 200.0).powi(2),
            grad: vec![2.0 * (x[0] - 1.0), 0.0, 2.0 * (x[2] - 200.0)],
            g: vec![x[0] - b + x[1], -x[0] - b + x[1]],
            jac: vec![(0, 0, 1.0), (0, 1, 1.0), (1, 0, -1.0), (1, 1, 1.0)],
            hess: vec![(0, 0, 2.0), (2, 2, 2.0)],
        }
    }
}

#[test]
fn a_filled_bands_pair_does_not_drive_the_penalty() {
    let r = solve(
        &FilledBand,
        &[0.0, FILLED_BAND, 0.0],
        &Settings::default(),
        |_| true,
    );
    assert_converged(&r);
    let want = [0.0, FILLED_BAND, 200.0];
    assert!(
        r.x.iter().zip(want).all(|(x, w)| (x - w).abs() < 1e-5),
        "{:?}",
        r.x
    );
    // The pair's net multiplier is 2 and the penalty starts at 10; the steering rule
    // takes it to 100 for two iterations, where the QP left violations of 1e-5. With the
    // pair's multipliers as the QP returned them (85 and 83 at a penalty of 100, the
    // centre of what the penalty allows) it followed them to 170.
    let top = r.history.iter().map(|h| h.penalty).fold(0.0, f64::max);
    assert!(
        top < 1.5e2,
        "penalty reached {top:.1e} in {} iterations",
        r.iterations
    );
}

#[test]
fn an_opposed_pair_keeps_its_net_multiplier() {
    let opposed = [Some(1), Some(0), None];
    assert_eq!(
        net_opposed(&[7.0, 5.0, 3.0], &opposed, 9.9),
        vec![2.0, 0.0, 3.0]
    );
    // An elastic side's multiplier is the penalty's: the pair is left as it is.
    assert_eq!(
        net_opposed(&[9.95, 3.0, 0.0], &opposed, 9.9),
        vec![9.95, 3.0, 0.0]
    );
    // One side active, the other's multiplier the interior point's round-off: as it is.
    assert_eq!(
        net_opposed(&[3.0, 1e-8, 0.0], &opposed, 9.9),
        vec![3.0, 1e-8, 0.0]
    );
}

/// `min (x − 10)²`, whose evaluation panics beyond `x = 3` (a bug anywhere below the
/// solver, as the panic inside QDLDL that session 45's 35-minute cartwheel run lost).
struct PanicsFarOut;

impl Nlp for PanicsFarOut {
    fn n(&self) -> usize {
        1
    }
    fn m(&self) -> usize {
        1
    }
    fn lower(&self) -> &[f64] {
        &[-100.0]
    }
    fn upper(&self) -> &[f64] {
        &[100.0]
    }
    fn is_equality(&self, _: usize) -> bool {
        false
    }
    fn has_cost_hessian(&self) -> bool {
        true
    }
    fn eval(&self, x: &[f64], _: bool) -> NlpEval {
        assert!(x[0] <= 3.0, "evaluated at {}", x[0]);
        NlpEval {
            f: (x[0] - 10.0).powi(2),
            grad: vec![2.0 * (x[0] - 10.0)],
            g: vec![x[0] - 50.0],
            jac: vec![(0, 0, 1.0)],
            hess: vec![(0, 0, 2.0)],
        }
    }
}

#[test]
fn a_panic_inside_the_solve_returns_the_last_accepted_point() {
    let r = solve(&PanicsFarOut, &[0.0], &Settings::default(), |_| true);
    assert_eq!(r.status, Status::Failed);
    let last = r
        .history
        .iter()
        .rev()
        .find(|h| h.accepted)
        .expect("an accepted step");
    assert!(r.x[0] > 0.0 && r.x[0] <= 3.0, "{:?}", r.x);
    assert!((r.cost - (r.x[0] - 10.0).powi(2)).abs() < 1e-12);
    assert_eq!(r.iterations, r.history.len());
    assert!(
        (last.cost - r.cost).abs() < 1e-12,
        "{} vs {}",
        last.cost,
        r.cost
    );
}
