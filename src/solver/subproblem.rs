//! The step QP: which rows and bounds it holds, its elastic slacks, its model Hessian,
//! how accurately it is solved, and the cost decrease its model predicts.

use super::*;

/// The step QPs' tolerance far from a solution (see [`qp_tolerance`]).
pub(super) const LOOSE_QP_TOL: f64 = 1e-6;

/// How accurately the next step's QP is solved: far from a KKT point a step is only
/// judged by the filter on the functions themselves, so its QP need not be solved to
/// the 1e-10 the convergence test needs. The tolerance is a thousandth of the larger of
/// the stationarity and the violation just measured, and small enough that the
/// objective's error (Clarabel's gap, relative to the model's size `model_size`) stays
/// below a hundredth of the predicted decrease `pred`; it lies between the tight
/// tolerance and [`LOOSE_QP_TOL`].
pub(super) fn qp_tolerance(kkt: f64, pred: f64, model_size: f64) -> f64 {
    let by_kkt = 1e-3 * kkt;
    let by_pred = 1e-2 * pred.abs() / (1.0 + model_size);
    let tol = by_kkt.min(by_pred);
    if tol.is_nan() {
        return qp::TIGHT_TOL;
    }
    tol.clamp(qp::TIGHT_TOL, LOOSE_QP_TOL)
}

/// Which NLP rows made it into the QP and where their multipliers are.
pub(super) struct RowMap {
    pub(super) rows: Vec<usize>,
    pub(super) eq_pos: Vec<usize>,
    pub(super) in_pos: Vec<usize>,
    /// Slack variable ranges in the QP's x.
    pub(super) slacks: Range<usize>,
    /// Each variable's upper and lower bound row among the QP's inequality rows
    /// (`usize::MAX` when screened out).
    pub(super) bound_pos: Vec<[usize; 2]>,
}

impl RowMap {
    pub(super) fn slack_sum(&self, x: &[f64]) -> f64 {
        x[self.slacks.clone()].iter().sum()
    }
}

