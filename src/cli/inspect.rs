//! `multicontact inspect LOG.mcap`: what a log holds, its metrics, its verdict.

use super::output::write_json;
use super::InspectArgs;
use crate::error::Error;
use crate::log::read::read_log;
use crate::log::record::SETTINGS_METADATA;
use serde_json::{json, Value};

pub fn run(args: &InspectArgs) -> Result<i32, Error> {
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
