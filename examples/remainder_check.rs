//! `cargo run --release --example remainder_check -- PLAN.json [SAMPLES]`: how well each
//! interval's Taylor model bounds its inequality functions on a plan. Per function and
//! interval, the model's bound is the largest Bernstein row with the epigraph variable
//! at the remainder estimate (what the rows hold ≤ 0); the dense maximum is over SAMPLES
//! instants (default 201), those with an exact row left out (the interval's end, the
//! first interval's start). Prints, per family, how many functions
//! the model fails to bound and by how much, and the worst cases with where in the
//! interval (u ∈ [−1, 1]) the dense maximum lies. Then the truncation error itself:
//! per function, the largest |g(u) − p(u)| over the samples (p the order-K polynomial,
//! from its Bernstein coefficients) against the remainder estimate r, inside the
//! interval (|u| ≤ 0.9) and near its ends.
use multicontact::planner::PlanFile;
use multicontact::problem::motion::At;
use multicontact::problem::{BlockKind, Problem};

struct Miss {
    by: f64,
    dense: f64,
    bound: f64,
    u: f64,
    phase: usize,
    interval: usize,
    label: String,
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    if a.len() < 2 {
        eprintln!("usage: remainder_check PLAN.json [SAMPLES]");
        std::process::exit(2);
    }
    let (pf, sc) = PlanFile::load(std::path::Path::new(&a[1])).unwrap_or_else(|e| {
        eprintln!("error: {e}");
        std::process::exit(e.exit_code())
    });
    let samples: usize = a.get(2).map_or(201, |s| s.parse().expect("SAMPLES"));
    let pb = Problem::new(sc).expect("problem");
    let order = pb.sc.planner.taylor_order;
    let x = pb.variables(&pf.parameters);
    let ev = pb.evaluate(&x, false);
    let mut misses: Vec<(String, Miss)> = Vec::new();
    let mut counts = std::collections::BTreeMap::<String, (usize, usize)>::new();
    for b in &pb.blocks {
        let BlockKind::Interval { phase, interval } = b.kind else {
            continue;
        };
        let functions = pb.inequality_function_rows(b);
        let (s0, s1) = pb.map.phases[phase].spline.interval_bounds(interval);
        let mut dense = vec![(f64::MIN, 0.0); functions.len()];
        for j in 0..samples {
            let u = -1.0 + 2.0 * j as f64 / (samples - 1) as f64;
            // Where the interval has an exact row the function is held as it is.
            if j + 1 == samples || (j == 0 && interval == 0) {
                continue;
            }
            let s = s0 + (s1 - s0) * 0.5 * (u + 1.0);
            let at = At {
                phase,
                interval,
                s0: s,
                half: 0.0,
            };
            let (g, _) = pb.functions_at(&pf.parameters, at);
            for (d, v) in dense.iter_mut().zip(g) {
                if v > d.0 {
                    *d = (v, u);
                }
            }
        }
        for (f, rows) in functions.iter().enumerate() {
            let bern: Vec<usize> = rows.clone().take(order + 1).collect();
            let bound = bern.iter().map(|&r| ev.values[r]).fold(f64::MIN, f64::max);
            let info = &pb.rows[bern[0]];
            let fam = format!("{:?}", info.family);
            let c = counts.entry(fam.clone()).or_default();
            c.0 += 1;
            let (d, u) = dense[f];
            if d > bound {
                c.1 += 1;
                misses.push((
                    fam,
                    Miss {
                        by: d - bound,
                        dense: d,
                        bound,
                        u,
                        phase,
                        interval,
                        label: info.label.clone(),
                    },
                ));
            }
        }
    }
    misses.sort_by(|a, b| b.1.by.total_cmp(&a.1.by));
    truncation(&pb, &pf.parameters, &x, &ev.values, samples);
    for (fam, (n, missed)) in &counts {
        let worst = misses.iter().find(|m| &m.0 == fam).map_or(0.0, |m| m.1.by);
        let violated = misses
            .iter()
            .filter(|m| &m.0 == fam && m.1.dense > 0.0)
            .count();
        println!(
            "{fam:<14} {n:>6} functions, model misses {missed:>4} (worst by {worst:.3e}), {violated} of them violated densely"
        );
    }
    for (fam, m) in misses.iter().take(15) {
        println!(
            "  {fam:<10} phase {} interval {} u {:+.3}: dense {:+.4e} bound {:+.4e} (by {:.3e}) {}",
            m.phase, m.interval, m.u, m.dense, m.bound, m.by, m.label
        );
    }
}

