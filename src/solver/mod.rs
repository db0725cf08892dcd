//! Sequential convex programming for the motion NLP (METHOD.md §8): an ℓ1 exact-penalty
//! merit with elastic slacks and a trust region (TrajOpt-style), convex QP subproblems
//! solved by Clarabel.
//!
//! Why this globalisation: the elastic subproblem is feasible at every iterate, however
//! inconsistent the linearised constraints (the paper's zero initial guess is far from
//! feasible), and the trust region bounds the step where a linearisation of sin/cos
//! kinematics stops being trustworthy. The model Hessian is the cost's Gauss-Newton
//! matrix plus a partitioned damped BFGS approximation of the constraints' curvature
//! (one small block per interval): a cost-only model converges only linearly.
//!
//! Tolerances (on constraints scaled by their units, see [`Nlp::row_scale`]):
//! converged when the largest scaled violation is at most `feasibility_tol`, the step
//! predicts a merit decrease of at most `optimality_tol · (1 + |f|)` and the scaled
//! stationarity residual `‖∇f + Jᵀλ + ν‖∞ / max(1, ‖∇f‖∞, ‖Jᵀλ‖∞)` with the QP's
//! multipliers is at most `stationarity_tol`.

pub mod bfgs;
pub mod qp;

use bfgs::BlockBfgs;
use qp::Qp;
use std::ops::Range;
use std::time::Instant;

/// An evaluation of the NLP at one point.
#[derive(Debug, Clone, Default)]
pub struct NlpEval {
    pub f: f64,
    pub grad: Vec<f64>,
    /// Constraint values: `≤ 0` (inequalities) or `= 0` (equalities), unscaled.
    pub g: Vec<f64>,
    pub jac: Vec<(usize, usize, f64)>,
    /// Upper-triangular model Hessian of `f` (Gauss-Newton), if the NLP has one.
    pub hess: Vec<(usize, usize, f64)>,
}

pub trait Nlp {
    fn n(&self) -> usize;
    fn m(&self) -> usize;
    fn lower(&self) -> &[f64];
    fn upper(&self) -> &[f64];
    fn is_equality(&self, row: usize) -> bool;
    /// A typical magnitude of row `row` in its unit; rows are divided by it.
    fn row_scale(&self, _row: usize) -> f64 {
        1.0
    }
    /// Whether `hess` models all of `f`'s curvature (else BFGS learns it too).
    fn has_cost_hessian(&self) -> bool;
    /// Blocks of rows with the variables they depend on, for the partitioned update.
    fn blocks(&self) -> Vec<(Vec<usize>, Range<usize>)> {
        vec![((0..self.n()).collect(), 0..self.m())]
    }
    fn eval(&self, x: &[f64], derivatives: bool) -> NlpEval;
    /// A name for row `row`'s family, for reporting infeasibility.
    fn row_family(&self, _row: usize) -> String {
        "constraint".into()
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    Converged,
    Infeasible,
    IterationLimit,
    Failed,
}

impl Status {
    pub fn name(self) -> &'static str {
        match self {
            Status::Converged => "converged",
            Status::Infeasible => "infeasible",
            Status::IterationLimit => "iteration_limit",
            Status::Failed => "failed",
        }
    }
}

#[derive(Debug, Clone)]
pub struct Settings {
    pub max_iterations: usize,
    pub feasibility_tol: f64,
    pub optimality_tol: f64,
    pub stationarity_tol: f64,
    pub initial_radius: f64,
    pub max_radius: f64,
    pub initial_penalty: f64,
    pub max_penalty: f64,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            max_iterations: 1000,
            feasibility_tol: 1e-7,
            optimality_tol: 1e-10,
            stationarity_tol: 1e-6,
            initial_radius: 0.5,
            max_radius: 10.0,
            initial_penalty: 10.0,
            max_penalty: 1e9,
        }
    }
}

/// One iteration, for progress display and logs.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Iteration {
    pub iteration: usize,
    pub cost: f64,
    /// Largest scaled constraint violation.
    pub violation: f64,
    /// ‖step‖∞ of the accepted step (0 when rejected).
    pub step: f64,
    pub radius: f64,
    pub penalty: f64,
    pub merit: f64,
    pub accepted: bool,
    pub seconds: f64,
}

