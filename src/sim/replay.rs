//! Open-loop replay of a plan: the robot starts in the plan's exact state and receives
//! the plan's joint torques at every step, with no feedback of any kind (unless PD
//! tracking is asked for, which is labelled as such everywhere).

use super::feedforward::{chi_at, engine_coordinates, start_velocity, ConsistentStep, FeedForward};
use super::reference::{Reference, Sample};
use super::world::{SimContact, World, WorldSettings};
use crate::metrics::step::{step_metrics, StanceTracker, StepMetrics};
use crate::model::Workspace;

/// Joint PD on the planned joint trajectory, on top of the planned torques.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tracking {
    pub kp: f64,
    pub kd: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReplaySettings {
    pub world: WorldSettings,
    /// Start from `q̇(t₀) − dt/2·q̈(t₀)`: a symplectic-Euler engine's velocities live
    /// half a step behind its positions.
    pub half_step_velocity: bool,
    /// The plan's torque sampled at each step's start, or (the default) the
    /// discretisation-consistent one, which also sets the start velocity
    /// (`half_step_velocity` is then unused). With explicit velocity-product forces the
    /// consistent torque took walk's worst 0.2 s window from 7.5 to 3.7 mrad
    /// (docs/replay.md, session 29).
    pub feed_forward: FeedForward,
    /// Start the contact solve from the plan's forces (`sim::warm_start`) rather than
    /// from zero impulses.
    pub seed_contacts: bool,
    pub tracking: Option<Tracking>,
    /// The whole-motion replay stops once the robot has clearly fallen: base drift past
    /// this distance (m) or angle (rad).
    pub fall_position: f64,
    pub fall_angle: f64,
}

impl Default for ReplaySettings {
    fn default() -> Self {
        ReplaySettings {
            world: WorldSettings::default(),
            half_step_velocity: true,
            feed_forward: FeedForward::Consistent,
            seed_contacts: true,
            tracking: None,
            fall_position: 0.5,
            fall_angle: 1.0,
        }
    }
}

/// One replay step: the state reached at `t` and everything measured there.
#[derive(Debug, Clone)]
pub struct Step {
    pub t: f64,
    pub phase: usize,
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    /// The torque applied during the step that ended at `t`.
    pub tau: Vec<f64>,
    /// Its feedback part (zero open-loop).
    pub feedback: Vec<f64>,
    pub contacts: Vec<SimContact>,
    pub metrics: StepMetrics,
}

/// One replay over `[start, end]`.
#[derive(Debug, Clone)]
pub struct Run {
    pub start: f64,
    pub end: f64,
    pub steps: Vec<Step>,
    /// When the robot was judged fallen (the run stopped there).
    pub fell: Option<f64>,
}

impl Run {
    pub fn last(&self) -> Option<&Step> {
        self.steps.last()
    }
}

/// Replays `[t0, t1]` from the plan's state at `t0`; stops early when `stop_on_fall`
/// and the fall thresholds are crossed.
pub fn replay(
    world: &mut World,
    reference: &mut Reference,
    t0: f64,
    t1: f64,
    settings: &ReplaySettings,
    stop_on_fall: bool,
) -> Run {
    let sc_model = reference.scenario().model.clone();
    let model = &sc_model;
    let mut ws = Workspace::<f64>::new(model);
    let dt = settings.world.dt;
    let first = reference.sample(t0);
    let consistent = settings.feed_forward == FeedForward::Consistent;
    let mut ws_ff = Workspace::<f64>::new(model);
    let qd0: Vec<f64> = if consistent {
        start_velocity(reference, t0, dt)
    } else if settings.half_step_velocity {
        first
            .qd
            .iter()
            .zip(&first.qdd)
            .map(|(v, a)| v - 0.5 * dt * a)
            .collect()
    } else {
        first.qd.clone()
    };
    world.set_state(&first.q, &qd0);
    if settings.seed_contacts {
        // Rapier's snapshot layout is pinned with its version; the tests check it.
        if let Err(e) = world.seed_contacts(&first.q, &qd0, &first.points) {
            panic!("cannot seed Rapier's contact solve: {e}");
        }
    }
    let mut tracker = StanceTracker::new(reference.scenario(), &mut ws, &first);
    let n = ((t1 - t0) / dt).round().max(0.0) as usize;
    let mut run = Run {
        start: t0,
        end: t0,
        steps: Vec::with_capacity(n),
        fell: None,
    };
    let mut current: Sample = first;
    let (mut q, mut qd) = (current.q.clone(), qd0);
    // The consistent torque needs χ one step back and one ahead: the sample ahead is
    // the one the step's metrics compare with, so it is evaluated once, before the step.
    let (mut chi_prev, mut chi_now) = if consistent {
        (
            chi_at(reference, t0 - dt),
            engine_coordinates(model, &current.q),
        )
    } else {
        (Vec::new(), Vec::new())
    };
    for k in 0..n {
        let t = t0 + (k + 1) as f64 * dt;
        let next = reference.sample(t);
        let mut tau = current.tau.clone();
        if consistent {
            let chi_next = engine_coordinates(model, &next.q);
            let step = ConsistentStep {
                prev: &chi_prev,
                sample: &current,
                next: &chi_next,
                h: dt,
                implicit_coriolis: settings.world.implicit_coriolis,
            };
            step.torque(model, &mut ws_ff, &mut tau);
            chi_prev = std::mem::replace(&mut chi_now, chi_next);
        }
        let mut feedback = vec![0.0; tau.len()];
        if let Some(pd) = settings.tracking {
            for j in 0..tau.len() {
                let fb =
                    pd.kp * (current.q[3 + j] - q[3 + j]) + pd.kd * (current.qd[3 + j] - qd[3 + j]);
                feedback[j] = fb;
                tau[j] += fb;
            }
        }
        world.set_torques(model, &tau);
        world.step();
        current = next;
        q = world.positions();
        qd = world.velocities();
        let contacts = world.contacts();
        let metrics = step_metrics(
            reference.scenario(),
            &mut ws,
            &current,
            &q,
            &contacts,
            &mut tracker,
        );
        let fallen = !q.iter().all(|x| x.is_finite())
            || metrics.base_position > settings.fall_position
            || metrics.base_angle > settings.fall_angle;
        run.steps.push(Step {
            t,
            phase: current.phase,
            q: q.clone(),
            qd: qd.clone(),
            tau,
            feedback,
            contacts,
            metrics,
        });
        run.end = t;
        if fallen && stop_on_fall {
            run.fell = Some(t);
            break;
        }
        if fallen && !q.iter().all(|x| x.is_finite()) {
            break;
        }
    }
    run
}

/// The windows of a segment replay: consecutive spans of `length` seconds (the last
/// one shorter) covering `[0, duration]`.
pub fn windows(duration: f64, length: f64) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    if length <= 0.0 || duration <= 0.0 {
        return out;
    }
    let mut t = 0.0;
    while t < duration - 1e-9 {
        let e = (t + length).min(duration);
        out.push((t, e));
        t = e;
    }
    out
}