/// The order-K polynomial at `u` from its Bernstein coefficients on [−1, 1].
fn de_casteljau(b: &[f64], u: f64) -> f64 {
    let v = 0.5 * (u + 1.0);
    let mut c = b.to_vec();
    for k in 1..c.len() {
        for i in 0..c.len() - k {
            c[i] = (1.0 - v) * c[i] + v * c[i + 1];
        }
    }
    c[0]
}

fn truncation(pb: &Problem, p: &[f64], x: &[f64], values: &[f64], samples: usize) {
    let order = pb.sc.planner.taylor_order;
    let np = pb.n_params();
    let mut var_of_row = std::collections::HashMap::new();
    for i in np..pb.n_vars() {
        if let Some(r) = pb.aux_row(i) {
            var_of_row.insert(r, i);
        }
    }
    // Per family: (functions, estimate exceeded inside, near the ends, worst inside).
    let mut fams = std::collections::BTreeMap::<String, (usize, usize, usize, f64, String)>::new();
    for b in &pb.blocks {
        let BlockKind::Interval { phase, interval } = b.kind else {
            continue;
        };
        let functions = pb.inequality_function_rows(b);
        let (s0, s1) = pb.map.phases[phase].spline.interval_bounds(interval);
        let mut g = vec![Vec::with_capacity(samples); functions.len()];
        for j in 0..samples {
            let u = -1.0 + 2.0 * j as f64 / (samples - 1) as f64;
            let at = At {
                phase,
                interval,
                s0: s0 + (s1 - s0) * 0.5 * (u + 1.0),
                half: 0.0,
            };
            for (f, v) in pb.functions_at(p, at).0.into_iter().enumerate() {
                g[f].push(v);
            }
        }
        let mut r = 0.0;
        for (f, rows) in functions.iter().enumerate() {
            let first = rows.start;
            if let Some(&var) = var_of_row.get(&first) {
                r = x[var];
            }
            let bern: Vec<f64> = rows
                .clone()
                .take(order + 1)
                .map(|row| values[row] - r)
                .collect();
            let info = &pb.rows[first];
            let e =
                fams.entry(format!("{:?}", info.family))
                    .or_insert((0, 0, 0, 0.0, String::new()));
            e.0 += 1;
            let (mut inside, mut ends) = (0.0f64, 0.0f64);
            for (j, gv) in g[f].iter().enumerate() {
                let u = -1.0 + 2.0 * j as f64 / (samples - 1) as f64;
                let err = (gv - de_casteljau(&bern, u)).abs();
                if u.abs() <= 0.9 {
                    inside = inside.max(err);
                } else {
                    ends = ends.max(err);
                }
            }
            if inside > r {
                e.1 += 1;
                if inside - r > e.3 {
                    e.3 = inside - r;
                    e.4 = format!(
                        "phase {phase} interval {interval} {}: error {inside:.3e}, r {r:.3e}",
                        info.label
                    );
                }
            }
            if ends > r {
                e.2 += 1;
            }
        }
    }
    for (fam, (n, inside, ends, worst, at)) in fams {
        println!(
            "{fam:<14} {n:>6} functions: truncation error above r inside (|u| <= 0.9) {inside}, near the ends {ends}; worst inside by {worst:.3e} ({at})"
        );
    }
}
