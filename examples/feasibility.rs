//! `cargo run --release --example feasibility -- SCENARIO [ITERATIONS] [eq]`: is the
//! motion NLP feasible at all? Levenberg-Marquardt on the scaled constraint violations
//! alone (equalities, and inequalities where violated), ignoring the cost, from the
//! posture guess. If this drives the violation to ~1e-10 the constraint set is consistent
//! and any stall is the optimiser's; if it stalls too, something over-constrains.
//!
//! `eq`: the equalities alone. `EXCLUDE=friction,clearance`: families left out, to find
//! which ones conflict. `MU=20,5,2`: continuation in the friction coefficient, each
//! solve warm-started from the last.

use multicontact::model::Scenario;
use multicontact::problem::init::Init;
use multicontact::problem::Problem;
use nalgebra::{DMatrix, DVector};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let path = args
        .get(1)
        .expect("usage: feasibility SCENARIO [ITERATIONS] [eq]");
    let iters: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(60);
    let only_eq = args.get(3).is_some_and(|s| s == "eq");
    let exclude: Vec<String> = std::env::var("EXCLUDE")
        .map(|v| v.split(',').map(String::from).collect())
        .unwrap_or_default();
    let sc = Scenario::load(std::path::Path::new(path)).unwrap_or_else(|e| {
        eprintln!("error: {e}");
        std::process::exit(2)
    });
    let mus: Vec<f64> = std::env::var("MU")
        .map(|v| v.split(',').filter_map(|s| s.parse().ok()).collect())
        .unwrap_or_else(|_| vec![sc.friction]);
    let mut x: Option<Vec<f64>> = None;
    let mut last = None;
    for mu in mus {
        let mut s = sc.clone();
        s.friction = mu;
        let pb = Problem::new(s).expect("problem");
        let x0 = x
            .take()
            .unwrap_or_else(|| pb.variables(&pb.initial_guess(Init::Posture)));
        println!("== μ = {mu}");
        x = Some(lm(&pb, x0, iters, only_eq, &exclude));
        last = Some(pb);
    }
    report(&last.unwrap(), &x.unwrap());
}

/// Scaled violations, which rows count, and the Jacobian triplets.
type Violations = (Vec<f64>, Vec<bool>, Vec<(usize, usize, f64)>);

fn violations(
    pb: &Problem,
    x: &[f64],
    deriv: bool,
    only_eq: bool,
    exclude: &[String],
) -> Violations {
    let ev = pb.evaluate(x, deriv);
    let m = ev.values.len();
    let mut r = vec![0.0; m];
    let mut active = vec![false; m];
    for i in 0..m {
        if exclude.iter().any(|e| e == pb.rows[i].family.name()) {
            continue;
        }
        let s = ev.values[i] / pb.rows[i].scale;
        if pb.rows[i].equality || (!only_eq && s > 0.0) {
            r[i] = s;
            active[i] = true;
        }
    }
    (r, active, ev.jacobian)
}

fn lm(pb: &Problem, mut x: Vec<f64>, iters: usize, only_eq: bool, exclude: &[String]) -> Vec<f64> {
    let n = pb.n_vars();
    let (lo, hi) = (pb.lower(), pb.upper());
    let mut lambda = 1e-3;
    let (mut r, mut active, mut jac) = violations(pb, &x, true, only_eq, exclude);
    for it in 0..iters {
        let m = r.len();
        let f: f64 = r.iter().map(|v| v * v).sum();
        let worst = r.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let mut j = DMatrix::<f64>::zeros(m, n);
        for &(row, c, v) in &jac {
            if active[row] {
                j[(row, c)] += v / pb.rows[row].scale;
            }
        }
        let jtj = j.transpose() * &j;
        let g = j.transpose() * DVector::from_vec(r.clone());
        println!(
            "it {it:3}  ½‖r‖² {:.3e}  max {:.3e}  ‖∇‖ {:.3e}  λ {lambda:.1e}",
            0.5 * f,
            worst,
            g.amax()
        );
        if worst < 1e-11 {
            break;
        }
        let mut improved = false;
        for _ in 0..30 {
            let mut a = jtj.clone();
            for i in 0..n {
                a[(i, i)] += lambda * (1.0 + jtj[(i, i)]);
            }
            let Some(ch) = a.cholesky() else {
                lambda *= 10.0;
                continue;
            };
            let d = ch.solve(&(-&g));
            let xt: Vec<f64> = (0..n).map(|i| (x[i] + d[i]).clamp(lo[i], hi[i])).collect();
            let (rt, _, _) = violations(pb, &xt, false, only_eq, exclude);
            if rt.iter().map(|v| v * v).sum::<f64>() < f {
                x = xt;
                (r, active, jac) = violations(pb, &x, true, only_eq, exclude);
                lambda = (lambda * 0.3).max(1e-12);
                improved = true;
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            println!("no decrease: stationary point of the violation");
            break;
        }
    }
    x
}

fn report(pb: &Problem, x: &[f64]) {
    let ev = pb.evaluate(x, false);
    println!("active inequality rows (scaled value > -1e-4):");
    let mut groups: std::collections::BTreeMap<String, (usize, f64)> = Default::default();
    let mut worst: Vec<(f64, usize)> = Vec::new();
    for (i, row) in pb.rows.iter().enumerate() {
        let v = ev.values[i] / row.scale;
        worst.push((if row.equality { v.abs() } else { v.max(0.0) }, i));
        if !row.equality && v > -1e-4 {
            let base = row.label.split(" #").next().unwrap_or(&row.label);
            let key = format!(
                "{} phase {} interval {:?} {}",
                row.family.name(),
                row.phase,
                row.interval,
                base
            );
            let e = groups.entry(key).or_insert((0, f64::MIN));
            e.0 += 1;
            e.1 = e.1.max(v);
        }
    }
    for (k, (c, v)) in &groups {
        println!("  {k}: {c} rows, max {v:.2e}");
    }
    worst.sort_by(|a, b| b.0.total_cmp(&a.0));
    for (v, i) in worst.iter().take(12) {
        let row = &pb.rows[*i];
        println!(
            "{v:.3e}  {:<10} phase {} interval {:?}  {}",
            row.family.name(),
            row.phase,
            row.interval,
            row.label
        );
    }
}
