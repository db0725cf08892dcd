//! The paper's experiments (METHOD.md §9, the OCR'd tables in shared/reference/) run on
//! our robots and scenarios, with the paper's figures beside ours.

use crate::model::scenario::{BaseMode, CostMode, ForceMode, PlannerFile, Transcription};
use crate::model::Scenario;
use crate::planner::plan;
use crate::problem::init::Init;
use crate::sim::replays::{run_replays, ReplayPlan};
use serde::Serialize;
use std::path::Path;
use std::time::Instant;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, clap::ValueEnum)]
pub enum Table {
    #[value(name = "I")]
    I,
    #[value(name = "II")]
    II,
    #[value(name = "grid")]
    Grid,
    #[value(name = "forces")]
    Forces,
    #[value(name = "III")]
    III,
    #[value(name = "IV")]
    IV,
    #[value(name = "all")]
    All,
}

impl Table {
    pub const EACH: [Table; 6] = [
        Table::I,
        Table::II,
        Table::Grid,
        Table::Forces,
        Table::III,
        Table::IV,
    ];

    pub fn title(self) -> &'static str {
        match self {
            Table::I => "Table I: base as variables, no cost, Taylor order 5",
            Table::II => "Table II: computed base, no cost, Taylor order 5",
            Table::Grid => {
                "Grid: Tables I and II with the grid transcription (10 points per interval)"
            }
            Table::Forces => "Forces as variables (Sec. III-C): cartwheel, no cost",
            Table::III => "Table III: computed base and forces, cases 1-3, no cost, order 8",
            Table::IV => "Table IV: the full problem with the torque cost, cases 1-3",
            Table::All => "all",
        }
    }
}

pub const MOTIONS: [&str; 3] = ["cartwheel", "climb", "walk"];

/// One experiment: a motion with planner overrides.
#[derive(Debug, Clone, Serialize)]
pub struct Run {
    pub table: Table,
    pub motion: String,
    pub label: String,
    #[serde(skip)]
    pub overrides: PlannerFile,
    /// The paper's row, as far as the OCR reads (iterations / CPU time / status / cost).
    pub paper: String,
}

fn paper_row(table: Table, motion: &str, key: usize) -> String {
    // (motion index, key) → the OCR'd figures; "?" where the scan is illegible.
    let m = MOTIONS.iter().position(|&x| x == motion).unwrap_or(9);
    let s = match (table, m, key) {
        (Table::I, 0, 0) => "200 / ? / max iter",
        (Table::I, 0, 1) => "? / 12.7 s / failed",
        (Table::I, 0, 2) => "? / ? / failed",
        (Table::I, 0, 3) => "106 / 16.8 s / failed",
        (Table::I, 1, 0) => "42 / 22.6 s / ok",
        (Table::I, 1, 1) => "112 / 60.7 s / failed",
        (Table::I, 1, 2) => "114 / 62.2 s / failed",
        (Table::I, 1, 3) => "170 / 94.4 s / failed",
        (Table::I, 2, 0) => "6 / 3.8 s / ok",
        (Table::I, 2, 1) => "11 / 6.5 s / ok",
        (Table::I, 2, 2) => "18 / 9.8 s / ok",
        (Table::I, 2, 3) => "18 / 10.0 s / ok",
        (Table::II, 0, 0) => "? / ? / ok",
        (Table::II, 0, 1) => "7 / 2.0 s / ok",
        (Table::II, 0, 2) => "? / ? / ok",
        (Table::II, 0, 3) => "4 / 2.1 s / ok",
        (Table::II, 1, 0) => "39 / 62.6 s / ok",
        (Table::II, 1, 1) => "68 / 126.7 s / ok",
        (Table::II, 1, 2) => "50 / 77.4 s / ok",
        (Table::II, 1, 3) => "45 / 63.9 s / ok",
        (Table::II, 2, 0) => "7 / 5.0 s / ok",
        (Table::II, 2, 1) => "7 / 11.0 s / ok",
        (Table::II, 2, 2) => "6 / 9.0 s / ok",
        (Table::II, 2, 3) => "6 / 9.8 s / ok",
        (Table::Grid, _, _) => "never converged (text)",
        (Table::Forces, _, _) => "over-constrained, no solution (text)",
        (Table::III, 0, 1) => "40 / 54.2 s / ok",
        (Table::III, 0, 2) => "32 / 48.5 s / ok",
        (Table::III, 0, 3) => "45 / 68.7 s / ok",
        (Table::III, 1, 1) => "1000 / 5618.8 s / max iter",
        (Table::III, 1, 2) => "177 / 1055.8 s / ok",
        (Table::III, 1, 3) => "82 / 533.5 s / ok",
        (Table::III, 2, 1) => "196 / 902.4 s / ok",
        (Table::III, 2, 2) => "87 / 440.6 s / ok",
        (Table::III, 2, 3) => "31 / 165.6 s / ok",
        (Table::IV, 0, 1) => "84 / 218.4 s / ok / 676",
        (Table::IV, 0, 2) => "245 / 709.2 s / ok / 534",
        (Table::IV, 0, 3) => "427 / 1247.0 s / ok / 499",
        (Table::IV, 1, 1) => "not run: infeasible without internal forces",
        (Table::IV, 1, 2) => "1572 / 19609.1 s / ok / 736.5",
        (Table::IV, 1, 3) => "878 / 11427.2 s / ok / 527.3",
        (Table::IV, 2, 1) => "? / ? / ? / ?",
        (Table::IV, 2, 2) => "? / 3516.8 s / ok / 171.0",
        (Table::IV, 2, 3) => "494 / 5194.6 s / ok / 154.1",
        _ => "—",
    };
    s.to_string()
}

