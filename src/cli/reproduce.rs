//! `multicontact reproduce`: the paper's tables, ours beside theirs.

use super::output::write_json;
use super::ReproduceArgs;
use crate::error::Error;
use crate::reproduce::{report, run_one, runs, MOTIONS};
use serde_json::json;
use std::time::Instant;

fn git_commit(dir: &std::path::Path) -> String {
    std::process::Command::new("git")
        .arg("-C")
        .arg(dir)
        .args(["rev-parse", "--short=12", "HEAD"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_else(|| "unknown".into())
}

pub fn run(args: &ReproduceArgs) -> Result<i32, Error> {
    let motions: Vec<String> = match &args.motions {
        Some(list) => list.clone(),
        None => MOTIONS.iter().map(|s| s.to_string()).collect(),
    };
    for m in &motions {
        if !MOTIONS.contains(&m.as_str()) {
            return Err(Error::Usage(format!(
                "--motion {m}: not a benchmark (known: {})",
                MOTIONS.join(", ")
            )));
        }
    }
    if !(args.budget.is_finite() && args.budget > 0.0) {
        return Err(Error::Usage(format!(
            "--budget must be a positive number of seconds, got {}",
            args.budget
        )));
    }
    let root = &args.scenarios;
    // A motion with a swing no motion can make has no plan to reproduce: say so before
    // its runs spend their budgets (each run reports a file it cannot load itself).
    for m in &motions {
        if let Ok(sc) = crate::model::Scenario::load(&root.join(format!("{m}.toml"))) {
            crate::model::reach::warn_of_barred_swings(&sc);
            // Every table has case-1 runs.
            let mut one = sc.clone();
            one.planner.case = 1;
            crate::problem::handover::warn_of_free_falls(&one);
        }
    }
    let list = runs(args.table, &motions);
    let clock = Instant::now();
    let mut outcomes = Vec::with_capacity(list.len());
    for (k, r) in list.iter().enumerate() {
        if !args.out.quiet {
            eprint!(
                "[{}/{}] {:?} {} {} ... ",
                k + 1,
                list.len(),
                r.table,
                r.motion,
                r.label
            );
        }
        let o = run_one(root, r, args.budget, true, &super::interrupted);
        if !args.out.quiet {
            eprintln!(
                "{} after {} iterations, {:.1} s (total {:.0} s)",
                o.status,
                o.iterations,
                o.seconds,
                clock.elapsed().as_secs_f64()
            );
        }
        outcomes.push(o);
        if super::interrupted() {
            break;
        }
    }
    let total = clock.elapsed().as_secs_f64();
    let machine = format!(
        "{} cores, {}",
        std::thread::available_parallelism().map_or(0, |n| n.get()),
        std::env::consts::OS
    );
    let header = format!(
        "Produced by `multicontact reproduce --table {}{}` at commit `{}` on this project's machine \
         ({machine}), {} build, in {:.0} s of wall time ({} runs).\n",
        clap::ValueEnum::to_possible_value(&args.table).map_or("all".into(), |v| v.get_name().to_string()),
        args.motions.as_ref().map_or(String::new(), |m| format!(" --motion {}", m.join(","))),
        git_commit(if root.as_os_str().is_empty() { std::path::Path::new(".") } else { root }),
        if cfg!(debug_assertions) { "debug" } else { "release" },
        total,
        outcomes.len()
    );
    let text = report(&outcomes, &header, args.budget);
    let out = &args.output;
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .map_err(|e| Error::Usage(format!("{}: cannot create: {e}", dir.display())))?;
    }
    let tmp = out.with_extension("md.tmp");
    let io = |e: std::io::Error| Error::Usage(format!("{}: cannot write: {e}", out.display()));
    std::fs::write(&tmp, &text).map_err(io)?;
    std::fs::rename(&tmp, out).map_err(io)?;
    if !args.out.quiet {
        println!(
            "{}: {} runs in {:.0} s",
            out.display(),
            outcomes.len(),
            total
        );
    }
    if let Some(j) = &args.out.json {
        write_json(
            j,
            &json!({"seconds": total, "runs": outcomes, "report": out.display().to_string()}),
        )?;
    }
    Ok(0)
}
