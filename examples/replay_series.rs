//! Prints the whole-motion drift series of a plan's open-loop replay (t, base position,
//! base angle, max joint) for inspection: `cargo run --release --example replay_series -- PLAN.json`.
use multicontact::planner::PlanFile;
use multicontact::problem::Problem;
use multicontact::sim::reference::Reference;
use multicontact::sim::replay::{replay, ReplaySettings};
use multicontact::sim::world::World;

fn main() {
    let path = std::env::args().nth(1).expect("PLAN.json");
    let (pf, sc) = PlanFile::load(std::path::Path::new(&path)).expect("plan");
    let problem = Problem::new(sc).expect("problem");
    let mut r = Reference::new(&problem, &pf.parameters);
    let sc = &problem.sc;
    let settings = ReplaySettings::default();
    let mut w = World::new(&sc.model, &sc.surfaces, sc.friction, settings.world);
    let d = r.duration();
    let run = replay(&mut w, &mut r, 0.0, d, &settings, true);
    for s in run.steps.iter().step_by(10) {
        let m = &s.metrics;
        let j: Vec<String> = m.joints.iter().map(|x| format!("{x:+.2e}")).collect();
        println!(
            "{:.3} {:.3e} {:.3e} {:.3e} [{}]",
            s.t,
            m.base_position,
            m.base_angle,
            m.joint,
            j.join(" ")
        );
    }
}
