//! `cargo run --release --example fd_check -- PLAN.json`: the analytic Jacobian of the
//! most violated rows against central differences at a saved plan.

use multicontact::planner::PlanFile;
use multicontact::problem::Problem;

fn main() {
    let path = std::env::args().nth(1).expect("usage: fd_check PLAN.json");
    let (pf, sc) = PlanFile::load(std::path::Path::new(&path)).expect("plan");
    let pb = Problem::new(sc).expect("problem");
    let x = pb.variables(&pf.parameters);
    let ev = pb.evaluate(&x, true);
    let mut rows: Vec<(f64, usize)> = ev
        .values
        .iter()
        .enumerate()
        .filter(|(i, _)| pb.rows[*i].equality)
        .map(|(i, v)| (v.abs() / pb.rows[i].scale, i))
        .collect();
    rows.sort_by(|a, b| b.0.total_cmp(&a.0));
    let chosen: Vec<usize> = rows.iter().take(6).map(|r| r.1).collect();
    let n = x.len();
    let mut worst = 0.0f64;
    for &r in &chosen {
        let mut analytic = vec![0.0; n];
        for &(row, c, v) in &ev.jacobian {
            if row == r {
                analytic[c] += v;
            }
        }
        let mut err = 0.0f64;
        let mut big = 0.0f64;
        for c in 0..n {
            let h = 1e-6 * (1.0 + x[c].abs());
            let mut xp = x.clone();
            xp[c] += h;
            let mut xm = x.clone();
            xm[c] -= h;
            let fd =
                (pb.evaluate(&xp, false).values[r] - pb.evaluate(&xm, false).values[r]) / (2.0 * h);
            err = err.max((fd - analytic[c]).abs());
            big = big.max(fd.abs());
        }
        worst = worst.max(err / big.max(1e-12));
        println!(
            "{:<70} value {:.3e}  max |J| {big:.3e}  max |J − FD| {err:.3e}",
            pb.rows[r].label, ev.values[r]
        );
    }
    println!("worst relative error {worst:.2e}");
}