fn no_cost(base: BaseMode, transcription: Transcription, order: usize, neq: usize) -> PlannerFile {
    PlannerFile {
        base: Some(base),
        transcription: Some(transcription),
        taylor_order: Some(order),
        grid_points: Some(10),
        equality_order: Some(neq),
        cost: Some(CostMode::None),
        max_iterations: Some(200),
        ..Default::default()
    }
}

/// The runs of `table` on `motions`.
pub fn runs(table: Table, motions: &[String]) -> Vec<Run> {
    let mut out = Vec::new();
    let tables: Vec<Table> = if table == Table::All {
        Table::EACH.to_vec()
    } else {
        vec![table]
    };
    for t in tables {
        for motion in motions {
            let mut push = |label: String, overrides: PlannerFile, key: usize| {
                out.push(Run {
                    table: t,
                    motion: motion.clone(),
                    label,
                    overrides,
                    paper: paper_row(t, motion, key),
                })
            };
            match t {
                Table::I | Table::II => {
                    let base = if t == Table::I {
                        BaseMode::Variables
                    } else {
                        BaseMode::Computed
                    };
                    for neq in 0..=3 {
                        push(
                            format!("N_eq {neq}"),
                            no_cost(base, Transcription::Taylor, 5, neq),
                            neq,
                        );
                    }
                }
                Table::Grid => {
                    for (name, base) in [
                        ("base variables", BaseMode::Variables),
                        ("computed base", BaseMode::Computed),
                    ] {
                        for neq in 0..=3 {
                            push(
                                format!("{name}, N_eq {neq}"),
                                no_cost(base, Transcription::Grid, 5, neq),
                                neq,
                            );
                        }
                    }
                }
                Table::Forces => {
                    if motion == "cartwheel" {
                        let mut o = no_cost(BaseMode::Computed, Transcription::Taylor, 8, 3);
                        o.forces = Some(ForceMode::Variables);
                        o.force_degree = Some(4);
                        o.max_iterations = Some(1000);
                        push("4th-order B-spline forces".into(), o, 0);
                    }
                }
                Table::III | Table::IV => {
                    for case in 1..=3u8 {
                        let mut o = no_cost(BaseMode::Computed, Transcription::Taylor, 8, 3);
                        o.case = Some(case);
                        if t == Table::IV {
                            // The optimal motions keep the scenario's own iteration limit:
                            // the cartwheel's cases need more than 1 000 (README, "The
                            // benchmark motions today").
                            o.cost = Some(CostMode::Torque);
                            o.max_iterations = None;
                        } else {
                            o.max_iterations = Some(1000);
                        }
                        push(format!("case {case}"), o, case as usize);
                    }
                }
                Table::All => {}
            }
        }
    }
    out
}

