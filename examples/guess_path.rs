//! `cargo run --release --example guess_path -- SCENARIO [SAMPLES_PER_PHASE] [PLAN.json]`:
//! the initial guess (or a saved plan) as a path: per sample the phase, the base pose,
//! the joints, and the lowest point of every link off stance (its shape's support points
//! less their radius, above the ground line y = 0). Shows where a guess passes through
//! the surfaces or flips between posture branches.
use multicontact::model::kinematics::forward_kinematics;
use multicontact::model::{Scenario, Workspace};
use multicontact::planner::PlanFile;
use multicontact::problem::init::Init;
use multicontact::problem::Problem;
use multicontact::sim::reference::Reference;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let path = args.get(1).expect("SCENARIO");
    let per: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(8);
    let (p, sc) = match args.get(3) {
        Some(plan) => {
            let (pf, sc) = PlanFile::load(std::path::Path::new(plan)).expect("plan");
            (pf.parameters, sc)
        }
        None => {
            let sc = Scenario::load(std::path::Path::new(path)).expect("scenario");
            let pb = Problem::new(sc.clone()).expect("problem");
            (pb.initial_guess(Init::Posture), sc)
        }
    };
    let problem = Problem::new(sc).expect("problem");
    let mut r = Reference::new(&problem, &p);
    let sc = &problem.sc;
    let m = &sc.model;
    let mut ws = Workspace::<f64>::new(m);
    let starts = r.phase_starts().to_vec();
    let durs = r.phase_durations().to_vec();
    for (k, (&t0, &d)) in starts.iter().zip(&durs).enumerate() {
        let stance: Vec<usize> = sc.phases[k]
            .stances
            .iter()
            .map(|s| m.contacts[s.body].link)
            .collect();
        for i in 0..=per {
            let t = (t0 + d * i as f64 / per as f64).min(r.duration() - 1e-12);
            let s = r.sample(t);
            forward_kinematics(m, &mut ws, &s.q);
            let mut lowest = (f64::MAX, 0usize);
            for (l, link) in m.links.iter().enumerate() {
                if stance.contains(&l) {
                    continue;
                }
                if let Some(shape) = &link.shape {
                    let (pts, rad) = shape.support_points();
                    for q in pts {
                        let y = ws.links[l].transform(q)[1] - rad;
                        if y < lowest.0 {
                            lowest = (y, l);
                        }
                    }
                }
            }
            let j: Vec<String> = s.q[3..].iter().map(|v| format!("{v:+.2}")).collect();
            println!(
                "{t:.3} p{k} base ({:+.3},{:+.3},{:+.2}) lowest {:+.3} ({}) joints [{}]",
                s.q[0],
                s.q[1],
                s.q[2],
                lowest.0,
                m.links[lowest.1].name,
                j.join(" ")
            );
        }
    }
}
