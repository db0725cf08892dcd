//! The standard replays of one plan: the whole motion open-loop (time to divergence,
//! growth rate), windows restarted from the plan (its consistency with physics), each
//! phase restarted likewise, and the model's linearised instability rate beside them.

use super::reference::Reference;
use super::replay::{replay, windows, ReplaySettings, Run};
use super::world::World;
use crate::metrics::linearised::instability_rate;
use crate::metrics::summary::{
    summarize_segment, summarize_whole, Divergence, SegmentSummary, WholeSummary,
};
use crate::problem::Problem;
use serde::Serialize;
use std::time::Instant;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReplayPlan {
    pub settings: ReplaySettings,
    /// Window length (s) of the segment replays.
    pub segment: f64,
    pub divergence: Divergence,
    /// Also replay every phase from its start.
    pub phases: bool,
}

impl Default for ReplayPlan {
    fn default() -> Self {
        ReplayPlan {
            settings: ReplaySettings::default(),
            segment: 0.2,
            divergence: Divergence::default(),
            phases: true,
        }
    }
}

/// The model's linearised rate at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LinearisedRate {
    pub t: f64,
    pub phase: usize,
    /// 1/s
    pub rate: f64,
}

pub struct Replays {
    pub duration: f64,
    pub whole_run: Run,
    pub whole: WholeSummary,
    pub windows: Vec<SegmentSummary>,
    pub phases: Vec<SegmentSummary>,
    pub linearised: Vec<LinearisedRate>,
    /// RMS feedback torque / RMS planned torque over the whole replay (tracking only).
    pub feedback_ratio: Option<f64>,
    /// Steps simulated in all replays, and the wall time they took.
    pub steps: usize,
    pub seconds: f64,
}

impl Replays {
    /// Simulated seconds per wall second over all replays.
    pub fn real_time_factor(&self, dt: f64) -> f64 {
        self.steps as f64 * dt / self.seconds.max(1e-9)
    }
    /// Worst window drift at its end: (m, rad, rad).
    pub fn segment_drift(&self) -> (f64, f64, f64) {
        self.windows.iter().fold((0.0, 0.0, 0.0), |a, s| {
            (
                a.0.max(s.base_position),
                a.1.max(s.base_angle),
                a.2.max(s.joint),
            )
        })
    }
    /// The longest time (s) a body in planned stance carried no force in any window.
    pub fn longest_unloaded(&self) -> f64 {
        self.windows
            .iter()
            .map(|s| s.contacts.longest_unloaded)
            .fold(0.0, f64::max)
    }
}

fn feedback_ratio(run: &Run) -> f64 {
    let (mut fb, mut ff) = (0.0, 0.0);
    for s in &run.steps {
        for (t, f) in s.tau.iter().zip(&s.feedback) {
            fb += f * f;
            ff += (t - f) * (t - f);
        }
    }
    (fb / ff.max(1e-300)).sqrt()
}

/// Runs every replay; `progress(what, done, total)` after each one.
pub fn run_replays(
    problem: &Problem,
    p: &[f64],
    plan: &ReplayPlan,
    mut progress: impl FnMut(&str, usize, usize),
) -> Replays {
    let sc = &problem.sc;
    let mut reference = Reference::new(problem, p);
    let duration = reference.duration();
    let starts = reference.phase_starts().to_vec();
    let durs = reference.phase_durations().to_vec();
    let spans = windows(duration, plan.segment);
    let total = 1 + spans.len() + if plan.phases { starts.len() } else { 0 };
    let clock = Instant::now();
    let mut steps = 0;
    let fresh = || World::new(&sc.model, &sc.surfaces, sc.friction, plan.settings.world);

    let whole_run = replay(
        &mut fresh(),
        &mut reference,
        0.0,
        duration,
        &plan.settings,
        true,
    );
    steps += whole_run.steps.len();
    progress("whole motion", 1, total);
    let whole = summarize_whole(&whole_run, plan.divergence);

    let mut segs = Vec::with_capacity(spans.len());
    for (k, &(a, b)) in spans.iter().enumerate() {
        let run = replay(&mut fresh(), &mut reference, a, b, &plan.settings, false);
        steps += run.steps.len();
        segs.push(summarize_segment(&run, None));
        progress("segments", 2 + k, total);
    }
    let mut phases = Vec::new();
    if plan.phases {
        for (k, (&a, &d)) in starts.iter().zip(&durs).enumerate() {
            let run = replay(
                &mut fresh(),
                &mut reference,
                a,
                a + d,
                &plan.settings,
                false,
            );
            steps += run.steps.len();
            phases.push(summarize_segment(&run, Some(k)));
            progress("phases", 2 + spans.len() + k, total);
        }
    }
    let seconds = clock.elapsed().as_secs_f64();
    let linearised = starts
        .iter()
        .zip(&durs)
        .map(|(&a, &d)| {
            let s = reference.sample(a + 0.5 * d);
            LinearisedRate {
                t: s.t,
                phase: s.phase,
                rate: instability_rate(sc, s.phase, &s.q, &s.qd, &s.tau),
            }
        })
        .collect();
    Replays {
        duration,
        feedback_ratio: plan.settings.tracking.map(|_| feedback_ratio(&whole_run)),
        whole_run,
        whole,
        windows: segs,
        phases,
        linearised,
        steps,
        seconds,
    }
}
