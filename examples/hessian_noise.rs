//! `cargo run --release --example hessian_noise -- PLAN.json [forward|central] [STEPS]`:
//! how far the computed curvature blocks (differences of exact gradients) move with
//! the difference step at a saved plan, so that the step and the scheme can be chosen
//! where truncation and round-off balance. STEPS is a comma-separated list of relative
//! steps, largest first (default 1e-4,1e-5,1e-6,1e-7,1e-8). Rows are weighted by a unit
//! multiplier in their scaled units (equalities only, which are always active), the
//! cost by the solver's weight.

use multicontact::planner::PlanFile;
use multicontact::problem::{Difference, Problem};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: hessian_noise PLAN.json [forward|central] [STEPS]";
    let path = args.first().expect(usage);
    let central = match args.get(1).map(String::as_str) {
        None | Some("forward") => false,
        Some("central") => true,
        Some(other) => panic!("{usage} (not {other})"),
    };
    let steps: Vec<f64> = args
        .get(2)
        .map_or("1e-4,1e-5,1e-6,1e-7,1e-8", String::as_str)
        .split(',')
        .map(|s| s.parse().expect(usage))
        .collect();
    let (pf, sc) = PlanFile::load(std::path::Path::new(path)).expect("plan");
    let pb = Problem::new(sc).expect("problem");
    let x = pb.variables(&pf.parameters);
    let w: Vec<f64> = pb
        .rows
        .iter()
        .map(|r| if r.equality { 1.0 / r.scale } else { 0.0 })
        .collect();
    let which = pb.curved_blocks();
    let cw = Some(1.0 / pb.cost_reference());
    let blocks: Vec<Vec<Vec<f64>>> = steps
        .iter()
        .map(|&h| {
            let d = if central {
                Difference::Central(h)
            } else {
                Difference::Forward(h)
            };
            let t = std::time::Instant::now();
            let b = pb.weighted_row_hessians_by(&x, &w, &which, cw, d);
            eprintln!("{d:?}: {:.1} s", t.elapsed().as_secs_f64());
            b
        })
        .collect();
    let norm = blocks[0]
        .iter()
        .flatten()
        .map(|v| v * v)
        .sum::<f64>()
        .sqrt();
    println!("{} blocks, ‖H‖_F {norm:.3e}", which.len());
    for k in 1..steps.len() {
        let (mut fro, mut max) = (0.0f64, 0.0f64);
        for (a, b) in blocks[k - 1].iter().zip(&blocks[k]) {
            for (u, v) in a.iter().zip(b) {
                fro += (u - v) * (u - v);
                max = max.max((u - v).abs());
            }
        }
        println!(
            "steps {:.0e} vs {:.0e}: ‖ΔH‖_F {:.3e} ({:.1e} of ‖H‖), max |ΔH| {max:.3e}",
            steps[k - 1],
            steps[k],
            fro.sqrt(),
            fro.sqrt() / norm
        );
    }
}
