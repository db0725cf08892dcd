//! `multicontact inspect LOG.mcap`: what a log holds, its metrics, its verdict; and
//! `multicontact inspect PLAN.json`: a plan file's scenario, settings, cost and the
//! dense verifier's findings.

use super::output::write_json;
use super::InspectArgs;
use crate::error::Error;
use crate::log::read::{load_plan, read_log};
use crate::log::record::SETTINGS_METADATA;
use crate::problem::Problem;
use serde_json::{json, Value};

pub fn run(args: &InspectArgs) -> Result<i32, Error> {
    if is_plan_file(&args.log) {
        return inspect_plan(args);
    }
    let c = read_log(&args.log)?;
    if !args.out.quiet {
        println!(
            "{}: {} messages, motion time {:.3} s to {:.3} s",
            c.file, c.messages, c.start, c.end
        );
        println!("  {:<24} {:<34} {:>9}", "topic", "schema", "messages");
        for t in &c.topics {
            println!("  {:<24} {:<34} {:>9}", t.topic, t.schema, t.messages);
        }
        if !c.attachments.is_empty() {
            println!("  attachments: {}", c.attachments.join(", "));
        }
        if let Some(settings) = c.metadata.get(SETTINGS_METADATA) {
            for (k, v) in settings {
                println!("  {k}: {v}");
            }
        }
        if let Some(s) = &c.summary {
            let get = |k: &str| s.get(k).and_then(Value::as_str).unwrap_or("-").to_string();
            println!(
                "  run: {} ({}), plan status {}",
                get("command"),
                get("ended"),
                get("status")
            );
            if let Some(m) = s.get("metrics").and_then(Value::as_object) {
                let verdicts = s.get("verdict").and_then(Value::as_object);
                for (k, v) in m {
                    let verdict = verdicts
                        .and_then(|vs| vs.get(k))
                        .and_then(Value::as_str)
                        .unwrap_or("");
                    let show = |x: &Value| match x.as_f64() {
                        Some(f) if x.is_f64() => format!("{f:.4e}"),
                        _ => x.to_string(),
                    };
                    let th = s
                        .get("thresholds")
                        .and_then(|t| t.get(k))
                        .map_or(String::new(), |t| format!("threshold {}", show(t)));
                    println!("    {k:<30} {:>12} {th:<22} {verdict}", show(v));
                }
            }
            if let Some(o) = s.get("overall").and_then(Value::as_str) {
                println!("  verdict: {o}");
            }
        }
    }
    if let Some(j) = &args.out.json {
        write_json(
            j,
            &json!({"file": c.file, "messages": c.messages, "start": c.start, "end": c.end,
                    "topics": c.topics, "attachments": c.attachments, "metadata": c.metadata,
                    "summary": c.summary}),
        )?;
    }
    Ok(0)
}

/// Whether `path` reads as a JSON plan file rather than a log: its first non-blank byte
/// opens an object. Anything else goes to the log reader and its errors.
fn is_plan_file(path: &std::path::Path) -> bool {
    use std::io::Read;
    let mut head = [0u8; 64];
    let n = std::fs::File::open(path)
        .and_then(|mut f| f.read(&mut head))
        .unwrap_or(0);
    head[..n]
        .iter()
        .find(|b| !b.is_ascii_whitespace())
        .is_some_and(|&b| b == b'{')
}

/// A plan file (`plan -o NAME.json`), rebuilt from its own texts and settings and
/// verified densely, as `plan` verifies what it writes: the one way to see what a
/// committed plan holds without solving again.
fn inspect_plan(args: &InspectArgs) -> Result<i32, Error> {
    let file = args.log.display().to_string();
    let (pf, sc) = load_plan(&args.log)?;
    let problem = Problem::new(sc)?;
    pf.check_parameter_count(&file, problem.n_params())?;
    let cost = problem
        .evaluate(&problem.variables(&pf.parameters), false)
        .cost;
    let v = problem.verify(&pf.parameters, crate::planner::VERIFY_SAMPLES);
    let sc = &problem.sc;
    if !args.out.quiet {
        println!(
            "{file}: plan of {} (robot {}), status {}, case {}, cost {cost:.4} (∫Στ² dt, N² m² s), duration {:.3} s",
            sc.name, pf.robot_file, pf.status, sc.planner.case, v.duration
        );
        println!(
            "  problem: {} parameters, {} constraints; transcription {}, Taylor order {}, equality order {}, degree {}, closure anchor {}",
            problem.n_params(),
            problem.rows.len(),
            word(&sc.planner.transcription),
            sc.planner.taylor_order,
            sc.planner.equality_order,
            sc.planner.degree,
            word(&sc.planner.closure_anchor),
        );
        super::plan::print_verification(&v);
    }
    if let Some(j) = &args.out.json {
        write_json(
            j,
            &json!({"file": file, "kind": "plan", "scenario": sc.name, "status": pf.status,
                    "cost": cost, "settings": pf.planner,
                    "problem": {"parameters": problem.n_params(), "constraints": problem.rows.len()},
                    "verification": super::plan::verification_json(&v)}),
        )?;
    }
    Ok(0)
}

/// A setting as the scenario file spells it.
fn word(setting: &impl serde::Serialize) -> String {
    match serde_json::to_value(setting) {
        Ok(Value::String(s)) => s,
        Ok(v) => v.to_string(),
        Err(_) => "?".into(),
    }
}
