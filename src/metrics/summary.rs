//! Summaries of replays: per segment the drift at its end and the worst contact
//! quantities inside it; for the whole motion the maxima, the time to divergence and
//! the fitted growth rate of the drift.

use crate::sim::replay::{Run, Step};
use serde::Serialize;
use std::collections::HashMap;

/// When the whole-motion replay counts as diverged: base drift past either value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Divergence {
    /// m
    pub position: f64,
    /// rad
    pub angle: f64,
}

impl Default for Divergence {
    fn default() -> Self {
        Divergence {
            position: 0.05,
            angle: 0.2,
        }
    }
}

/// Contact quantities judged over a replay (stance bodies only).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ContactSummary {
    /// m
    pub slip: f64,
    /// m
    pub separation: f64,
    pub min_simulated_margin: f64,
    pub min_planned_margin: f64,
    /// Steps with a link touching a surface outside any planned stance.
    pub unplanned_steps: usize,
    /// Longest time (s) a body in planned stance carried no simulated normal force
    /// without a break: what stands behind a simulated margin of −1 (a foot landing a
    /// few steps late reads −1 as much as one that never lands).
    pub longest_unloaded: f64,
}

fn contact_summary(start: f64, steps: &[Step]) -> ContactSummary {
    let mut c = ContactSummary {
        slip: 0.0,
        separation: 0.0,
        min_simulated_margin: 1.0,
        min_planned_margin: 1.0,
        unplanned_steps: 0,
        longest_unloaded: 0.0,
    };
    // Per stance body: when its current unloaded run began. A step stands for the
    // interval since the previous one (the replay's start for the first).
    let mut unloaded_since: HashMap<usize, f64> = HashMap::new();
    let mut previous_t = start;
    for s in steps {
        unloaded_since.retain(|body, _| s.metrics.bodies.iter().any(|b| b.body == *body));
        for b in &s.metrics.bodies {
            c.slip = c.slip.max(b.slip);
            c.separation = c.separation.max(b.separation);
            if b.arriving {
                // The step straddles its touchdown; an unloaded run starts after it.
                continue;
            }
            c.min_simulated_margin = c.min_simulated_margin.min(b.simulated_margin);
            if b.simulated[0] > 0.0 {
                unloaded_since.remove(&b.body);
            } else {
                let since = *unloaded_since.entry(b.body).or_insert(previous_t);
                c.longest_unloaded = c.longest_unloaded.max(s.t - since);
            }
        }
        c.min_planned_margin = c.min_planned_margin.min(s.metrics.planned_point_margin);
        c.unplanned_steps += usize::from(!s.metrics.unplanned.is_empty());
        previous_t = s.t;
    }
    c
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SegmentSummary {
    pub start: f64,
    pub end: f64,
    /// The phase this segment is (for per-phase segments).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub phase: Option<usize>,
    /// Drift at the segment's end: m, rad, rad (max over joints).
    pub base_position: f64,
    pub base_angle: f64,
    pub joint: f64,
    pub contacts: ContactSummary,
    /// The same window replayed by an ideal engine (`sim::ideal`: the model's own
    /// dynamics with exact contacts, fed as Rapier is): what any such engine drifts at
    /// the replay's time step, so that the rest is Rapier's. Windows of open-loop replays
    /// of the sampled torques from the half-step velocity only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ideal_engine: Option<crate::metrics::step::Drift>,
}

pub fn summarize_segment(run: &Run, phase: Option<usize>) -> SegmentSummary {
    let (p, a, j) = run.last().map_or((0.0, 0.0, 0.0), |s| {
        (
            s.metrics.base_position,
            s.metrics.base_angle,
            s.metrics.joint,
        )
    });
    SegmentSummary {
        start: run.start,
        end: run.end,
        phase,
        base_position: p,
        base_angle: a,
        joint: j,
        contacts: contact_summary(run.start, &run.steps),
        ideal_engine: None,
    }
}

/// An exponential fit `e(t) ≈ e₀·exp(λ t)` of the base position drift.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GrowthFit {
    /// 1/s
    pub rate: f64,
    /// The span fitted (s).
    pub from: f64,
    pub to: f64,
    pub samples: usize,
}

/// Below this the drift is the engine's first error, not yet the unstable mode.
pub const GROWTH_FIT_FLOOR: f64 = 1e-4;

