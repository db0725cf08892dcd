//! `multicontact simulate PLAN`: replay a saved plan open-loop and measure it.

use super::output::write_json;
use super::replay_report::{metrics_json, print_report, replay_json};
use super::SimulateArgs;
use crate::error::Error;
use crate::log::read::load_plan;
use crate::log::record::{write_plan, write_replays, write_setup, write_summary};
use crate::log::writer::Log;
use crate::problem::Problem;
use crate::sim::reference::Reference;
use crate::sim::replays::run_replays;
use serde_json::json;

pub fn run(args: &SimulateArgs) -> Result<i32, Error> {
    args.log.check()?;
    let (pf, sc) = load_plan(&args.plan)?;
    let problem = Problem::new(sc)?;
    if pf.parameters.len() != problem.n_params() {
        return Err(Error::input(
            &args.plan.display().to_string(),
            "parameters",
            format!(
                "holds {} values; the problem has {}",
                pf.parameters.len(),
                problem.n_params()
            ),
        ));
    }
    let plan = args.replay.plan()?;
    let quiet = args.out.quiet;
    let out = args.output.clone().unwrap_or_else(|| {
        std::path::Path::new("out").join(format!("{}.sim.mcap", problem.sc.name))
    });
    let mut log = Log::create(&out)?;
    let r = run_replays(&problem, &pf.parameters, &plan, super::progress_line(quiet));
    let w = plan.settings.world;
    let mut reference = Reference::new(&problem, &pf.parameters);
    let settings = json!({"planner": problem.sc.planner, "replay": args.replay.describe(),
                          "sample_rate": args.log.sample_rate, "scene_rate": args.log.scene_rate});
    write_setup(&mut log, &pf, &reference, settings)?;
    write_plan(
        &mut log,
        &mut reference,
        args.log.sample_rate,
        args.log.scene_rate,
    )?;
    write_replays(&mut log, &problem.sc, &r, args.log.scene_rate, w.dt)?;
    let ended = super::ended();
    write_summary(
        &mut log,
        r.duration,
        json!({"command": "simulate", "ended": ended, "status": pf.status, "metrics": metrics_json(&r),
               "replay": replay_json(&r, &plan.settings)}),
    )?;
    let out = log.finish()?;
    if !quiet {
        print_report(&problem.sc.name, &r, None, &plan.settings);
    }
    if let Some(j) = &args.out.json {
        write_json(
            j,
            &json!({
                "scenario": problem.sc.name,
                "plan_file": args.plan.display().to_string(),
                "plan_status": pf.status,
                "log": out.display().to_string(),
                "replay": replay_json(&r, &plan.settings),
                "metrics": metrics_json(&r),
            }),
        )?;
    }
    Ok(0)
}
