//! `multicontact plan`: solve a scenario's motion, verify it densely, save the plan.

use super::output::write_json;
use super::PlanArgs;
use crate::error::Error;
use crate::log::record::{write_iteration, write_plan, write_setup, write_summary};
use crate::log::writer::Log;
use crate::model::reach::warn_of_barred_swings;
use crate::model::Scenario;
use crate::planner::{plan, PlanFile, PlanResult, PLAN_FORMAT};
use crate::problem::handover::warn_of_free_falls;
use crate::problem::verify::Verification;
use crate::sim::reference::Reference;
use crate::solver::{Iteration, Status};
use serde_json::json;
use std::io::IsTerminal;
use std::path::Path;

pub fn run(args: &PlanArgs) -> Result<i32, Error> {
    args.log.check()?;
    let base = Scenario::load(&args.scenario)?;
    let overrides = args.overrides();
    let sc = Scenario::from_texts(
        &base.file,
        &base.text,
        &base.robot_file,
        &base.robot_text,
        Some(&overrides),
    )?;
    let name = sc.name.clone();
    let tty = std::io::stderr().is_terminal() && !args.out.quiet;
    if tty {
        eprintln!(
            "{:>5} {:>12} {:>10} {:>9} {:>9} {:>9} {:>8}",
            "iter", "cost", "violation", "step", "radius", "penalty", "time"
        );
    }
    let show = |it: &Iteration| {
        if tty {
            eprintln!(
                "{:>5} {:>12.5e} {:>10.2e} {:>9.2e} {:>9.2e} {:>9.1e} {:>7.1}s{}",
                it.iteration,
                it.cost,
                it.violation,
                it.step,
                it.radius,
                it.penalty,
                it.seconds,
                if it.accepted { "" } else { "  (rejected)" }
            );
        }
        !super::interrupted()
    };
    if args.warm_start.is_none() {
        warn_of_barred_swings(&sc);
    }
    warn_of_free_falls(&sc);
    let result = plan(sc, args.init, args.warm_start.as_deref(), None, show)?;
    let out = args
        .output
        .clone()
        .unwrap_or_else(|| Path::new("out").join(format!("{name}.mcap")));
    if out.extension().is_some_and(|e| e == "json") {
        save_plan(&result, &out)?;
    } else {
        let mut log = Log::create(&out)?;
        log_plan(&mut log, &result, &args.log)?;
        let ended = super::ended();
        write_summary(
            &mut log,
            result.verification.duration,
            json!({"command": "plan", "ended": ended, "status": result.status().name(),
                   "plan": plan_summary(&result)}),
        )?;
        log.finish()?;
    }
    let summary = plan_summary(&result);
    if !args.out.quiet {
        print_summary(&result, &out);
    }
    if let Some(j) = &args.out.json {
        let mut s = summary;
        s["plan_file"] = json!(out.display().to_string());
        write_json(j, &s)?;
    }
    Ok(if result.status() == Status::Converged {
        0
    } else {
        1
    })
}

/// The plan as stored: texts, resolved settings, P.
pub fn plan_file(r: &PlanResult) -> PlanFile {
    let sc = &r.problem.sc;
    PlanFile {
        format: PLAN_FORMAT.into(),
        scenario: sc.name.clone(),
        scenario_file: sc.file.display().to_string(),
        scenario_text: sc.text.clone(),
        robot_file: sc.robot_ref.clone(),
        robot_text: sc.robot_text.clone(),
        planner: sc.planner.to_file(),
        status: r.status().name().into(),
        parameters: r.solve.x.clone(),
    }
}

/// The plan's part of a log: the stored plan, settings, files, `/robot`, the solver's
/// iterations and the plan sampled at the log rate.
pub fn log_plan(log: &mut Log, r: &PlanResult, args: &super::LogArgs) -> Result<(), Error> {
    let pf = plan_file(r);
    let mut reference = Reference::new(&r.problem, &r.solve.x);
    let settings = json!({"planner": r.problem.sc.planner, "init": r.init,
                          "sample_rate": args.sample_rate, "scene_rate": args.scene_rate});
    write_setup(log, &pf, &reference, settings)?;
    for it in &r.solve.history {
        write_iteration(log, it)?;
    }
    write_plan(log, &mut reference, args.sample_rate, args.scene_rate)
}

pub fn save_plan(r: &PlanResult, out: &Path) -> Result<(), Error> {
    let pf = plan_file(r);
    if r.solve.x.iter().any(|v| !v.is_finite()) {
        return Err(Error::Internal(
            "the plan holds a non-finite parameter".into(),
        ));
    }
    if let Some(dir) = out.parent() {
        if !dir.as_os_str().is_empty() {
            std::fs::create_dir_all(dir)
                .map_err(|e| Error::Usage(format!("{}: cannot create: {e}", dir.display())))?;
        }
    }
    let v = serde_json::to_value(&pf).map_err(|e| Error::Internal(e.to_string()))?;
    write_json(out, &v)
}

