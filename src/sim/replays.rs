//! The standard replays of one plan: the whole motion open-loop (time to divergence,
//! growth rate), windows restarted from the plan (its consistency with physics), each
//! phase restarted likewise, and the model's linearised instability rate beside them.

use super::feedforward::FeedForward;
use super::ideal::{replay_window, Integrator};
use super::reference::Reference;
use super::replay::{replay, windows, ReplaySettings, Run};
use super::world::World;
use crate::metrics::linearised::instability_rate;
use crate::metrics::summary::{
    summarize_segment, summarize_whole, Divergence, SegmentSummary, WholeSummary,
};
use crate::problem::Problem;
use serde::Serialize;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc;
use std::time::Instant;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReplayPlan {
    pub settings: ReplaySettings,
    /// Window length (s) of the segment replays.
    pub segment: f64,
    pub divergence: Divergence,
    /// Also replay every phase from its start.
    pub phases: bool,
    /// Worker threads for the replays, which are independent (0: one per core). The
    /// results do not depend on it: every replay has its own world and reference.
    pub threads: usize,
}

impl Default for ReplayPlan {
    fn default() -> Self {
        ReplayPlan {
            settings: ReplaySettings::default(),
            segment: 0.2,
            divergence: Divergence::default(),
            phases: true,
            threads: 0,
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
    /// The window whose joints end farthest from the plan, by Rapier and by the ideal
    /// engine (when it ran): `(window, Rapier's, ideal's)` for each.
    pub fn worst_joint_windows(&self) -> Option<[(&SegmentSummary, f64, f64); 2]> {
        let pairs: Vec<(&SegmentSummary, f64, f64)> = self
            .windows
            .iter()
            .filter_map(|s| s.ideal_engine.map(|d| (s, s.joint, d.joint)))
            .collect();
        let by = |key: fn(&(&SegmentSummary, f64, f64)) -> f64| {
            pairs
                .iter()
                .copied()
                .max_by(|a, b| key(a).total_cmp(&key(b)))
        };
        Some([by(|p| p.1)?, by(|p| p.2)?])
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

/// One replay of [`run_replays`]: the whole motion, or a window or phase `[a, b]`.
#[derive(Debug, Clone, Copy)]
enum Job {
    Whole,
    Window(usize, f64, f64),
    Phase(usize, f64, f64),
}

/// What a worker sends back: a segment is summarised where it ran, so that only the
/// whole motion's steps are kept.
enum Outcome {
    Whole(Run),
    Window(usize, SegmentSummary, usize),
    Phase(usize, SegmentSummary, usize),
}

/// Runs every replay; `progress(what, done, total)` after each one. The replays run on
/// `plan.threads` workers, the whole motion (the longest) first.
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
    let mut jobs = vec![Job::Whole];
    jobs.extend(
        spans
            .iter()
            .enumerate()
            .map(|(k, &(a, b))| Job::Window(k, a, b)),
    );
    if plan.phases {
        jobs.extend(
            starts
                .iter()
                .zip(&durs)
                .enumerate()
                .map(|(k, (&a, &d))| Job::Phase(k, a, a + d)),
        );
    }
    let total = jobs.len();
    let threads = match plan.threads {
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        n => n,
    }
    .min(total);
    let clock = Instant::now();
    let next = AtomicUsize::new(0);
    let (tx, rx) = mpsc::channel();
    let mut whole_run = None;
    let mut segs: Vec<Option<SegmentSummary>> = vec![None; spans.len()];
    let mut phases: Vec<Option<SegmentSummary>> =
        vec![None; if plan.phases { starts.len() } else { 0 }];
    let mut steps = 0;
    std::thread::scope(|scope| {
        for _ in 0..threads {
            let tx = tx.clone();
            let (jobs, next) = (&jobs, &next);
            scope.spawn(move || {
                let mut reference = Reference::new(problem, p);
                while let Some(&job) = jobs.get(next.fetch_add(1, Ordering::Relaxed)) {
                    let mut world =
                        World::new(&sc.model, &sc.surfaces, sc.friction, plan.settings.world);
                    let outcome = match job {
                        Job::Whole => Outcome::Whole(replay(
                            &mut world,
                            &mut reference,
                            0.0,
                            duration,
                            &plan.settings,
                            true,
                        )),
                        Job::Window(k, a, b) | Job::Phase(k, a, b) => {
                            let run =
                                replay(&mut world, &mut reference, a, b, &plan.settings, false);
                            let n = run.steps.len();
                            match job {
                                Job::Window(..) => {
                                    Outcome::Window(k, summarize_segment(&run, None), n)
                                }
                                _ => Outcome::Phase(k, summarize_segment(&run, Some(k)), n),
                            }
                        }
                    };
                    if tx.send(outcome).is_err() {
                        return;
                    }
                }
            });
        }
        drop(tx);
        for (done, outcome) in rx.iter().enumerate() {
            let what = match outcome {
                Outcome::Whole(run) => {
                    steps += run.steps.len();
                    whole_run = Some(run);
                    "whole motion"
                }
                Outcome::Window(k, s, n) => {
                    steps += n;
                    segs[k] = Some(s);
                    "segments"
                }
                Outcome::Phase(k, s, n) => {
                    steps += n;
                    phases[k] = Some(s);
                    "phases"
                }
            };
            progress(what, done + 1, total);
        }
    });
    // A worker that panicked has already propagated its panic out of the scope, so
    // every job has its result here.
    let whole_run = whole_run.expect("the whole-motion replay ran");
    let whole = summarize_whole(&whole_run, plan.divergence);
    let mut segs: Vec<SegmentSummary> = segs
        .into_iter()
        .map(|s| s.expect("every window ran"))
        .collect();
    let phases: Vec<SegmentSummary> = phases
        .into_iter()
        .map(|s| s.expect("every phase ran"))
        .collect();
    let seconds = clock.elapsed().as_secs_f64();
    // After the clock: the yardstick is not part of the replay's speed.
    // Only where Rapier is fed as the ideal engine is: open-loop, the sampled torques,
    // the velocity started half a step back.
    let fed_alike = plan.settings.tracking.is_none()
        && plan.settings.feed_forward == FeedForward::Sampled
        && plan.settings.half_step_velocity;
    if fed_alike {
        for s in &mut segs {
            s.ideal_engine = Some(replay_window(
                &mut reference,
                s.start,
                s.end,
                plan.settings.world.dt,
                Integrator::Engine,
                |_, _| {},
            ));
        }
    }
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