#[derive(Debug, Clone, Serialize)]
pub struct Outcome {
    #[serde(flatten)]
    pub run: Run,
    /// converged, infeasible, iteration_limit, failed, time_limit or error
    pub status: String,
    pub parameters: usize,
    pub constraints: usize,
    pub iterations: usize,
    pub seconds: f64,
    pub cost: Option<f64>,
    /// The dense verifier's largest inequality violation (own units) and closure.
    pub max_inequality: f64,
    pub closure_position: f64,
    pub closure_angle: f64,
    /// Largest scaled violation at the transcription's own points (the solver's view).
    pub solver_violation: f64,
    /// Table IV: the open-loop replay's worst 0.2 s-window base drift (m) and lowest
    /// simulated margin.
    pub replay_drift: Option<f64>,
    pub replay_margin: Option<f64>,
    pub error: Option<String>,
}

/// Runs one experiment with a wall-clock budget (s); Table IV runs are also replayed
/// when `replay` is set.
pub fn run_one(
    root: &Path,
    run: &Run,
    budget: f64,
    replay: bool,
    stop: &dyn Fn() -> bool,
) -> Outcome {
    let mut o = Outcome {
        run: run.clone(),
        status: "error".into(),
        parameters: 0,
        constraints: 0,
        iterations: 0,
        seconds: 0.0,
        cost: None,
        max_inequality: 0.0,
        closure_position: 0.0,
        closure_angle: 0.0,
        solver_violation: 0.0,
        replay_drift: None,
        replay_margin: None,
        error: None,
    };
    let path = root.join(format!("{}.toml", run.motion));
    let sc = Scenario::load(&path).and_then(|b| {
        Scenario::from_texts(
            &b.file,
            &b.text,
            &b.robot_file,
            &b.robot_text,
            Some(&run.overrides),
        )
    });
    let sc = match sc {
        Ok(sc) => sc,
        Err(e) => {
            o.error = Some(e.to_string());
            return o;
        }
    };
    let clock = Instant::now();
    let deadline = clock + std::time::Duration::from_secs_f64(budget);
    let result = plan(sc, Init::Posture, None, Some(deadline), |_| !stop());
    let r = match result {
        Ok(r) => r,
        Err(e) => {
            o.error = Some(e.to_string());
            return o;
        }
    };
    o.seconds = clock.elapsed().as_secs_f64();
    o.status = if r.solve.timed_out {
        "time_limit".into()
    } else {
        r.status().name().into()
    };
    o.parameters = r.problem.n_params();
    o.constraints = r.problem.rows.len();
    o.iterations = r.solve.iterations;
    if r.problem.sc.planner.cost == CostMode::Torque {
        o.cost = Some(r.solve.cost);
    }
    o.max_inequality = r.verification.max_inequality();
    o.closure_position = r.verification.closure_position.violation;
    o.closure_angle = r.verification.closure_angle.violation;
    o.solver_violation = r.solve.violation;
    if replay && run.table == Table::IV {
        let rp = run_replays(
            &r.problem,
            &r.solve.x,
            &ReplayPlan {
                phases: false,
                ..Default::default()
            },
            |_, _, _| {},
        );
        o.replay_drift = Some(rp.segment_drift().0);
        o.replay_margin = Some(
            rp.windows
                .iter()
                .fold(1.0f64, |a, s| a.min(s.contacts.min_simulated_margin)),
        );
    }
    o
}

fn fmt_e(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else {
        format!("{x:.1e}")
    }
}

