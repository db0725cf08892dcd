//! `cargo run --release --example band_fill -- PLAN.json [N]`: how much of each closure
//! band its remainder variable takes, fullest first. Both sides of a band can bind only
//! when the remainder fills it (`r = closure_tolerance`), and then the QP fixes only the
//! difference of their multipliers (`solver::net_opposed`). The epigraph variables are
//! the plan's remainder estimates (at least their floor), as `Problem::variables` sets
//! them; a band side's Bernstein rows of one index sum to `2 (r − tolerance)`.

use multicontact::solver::Nlp;

mod common;

fn main() {
    let (pf, pb) = common::plan_and_problem("band_fill PLAN.json [N]");
    let n: usize = std::env::args()
        .nth(2)
        .and_then(|s| s.parse().ok())
        .unwrap_or(15);
    let tol = pb.sc.planner.closure_tolerance;
    let ev = pb.evaluate(&pb.variables(&pf.parameters), false);
    let mut fill: Vec<(f64, usize)> = (0..pb.rows.len())
        .filter(|&r| pb.rows[r].label.ends_with(" band upper #0"))
        .filter_map(|r| {
            let s = pb.opposed_row(r)?;
            let rem = tol + 0.5 * (ev.values[r] + ev.values[s]);
            Some((rem / tol, r))
        })
        .collect();
    fill.sort_by(|a, b| b.0.total_cmp(&a.0));
    println!("{} bands, tolerance {tol:.1e}", fill.len());
    for (f, r) in fill.iter().take(n) {
        let row = &pb.rows[*r];
        println!(
            "{:6.1} %  phase {} interval {:?}  {}",
            100.0 * f,
            row.phase,
            row.interval,
            row.label.trim_end_matches(" band upper #0")
        );
    }
}