#[derive(Debug, Clone)]
pub struct SolveResult {
    pub x: Vec<f64>,
    pub status: Status,
    pub iterations: usize,
    pub cost: f64,
    pub violation: f64,
    pub seconds: f64,
    /// Families still violated (infeasible or not converged).
    pub violated: Vec<String>,
    pub history: Vec<Iteration>,
    /// Non-zeros of the constraint Jacobian at the final point.
    pub jacobian_nonzeros: usize,
}

struct Point {
    x: Vec<f64>,
    ev: NlpEval,
    /// Scaled constraint values.
    gs: Vec<f64>,
}

/// How far row `i` (scaled value `g`) is from holding.
fn row_violation<N: Nlp>(nlp: &N, i: usize, g: f64) -> f64 {
    if nlp.is_equality(i) {
        g.abs()
    } else {
        g.max(0.0)
    }
}

fn violation<N: Nlp>(nlp: &N, gs: &[f64]) -> f64 {
    gs.iter()
        .enumerate()
        .map(|(i, &g)| row_violation(nlp, i, g))
        .fold(0.0, f64::max)
}

fn penalty_sum<N: Nlp>(nlp: &N, gs: &[f64]) -> f64 {
    gs.iter()
        .enumerate()
        .map(|(i, &g)| row_violation(nlp, i, g))
        .sum()
}

