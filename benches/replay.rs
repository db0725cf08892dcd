//! `cargo bench --bench replay`: replay speed as a real-time factor (simulated seconds
//! per wall second) at 1 ms for each benchmark scenario: the whole motion, then every
//! 0.2 s window and every phase, restarted from the plan. The plan is the scenario's
//! committed plan (`validation/plans/NAME.plan.json`, what `validate` in CI replays);
//! until session 31 it was the posture initial guess, which is still timed at the
//! defaults (row "guess") because its windows start feet in and around the ground and
//! cost more contacts per step. The whole-motion replay stops where the robot falls.
//! Each scenario runs at the replay's
//! defaults (one substep, rigid contacts, 64 Gauss-Seidel sweeps started from the plan's
//! forces, friction in the bias pass, explicit velocity-product forces, the consistent
//! feed-forward, sticking contacts held in displacement), at session 30's (the same with
//! stock Rapier's velocity-level friction rows), at session 28's (the same with Rapier's implicit velocity-product
//! forces and the sampled torque), at session 15's (1 kHz contacts, 16 sweeps), at
//! session 14's (two substeps, 2 kHz) and at Rapier's own solve on top of those (1
//! sweep, no bias friction), which the replay used until session 14. At the
//! defaults it also times `run_replays`, the whole motion, windows and phases on one
//! worker per core, as `simulate` and `validate` run them.

use multicontact::log::read::load_plan;
use multicontact::model::Scenario;
use multicontact::problem::init::Init;
use multicontact::problem::Problem;
use multicontact::sim::reference::Reference;
use multicontact::sim::replay::{replay, windows, ReplaySettings};
use multicontact::sim::replays::{run_replays, ReplayPlan};
use multicontact::sim::world::World;
use std::path::Path;
use std::time::Instant;

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let default = ReplaySettings::default();
    // Session 30's defaults: stock Rapier's friction rows, a sticking point's velocity
    // held instead of its displacement (what `sim::sticking`'s hook costs).
    let mut s30 = default;
    s30.world.hold_sticking = false;
    let mut s28 = s30;
    s28.world.implicit_coriolis = true;
    s28.feed_forward = multicontact::sim::feedforward::FeedForward::Sampled;
    let mut soft = s28;
    soft.world.contact_frequency = 1000.0;
    soft.world.pgs_iterations = 16;
    let mut two = soft;
    two.world.substeps = 2;
    two.world.contact_frequency = 2000.0;
    let mut rapier = two;
    rapier.world.pgs_iterations = 1;
    rapier.world.bias_friction = false;
    println!(
        "{:<10} {:>12} {:>9} {:>14} {:>14} {:>16} {:>15} {:>18}",
        "scenario",
        "solve",
        "duration",
        "whole steps",
        "whole (x RT)",
        "segment steps",
        "segments (x RT)",
        "all, cores (x RT)"
    );
    let plans = Path::new(env!("CARGO_MANIFEST_DIR")).join("validation/plans");
    for (name, (label, settings)) in ["cartwheel", "walk", "climb"].into_iter().flat_map(|n| {
        [
            (n, ("default", default)),
            (n, ("guess", default)),
            (n, ("session 30", s30)),
            (n, ("session 28", s28)),
            (n, ("1 kHz, 16", soft)),
            (n, ("2 substeps", two)),
            (n, ("2, Rapier's", rapier)),
        ]
    }) {
        let dt = settings.world.dt;
        let (pb, p) = if label == "guess" {
            let sc = Scenario::load(&root.join(format!("{name}.toml"))).expect("scenario");
            let pb = Problem::new(sc).expect("problem");
            let p = pb.initial_guess(Init::Posture);
            (pb, p)
        } else {
            let (pf, sc) = load_plan(&plans.join(format!("{name}.plan.json"))).expect("plan");
            (Problem::new(sc).expect("problem"), pf.parameters)
        };
        let sc = &pb.sc;
        let mut r = Reference::new(&pb, &p);
        let d = r.duration();
        let t = Instant::now();
        let mut w = World::new(&sc.model, &sc.surfaces, sc.friction, settings.world);
        let whole = replay(&mut w, &mut r, 0.0, d, &settings, true).steps.len();
        let whole_s = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let mut seg = 0;
        let mut spans = windows(d, 0.2);
        let mut t0 = 0.0;
        for &dur in r.phase_durations().to_vec().iter() {
            spans.push((t0, t0 + dur));
            t0 += dur;
        }
        for (a, b) in spans {
            let mut w = World::new(&sc.model, &sc.surfaces, sc.friction, settings.world);
            seg += replay(&mut w, &mut r, a, b, &settings, false).steps.len();
        }
        let seg_s = t.elapsed().as_secs_f64();
        let all = if settings == default {
            let plan = ReplayPlan::default();
            let r = run_replays(&pb, &p, &plan, |_, _, _| {});
            format!("{:.1}x", r.real_time_factor(dt))
        } else {
            "-".into()
        };
        println!(
            "{:<10} {:>12} {:>8.2}s {:>14} {:>13.1}x {:>16} {:>14.1}x {:>18}",
            name,
            label,
            d,
            whole,
            whole as f64 * dt / whole_s,
            seg,
            seg as f64 * dt / seg_s,
            all
        );
    }
}
