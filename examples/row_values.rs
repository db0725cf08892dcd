//! `cargo run --release --example row_values -- PLAN.json TEXT`: the scaled value of
//! every row whose label contains TEXT (with the phase and interval), and of the
//! epigraph remainder variables, for reading a stall's rows off a saved plan.

use multicontact::planner::PlanFile;
use multicontact::problem::Problem;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (Some(path), Some(text)) = (args.get(1), args.get(2)) else {
        eprintln!("usage: row_values PLAN.json TEXT");
        std::process::exit(2);
    };
    let (pf, sc) = match PlanFile::load(std::path::Path::new(path)) {
        Ok(x) => x,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(e.exit_code());
        }
    };
    let pb = Problem::new(sc).expect("problem");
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
