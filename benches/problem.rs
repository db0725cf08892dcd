//! `cargo bench --bench problem`: one full evaluation (every constraint value and the
//! sparse Jacobian, the cost residuals and theirs) of each benchmark scenario at the
//! paper's initial guess, the values alone (median of 11 runs), and the Lagrangian's
//! curvature blocks the solver computes near a solution (`Problem::weighted_row_hessians`
//! with unit row weights and the cost; median of 3).

use multicontact::model::Scenario;
use multicontact::problem::Problem;
use std::path::Path;
use std::time::{Duration, Instant};

fn median(runs: usize, mut f: impl FnMut()) -> Duration {
    f();
    let mut v: Vec<Duration> = (0..runs)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed()
        })
        .collect();
    v.sort();
    v[v.len() / 2]
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    println!(
        "{:<10} {:>10} {:>12} {:>14} {:>16} {:>12} {:>12}",
        "scenario",
        "parameters",
        "constraints",
        "jacobian nnz",
        "values+jacobian",
        "values only",
        "curvature"
    );
    for name in ["cartwheel", "walk", "climb"] {
        let sc = Scenario::load(&root.join(format!("{name}.toml"))).expect("scenario");
        let pb = Problem::new(sc).expect("problem");
        let p = pb.variables(&pb.map.zero_guess(&pb.sc));
        let ev = pb.evaluate(&p, true);
        let full = median(11, || {
            std::hint::black_box(pb.evaluate(&p, true));
        });
        let values = median(11, || {
            std::hint::black_box(pb.evaluate(&p, false));
        });
        let w: Vec<f64> = pb.rows.iter().map(|r| 1.0 / r.scale).collect();
        let which = pb.curved_blocks();
        let cw = 1.0 / pb.cost_reference();
        let curvature = median(3, || {
            std::hint::black_box(pb.weighted_row_hessians(&p, &w, &which, Some(cw)));
        });
        println!(
            "{:<10} {:>10} {:>12} {:>14} {:>13.1} ms {:>9.1} ms {:>9.0} ms",
            name,
            pb.n_params(),
            pb.rows.len(),
            ev.jacobian.len() + ev.residual_jacobian.len(),
            full.as_secs_f64() * 1e3,
            values.as_secs_f64() * 1e3,
            curvature.as_secs_f64() * 1e3
        );
    }
}