/// Solves `nlp` from `x0`; `progress` sees every iteration (and may stop the solve by
/// returning false).
pub fn solve<N: Nlp>(
    nlp: &N,
    x0: &[f64],
    st: &Settings,
    mut progress: impl FnMut(&Iteration) -> bool,
) -> SolveResult {
    let start = Instant::now();
    let n = nlp.n();
    let m = nlp.m();
    let (lo, hi) = (nlp.lower().to_vec(), nlp.upper().to_vec());
    let scale: Vec<f64> = (0..m).map(|i| 1.0 / nlp.row_scale(i)).collect();
    let eq: Vec<bool> = (0..m).map(|i| nlp.is_equality(i)).collect();
    let at = |x: Vec<f64>, deriv: bool| -> Point {
        let ev = nlp.eval(&x, deriv);
        let gs = ev.g.iter().zip(&scale).map(|(g, s)| g * s).collect();
        Point { x, ev, gs }
    };
    let x0: Vec<f64> = x0
        .iter()
        .enumerate()
        .map(|(i, v)| v.clamp(lo[i], hi[i]))
        .collect();
    let mut cur = at(x0, true);
    let mut blocks: Vec<(BlockBfgs, Range<usize>)> = nlp
        .blocks()
        .into_iter()
        .map(|(vars, rows)| (BlockBfgs::new(vars, 1e-4), rows))
        .collect();
    let learn_cost = !nlp.has_cost_hessian();
    let mut radius = st.initial_radius;
    let mut mu = st.initial_penalty;
    let mut history = Vec::new();
    let mut status = Status::IterationLimit;
    let mut lambda = vec![0.0; m];
    let mut iterations = 0;
    let finite = |p: &Point| p.ev.f.is_finite() && p.gs.iter().all(|g| g.is_finite());
    if !finite(&cur) {
        return finish(nlp, cur, Status::Failed, 0, start, history);
    }
    let mut stalled = 0;
    for it in 0..st.max_iterations {
        iterations = it + 1;
        let viol = violation(nlp, &cur.gs);
        let merit = cur.ev.f + mu * penalty_sum(nlp, &cur.gs);
        // ---- the elastic trust-region QP in (d, t, s⁺, s⁻)
        let t_build = Instant::now();
        let (qp, map) = build_qp(nlp, &cur, &blocks, &eq, &scale, &lo, &hi, radius, mu);
        let t_solve = Instant::now();
        let sol = qp.solve();
        if trace() {
            eprintln!(
                "  qp: {} vars, {} eq, {} ineq rows, {} P nnz; build {:.0} ms, solve {:.0} ms",
                qp.n,
                qp.b_eq.len(),
                qp.b_in.len(),
                qp.p.len(),
                (t_solve - t_build).as_secs_f64() * 1e3,
                t_solve.elapsed().as_secs_f64() * 1e3
            );
        }
        use clarabel::solver::SolverStatus as S;
        if !matches!(sol.status, S::Solved | S::AlmostSolved) {
            radius *= 0.25;
            if radius < 1e-12 {
                status = Status::Failed;
                break;
            }
            continue;
        }
        let d = &sol.x[..n];
        let step = d.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        // Multipliers of the scaled rows.
        let mut lam = vec![0.0; m];
        for (k, &row) in map.rows.iter().enumerate() {
            lam[row] = if eq[row] {
                sol.z_eq[map.eq_pos[k]]
            } else {
                sol.z_in[map.in_pos[k]]
            };
        }
        let pred = predicted_reduction(nlp, &cur, &qp, &sol.x, mu);
        // Stationarity of the scaled KKT system at the current point.
        let stationarity = stationarity(nlp, &cur, &lam, &scale, &lo, &hi);
        if trace() {
            eprintln!("it {it} viol {viol:.2e} pred {pred:.2e} step {step:.2e} stat {stationarity:.2e} f {} mu {mu:.1e} radius {radius:.1e}", cur.ev.f);
        }
        let converged = viol <= st.feasibility_tol
            && (pred <= st.optimality_tol * (1.0 + cur.ev.f.abs()) || step <= 1e-10)
            && stationarity <= st.stationarity_tol;
        if converged {
            status = Status::Converged;
            let rec = record(it, &cur, viol, 0.0, radius, mu, merit, true, start);
            progress(&rec);
            history.push(rec);
            break;
        }
        let trial_x: Vec<f64> = (0..n)
            .map(|i| (cur.x[i] + d[i]).clamp(lo[i], hi[i]))
            .collect();
        let mut trial = at(trial_x, false);
        let mut trial_merit = trial.ev.f + mu * penalty_sum(nlp, &trial.gs);
        let mut actual = merit - trial_merit;
        let mut rho = if pred > 0.0 { actual / pred } else { -1.0 };
        let mut step = step;
        if !(finite(&trial) && rho > 0.1 && actual > 0.0) && finite(&trial) {
            // Second-order correction (Nocedal & Wright §18.3): the linearisation missed
            // the constraints' curvature along d (the Maratos effect of the ℓ1 merit);
            // re-solve with the constraints' constant terms taken at x + d, shifted back.
            let shifted: Vec<f64> = linear_shift(&cur, &trial, d, &scale);
            let soc_point = Point {
                x: cur.x.clone(),
                ev: NlpEval {
                    g: Vec::new(),
                    ..cur.ev.clone()
                },
                gs: shifted,
            };
            let (qp2, _) = build_qp(nlp, &soc_point, &blocks, &eq, &scale, &lo, &hi, radius, mu);
            let sol2 = qp2.solve();
            if matches!(sol2.status, S::Solved | S::AlmostSolved) {
                let x2: Vec<f64> = (0..n)
                    .map(|i| (cur.x[i] + sol2.x[i]).clamp(lo[i], hi[i]))
                    .collect();
                let t2 = at(x2, false);
                let m2 = t2.ev.f + mu * penalty_sum(nlp, &t2.gs);
                if finite(&t2) && merit - m2 > 0.1 * pred && m2 < trial_merit {
                    step = sol2.x[..n].iter().fold(0.0f64, |a, v| a.max(v.abs()));
                    trial = t2;
                    trial_merit = m2;
                    actual = merit - trial_merit;
                    rho = actual / pred;
                }
            }
        }
        let accepted = finite(&trial) && rho > 0.1 && actual > 0.0;
        if accepted {
            let t_eval = Instant::now();
            let next = at(trial.x, true);
            if trace() {
                eprintln!(
                    "  eval with derivatives {:.0} ms",
                    t_eval.elapsed().as_secs_f64() * 1e3
                );
            }
            update_bfgs(nlp, &mut blocks, &cur, &next, &lam, &scale, learn_cost);
            if rho > 0.5 && step > 0.5 * radius {
                radius = (2.0 * radius).min(st.max_radius);
            }
            cur = next;
            stalled = 0;
        } else {
            radius *= if rho > 0.0 { 0.5 } else { 0.25 };
            stalled += 1;
        }
        lambda = lam;
        // Exact penalty needs μ above the multipliers of the rows the step satisfies
        // (an elastic row's multiplier is μ itself and says nothing). When the step
        // model has converged with the constraints still violated, the penalty is too
        // weak: raise it (TrajOpt's outer loop).
        let slack = map.slack_sum(&sol.x);
        let lam_sat = map
            .rows
            .iter()
            .map(|&r| lambda[r].abs())
            .filter(|l| *l < 0.99 * mu)
            .fold(0.0f64, f64::max);
        if accepted && slack <= st.feasibility_tol && lam_sat > mu / 1.5 {
            mu = (2.0 * lam_sat).min(10.0 * mu).min(st.max_penalty);
        } else if accepted && violation(nlp, &cur.gs) <= st.feasibility_tol && lam_sat < mu / 20.0 {
            // Feasible, and the penalty far above every multiplier: a penalty raised to
            // get here (up to 1e9) now only amplifies round-off in the constraints
            // (1e-10 × 1e9 outweighs the cost) and shrinks every step to nothing. Exact
            // penalty needs μ above the multipliers only; come down towards them.
            mu = (4.0 * lam_sat).max(mu / 10.0).max(st.initial_penalty);
        }
        let cur_viol = violation(nlp, &cur.gs);
        if cur_viol > st.feasibility_tol
            && slack > 0.0
            && (pred <= 1e-3 * (1.0 + merit.abs()) || radius < 1e-3)
        {
            let raised = (10.0 * mu).min(st.max_penalty);
            // A stronger penalty changes the model, so the region may grow again; at the
            // ceiling, regrowing it would only repeat the rejected steps forever.
            if raised > mu {
                radius = radius.max(1e-3);
            }
            mu = raised;
        }
        let rec = record(
            it,
            &cur,
            violation(nlp, &cur.gs),
            if accepted { step } else { 0.0 },
            radius,
            mu,
            cur.ev.f + mu * penalty_sum(nlp, &cur.gs),
            accepted,
            start,
        );
        let go_on = progress(&rec);
        history.push(rec);
        if !go_on {
            status = Status::Failed;
            break;
        }
        if radius < 1e-10 || stalled > 30 {
            // No step is accepted any more. Only a penalty at its ceiling makes that a
            // verdict of infeasibility; below it, the method has failed to progress.
            let infeasible = violation(nlp, &cur.gs) > st.feasibility_tol && mu >= st.max_penalty;
            status = if infeasible {
                Status::Infeasible
            } else {
                Status::Failed
            };
            break;
        }
        if mu >= st.max_penalty
            && violation(nlp, &cur.gs) > st.feasibility_tol
            && pred < 1e-9 * (1.0 + merit.abs())
        {
            status = Status::Infeasible;
            break;
        }
    }
    finish(nlp, cur, status, iterations, start, history)
}

