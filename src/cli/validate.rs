//! `multicontact validate SCENARIO...`: plan, replay, judge against the thresholds.

use super::output::write_json;
use super::plan::{log_plan, plan_summary};
use super::replay_report::{metrics_json, print_report, replay_json};
use super::ValidateArgs;
use crate::error::Error;
use crate::log::record::{write_replays, write_summary};
use crate::log::writer::Log;
use crate::metrics::thresholds::{judge, Judgement, Metric, Thresholds};
use crate::model::scenario::PlannerFile;
use crate::model::Scenario;
use crate::planner::{plan, plan_problem, WarmStart};
use crate::problem::Problem;
use crate::sim::replays::run_replays;
use crate::solver::{Iteration, Status};
use serde_json::{json, Value};
use std::io::IsTerminal;

/// One scenario's outcome.
struct Outcome {
    name: String,
    converged: bool,
    status: String,
    judged: Vec<Judgement>,
    seconds: f64,
}

impl Outcome {
    fn pass(&self) -> bool {
        self.converged && self.judged.iter().all(|j| j.pass)
    }
    fn failed(&self) -> Vec<String> {
        let mut f: Vec<String> = Vec::new();
        if !self.converged {
            f.push(format!("plan ({})", self.status));
        }
        f.extend(
            self.judged
                .iter()
                .filter(|j| !j.pass)
                .map(|j| j.metric.name().to_string()),
        );
        f
    }
}

pub fn run(args: &ValidateArgs) -> Result<i32, Error> {
    // Every input is checked before any long work starts.
    let thresholds = Thresholds::load(&args.thresholds)?;
    let replay_plan = args.replay.plan()?;
    args.log.check()?;
    let overrides = PlannerFile {
        max_iterations: args.max_iterations,
        ..Default::default()
    };
    let mut scenarios = Vec::new();
    for path in &args.scenarios {
        let base = Scenario::load(path)?;
        scenarios.push(Scenario::from_texts(
            &base.file,
            &base.text,
            &base.robot_file,
            &base.robot_text,
            Some(&overrides),
        )?);
    }
    let mut starts = warm_starts(&args.warm_start, &scenarios)?;
    std::fs::create_dir_all(&args.output)
        .map_err(|e| Error::Usage(format!("{}: cannot create: {e}", args.output.display())))?;
    let quiet = args.out.quiet;
    let tty = !quiet && std::io::stderr().is_terminal();
    let mut outcomes = Vec::new();
    let mut results = Vec::new();
    for (k, sc) in scenarios.into_iter().enumerate() {
        let name = sc.name.clone();
        let clock = std::time::Instant::now();
        let log_path = args.output.join(format!("{name}.mcap"));
        let mut log = Log::create(&log_path)?;
        let show = |it: &Iteration| {
            if tty {
                eprint!(
                    "\r  {name}: planning, iteration {} cost {:.4e} violation {:.2e} ({:.0} s)\x1b[K",
                    it.iteration, it.cost, it.violation, it.seconds
                );
            }
            !super::interrupted()
        };
        crate::model::reach::warn_of_barred_swings(&sc);
        crate::problem::handover::warn_of_free_falls(&sc);
        let result = match starts[k].take() {
            Some((problem, warm)) => plan_problem(problem, args.init, Some(warm), None, show)?,
            None => plan(sc, args.init, None, None, show)?,
        };
        if tty {
            eprintln!();
        }
        let converged = result.status() == Status::Converged;
        let r = run_replays(
            &result.problem,
            &result.solve.x,
            &replay_plan,
            super::progress_line(quiet),
        );
        let limits = thresholds.for_scenario(&name);
        let judged: Vec<Judgement> = Metric::ALL
            .iter()
            .map(|&m| judge(m, m.value(&r), limits[&m]))
            .collect();
        if !quiet {
            println!(
                "{name}: plan {} after {} iterations ({:.1} s){}",
                result.status().name(),
                result.solve.iterations,
                result.solve.seconds,
                result
                    .warm_start
                    .as_ref()
                    .map_or(String::new(), |w| format!(", warm-started from {w}")),
            );
            print_report(&name, &r, Some(&judged), &replay_plan.settings);
        }
        let outcome = Outcome {
            name: name.clone(),
            converged,
            status: result.status().name().to_string(),
            judged,
            seconds: clock.elapsed().as_secs_f64(),
        };
        if !quiet {
            println!(
                "  verdict: {}",
                if outcome.pass() {
                    "pass".to_string()
                } else {
                    format!("FAIL ({})", outcome.failed().join(", "))
                }
            );
        }
        let w = replay_plan.settings.world;
        let th: serde_json::Map<String, Value> = limits
            .iter()
            .map(|(k, v)| (k.name().to_string(), json!(v)))
            .collect();
        let verdicts: serde_json::Map<String, Value> = outcome
            .judged
            .iter()
            .map(|j| {
                (
                    j.metric.name().to_string(),
                    json!(if j.pass { "pass" } else { "fail" }),
                )
            })
            .collect();
        let log_clock = std::time::Instant::now();
        log_plan(&mut log, &result, &args.log)?;
        write_replays(&mut log, &result.problem.sc, &r, args.log.scene_rate, w.dt)?;
        let verdict = if outcome.pass() { "pass" } else { "fail" };
        let ended = super::ended();
        write_summary(
            &mut log,
            r.duration,
            json!({"command": "validate", "ended": ended, "status": result.status().name(),
                   "plan": plan_summary(&result), "metrics": metrics_json(&r), "thresholds": th,
                   "verdict": verdicts, "overall": verdict, "failed": outcome.failed()}),
        )?;
        let (messages, bytes) = (log.counts().values().sum::<u64>(), log.bytes());
        let log_path = log.finish()?;
        let log_seconds = log_clock.elapsed().as_secs_f64();
        results.push(json!({
            "scenario": name,
            "plan": plan_summary(&result),
            "replay": replay_json(&r, &replay_plan.settings),
            "metrics": metrics_json(&r),
            "thresholds": th,
            "verdict": verdict,
            "failed": outcome.failed(),
            "log": log_path.display().to_string(),
            "log_stats": {"messages": messages, "json_bytes": bytes, "seconds": log_seconds,
                          "seconds_total": outcome.seconds + log_seconds,
                          "file_bytes": std::fs::metadata(&log_path).map(|m| m.len()).unwrap_or(0)},
        }));
        outcomes.push(outcome);
        if super::interrupted() {
            break;
        }
    }
    let pass = outcomes.iter().all(Outcome::pass) && outcomes.len() == args.scenarios.len();
    if let Some(j) = &args.out.json {
        write_json(
            j,
            &json!({"verdict": if pass { "pass" } else { "fail" }, "thresholds_file": thresholds.file, "scenarios": results}),
        )?;
    }
    if let Some(path) = &args.junit {
        write_junit(path, &outcomes)?;
    }
    Ok(if pass { 0 } else { 1 })
}

