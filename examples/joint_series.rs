//! `cargo run --release --example joint_series -- PLAN.json [EVERY]`: the plan's
//! configuration (base x, y, θ, then the joints) every EVERY seconds (default 0.05).
use multicontact::planner::PlanFile;
use multicontact::problem::Problem;
use multicontact::sim::reference::Reference;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let path = args.get(1).expect("PLAN.json");
    let every: f64 = args.get(2).map_or(0.05, |s| s.parse().expect("EVERY"));
    let (pf, sc) = PlanFile::load(std::path::Path::new(path)).expect("plan");
    let problem = Problem::new(sc).expect("problem");
    let mut r = Reference::new(&problem, &pf.parameters);
    let names: Vec<String> = problem
        .sc
        .model
        .joints
        .iter()
        .map(|j| j.name.clone())
        .collect();
    println!("t phase base_x base_y base_th {}", names.join(" "));
    let d = r.duration();
    let mut t = 0.0;
    while t <= d + 1e-12 {
        let s = r.sample(t.min(d));
        let q: Vec<String> = s.q.iter().map(|v| format!("{v:+.4}")).collect();
        println!("{:.3} {} {}", s.t, s.phase, q.join(" "));
        t += every;
    }
}
