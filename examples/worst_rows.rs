//! `cargo run --release --example worst_rows -- PLAN.json [N]`: the N most violated rows
//! of a saved plan (scaled by their units), for diagnosing a plan that did not converge.

mod common;

fn main() {
    let (pf, pb) = common::plan_and_problem("worst_rows PLAN.json [N]");
    let n: usize = std::env::args()
        .nth(2)
        .and_then(|s| s.parse().ok())
        .unwrap_or(15);
    let ev = pb.evaluate(&pb.variables(&pf.parameters), false);
    let mut v: Vec<(f64, usize)> = ev
        .values
        .iter()
        .enumerate()
        .map(|(i, &g)| {
            let s = g / pb.rows[i].scale;
            (
                if pb.rows[i].equality {
                    s.abs()
                } else {
                    s.max(0.0)
                },
                i,
            )
        })
        .collect();
    v.sort_by(|a, b| b.0.total_cmp(&a.0));
    for (x, i) in v.iter().take(n) {
        let r = &pb.rows[*i];
        println!(
            "{x:.3e}  {:<10} phase {} interval {:?}  {}",
            r.family.name(),
            r.phase,
            r.interval,
            r.label
        );
    }
}