/// The Markdown report.
pub fn report(outcomes: &[Outcome], header: &str, budget: f64) -> String {
    let mut s = String::new();
    s.push_str("# Reproducing the paper's experiments\n\n");
    s.push_str(header);
    let converged = outcomes.iter().filter(|o| o.status == "converged").count();
    s.push_str(&format!(
        "\n**{converged} of {} runs converged.** Statuses are what happened; a `time_limit` run is \
         reported with the violations of the point where its budget ran out.\n",
        outcomes.len()
    ));
    s.push_str(&format!(
        "\nEvery run starts from the posture initial guess and has a wall-clock budget of {budget:.0} s \
         (`time_limit` when it ran out) on top of the paper's iteration limit. Violations are the dense \
         verifier's (201 samples per interval) in the constraints' own units; \"at points\" is the \
         solver's largest scaled violation at the transcription's own points (for grid runs: at the grid \
         points only). The paper column is its row as far as the OCR of the scan can be read \
         (iterations / CPU time on 2010 hardware with IPOPT / status / cost).\n\n"
    ));
    for t in Table::EACH {
        let rows: Vec<&Outcome> = outcomes.iter().filter(|o| o.run.table == t).collect();
        if rows.is_empty() {
            continue;
        }
        s.push_str(&format!("## {}\n\n", t.title()));
        let iv = t == Table::IV;
        s.push_str("| motion | run | parameters | constraints | iterations | seconds | status | cost | inequalities (dense) | at points | closure m / rad |");
        if iv {
            s.push_str(" replay drift (m) | replay min margin |");
        }
        s.push_str(" paper |\n|");
        for _ in 0..(12 + if iv { 2 } else { 0 }) {
            s.push_str(" --- |");
        }
        s.push('\n');
        for o in rows {
            s.push_str(&format!(
                "| {} | {} | {} | {} | {} | {:.1} | {} | {} | {} | {} | {} / {} |",
                o.run.motion,
                o.run.label,
                o.parameters,
                o.constraints,
                o.iterations,
                o.seconds,
                o.status,
                o.cost.map_or("—".into(), |c| format!("{c:.1}")),
                fmt_e(o.max_inequality),
                fmt_e(o.solver_violation),
                fmt_e(o.closure_position),
                fmt_e(o.closure_angle),
            ));
            if iv {
                s.push_str(&format!(
                    " {} | {} |",
                    o.replay_drift.map_or("—".into(), fmt_e),
                    o.replay_margin.map_or("—".into(), |m| format!("{m:.2}"))
                ));
            }
            s.push_str(&format!(" {} |\n", o.run.paper));
            if let Some(e) = &o.error {
                s.push_str(&format!("\n> {}: {e}\n\n", o.run.motion));
            }
        }
        s.push('\n');
    }
    s.push_str("## Findings\n\n");
    for f in findings(outcomes) {
        s.push_str(&format!("- {f}\n"));
    }
    s
}

fn count(outcomes: &[Outcome], t: Table, pred: impl Fn(&Outcome) -> bool) -> (usize, usize) {
    let rows: Vec<&Outcome> = outcomes.iter().filter(|o| o.run.table == t).collect();
    (rows.iter().filter(|o| pred(o)).count(), rows.len())
}

