//! `cargo run --release --example kink_check -- PLAN.json [DIRECTIONS]`: ranks rows (and
//! the cost) by the curvature their first-order model misses at the saved point. Along random
//! directions d, a smooth function's linearisation error |g(x + t d) − g(x) − t J d| / t
//! falls like t; at a kink it stays of order |J d| however small t gets. A solver sitting
//! on a kink rejects every step, at any trust radius.

use multicontact::planner::PlanFile;
use multicontact::problem::Problem;

fn main() {
    let mut args = std::env::args().skip(1);
    let path = args
        .next()
        .expect("usage: kink_check PLAN.json [DIRECTIONS]");
    let dirs: usize = args.next().map(|s| s.parse().expect("count")).unwrap_or(4);
    let (pf, sc) = PlanFile::load(std::path::Path::new(&path)).expect("plan");
    let pb = Problem::new(sc).expect("problem");
    let x = pb.variables(&pf.parameters);
    let n = x.len();
    let ev = pb.evaluate(&x, true);
    let grad = ev.cost_gradient(n);
    let m = ev.values.len();
    // Deterministic pseudo-random directions (xorshift), unit ∞-norm.
    let mut seed = 0x9e3779b97f4a7c15u64;
    let mut rnd = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let ts = [1e-4, 1e-5, 1e-6, 1e-7];
    let mut worst: Vec<(f64, usize, [f64; 4])> = Vec::new();
    let mut cost_ratio = [0.0f64; 4];
    for _ in 0..dirs {
        let d: Vec<f64> = (0..n).map(|_| rnd()).collect();
        let mut jd = vec![0.0; m];
        for &(r, c, v) in &ev.jacobian {
            jd[r] += v * d[c];
        }
        let gd: f64 = grad.iter().zip(&d).map(|(a, b)| a * b).sum();
        let mut errs = vec![[0.0f64; 4]; m];
        for (k, &t) in ts.iter().enumerate() {
            let xt: Vec<f64> = x.iter().zip(&d).map(|(a, b)| a + t * b).collect();
            let et = pb.evaluate(&xt, false);
            for r in 0..m {
                errs[r][k] =
                    ((et.values[r] - ev.values[r] - t * jd[r]) / t).abs() / pb.rows[r].scale;
            }
            let ce = ((et.cost - ev.cost - t * gd) / t).abs() / gd.abs().max(1e-12);
            cost_ratio[k] = cost_ratio[k].max(ce);
        }
        for (r, e) in errs.into_iter().enumerate() {
            // Curvature seen at the smallest step, ½|dᵀ∇²g d| ≈ error / t; a smoothed
            // kink of width w shows error ≈ |J d| for t ≫ w.
            worst.push((e[3] / ts[3], r, e));
        }
    }
    worst.sort_by(|a, b| b.0.total_cmp(&a.0));
    worst.dedup_by_key(|w| w.1);
    println!(
        "cost: relative linearisation error at t = {ts:?}: {}",
        sci(&cost_ratio)
    );
    println!("rows by curvature along random directions (scaled error / t at t = 1e-7):");
    for (_, r, e) in worst.iter().take(25) {
        println!(
            "{:<70} value {:+.3e} curvature {:.2e} scaled errors {}",
            pb.rows[*r].label,
            ev.values[*r] / pb.rows[*r].scale,
            e[3] / ts[3],
            sci(e)
        );
    }
}

fn sci(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:.2e}"))
        .collect::<Vec<_>>()
        .join(" ")
}