pub fn plan_summary(r: &PlanResult) -> serde_json::Value {
    let v = &r.verification;
    let sc = &r.problem.sc;
    let mut summary = json!({
        "scenario": sc.name,
        "status": r.status().name(),
        "ended": super::ended(),
        "iterations": r.solve.iterations,
        "restarts": r.solve.restarts,
        "seconds": r.solve.seconds,
        "cost": r.solve.cost,
        "init": r.init,
        "violated": r.solve.violated,
        "refinements": r.refinements,
        "settings": sc.planner,
        "problem": {
            "parameters": r.problem.n_params(),
            "constraints": r.problem.rows.len(),
            "jacobian_nonzeros": r.solve.jacobian_nonzeros,
        },
        "verification": verification_json(v),
    });
    if let Some(w) = &r.warm_start {
        summary["warm_start"] = json!(w);
    }
    summary
}

/// The dense verifier's findings as the JSON summaries of `plan` and `inspect` give them.
pub fn verification_json(v: &Verification) -> serde_json::Value {
    json!({
        "samples_per_interval": v.samples_per_interval,
        "max_violation": {
            "joint_position": v.joint_position.violation,
            "joint_velocity": v.joint_velocity.violation,
            "torque": v.torque.violation,
            "friction": v.friction.violation,
            "clearance": v.clearance.violation,
        },
        "max_closure": {"position": v.closure_position.violation, "angle": v.closure_angle.violation},
        "where": {
            "joint_position": v.joint_position, "joint_velocity": v.joint_velocity, "torque": v.torque,
            "friction": v.friction, "clearance": v.clearance,
            "closure_position": v.closure_position, "closure_angle": v.closure_angle,
        },
        "balance": v.balance.violation,
        "min_margin": v.min_margin,
        "cost": v.cost,
        "duration": v.duration,
    })
}

/// The dense verifier's findings, one line per family, as `plan` and `inspect` print them.
pub fn print_verification(v: &Verification) {
    println!(
        "  dense verification ({} samples per interval), largest violation:",
        v.samples_per_interval
    );
    for (name, w, unit) in [
        ("joint position", &v.joint_position, "rad"),
        ("joint velocity", &v.joint_velocity, "rad/s"),
        ("torque", &v.torque, "N m"),
        ("friction", &v.friction, "N"),
        ("clearance", &v.clearance, "m"),
        ("closure position", &v.closure_position, "m"),
        ("closure angle", &v.closure_angle, "rad"),
    ] {
        let at = if w.violation > 0.0 {
            format!(
                "  (phase {} interval {} t = {:.3} s, {})",
                w.phase, w.interval, w.t, w.what
            )
        } else {
            String::new()
        };
        println!("    {name:<17} {:>10.2e} {unit}{at}", w.violation);
    }
    println!("    min friction margin {:.3}", v.min_margin);
}

fn print_summary(r: &PlanResult, out: &Path) {
    let v = &r.verification;
    let sc = &r.problem.sc;
    // A run stopped by Ctrl-C ends `failed` (the solver's word for any stop from
    // outside); say why.
    let status = if super::interrupted() {
        format!("{} (interrupted)", r.status().name())
    } else {
        r.status().name().to_string()
    };
    let restarts = match r.solve.restarts {
        0 => String::new(),
        1 => " (1 restart)".to_string(),
        k => format!(" ({k} restarts)"),
    };
    println!(
        "{}: {} after {} iterations{restarts} in {:.1} s, cost {:.4} (∫Στ² dt, N² m² s), duration {:.3} s",
        sc.name, status, r.solve.iterations, r.solve.seconds, r.solve.cost, v.duration
    );
    for (k, f) in r.refinements.iter().enumerate() {
        println!(
            "  refinement {}: converged after {} iterations with an inequality {:.2e} off densely; {} exact instants added",
            k + 1,
            f.after_iterations,
            f.dense_violation,
            f.instants.len()
        );
    }
    let start = match &r.warm_start {
        Some(w) => format!("warm start from {w}"),
        None => format!("init {:?}", r.init),
    };
    println!(
        "  problem: {} parameters, {} constraints; {start}",
        r.problem.n_params(),
        r.problem.rows.len(),
    );
    print_verification(v);
    if !r.solve.violated.is_empty() {
        println!("  still violated: {}", r.solve.violated.join(", "));
    }
    println!("  plan written to {}", out.display());
}
