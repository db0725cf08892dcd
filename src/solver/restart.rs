//! Restarting a solve that has stalled on the computed curvature.
//!
//! The computed curvature is convexified and clipped block by block, and where the
//! clipped share is large the model is much stiffer than the Lagrangian along the steps:
//! on session 30's cartwheel (case 3) 12 times (model 1.7e-5 against 1.4e-6 unclipped),
//! and the steps shrank to 1e-3 with a predicted decrease of 3e-8 per iteration. Its
//! stationarity fell only from 1.2e-3 to 5.2e-4 in 360 iterations. The same point
//! warm-started (fresh BFGS blocks until the cost stalls, penalty, region and filter at
//! their initial values) converged in 110 iterations: after 20 BFGS steps the computed
//! curvature was 1.3 times the unclipped one. A restart does exactly that, from within
//! the solve, once the best stationarity with the computed curvature has not halved for
//! [`RESTART_AFTER`] iterations, or once several step QPs in a row have failed at one
//! point (`QP_FAILURES_BEFORE_RESTART`), which a fresh model also gets past.

use super::{failed_at, solve_once, Iteration, Nlp, Settings, SolveResult, Stall};
use std::panic::AssertUnwindSafe;
use std::time::Instant;

/// Iterations on the computed curvature without the best stationarity halving after
/// which the solve restarts (`Settings::restart_after`'s default). Walk's cold solve
/// converges in 300 iterations with the computed curvature from iteration 138; the stuck
/// cartwheel run would have restarted at iteration 336.
pub const RESTART_AFTER: usize = 100;

/// Restarts per solve at most: each costs the BFGS iterations before the computed
/// curvature returns.
pub const MAX_RESTARTS: usize = 3;

/// Solves `nlp` from `x0` (see [`solve_once`]), restarting from the current point when
/// the solve stalls, within `st.max_iterations` in all. Iterations are numbered and
/// timed across restarts, as one solve.
pub fn solve<N: Nlp>(
    nlp: &N,
    x0: &[f64],
    st: &Settings,
    mut progress: impl FnMut(&Iteration) -> bool,
) -> SolveResult {
    let start = Instant::now();
    let mut x = x0.to_vec();
    let mut done = 0;
    let mut history: Vec<Iteration> = Vec::new();
    let mut restarts = 0;
    loop {
        let offset = start.elapsed().as_secs_f64();
        let shift = |it: &Iteration| Iteration {
            iteration: it.iteration + done,
            seconds: it.seconds + offset,
            ..it.clone()
        };
        let part_settings = Settings {
            max_iterations: st.max_iterations - done,
            restart_after: st.restart_after.filter(|_| restarts < MAX_RESTARTS),
            ..st.clone()
        };
        let mut accepted = x.clone();
        let mut seen: Vec<Iteration> = Vec::new();
        let run = std::panic::catch_unwind(AssertUnwindSafe(|| {
            solve_once(nlp, &x, &part_settings, &mut accepted, |it| {
                seen.push(shift(it));
                progress(&seen[seen.len() - 1])
            })
        }));
        let (mut part, stuck) = match run {
            Ok(done_part) => done_part,
            Err(payload) => {
                // A bug in a dependency or in this solver should not cost the run's work
                // (cartwheel case 3, cold, lost 35 minutes to a panic inside QDLDL in
                // session 45): the latest accepted point comes back as a failed solve.
                let what = payload
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| payload.downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "unknown".into());
                eprintln!(
                    "solver: panic after iteration {} ({what}); returning the last accepted point as failed",
                    done + seen.len()
                );
                let iterations = done + seen.len();
                history.append(&mut seen);
                let mut part = failed_at(nlp, accepted, iterations, history);
                part.seconds = start.elapsed().as_secs_f64();
                part.restarts = restarts;
                return part;
            }
        };
        history.extend(part.history.iter().map(shift));
        done += part.iterations;
        // A part stops stuck only with iterations left (see `solve_once`).
        let Some(why) = stuck else {
            part.iterations = done;
            part.seconds = start.elapsed().as_secs_f64();
            part.history = history;
            part.restarts = restarts;
            return part;
        };
        if super::trace() {
            let reason = match why {
                Stall::Stationarity => format!(
                    "the best stationarity did not halve in {} iterations",
                    st.restart_after.unwrap_or(0)
                ),
                Stall::QpFailures => "the step QPs failed again and again".to_string(),
            };
            eprintln!("  restart {} at iteration {done}: {reason}", restarts + 1);
        }
        restarts += 1;
        x = part.x;
    }
}
