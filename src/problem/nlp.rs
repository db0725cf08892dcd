//! The motion problem as the solver's NLP: cost `Σ r²` with its Gauss-Newton model,
//! rows scaled by their units, one quasi-Newton block per interval and boundary.

use super::Problem;
use crate::solver::{Nlp, NlpEval};
use crate::trajectory::params::ParamKind;
use std::ops::Range;

/// A phase duration moves a tenth as far per step as the other variables (seconds
/// against radians). Every time derivative scales with `1/T`, so the rows most curved
/// along a step are the ones that hold `c''/T²` (acceleration continuity at the phase
/// boundaries): walk's late steps broke them by 0.37 at a step of 2e-3, and the region
/// stayed at 5e-4-2e-3 for every variable. With durations at a tenth, walk reached a
/// cost of 4 439 after 250 iterations in 628 s, against 5 255 in 767 s (README,
/// "Session 7").
const DURATION_TRUST_SCALE: f64 = 0.1;

impl Problem {
    /// `Σ_j (τ_max,j / 10)² · Σ T_initial` (N² m² s): the cost's unit in the solver.
    pub fn cost_reference(&self) -> f64 {
        let t: f64 = self.sc.phases.iter().map(|p| p.duration.initial).sum();
        let tau: f64 = self
            .sc
            .model
            .joints
            .iter()
            .map(|j| (0.1 * j.torque).powi(2))
            .sum();
        (tau * t).max(1e-12)
    }
}

impl Nlp for Problem {
    fn n(&self) -> usize {
        self.n_vars()
    }
    fn m(&self) -> usize {
        self.rows.len()
    }
    fn lower(&self) -> &[f64] {
        Problem::lower(self)
    }
    fn upper(&self) -> &[f64] {
        Problem::upper(self)
    }
    fn is_equality(&self, row: usize) -> bool {
        self.rows[row].equality
    }
    fn row_scale(&self, row: usize) -> f64 {
        self.rows[row].scale
    }
    fn has_cost_hessian(&self) -> bool {
        true
    }
    fn blocks(&self) -> Vec<(Vec<usize>, Range<usize>)> {
        // Linear rows have no curvature to learn.
        self.curved_blocks()
            .into_iter()
            .map(|b| (self.blocks[b].locals.clone(), self.blocks[b].rows.clone()))
            .collect()
    }
    fn lagrangian_hessians(&self, x: &[f64], w: &[f64]) -> Option<Vec<Vec<f64>>> {
        let all: Vec<usize> = (0..self.curved_blocks().len()).collect();
        self.lagrangian_hessians_of(x, w, &all)
    }
    fn lagrangian_hessians_of(
        &self,
        x: &[f64],
        w: &[f64],
        which: &[usize],
    ) -> Option<Vec<Vec<f64>>> {
        // Each interval's cost residuals share the interval block's locals, so the cost's
        // curvature splits into the interval blocks' shares (whole, not Gauss-Newton's).
        if !self.cost_blocks_match_intervals() {
            return None;
        }
        // `which` counts the blocks of `blocks()`, the curved ones.
        let curved = self.curved_blocks();
        let chosen: Vec<usize> = which.iter().map(|&k| curved[k]).collect();
        let cost_weight = 1.0 / self.cost_reference();
        Some(self.weighted_row_hessians(x, w, &chosen, Some(cost_weight)))
    }
    fn opposed_row(&self, row: usize) -> Option<usize> {
        self.opposed[row]
    }
    fn row_family(&self, row: usize) -> String {
        self.rows[row].family.name().to_string()
    }
    fn variable_scale(&self, i: usize) -> f64 {
        if let Some(s) = self.aux_trust_scale(i) {
            return s;
        }
        match self.map.kinds[i] {
            ParamKind::Duration { .. } => DURATION_TRUST_SCALE,
            _ => 1.0,
        }
    }
    fn variable_label(&self, i: usize) -> String {
        match self.aux_row(i) {
            Some(r) => format!("remainder bound of {}", self.row_label(r)),
            None => self.map.describe(&self.sc, i),
        }
    }
    fn row_label(&self, row: usize) -> String {
        let r = &self.rows[row];
        format!("{} phase {} ({})", r.family.name(), r.phase, r.label)
    }
    fn eval(&self, x: &[f64], derivatives: bool) -> NlpEval {
        let mut ev = self.evaluate(x, derivatives);
        // The cost in units of a reference (every joint at a tenth of its torque limit for
        // the initial total duration), so that multipliers and penalties are O(1)-O(1e3)
        // instead of O(1e6): the QPs stay well conditioned.
        let w = 1.0 / self.cost_reference().sqrt();
        for r in &mut ev.residuals {
            *r *= w;
        }
        for t in &mut ev.residual_jacobian {
            t.2 *= w;
        }
        ev.cost *= w * w;
        let mut hess = Vec::new();
        let mut grad = vec![0.0; x.len()];
        if derivatives {
            grad = ev.cost_gradient(x.len());
            // Gauss-Newton 2 JᵣᵀJᵣ, block by block: a block's residuals share its locals.
            let mut by_row: Vec<Vec<(usize, f64)>> = vec![Vec::new(); self.n_residuals];
            for &(r, c, v) in &ev.residual_jacobian {
                by_row[r].push((c, v));
            }
            for b in &self.cost_blocks {
                let loc = &b.locals;
                let k = loc.len();
                let mut pos = std::collections::HashMap::with_capacity(k);
                for (i, &g) in loc.iter().enumerate() {
                    pos.insert(g, i);
                }
                let mut h = vec![0.0; k * k];
                for r in b.rows.clone() {
                    let row = &by_row[r];
                    for &(ci, vi) in row {
                        let pi = pos[&ci];
                        for &(cj, vj) in row {
                            h[pi * k + pos[&cj]] += 2.0 * vi * vj;
                        }
                    }
                }
                for i in 0..k {
                    for j in 0..k {
                        let (gi, gj) = (loc[i], loc[j]);
                        if gi <= gj && h[i * k + j] != 0.0 {
                            hess.push((gi, gj, h[i * k + j]));
                        }
                    }
                }
            }
        }
        NlpEval {
            f: ev.cost,
            grad,
            g: ev.values,
            jac: ev.jacobian,
            hess,
        }
    }
}
