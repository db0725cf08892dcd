//! The Newton step on the QP's active set as the SQP uses it: its reach, its
//! second-order correction, its model's decrease and the ratio test that cuts it back.

use super::*;

/// The Newton step's reach (see `solve`), in lengths of the QP's step: at first, and
/// at most.
pub(super) const NEWTON_REACH_START: f64 = 2.0;

pub(super) const NEWTON_REACH_MAX: f64 = 1e3;

pub(super) const NEWTON_REACH_MIN: f64 = 1.5;

/// How far a Newton step on the active set may raise the violation: to this multiple of
/// the current violation or of the feasibility tolerance, whichever is larger (the
/// filter judges it as well).
///
/// With no increase allowed above the tolerance, most were refused late in a solve: the
/// rows' curvature breaks them by `½ κ ‖d‖²` along a step, and on cold `step` a Newton
/// step 1.5× the QP's (the reach it falls to once refused) broke the
/// acceleration-continuity rows by 4-8e-7 (scaled) against a tolerance of 1e-7; 67 of 91
/// were refused, and the QP's steps, on a model 30× too stiff along them, crawled. The
/// next step's QP takes such a violation back out, as it does the QP's own steps'. With
/// the band cold runs took 17 % fewer iterations at the same costs (`step` 162 → 116,
/// cartwheel_near case 3 719 → 427; walk case 1 540 → 601); a band on the tolerance
/// alone, `max(violation, 10 tol)`, allowed nothing from iterates at 1e-6 and took 183
/// on `step` (docs/benchmarks.md, session 43). With no limit at all, Newton steps broke
/// rows by 1e-5 for a cost below the optimum, and `step` cycled there (session 19).
pub const NEWTON_BAND: f64 = 10.0;

/// The decrease `−(gᵀd + ½ dᵀHd)` that the model with curvature `h` (upper-triangular
/// entries, over the QP's variables) predicts for the step `d` of the NLP's variables.
pub(super) fn newton_decrease(grad: &[f64], h: &[(usize, usize, f64)], d: &[f64]) -> f64 {
    let n = d.len();
    let lin: f64 = (0..n).map(|k| grad[k] * d[k]).sum();
    let quad: f64 = h
        .iter()
        .filter(|&&(i, j, _)| i < n && j < n)
        .map(|&(i, j, v)| if i == j { 0.5 } else { 1.0 } * v * d[i] * d[j])
        .sum();
    -(lin + quad)
}

/// The Newton trial `t` corrected to second order on its `active` set
/// ([`eqp::Newton::correction`]): its step and the point, or nothing when the correction is
/// refused or longer than the step it corrects.
#[allow(clippy::too_many_arguments)]
pub(super) fn newton_correction<N: Nlp>(
    nlp: &N,
    cur: &Point,
    t: &Point,
    qp: &Qp,
    map: &RowMap,
    active: &[bool],
    newton: &mut eqp::Newton,
    scale: &[f64],
    (lo, hi): (&[f64], &[f64]),
    at: &impl Fn(Vec<f64>, bool) -> Point,
) -> Option<(Vec<f64>, Point)> {
    let n = cur.x.len();
    let de: Vec<f64> = (0..n).map(|i| t.x[i] - cur.x[i]).collect();
    // On the held rows the correction aims at the QP's bound, which also takes up what
    // the Newton solve itself left on them (the QP's rows are `J d ≤ b`, b = −excess,
    // so the row there is `gs(cur) + b`); the other rows are not held.
    let (mut eq_missed, mut in_missed) = (vec![0.0; qp.b_eq.len()], vec![0.0; qp.b_in.len()]);
    for (k, &r) in map.rows.iter().enumerate() {
        if map.eq_pos[k] != usize::MAX {
            let q = map.eq_pos[k];
            eq_missed[q] = t.gs[r] - cur.gs[r] - qp.b_eq[q];
        } else {
            let q = map.in_pos[k];
            in_missed[q] = t.gs[r] - cur.gs[r] - qp.b_in[q];
        }
    }
    if trace() {
        // What the worst row's linearisation at `cur` missed at the trial.
        let mut missed: Vec<f64> = (0..t.gs.len()).map(|r| t.gs[r] - cur.gs[r]).collect();
        for &(r, c, v) in &cur.ev.jac {
            missed[r] -= v * scale[r] * de[c];
        }
        let worst = (0..t.gs.len())
            .max_by(|&a, &b| {
                row_violation(nlp, a, t.gs[a]).total_cmp(&row_violation(nlp, b, t.gs[b]))
            })
            .unwrap_or(0);
        let k = map.rows.iter().position(|&r| r == worst);
        let held = k.map(|k| map.eq_pos[k] != usize::MAX || active[map.in_pos[k]]);
        eprintln!(
            "  newton correction: worst row {} {:.2e} (at the point {:.2e}, missed {:.2e}; in the QP {}, held {:?})",
            nlp.row_label(worst),
            t.gs[worst],
            cur.gs[worst],
            missed[worst],
            k.is_some(),
            held
        );
    }
    let p = newton
        .correction((&eq_missed, &in_missed))
        .inspect_err(|why| {
            if trace() {
                eprintln!("  newton correction: refused, {why:?}");
            }
        })
        .ok()?;
    // A correction longer than the step it corrects has left the region where the
    // rows' curvature made it: late on `step` such corrections (4× the step, in cheap
    // directions of the curvature's metric) raised the violation 2e-6 → 6e-5 (and taken
    // least-norm in the region's metric instead, to 0.6). Taken at any length on cold
    // `step` (session 43), 67 of the 83 evaluated were refused (the violation rising to
    // as much as 60) and the path was the same.
    let p = &p[..n];
    if scaled_step(nlp, p) > scaled_step(nlp, &de) {
        if trace() {
            eprintln!(
                "  newton correction: {:.2e} long against the step's {:.2e}, not taken",
                scaled_step(nlp, p),
                scaled_step(nlp, &de)
            );
        }
        return None;
    }
    let x: Vec<f64> = (0..n)
        .map(|i| (t.x[i] + p[i]).clamp(lo[i], hi[i]))
        .collect();
    let dc = (0..n).map(|i| x[i] - cur.x[i]).collect();
    Some((dc, at(x, false)))
}

/// The largest β in [0, 1] for which `d + β (e − d)` stays within the bounds and a
/// region of `region(i)` per variable (d itself within them).
pub(super) fn box_ratio(
    cur: &Point,
    (lo, hi): (&[f64], &[f64]),
    d: &[f64],
    e: &[f64],
    region: impl Fn(usize) -> f64,
) -> f64 {
    (0..d.len()).fold(1.0f64, |a, i| {
        let [up, down] = bound_room(cur, lo, hi, region(i), i);
        let room = if e[i] > d[i] { up - d[i] } else { down + d[i] };
        let along = (e[i] - d[i]).abs();
        if along > 0.0 {
            a.min(room.max(0.0) / along)
        } else {
            a
        }
    })
}
