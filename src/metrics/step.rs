//! What is measured at every replay step: drift from the plan, and per stance body the
//! slip, separation and friction-cone margins (planned and simulated).

use crate::model::kinematics::{contact_frame, contact_point, forward_kinematics};
use crate::model::{Scenario, Workspace};
use crate::sim::reference::Sample;
use crate::sim::world::SimContact;

/// DESIGN.md's margin: `(μ f_n − |f_t|) / (μ f_n)` where `f_n > 0`, else −1.
pub fn margin(mu: f64, normal: f64, tangential: f64) -> f64 {
    if normal > 0.0 {
        (mu * normal - tangential.abs()) / (mu * normal)
    } else {
        -1.0
    }
}

/// One stance body at one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyMetrics {
    pub body: usize,
    /// Tangential displacement (m) of the body's frame since it entered stance in this
    /// replay (or since the replay began).
    pub slip: f64,
    /// Largest normal gap (m) of its contact points above the stance target's line
    /// (0 when touching or pressed in).
    pub separation: f64,
    /// Simulated force on the body (sum over its contact points), normal and tangential
    /// along the stance target.
    pub simulated: [f64; 2],
    pub planned: [f64; 2],
    /// Margins of the per-body sums (per-point friction is not unique in either model).
    pub simulated_margin: f64,
    pub planned_margin: f64,
    /// The body's stance began inside this step: the plan has it in swing at the step's
    /// start, so the step ran under the swing's torques and its impulse covers part of a
    /// step of stance at most. Its simulated force is recorded but not judged.
    pub arriving: bool,
}

#[derive(Debug, Clone, PartialEq)]
pub struct StepMetrics {
    /// |base position − plan| (m), |base angle − plan| (rad), max |joint − plan| (rad).
    pub base_position: f64,
    pub base_angle: f64,
    pub joint: f64,
    pub joints: Vec<f64>,
    pub bodies: Vec<BodyMetrics>,
    /// Links touching a surface outside any planned stance.
    pub unplanned: Vec<usize>,
    /// Lowest planned per-point margin among the stance points.
    pub planned_point_margin: f64,
}

/// How far a configuration is from the plan's.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Drift {
    /// |base position − plan| (m).
    pub base_position: f64,
    /// |base angle − plan| (rad).
    pub base_angle: f64,
    /// max |joint − plan| (rad).
    pub joint: f64,
}

/// The drift of configuration `q` from the plan's `plan_q` (model convention).
pub fn drift(q: &[f64], plan_q: &[f64]) -> Drift {
    Drift {
        base_position: (q[0] - plan_q[0]).hypot(q[1] - plan_q[1]),
        base_angle: (q[2] - plan_q[2]).abs(),
        joint: q[3..]
            .iter()
            .zip(&plan_q[3..])
            .fold(0.0f64, |a, (x, y)| a.max((x - y).abs())),
    }
}

/// Where each stance body was when its stance began, for slip.
pub struct StanceTracker {
    phase: usize,
    origin: Vec<Option<[f64; 2]>>,
}

impl StanceTracker {
    pub fn new(sc: &Scenario, ws: &mut Workspace<f64>, first: &Sample) -> StanceTracker {
        let m = &sc.model;
        forward_kinematics(m, ws, &first.q);
        let mut origin = vec![None; m.contacts.len()];
        for s in &sc.phases[first.phase].stances {
            let f = contact_frame(m, ws, s.body);
            origin[s.body] = Some([f[0], f[1]]);
        }
        StanceTracker {
            phase: first.phase,
            origin,
        }
    }
}

pub fn step_metrics(
    sc: &Scenario,
    ws: &mut Workspace<f64>,
    plan: &Sample,
    q: &[f64],
    contacts: &[SimContact],
    tracker: &mut StanceTracker,
) -> StepMetrics {
    let m = &sc.model;
    let joints: Vec<f64> = (0..m.n_joints())
        .map(|j| q[3 + j] - plan.q[3 + j])
        .collect();
    forward_kinematics(m, ws, q);
    let phase = &sc.phases[plan.phase];
    let changed = plan.phase != tracker.phase;
    let was_free: Vec<bool> = if changed {
        tracker.origin.iter().map(Option::is_none).collect()
    } else {
        Vec::new()
    };
    if changed {
        let mut origin = vec![None; m.contacts.len()];
        for s in &phase.stances {
            // A body that stays in stance keeps its origin; one that arrives starts here.
            origin[s.body] = tracker.origin[s.body].or_else(|| {
                let f = contact_frame(m, ws, s.body);
                Some([f[0], f[1]])
            });
        }
        tracker.origin = origin;
        tracker.phase = plan.phase;
    }
    let mut bodies = Vec::with_capacity(phase.stances.len());
    let mut planned_point_margin = 1.0f64;
    for s in &phase.stances {
        let (sn, cs) = s.target[2].sin_cos();
        let (t, n) = ([cs, sn], [-sn, cs]);
        let f = contact_frame(m, ws, s.body);
        let o = tracker.origin[s.body].unwrap_or([f[0], f[1]]);
        let slip = ((f[0] - o[0]) * t[0] + (f[1] - o[1]) * t[1]).abs();
        let separation = (0..m.contacts[s.body].points.len())
            .map(|i| {
                let p = contact_point(m, ws, s.body, i);
                (p[0] - s.target[0]) * n[0] + (p[1] - s.target[1]) * n[1]
            })
            .fold(0.0f64, f64::max);
        let mut sim = [0.0, 0.0];
        for c in contacts.iter().filter(|c| c.body == Some(s.body)) {
            sim[0] += c.force[0] * n[0] + c.force[1] * n[1];
            sim[1] += c.force[0] * t[0] + c.force[1] * t[1];
        }
        let mut planned = [0.0, 0.0];
        for p in plan.points.iter().filter(|p| p.body == s.body) {
            planned[0] += p.normal;
            planned[1] += p.tangential;
            planned_point_margin =
                planned_point_margin.min(margin(sc.friction, p.normal, p.tangential));
        }
        bodies.push(BodyMetrics {
            body: s.body,
            slip,
            separation,
            simulated: sim,
            planned,
            simulated_margin: margin(sc.friction, sim[0], sim[1]),
            planned_margin: margin(sc.friction, planned[0], planned[1]),
            arriving: changed && was_free[s.body],
        });
    }
    let mut unplanned: Vec<usize> = contacts
        .iter()
        .filter(|c| match c.body {
            Some(b) => phase.stance_of(b).is_none(),
            None => true,
        })
        .map(|c| c.link)
        .collect();
    unplanned.sort_unstable();
    unplanned.dedup();
    let d = drift(q, &plan.q);
    StepMetrics {
        base_position: d.base_position,
        base_angle: d.base_angle,
        joint: d.joint,
        joints,
        bodies,
        unplanned,
        planned_point_margin,
    }
}
