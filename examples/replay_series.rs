//! Prints the drift series of a plan's open-loop replay for inspection:
//! `cargo run --release --example replay_series -- PLAN [T0 T1 [EVERY]]` (PLAN: a plan
//! file or a log of `plan`/`validate`).
//! Without a window, the whole motion (stopping at a fall), every 10th step; with one,
//! a segment restarted from the plan at T0, with the phase, per stance body the
//! simulated and planned normal force and slip, and any unplanned contact.
//! `replay_series PLAN unloaded [WINDOW]`: every 0.2 s (or WINDOW) segment replay,
//! printing each step where a body in planned stance carries no simulated normal force
//! (DESIGN.md's margin −1) or a force outside its cone, with the time since its phase
//! began and its separation, and whether the step straddles the body's touchdown (not
//! judged).
use multicontact::problem::Problem;
use multicontact::sim::reference::Reference;
use multicontact::sim::replay::{replay, ReplaySettings};
use multicontact::sim::world::World;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let path = args.get(1).expect("PLAN");
    let (pf, sc) = multicontact::log::read::load_plan(std::path::Path::new(path)).expect("plan");
    let problem = Problem::new(sc).expect("problem");
    let mut r = Reference::new(&problem, &pf.parameters);
    let sc = &problem.sc;
    let settings = ReplaySettings::default();
    let d = r.duration();
    if args.get(2).is_some_and(|a| a == "unloaded") {
        let win: f64 = args.get(3).map_or(0.2, |s| s.parse().expect("WINDOW"));
        let starts = r.phase_starts().to_vec();
        let mut t0 = 0.0;
        let (mut steps, mut unloaded) = (0usize, 0usize);
        while t0 < d - 1e-9 {
            let t1 = (t0 + win).min(d);
            // A fresh world per window, as `simulate` and `validate` replay them (a
            // reused one would start with the last window's contacts warm).
            let mut w = World::new(&sc.model, &sc.surfaces, sc.friction, settings.world);
            let run = replay(&mut w, &mut r, t0, t1, &settings, false);
            for s in &run.steps {
                steps += 1;
                for b in s.metrics.bodies.iter().filter(|b| b.simulated_margin < 0.0) {
                    unloaded += 1;
                    println!(
                        "{:.3} p{} (+{:.5} s into phase, +{:.3} s into window) body {} fn {:.1}/{:.1} ft {:.1}/{:.1} separation {:.2e}{}",
                        s.t,
                        s.phase,
                        s.t - starts[s.phase],
                        s.t - t0,
                        b.body,
                        b.simulated[0],
                        b.planned[0],
                        b.simulated[1],
                        b.planned[1],
                        b.separation,
                        if b.arriving { " (arriving: not judged)" } else { "" }
                    );
                }
            }
            t0 = t1;
        }
        println!("{unloaded} unloaded body-steps in {steps} steps");
        return;
    }
    let mut w = World::new(&sc.model, &sc.surfaces, sc.friction, settings.world);
    let window = args.len() >= 4;
    let (t0, t1) = if window {
        (args[2].parse().expect("T0"), args[3].parse().expect("T1"))
    } else {
        (0.0, d)
    };
    let every: usize = args.get(4).map_or(10, |s| s.parse().expect("EVERY"));
    let run = replay(&mut w, &mut r, t0, t1, &settings, !window);
    for s in run.steps.iter().step_by(every) {
        let m = &s.metrics;
        let j: Vec<String> = m.joints.iter().map(|x| format!("{x:+.2e}")).collect();
        let b: Vec<String> = m
            .bodies
            .iter()
            .map(|b| {
                format!(
                    "b{} fn {:.1}/{:.1} slip {:.1e}",
                    b.body, b.simulated[0], b.planned[0], b.slip
                )
            })
            .collect();
        let unplanned = if m.unplanned.is_empty() {
            String::new()
        } else {
            format!(" UNPLANNED {:?}", m.unplanned)
        };
        let raw: Vec<String> = s
            .contacts
            .iter()
            .map(|c| {
                format!(
                    "l{}@({:.3},{:.4}) f({:.1},{:.1})",
                    c.link, c.position[0], c.position[1], c.force[0], c.force[1]
                )
            })
            .collect();
        println!(
            "{:.3} p{} {:.3e} {:.3e} {:.3e} [{}] {}{} | {}",
            s.t,
            s.phase,
            m.base_position,
            m.base_angle,
            m.joint,
            j.join(" "),
            b.join("; "),
            unplanned,
            raw.join(" ")
        );
    }
}