/// Each warm start's problem and parameters, at the index of the scenario its plan was
/// planned for (by name). Checked before any planning, so that a wrong file fails at
/// once rather than after an earlier scenario's half hour.
fn warm_starts(
    files: &[std::path::PathBuf],
    scenarios: &[Scenario],
) -> Result<Vec<Option<(Problem, WarmStart)>>, Error> {
    let mut starts: Vec<Option<(Problem, WarmStart)>> = scenarios.iter().map(|_| None).collect();
    for path in files {
        let (pf, planned) = crate::log::read::load_plan(path)?;
        let file = path.display().to_string();
        let Some(k) = scenarios.iter().position(|sc| sc.name == planned.name) else {
            let names: Vec<&str> = scenarios.iter().map(|sc| sc.name.as_str()).collect();
            return Err(Error::input(
                &file,
                "scenario",
                format!(
                    "is '{}', not one of the scenarios to validate ({})",
                    planned.name,
                    names.join(", ")
                ),
            ));
        };
        if starts[k].is_some() {
            return Err(Error::input(
                &file,
                "scenario",
                format!("'{}' already has a warm start", planned.name),
            ));
        }
        let problem = Problem::new(scenarios[k].clone())?;
        let warm = WarmStart::of(&problem, path, pf, &planned)?;
        starts[k] = Some((warm.problem_for(problem)?, warm));
    }
    Ok(starts)
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn junit_xml(outcomes: &[Outcome]) -> String {
    let mut cases = String::new();
    let (mut tests, mut failures) = (0, 0);
    for o in outcomes {
        let mut case = |name: &str, failure: Option<String>| {
            tests += 1;
            cases.push_str(&format!(
                "    <testcase classname=\"{}\" name=\"{}\">",
                xml_escape(&o.name),
                xml_escape(name)
            ));
            if let Some(f) = failure {
                failures += 1;
                cases.push_str(&format!("<failure message=\"{}\"/>", xml_escape(&f)));
            }
            cases.push_str("</testcase>\n");
        };
        case(
            "plan_converged",
            (!o.converged).then(|| format!("planner status: {}", o.status)),
        );
        for j in &o.judged {
            let rel = match j.metric.direction() {
                crate::metrics::thresholds::Direction::AtMost => "<=",
                crate::metrics::thresholds::Direction::AtLeast => ">=",
            };
            case(
                j.metric.name(),
                (!j.pass).then(|| {
                    format!(
                        "{} = {:.4e} {}, needs {rel} {:.4e}",
                        j.metric.name(),
                        j.value,
                        j.metric.unit(),
                        j.threshold
                    )
                }),
            );
        }
    }
    let time: f64 = outcomes.iter().map(|o| o.seconds).sum();
    format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites>\n  <testsuite name=\"multicontact validate\" tests=\"{tests}\" failures=\"{failures}\" time=\"{time:.3}\">\n{cases}  </testsuite>\n</testsuites>\n"
    )
}

fn write_junit(path: &std::path::Path, outcomes: &[Outcome]) -> Result<(), Error> {
    let tmp = path.with_extension("xml.tmp");
    let io = |e: std::io::Error| Error::Usage(format!("{}: cannot write: {e}", path.display()));
    std::fs::write(&tmp, junit_xml(outcomes)).map_err(io)?;
    std::fs::rename(&tmp, path).map_err(io)
}