/// Least-squares line through `ln e` where `floor ≤ e ≤ ceiling`, up to the first time
/// `e` passes the ceiling; `None` with fewer than 20 samples or under 0.05 s.
pub fn fit_growth(ts: &[f64], es: &[f64], floor: f64, ceiling: f64) -> Option<GrowthFit> {
    let end = es.iter().position(|&e| e > ceiling).unwrap_or(es.len());
    let pts: Vec<(f64, f64)> = ts[..end]
        .iter()
        .zip(&es[..end])
        .filter(|(_, &e)| e >= floor)
        .map(|(&t, &e)| (t, e.ln()))
        .collect();
    if pts.len() < 20 {
        return None;
    }
    let (from, to) = (pts[0].0, pts[pts.len() - 1].0);
    if to - from < 0.05 {
        return None;
    }
    let n = pts.len() as f64;
    let mt = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxy: f64 = pts.iter().map(|p| (p.0 - mt) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mt).powi(2)).sum();
    Some(GrowthFit {
        rate: sxy / sxx,
        from,
        to,
        samples: pts.len(),
    })
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WholeSummary {
    /// How far the replay ran (s) and when it stopped for a fall.
    pub replayed: f64,
    pub fell: Option<f64>,
    /// Maxima over the replay: m, rad, rad.
    pub base_position: f64,
    pub base_angle: f64,
    pub joint: f64,
    pub final_base_position: f64,
    pub final_base_angle: f64,
    pub final_joint: f64,
    /// First time the base drift passes the divergence thresholds (`None`: never).
    pub time_to_divergence: Option<f64>,
    pub growth: Option<GrowthFit>,
    /// Contact quantities up to the divergence time.
    pub contacts: ContactSummary,
}

pub fn summarize_whole(run: &Run, div: Divergence) -> WholeSummary {
    let ts: Vec<f64> = run.steps.iter().map(|s| s.t).collect();
    let es: Vec<f64> = run.steps.iter().map(|s| s.metrics.base_position).collect();
    let diverged = run
        .steps
        .iter()
        .find(|s| s.metrics.base_position > div.position || s.metrics.base_angle > div.angle)
        .map(|s| s.t);
    let max = |f: &dyn Fn(&crate::metrics::step::StepMetrics) -> f64| {
        run.steps
            .iter()
            .map(|s| f(&s.metrics))
            .fold(0.0f64, f64::max)
    };
    let last = run.last();
    let until = run
        .steps
        .iter()
        .position(|s| diverged.is_some_and(|d| s.t > d))
        .unwrap_or(run.steps.len());
    WholeSummary {
        replayed: run.end - run.start,
        fell: run.fell,
        base_position: max(&|m| m.base_position),
        base_angle: max(&|m| m.base_angle),
        joint: max(&|m| m.joint),
        final_base_position: last.map_or(0.0, |s| s.metrics.base_position),
        final_base_angle: last.map_or(0.0, |s| s.metrics.base_angle),
        final_joint: last.map_or(0.0, |s| s.metrics.joint),
        time_to_divergence: diverged,
        growth: fit_growth(&ts, &es, GROWTH_FIT_FLOOR, div.position),
        contacts: contact_summary(run.start, &run.steps[..until]),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::step::{BodyMetrics, StepMetrics};

    /// A step at `t` whose stance bodies carry the normal forces `normals` (body, N).
    fn step(t: f64, normals: &[(usize, f64)]) -> Step {
        let bodies = normals
            .iter()
            .map(|&(body, f)| BodyMetrics {
                body,
                slip: 0.0,
                separation: 0.0,
                simulated: [f, 0.0],
                planned: [100.0, 0.0],
                simulated_margin: crate::metrics::step::margin(1.0, f, 0.0),
                planned_margin: 1.0,
                arriving: false,
            })
            .collect();
        Step {
            t,
            phase: 0,
            q: vec![],
            qd: vec![],
            tau: vec![],
            feedback: vec![],
            contacts: vec![],
            metrics: StepMetrics {
                base_position: 0.0,
                base_angle: 0.0,
                joint: 0.0,
                joints: vec![],
                bodies,
                unplanned: vec![],
                planned_point_margin: 1.0,
            },
        }
    }

    #[test]
    fn longest_unloaded_is_the_longest_unbroken_run_per_body() {
        let dt = 1e-3;
        // Body 0: unloaded for steps 1-3 (3 ms), loaded, then unloaded for step 6 (1 ms).
        // Body 1: enters stance at step 4 unloaded for 2 ms, then leaves stance while
        // still unloaded; its run ends there and must not join a later one.
        let forces: [&[(usize, f64)]; 9] = [
            &[(0, 10.0)],
            &[(0, 0.0)],
            &[(0, 0.0)],
            &[(0, 0.0)],
            &[(0, 5.0), (1, 0.0)],
            &[(0, 5.0), (1, 0.0)],
            &[(0, 0.0)],
            &[(0, 5.0)],
            &[(0, 5.0), (1, 0.0)],
        ];
        let steps: Vec<Step> = forces
            .iter()
            .enumerate()
            .map(|(k, f)| step(2.0 + (k + 1) as f64 * dt, f))
            .collect();
        let c = contact_summary(2.0, &steps);
        assert!(
            (c.longest_unloaded - 3e-3).abs() < 1e-12,
            "{}",
            c.longest_unloaded
        );
        assert_eq!(c.min_simulated_margin, -1.0);
        // Unloaded from a replay's very first step: the run counts that step's interval
        // from the replay's start.
        let c = contact_summary(2.001, &steps[1..4]);
        assert!(
            (c.longest_unloaded - 3e-3).abs() < 1e-12,
            "{}",
            c.longest_unloaded
        );
        let loaded: Vec<Step> = (1..4).map(|k| step(k as f64 * dt, &[(0, 1.0)])).collect();
        assert_eq!(contact_summary(0.0, &loaded).longest_unloaded, 0.0);
    }
}
