//! `cargo run --release --example row_values -- PLAN.json TEXT`: the scaled value of
//! every row whose label contains TEXT (with the phase and interval), and of the
//! epigraph remainder variables, for reading a stall's rows off a saved plan.

mod common;

fn main() {
    const USAGE: &str = "row_values PLAN.json TEXT";
    let (pf, pb) = common::plan_and_problem(USAGE);
    let Some(text) = std::env::args().nth(2) else {
        eprintln!("usage: {USAGE}");
        std::process::exit(2);
    };
    let ev = pb.evaluate(&pb.variables(&pf.parameters), false);
    for (i, row) in pb.rows.iter().enumerate() {
        if row.label.contains(text.as_str()) {
            println!(
                "{:+.3e}  phase {} interval {:?}  {}",
                ev.values[i] / row.scale,
                row.phase,
                row.interval,
                row.label
            );
        }
    }
}