#[allow(clippy::too_many_arguments)]
pub(super) fn build_qp<N: Nlp>(
    nlp: &N,
    cur: &Point,
    blocks: &[(BlockBfgs, Range<usize>)],
    eq: &[bool],
    scale: &[f64],
    lo: &[f64],
    hi: &[f64],
    radius: f64,
    mu: f64,
    reach: f64,
    forced: &[bool],
    screen: Option<&Screen>,
    tolerated: f64,
) -> (Qp, RowMap) {
    let n = nlp.n();
    // What the QP asks of each row: to hold up to `tolerated` (see TOLERATED), so that
    // a row within it asks no repair and one beyond it only the excess.
    let excess = |r: usize| {
        let g = cur.gs[r];
        if eq[r] {
            g - g.clamp(-tolerated, tolerated)
        } else {
            g - g.clamp(0.0, tolerated)
        }
    };
    // Row-wise Jacobian (scaled) and the rows a step of length `reach` could make active
    // (plus the `forced` ones, which an earlier solve's step violated).
    // The region is |dᵢ| ≤ radius · scaleᵢ, so a row's reach weighs each column by its
    // variable's scale (a duration's is 0.1 s, an epigraph variable's its function's unit).
    let m = eq.len();
    let var_scale: Vec<f64> = (0..n).map(|i| nlp.variable_scale(i)).collect();
    let mut row_l1 = vec![0.0; m];
    for &(r, c, v) in &cur.ev.jac {
        row_l1[r] += (v * scale[r]).abs() * var_scale[c];
    }
    let within = |r: usize| screen.is_none_or(|_| cur.gs[r] > -SCREEN);
    let keep: Vec<bool> = (0..m)
        .map(|r| eq[r] || forced[r] || (within(r) && cur.gs[r] + row_l1[r] * reach > -1e-9))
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
                excess(r).abs() > tol
            } else {
                excess(r) > tol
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
    // The blocks' augmentation ½ σᵣ (aᵣ·d + cᵣ)²: its quadratic part is in the blocks.
    let sigma = augmentation_weights(blocks, m);
    for &(r, c, v) in &cur.ev.jac {
        if sigma[r] != 0.0 {
            qp.q[c] += sigma[r] * excess(r) * v * scale[r];
        }
    }
    for k in n..nv {
        qp.q[k] = mu;
    }
    qp.p = model_hessian(cur, blocks, n, false);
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
            qp.b_eq[k] = -excess(r);
        } else {
            // g + J d − t ≤ 0
            if sl != usize::MAX {
                qp.ineq.push((k, sl, -1.0));
            }
            b_in[k] = -excess(r);
        }
    }
    let mut nrow = n_in_rows;
    // t, s⁺, s⁻ ≥ 0
    for k in n..nv {
        qp.ineq.push((nrow, k, -1.0));
        b_in.push(0.0);
        nrow += 1;
    }
    // Bounds and trust region on d: with a screen, only those within SCREEN of binding
    // (in their variable's scale) or forced.
    let mut bound_pos = vec![[usize::MAX; 2]; n];
    for i in 0..n {
        let room = bound_room(cur, lo, hi, radius * var_scale[i], i);
        for (side, (sign, b)) in [(1.0, room[0]), (-1.0, room[1])].into_iter().enumerate() {
            let kept = screen.is_none_or(|sc| sc.bounds[2 * i + side] || b < SCREEN * var_scale[i]);
            if kept {
                qp.ineq.push((nrow, i, sign));
                b_in.push(b);
                bound_pos[i][side] = nrow;
                nrow += 1;
            }
        }
    }
    qp.b_in = b_in;
    if qp::dumping() {
        label_qp(nlp, &mut qp, &rows, &elastic, n, &bound_pos);
    }
    (
        qp,
        RowMap {
            rows,
            eq_pos,
            in_pos,
            slacks: n..nv,
            bound_pos,
        },
    )
}

/// The model's Hessian over d (upper-triangular entries): the point's own (the cost's
/// curvature, or with whole blocks their sum's correction), the blocks' (their convex
/// part, or with `unclipped` the computed matrices they were made from, and then no
/// correction), and 1e-8 on the diagonal.
pub(super) fn model_hessian(
    cur: &Point,
    blocks: &[(BlockBfgs, Range<usize>)],
    n: usize,
    unclipped: bool,
) -> Vec<(usize, usize, f64)> {
    // With the blocks whole the point's Hessian is their sum's correction (see
    // `convexity`), which the unclipped model leaves out.
    let whole = blocks.iter().any(|(b, _)| b.whole);
    let mut p = if unclipped && whole {
        Vec::new()
    } else {
        cur.ev.hess.clone()
    };
    push_blocks(&mut p, blocks, n, unclipped);
    p
}

/// The diagonal the model adds to its blocks: definite wherever they are semidefinite.
pub(super) const MODEL_DIAGONAL: f64 = 1e-8;

/// Appends the blocks' upper-triangular entries (their models, or with `unclipped` the
/// computed matrices they were made from) and [`MODEL_DIAGONAL`] over `n` variables.
pub(super) fn push_blocks(
    p: &mut Vec<(usize, usize, f64)>,
    blocks: &[(BlockBfgs, Range<usize>)],
    n: usize,
    unclipped: bool,
) {
    for (b, _) in blocks {
        let k = b.vars.len();
        let m = match (&b.raw, unclipped) {
            (Some(raw), true) => raw,
            _ => b.model(),
        };
        for i in 0..k {
            for j in 0..k {
                let (gi, gj) = (b.vars[i], b.vars[j]);
                if gi <= gj {
                    p.push((gi, gj, m[i * k + j]));
                }
            }
        }
    }
    p.extend((0..n).map(|i| (i, i, MODEL_DIAGONAL)));
}

