//! The planned contact forces of a plan, per stance body: `cargo run --release --example
//! planned_forces -- PLAN [EVERY]` (PLAN: a plan file or a log of `plan`/`validate`;
//! EVERY: seconds between samples, default 0.1). Per body the summed normal and
//! tangential force along its stance's frame and the largest |f_t| / f_n of its points,
//! against the scenario's μ: to see how far inside their cones the forces run and how
//! hard the stances push against each other (a wall's normal force that the other
//! stances' horizontal forces balance is an internal force).
use multicontact::problem::Problem;
use multicontact::sim::reference::Reference;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let path = args.get(1).expect("usage: planned_forces PLAN [EVERY]");
    let every: f64 = args.get(2).map_or(0.1, |s| s.parse().expect("EVERY"));
    let (pf, sc) = multicontact::log::read::load_plan(std::path::Path::new(path)).expect("plan");
    let problem = Problem::new(sc).expect("problem");
    let mut r = Reference::new(&problem, &pf.parameters);
    let mu = problem.sc.friction;
    let names: Vec<String> = problem
        .sc
        .model
        .contacts
        .iter()
        .map(|c| c.name.clone())
        .collect();
    println!("friction coefficient {mu}");
    let d = r.duration();
    let mut t = 0.0;
    while t <= d + 1e-12 {
        let s = r.sample(t.min(d));
        let mut bodies: Vec<usize> = s.points.iter().map(|p| p.body).collect();
        bodies.dedup();
        let mut line = format!("{:.3} p{}", s.t, s.phase);
        let mut horizontal = Vec::new();
        for b in bodies {
            let pts: Vec<_> = s.points.iter().filter(|p| p.body == b).collect();
            let fnorm: f64 = pts.iter().map(|p| p.normal).sum();
            let ftan: f64 = pts.iter().map(|p| p.tangential).sum();
            let fx: f64 = pts.iter().map(|p| p.force[0]).sum();
            let ratio = pts
                .iter()
                .map(|p| p.tangential.abs() / p.normal.max(1e-12))
                .fold(0.0f64, f64::max);
            line += &format!(
                "  {} fn {fnorm:.1} ft {ftan:+.1} |ft|/fn {ratio:.2}",
                names[b]
            );
            horizontal.push(fx);
        }
        let squeeze = horizontal
            .iter()
            .filter(|x| **x > 0.0)
            .sum::<f64>()
            .min(-horizontal.iter().filter(|x| **x < 0.0).sum::<f64>());
        line += &format!("  opposed horizontal {squeeze:.1} N");
        println!("{line}");
        t += every;
    }
}
