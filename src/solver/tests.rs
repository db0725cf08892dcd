//! The solver on small NLPs with known answers.

use super::*;

/// Hock-Schittkowski problem 71.
struct Hs71 {
    lo: Vec<f64>,
    hi: Vec<f64>,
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
    let nlp = Hs71 {
        lo: vec![1.0; 4],
        hi: vec![5.0; 4],
    };
    let st = Settings {
        max_iterations: 200,
        ..Default::default()
    };
    let r = solve(&nlp, &[1.0, 5.0, 5.0, 1.0], &st, |_| true);
    assert_eq!(
        r.status,
        Status::Converged,
        "after {} iterations at {:?}",
        r.iterations,
        r.x
    );
    let want = [1.0, 4.742_999_64, 3.821_149_98, 1.379_408_29];
    for i in 0..4 {
        assert!(
            (r.x[i] - want[i]).abs() < 1e-5,
            "x[{i}] = {} vs {}",
            r.x[i],
            want[i]
        );
    }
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
    let nlp = Hs71Computed(Hs71 {
        lo: vec![1.0; 4],
        hi: vec![5.0; 4],
    });
    let run = |window: Option<usize>| {
        let st = Settings {
            max_iterations: 200,
            curvature_window: window,
            ..Default::default()
        };
        solve(&nlp, &[1.0, 5.0, 5.0, 1.0], &st, |_| true)
    };
    let computed = run(Some(0));
    assert_eq!(computed.status, Status::Converged, "{:?}", computed.x);
    let want = [1.0, 4.742_999_64, 3.821_149_98, 1.379_408_29];
    for i in 0..4 {
        assert!((computed.x[i] - want[i]).abs() < 1e-5, "{:?}", computed.x);
    }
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
    assert_eq!(
        r.status,
        Status::Converged,
        "after {} iterations at {:?}",
        r.iterations,
        r.x
    );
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
