//! `cargo bench --bench planning`: plans the paper's three motions in its three force
//! cases (Table IV: torque cost, every bound, μ = 2, Taylor order 8, `equality_order` 3,
//! the posture initial guess) and writes the table into `docs/benchmarks.md` between
//! its `planning-table` markers: iterations, wall seconds, cost and the dense
//! verifier's largest violations beside the paper's figures.
//!
//! `PLAN_BUDGET=SECONDS` caps each run's wall time (default 600; a run over it is
//! reported `time_limit` with the violations where it stopped). `PLAN_MOTIONS=walk,climb`
//! restricts the motions: the rows of the others are kept from the table already in
//! the file, each with the budget it ran under, so the nine can be run in parts.
//! `PLAN_CASES=2,3` likewise restricts the force cases (the other cases' rows are kept).
//! Targets on the 2-core machine: each motion under 10 s, all nine runs under 60 s.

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
    let cases: Option<Vec<String>> = std::env::var("PLAN_CASES")
        .ok()
        .map(|v| v.split(',').map(|c| format!("case {}", c.trim())).collect());
    for m in &motions {
        if let Ok(sc) = Scenario::load(&root.join("scenarios").join(format!("{m}.toml"))) {
            warn_of_barred_swings(&sc);
        }
    }
    let mut outcomes = Vec::new();
    let chosen = |label: &str| cases.as_ref().is_none_or(|c| c.iter().any(|l| l == label));
    for run in runs(Table::IV, &motions)
        .into_iter()
        .filter(|r| chosen(&r.label))
    {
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
    let doc = root.join("docs/benchmarks.md");
    let text = std::fs::read_to_string(&doc).unwrap_or_default();
    let mut rows: Vec<Row> = outcomes.iter().map(|o| Row::of(o, budget)).collect();
    let kept = kept_rows(&text, &motions, &chosen);
    rows.extend(kept);
    rows.sort_by_key(|r| {
        let m = MOTIONS
            .iter()
            .position(|&m| m == r.motion)
            .unwrap_or(MOTIONS.len());
        (m, r.case.clone())
    });
    let table = table(&rows);
    println!("{table}");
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

/// One line of the table: a run of this invocation, or one kept from the file.
struct Row {
    motion: String,
    case: String,
    /// Everything after the motion and case cells, as written.
    cells: String,
    seconds: f64,
    converged: bool,
}

impl Row {
    fn of(o: &Outcome, budget: f64) -> Row {
        let cells = format!(
            "{:.0} | {} | {} | {:.1} | {} | {} | {} / {} | {} |",
            budget,
            o.error.as_deref().unwrap_or(&o.status),
            o.iterations,
            o.seconds,
            o.cost.map_or("—".into(), |c| format!("{c:.1}")),
            sci(o.max_inequality),
            sci(o.closure_position),
            sci(o.closure_angle),
            o.run.paper
        );
        Row {
            motion: o.run.motion.to_string(),
            case: o.run.label.to_string(),
            cells,
            seconds: o.seconds,
            converged: o.status == "converged",
        }
    }
}

const HEADER: &str = "| motion | case | budget (s) | status | iterations | seconds | cost (N² m² s) | inequality violation (dense, own units) | closure (dense) m / rad | paper Table IV: iterations / CPU / status / cost |";

/// The rows of the table in `text` that this invocation did not run, by motion and case
/// (only from a table with this header: an older layout is not merged).
fn kept_rows(text: &str, ran: &[String], case_ran: &dyn Fn(&str) -> bool) -> Vec<Row> {
    let (Some(a), Some(b)) = (text.find(BEGIN), text.find(END)) else {
        return Vec::new();
    };
    if a > b || !text[a..b].contains(HEADER) {
        return Vec::new();
    }
    text[a..b]
        .lines()
        .filter_map(|line| {
            let cells: Vec<&str> = line
                .trim()
                .trim_matches('|')
                .split(" | ")
                .map(str::trim)
                .collect();
            if cells.len() < 10 || cells[0] == "motion" || cells[0].starts_with("---") {
                return None;
            }
            let motion = cells[0].to_string();
            if ran.contains(&motion) && case_ran(cells[1]) {
                return None;
            }
            Some(Row {
                case: cells[1].to_string(),
                cells: format!("{} |", cells[2..].join(" | ")),
                seconds: cells[5].parse().ok()?,
                converged: cells[3] == "converged",
                motion,
            })
        })
        .collect()
}

fn table(rows: &[Row]) -> String {
    let mut s = String::new();
    let total: f64 = rows.iter().map(|r| r.seconds).sum();
    let _ = writeln!(
        s,
        "`cargo bench --bench planning` (release, both cores), each run capped at its \
         budget; the scenarios' settings (degree 7) with case and torque cost set as Table IV.\n"
    );
    s.push_str(HEADER);
    s.push('\n');
    s.push_str("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
    for r in rows {
        let _ = writeln!(s, "| {} | {} | {}", r.motion, r.case, r.cells);
    }
    let converged = rows.iter().filter(|r| r.converged).count();
    let _ = writeln!(
        s,
        "\n{converged} of {} runs converged; all runs together {total:.0} s (target 60 s; each \
         motion's target 10 s).\n",
        rows.len()
    );
    s
}
