//! `cargo run --release --example row_norms -- PLAN.json`: per family and kind of row,
//! the largest Jacobian entry of each row in the row's unit (as the solver scales it):
//! the least, mean and largest over the kind's rows, and the plan's phase durations.
//! Rows whose entries are far above the others dominate the filter's violation after
//! any short step; climb's boundary acceleration rows read 3.4e4 against 1 for the
//! position rows (docs/planner.md, session 33).
use multicontact::trajectory::params::ParamKind;
use std::collections::BTreeMap;

/// The words of a row label that say what kind of row it is (body, joint and phase
/// names and numbers left out), so that rows of one kind group together.
fn kind(label: &str) -> String {
    const KINDS: [&str; 12] = [
        "position",
        "velocity",
        "acceleration",
        "pose",
        "arrives",
        "leaves",
        "cone",
        "over",
        "band",
        "rest",
        "continuous",
        "remainder",
    ];
    label
        .split_whitespace()
        .filter(|w| KINDS.contains(w))
        .collect::<Vec<_>>()
        .join(" ")
}

mod common;

fn main() {
    let (pf, pb) = common::plan_and_problem("row_norms PLAN.json");
    let ev = pb.evaluate(&pb.variables(&pf.parameters), true);
    let mut largest = vec![0.0f64; pb.rows.len()];
    for &(r, _, v) in &ev.jacobian {
        largest[r] = largest[r].max((v / pb.rows[r].scale).abs());
    }
    // (rows, least, sum, largest) per kind.
    let mut groups: BTreeMap<String, (usize, f64, f64, f64)> = BTreeMap::new();
    for (row, &l) in pb.rows.iter().zip(&largest) {
        let key = format!(
            "{} {} {}",
            row.family.name(),
            if row.equality { "=" } else { "≤" },
            kind(&row.label)
        );
        let g = groups.entry(key).or_insert((0, f64::INFINITY, 0.0, 0.0));
        *g = (g.0 + 1, g.1.min(l), g.2 + l, g.3.max(l));
    }
    println!(
        "{:<50} {:>6} {:>10} {:>10} {:>10}",
        "family, kind", "rows", "least", "mean", "largest"
    );
    for (k, (n, lo, sum, hi)) in groups {
        println!(
            "{k:<50} {n:>6} {lo:>10.2e} {:>10.2e} {hi:>10.2e}",
            sum / n as f64
        );
    }
    let durations: Vec<String> = pb
        .map
        .kinds
        .iter()
        .zip(&pf.parameters)
        .filter(|(k, _)| matches!(k, ParamKind::Duration { .. }))
        .map(|(_, x)| format!("{x:.3}"))
        .collect();
    println!("phase durations (s): {}", durations.join(" "));
}
