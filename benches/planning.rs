//! `cargo bench --bench planning`: plans the paper's three motions in its three force
//! cases (Table IV: torque cost, every bound, μ = 2, Taylor order 8, `equality_order` 3,
//! the posture initial guess) and writes the table into `docs/benchmarks.md` between
//! its `planning-table` markers: iterations, wall seconds, cost and the dense
//! verifier's largest violations beside the paper's figures.
//!
//! `PLAN_BUDGET=SECONDS` caps each run's wall time (default 600; a run over it is
//! reported `time_limit` with the violations where it stopped). `PLAN_MOTIONS=walk,climb`
//! restricts the motions. Targets on the 2-core machine: each motion under 10 s, all
//! nine runs under 60 s.

use multicontact::model::reach::warn_of_barred_swings;
use multicontact::model::Scenario;
use multicontact::reproduce::{run_one, runs, Outcome, Table, MOTIONS};
use std::fmt::Write as _;
use std::path::Path;

const BEGIN: &str = "<!-- planning-table:begin -->";
const END: &str = "<!-- planning-table:end -->";

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let budget: f64 = std::env::var("PLAN_BUDGET")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(600.0);
    let motions: Vec<String> = std::env::var("PLAN_MOTIONS")
        .map(|v| v.split(',').map(str::to_string).collect())
        .unwrap_or_else(|_| MOTIONS.iter().map(|s| s.to_string()).collect());
    for m in &motions {
        if let Ok(sc) = Scenario::load(&root.join("scenarios").join(format!("{m}.toml"))) {
            warn_of_barred_swings(&sc);
        }
    }
    let mut outcomes = Vec::new();
    for run in runs(Table::IV, &motions) {
        eprintln!("planning {} {} ...", run.motion, run.label);
        let o = run_one(&root.join("scenarios"), &run, budget, false, &|| false);
        eprintln!(
            "  {} after {} iterations, {:.1} s, cost {}",
            o.status,
            o.iterations,
            o.seconds,
            o.cost.map_or("—".into(), |c| format!("{c:.1}"))
        );
        outcomes.push(o);
    }
    let table = table(&outcomes, budget);
    println!("{table}");
    let doc = root.join("docs/benchmarks.md");
    let text = std::fs::read_to_string(&doc).unwrap_or_default();
    let new = match (text.find(BEGIN), text.find(END)) {
        (Some(a), Some(b)) if a < b => {
            format!("{}{BEGIN}\n{table}{}", &text[..a], &text[b..])
        }
        _ => format!("{text}\n{BEGIN}\n{table}{END}\n"),
    };
    std::fs::write(&doc, new).expect("write docs/benchmarks.md");
    eprintln!("table written to {}", doc.display());
}

fn sci(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else {
        format!("{x:.1e}")
    }
}

fn table(outcomes: &[Outcome], budget: f64) -> String {
    let mut s = String::new();
    let total: f64 = outcomes.iter().map(|o| o.seconds).sum();
    let _ = writeln!(
        s,
        "`cargo bench --bench planning` (release, both cores), budget {budget:.0} s per run; \
         the scenarios' settings (degree 7) with case and torque cost set as Table IV.\n"
    );
    s.push_str(
        "| motion | case | status | iterations | seconds | cost (N² m² s) | inequality violation (dense, own units) | closure (dense) m / rad | paper Table IV: iterations / CPU / status / cost |\n",
    );
    s.push_str("| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
    for o in outcomes {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {:.1} | {} | {} | {} / {} | {} |",
            o.run.motion,
            o.run.label,
            o.error.as_deref().unwrap_or(&o.status),
            o.iterations,
            o.seconds,
            o.cost.map_or("—".into(), |c| format!("{c:.1}")),
            sci(o.max_inequality),
            sci(o.closure_position),
            sci(o.closure_angle),
            o.run.paper
        );
    }
    let converged = outcomes.iter().filter(|o| o.status == "converged").count();
    let _ = writeln!(
        s,
        "\n{converged} of {} runs converged; all runs together {total:.0} s (target 60 s; each \
         motion's target 10 s).\n",
        outcomes.len()
    );
    s
}