#[allow(clippy::too_many_arguments)]
fn record(
    it: usize,
    p: &Point,
    violation: f64,
    step: f64,
    radius: f64,
    penalty: f64,
    merit: f64,
    accepted: bool,
    start: Instant,
) -> Iteration {
    Iteration {
        iteration: it,
        cost: p.ev.f,
        violation,
        step,
        radius,
        penalty,
        merit,
        accepted,
        seconds: start.elapsed().as_secs_f64(),
    }
}

fn finish<N: Nlp>(
    nlp: &N,
    cur: Point,
    status: Status,
    iterations: usize,
    start: Instant,
    history: Vec<Iteration>,
) -> SolveResult {
    let viol = violation(nlp, &cur.gs);
    let mut violated: Vec<String> = Vec::new();
    if status != Status::Converged {
        for (i, &g) in cur.gs.iter().enumerate() {
            if row_violation(nlp, i, g) > 1e-6 {
                let f = nlp.row_family(i);
                if !violated.contains(&f) {
                    violated.push(f);
                }
            }
        }
    }
    SolveResult {
        jacobian_nonzeros: cur.ev.jac.len(),
        cost: cur.ev.f,
        violation: viol,
        x: cur.x,
        status,
        iterations,
        seconds: start.elapsed().as_secs_f64(),
        violated,
        history,
    }
}

/// Which NLP rows made it into the QP and where their multipliers are.
struct RowMap {
    rows: Vec<usize>,
    eq_pos: Vec<usize>,
    in_pos: Vec<usize>,
    /// Slack variable ranges in the QP's x.
    slacks: Range<usize>,
}

impl RowMap {
    fn slack_sum(&self, x: &[f64]) -> f64 {
        x[self.slacks.clone()].iter().sum()
    }
}