/// How far variable `i` may move up and down in the QP: to its bound, and at most
/// `region` (never negative).
pub(super) fn bound_room(cur: &Point, lo: &[f64], hi: &[f64], region: f64, i: usize) -> [f64; 2] {
    [
        (hi[i] - cur.x[i]).min(region).max(0.0),
        (cur.x[i] - lo[i]).min(region).max(0.0),
    ]
}

/// Names the rows and variables of a QP from [`build_qp`] in its own order: the kept
/// rows, the slacks' sign rows, then each variable's upper and lower bound row.
pub(super) fn label_qp<N: Nlp>(
    nlp: &N,
    qp: &mut Qp,
    rows: &[usize],
    elastic: &[bool],
    n: usize,
    bound_pos: &[[usize; 2]],
) {
    let eq = |r: usize| nlp.is_equality(r);
    qp.eq_labels = rows
        .iter()
        .filter(|&&r| eq(r))
        .map(|&r| nlp.row_label(r))
        .collect();
    qp.in_labels = rows
        .iter()
        .filter(|&&r| !eq(r))
        .map(|&r| nlp.row_label(r))
        .collect();
    qp.var_labels = (0..n).map(|i| nlp.variable_label(i)).collect();
    for (k, &r) in rows.iter().enumerate() {
        if elastic[k] {
            let signs: &[&str] = if eq(r) { &["s+", "s-"] } else { &["t"] };
            for s in signs {
                qp.var_labels.push(format!("{s} of {}", nlp.row_label(r)));
            }
        }
    }
    for k in n..qp.n {
        let v = qp.var_labels[k].clone();
        qp.in_labels.push(format!("{v} >= 0"));
    }
    for (i, pos) in bound_pos.iter().enumerate() {
        let v = &qp.var_labels[i];
        if pos[0] != usize::MAX {
            qp.in_labels.push(format!("upper bound of {v}"));
        }
        if pos[1] != usize::MAX {
            qp.in_labels.push(format!("lower bound of {v}"));
        }
    }
}

/// The share of `feasibility_tol` (scaled) a row may stay off in the step QPs: a row
/// within it is asked only not to get worse, one beyond it to come back to it. Asked to
/// hold exactly, rows off by ~1e-9 (far inside the tolerance) made a cold `step`'s steps
/// for its last 350 of 483 iterations: h-type steps of 1.6e-4 through the ill-conditioned
/// closure rows, whose curvature broke them again, while the cost moved by 7e-6
/// (relative). With the curvature kept (`CurvatureAt`) it converged in 373 iterations,
/// and with a tenth tolerated as well in 297 (one run each).
pub(super) const TOLERATED: f64 = 0.1;

/// `−(∇fᵀd + ½ dᵀBd)`: the cost decrease the QP's model predicts for the step `x[..n]`.
/// The blocks' augmentation (`½ σᵣ (aᵣ·d + cᵣ)²`, zero where the rows hold) is not part
/// of the cost's model and is left out.
pub(super) fn model_cost_reduction(
    cur: &Point,
    qp: &Qp,
    x: &[f64],
    n: usize,
    blocks: &[(BlockBfgs, Range<usize>)],
    scale: &[f64],
) -> f64 {
    let mut quad = 0.0;
    for &(i, j, v) in &qp.p {
        if i < n && j < n {
            let w = if i == j { 0.5 } else { 1.0 };
            quad += w * v * x[i] * x[j];
        }
    }
    let lin: f64 = (0..n).map(|k| cur.ev.grad[k] * x[k]).sum();
    let sigma = augmentation_weights(blocks, cur.gs.len());
    let mut ad = vec![0.0; sigma.len()];
    for &(r, c, v) in &cur.ev.jac {
        if sigma[r] != 0.0 {
            ad[r] += v * scale[r] * x[c];
        }
    }
    let augmentation: f64 = sigma.iter().zip(&ad).map(|(s, a)| 0.5 * s * a * a).sum();
    -(lin + quad) + augmentation
}
