//! `cargo bench --bench dynamics`: one RNEA of each robot in f64, with 40-direction
//! duals and as an order-8 Taylor series, and one forward kinematics + contact-point
//! Jacobian. A plain timing harness: median of batches, release profile.

use multicontact::model::dynamics::rnea;
use multicontact::model::kinematics::{contact_point, forward_kinematics, point_jacobian};
use multicontact::model::{Model, Workspace};
use multicontact::scalar::{Dual, Scalar, Taylor};
use std::hint::black_box;
use std::path::Path;
use std::time::{Duration, Instant};

/// Median time per call over batches that each take about 20 ms.
fn time_it(mut f: impl FnMut()) -> Duration {
    let mut n = 1u64;
    loop {
        let t = Instant::now();
        for _ in 0..n {
            f();
        }
        if t.elapsed() > Duration::from_millis(20) {
            break;
        }
        n *= 2;
    }
    let mut samples: Vec<Duration> = (0..15)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..n {
                f();
            }
            t.elapsed() / n as u32
        })
        .collect();
    samples.sort();
    samples[samples.len() / 2]
}

fn state(dof: usize, k: f64) -> Vec<f64> {
    (0..dof).map(|i| ((i as f64 + 1.0) * k).sin()).collect()
}

fn bench_rnea<S: Scalar>(m: &Model, lift: impl Fn(usize, f64) -> S) -> Duration {
    let dof = m.dof();
    let q: Vec<S> = state(dof, 0.7)
        .into_iter()
        .enumerate()
        .map(|(i, v)| lift(i, v))
        .collect();
    let v: Vec<S> = state(dof, 1.3).into_iter().map(S::cst).collect();
    let a: Vec<S> = state(dof, 2.1).into_iter().map(S::cst).collect();
    let mut ws = Workspace::<S>::new(m);
    let mut out = vec![S::zero(); dof];
    time_it(|| {
        rnea(
            m,
            &mut ws,
            black_box(&q),
            black_box(&v),
            black_box(&a),
            &mut out,
        );
        black_box(&out);
    })
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/robots");
    println!("{:<10} {:<40} {:>12}", "robot", "benchmark", "time");
    for name in ["walker", "climber"] {
        let m = Model::load(&root.join(format!("{name}.toml"))).expect("robot");
        let report =
            |what: &str, d: Duration| println!("{name:<10} {what:<40} {:>9.0} ns", d.as_nanos());
        report("rnea f64", bench_rnea::<f64>(&m, |_, v| v));
        report(
            "rnea Dual<40>",
            bench_rnea::<Dual<40>>(&m, |i, v| Dual::var(v, i % 40)),
        );
        report(
            "rnea Taylor<f64, 9> (order 8)",
            bench_rnea::<Taylor<f64, 9>>(&m, |_, v| Taylor::variable(v)),
        );
        let dof = m.dof();
        let q = state(dof, 0.7);
        let mut ws = Workspace::<f64>::new(&m);
        let mut jac = vec![[0.0; 2]; dof];
        let body = 0;
        let link = m.contacts[body].link;
        report(
            "forward kinematics + point Jacobian f64",
            time_it(|| {
                forward_kinematics(&m, &mut ws, black_box(&q));
                let p = contact_point(&m, &ws, body, 0);
                point_jacobian(&m, &ws, link, p, &mut jac);
                black_box(&jac);
            }),
        );
    }
}