#[allow(clippy::too_many_arguments)]
fn build_qp<N: Nlp>(
    nlp: &N,
    cur: &Point,
    blocks: &[(BlockBfgs, Range<usize>)],
    eq: &[bool],
    scale: &[f64],
    lo: &[f64],
    hi: &[f64],
    radius: f64,
    mu: f64,
) -> (Qp, RowMap) {
    let n = nlp.n();
    // Row-wise Jacobian (scaled) and the rows a step within the region could make active.
    let m = eq.len();
    let mut row_l1 = vec![0.0; m];
    for &(r, _, v) in &cur.ev.jac {
        row_l1[r] += (v * scale[r]).abs();
    }
    let keep: Vec<bool> = (0..m)
        .map(|r| eq[r] || cur.gs[r] + row_l1[r] * radius > -1e-9)
        .collect();
    let rows: Vec<usize> = (0..m).filter(|&r| keep[r]).collect();
    let mut pos = vec![usize::MAX; m];
    let (mut eq_pos, mut in_pos) = (Vec::new(), Vec::new());
    let (mut n_eq, mut n_in_rows) = (0, 0);
    for &r in &rows {
        if eq[r] {
            pos[r] = n_eq;
            eq_pos.push(n_eq);
            in_pos.push(usize::MAX);
            n_eq += 1;
        } else {
            pos[r] = n_in_rows;
            in_pos.push(n_in_rows);
            eq_pos.push(usize::MAX);
            n_in_rows += 1;
        }
    }
    // Variables: d (n), then elastic slacks only for the rows violated now: t for
    // inequalities, s⁺ and s⁻ for equalities. Every other row holds at d = 0 (which
    // the region and the bounds contain), so the QP is always feasible.
    let tol = 1e-12;
    let elastic: Vec<bool> = rows
        .iter()
        .map(|&r| {
            if eq[r] {
                cur.gs[r].abs() > tol
            } else {
                cur.gs[r] > tol
            }
        })
        .collect();
    let mut slot = vec![usize::MAX; m];
    let mut nv = n;
    for (k, &r) in rows.iter().enumerate() {
        if elastic[k] {
            slot[r] = nv;
            nv += if eq[r] { 2 } else { 1 };
        }
    }
    let mut qp = Qp {
        n: nv,
        q: vec![0.0; nv],
        ..Default::default()
    };
    qp.q[..n].copy_from_slice(&cur.ev.grad);
    for k in n..nv {
        qp.q[k] = mu;
    }
    qp.p.extend(cur.ev.hess.iter().copied());
    for (b, _) in blocks {
        let k = b.vars.len();
        for i in 0..k {
            for j in 0..k {
                let (gi, gj) = (b.vars[i], b.vars[j]);
                if gi <= gj {
                    qp.p.push((gi, gj, b.b[i * k + j]));
                }
            }
        }
    }
    for i in 0..n {
        qp.p.push((i, i, 1e-8));
    }
    for &(r, c, v) in &cur.ev.jac {
        if !keep[r] {
            continue;
        }
        let v = v * scale[r];
        if eq[r] {
            qp.eq.push((pos[r], c, v));
        } else {
            qp.ineq.push((pos[r], c, v));
        }
    }
    qp.b_eq = vec![0.0; n_eq];
    let mut b_in = vec![0.0; n_in_rows];
    for &r in &rows {
        let k = pos[r];
        let sl = slot[r];
        if eq[r] {
            // g + J d − s⁺ + s⁻ = 0
            if sl != usize::MAX {
                qp.eq.push((k, sl, -1.0));
                qp.eq.push((k, sl + 1, 1.0));
            }
            qp.b_eq[k] = -cur.gs[r];
        } else {
            // g + J d − t ≤ 0
            if sl != usize::MAX {
                qp.ineq.push((k, sl, -1.0));
            }
            b_in[k] = -cur.gs[r];
        }
    }
    let mut nrow = n_in_rows;
    // t, s⁺, s⁻ ≥ 0
    for k in n..nv {
        qp.ineq.push((nrow, k, -1.0));
        b_in.push(0.0);
        nrow += 1;
    }
    // Bounds and trust region on d.
    for i in 0..n {
        let up = (hi[i] - cur.x[i]).min(radius);
        let dn = (cur.x[i] - lo[i]).min(radius);
        qp.ineq.push((nrow, i, 1.0));
        b_in.push(up.max(0.0));
        nrow += 1;
        qp.ineq.push((nrow, i, -1.0));
        b_in.push(dn.max(0.0));
        nrow += 1;
    }
    qp.b_in = b_in;
    (
        qp,
        RowMap {
            rows,
            eq_pos,
            in_pos,
            slacks: n..nv,
        },
    )
}