/// One line per claim of the paper: whether our numbers confirm it.
pub fn findings(outcomes: &[Outcome]) -> Vec<String> {
    let conv = |o: &Outcome| o.status == "converged";
    let mut f = Vec::new();
    let (c1, n1) = count(outcomes, Table::I, conv);
    let (c2, n2) = count(outcomes, Table::II, conv);
    if n1 + n2 > 0 {
        let verdict = if n1 == 0 || n2 == 0 {
            "not tested on both"
        } else if c1 + c2 == 0 {
            "undecided: no run of either converged within its budget"
        } else if c2 > c1 {
            "confirmed"
        } else {
            "not confirmed"
        };
        f.push(format!(
            "*Computed base converges where a parameterised base fails*: {verdict} — {c1}/{n1} runs converged with the base as variables, {c2}/{n2} with the computed base."
        ));
    }
    let (cg, ng) = count(outcomes, Table::Grid, conv);
    if ng > 0 {
        let between = outcomes
            .iter()
            .filter(|o| o.run.table == Table::Grid && o.max_inequality > 1e-6)
            .count();
        let taylor_converged = outcomes
            .iter()
            .filter(|o| matches!(o.run.table, Table::I | Table::II))
            .any(conv);
        let verdict = if cg > 0 && between > 0 {
            "confirmed: converged at the grid points, violated between them"
        } else if cg > 0 {
            "not confirmed"
        } else if taylor_converged {
            "confirmed: the grid runs fail where Taylor runs converge"
        } else {
            "consistent, but not telling: no Taylor run converged either"
        };
        f.push(format!(
            "*Grid transcription fails or violates between grid points*: {cg}/{ng} grid runs converged; {between}/{ng} end with an inequality violated between grid points by more than 1e-6 (dense verifier) — {verdict}."
        ));
    }
    if let Some(o) = outcomes.iter().find(|o| o.run.table == Table::Forces) {
        f.push(format!(
            "*Forces as variables over-constrain the problem*: the cartwheel with B-spline forces ended `{}` after {} iterations (balance equalities left: closure {} m) — {}.",
            o.status,
            o.iterations,
            fmt_e(o.closure_position),
            if conv(o) {
                "not confirmed"
            } else if o.status == "infeasible" {
                "confirmed"
            } else {
                "undecided (it neither converged nor proved infeasibility)"
            }
        ));
    }
    for motion in MOTIONS {
        let cost = |case: u8| {
            outcomes
                .iter()
                .find(|o| {
                    o.run.table == Table::IV
                        && o.run.motion == motion
                        && o.run.label == format!("case {case}")
                        && conv(o)
                })
                .and_then(|o| o.cost)
        };
        let present = outcomes
            .iter()
            .any(|o| o.run.table == Table::IV && o.run.motion == motion);
        if !present {
            continue;
        }
        let (a, b, c) = (cost(1), cost(2), cost(3));
        let text = match (a, b, c) {
            (_, Some(b), Some(c)) => {
                let ok23 = c <= b * (1.0 + 1e-6);
                let ok12 = a.is_none_or(|a| b <= a * (1.0 + 1e-6));
                format!(
                    "{} — costs case 1 {}, case 2 {b:.1}, case 3 {c:.1}",
                    if ok23 && ok12 {
                        "confirmed"
                    } else {
                        "not confirmed"
                    },
                    a.map_or("—".into(), |a| format!("{a:.1}"))
                )
            }
            _ => "not testable: cases 2 and 3 did not both converge".into(),
        };
        f.push(format!(
            "*Case 3 ≤ case 2 ≤ case 1 in cost* on {motion}: {text}."
        ));
    }
    if let Some(o) = outcomes
        .iter()
        .find(|o| o.run.table == Table::IV && o.run.motion == "climb" && o.run.label == "case 1")
    {
        f.push(format!(
            "*Climb is infeasible in case 1*: ours ended `{}` — {}.",
            o.status,
            match o.status.as_str() {
                "infeasible" => "confirmed",
                "converged" => "not confirmed",
                _ => "undecided (the solver neither converged nor proved infeasibility)",
            }
        ));
    }
    f
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Table IV's optimal motions run to the scenario's own iteration limit (the
    /// cartwheel's 1 500: its cold runs take 960-1 160), the feasibility tables to the
    /// paper's limits.
    #[test]
    fn only_table_four_keeps_the_scenarios_iteration_limit() {
        let motions: Vec<String> = MOTIONS.iter().map(|s| s.to_string()).collect();
        let all = runs(Table::All, &motions);
        for r in &all {
            match r.table {
                Table::IV => assert_eq!(r.overrides.max_iterations, None, "{r:?}"),
                _ => assert!(r.overrides.max_iterations.is_some(), "{r:?}"),
            }
        }
        assert_eq!(all.iter().filter(|r| r.table == Table::IV).count(), 9);
    }
}