/// `g(x + d) − J(x) d`, scaled: constant terms that make the linear model at x exact at
/// x + d.
fn linear_shift(cur: &Point, trial: &Point, d: &[f64], scale: &[f64]) -> Vec<f64> {
    let mut g = trial.gs.clone();
    for &(r, c, v) in &cur.ev.jac {
        g[r] -= v * scale[r] * d[c];
    }
    g
}

/// `m(0) − m(d)`: the QP objective (μ Σ slacks included) against the penalty of the
/// current violation.
fn predicted_reduction<N: Nlp>(nlp: &N, cur: &Point, qp: &Qp, x: &[f64], mu: f64) -> f64 {
    let mut quad = 0.0;
    for &(i, j, v) in &qp.p {
        let w = if i == j { 0.5 } else { 1.0 };
        quad += w * v * x[i] * x[j];
    }
    let lin: f64 = (0..qp.n).map(|k| qp.q[k] * x[k]).sum();
    mu * penalty_sum(nlp, &cur.gs) - (lin + quad)
}

fn stationarity<N: Nlp>(
    nlp: &N,
    cur: &Point,
    lam: &[f64],
    scale: &[f64],
    lo: &[f64],
    hi: &[f64],
) -> f64 {
    let n = nlp.n();
    let mut r = cur.ev.grad.clone();
    let mut jl = vec![0.0; n];
    for &(row, c, v) in &cur.ev.jac {
        jl[c] += lam[row] * v * scale[row];
    }
    for i in 0..n {
        r[i] += jl[i];
    }
    // Active bounds absorb the residual of the right sign.
    for i in 0..n {
        let at_lo = cur.x[i] <= lo[i] + 1e-9 && r[i] > 0.0;
        let at_hi = cur.x[i] >= hi[i] - 1e-9 && r[i] < 0.0;
        if at_lo || at_hi {
            r[i] = 0.0;
        }
    }
    // Relative to the larger of the two terms that must cancel: their sum can be no
    // more accurate than the QP's multipliers times the Jacobian (with degree-7 splines
    // entries reach 1e3-1e4, and a converged balance plan read 1e-5 against ∇f alone).
    let gmax = cur.ev.grad.iter().fold(1.0f64, |a, v| a.max(v.abs()));
    let jmax = jl.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    r.iter().fold(0.0f64, |a, v| a.max(v.abs())) / gmax.max(jmax)
}

fn update_bfgs<N: Nlp>(
    nlp: &N,
    blocks: &mut [(BlockBfgs, Range<usize>)],
    a: &Point,
    b: &Point,
    lam: &[f64],
    scale: &[f64],
    learn_cost: bool,
) {
    let n = nlp.n();
    let m = lam.len();
    // λᵀ∇g per block, from one pass over each Jacobian's triplets.
    let mut row_block = vec![usize::MAX; m];
    for (k, (_, rows)) in blocks.iter().enumerate() {
        for r in rows.clone() {
            row_block[r] = k;
        }
    }
    let block_grads = |p: &Point| -> Vec<Vec<f64>> {
        let mut g = vec![vec![0.0; n]; blocks.len()];
        for &(r, c, v) in &p.ev.jac {
            let k = row_block[r];
            if k != usize::MAX {
                g[k][c] += lam[r] * v * scale[r];
            }
        }
        g
    };
    let (ga, gb) = (block_grads(a), block_grads(b));
    for (k, (bf, _)) in blocks.iter_mut().enumerate() {
        let s: Vec<f64> = bf.vars.iter().map(|&v| b.x[v] - a.x[v]).collect();
        let y: Vec<f64> = bf
            .vars
            .iter()
            .map(|&v| {
                let cost = if learn_cost {
                    b.ev.grad[v] - a.ev.grad[v]
                } else {
                    0.0
                };
                gb[k][v] - ga[k][v] + cost
            })
            .collect();
        bf.update(&s, &y);
    }
}

#[cfg(test)]
mod tests;

/// `MULTICONTACT_TRACE=1` prints each iteration's QP size, timings and KKT measures.
fn trace() -> bool {
    static ON: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *ON.get_or_init(|| std::env::var_os("MULTICONTACT_TRACE").is_some())
}
