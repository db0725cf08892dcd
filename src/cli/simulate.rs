//! `multicontact simulate PLAN`: replay a saved plan open-loop and measure it.

use super::output::write_json;
use super::replay_report::{metrics_json, print_report, replay_json};
use super::SimulateArgs;
use crate::error::Error;
use crate::planner::PlanFile;
use crate::problem::Problem;
use crate::sim::replays::run_replays;
use serde_json::json;

pub fn run(args: &SimulateArgs) -> Result<i32, Error> {
    let (pf, sc) = PlanFile::load(&args.plan)?;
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
    let r = run_replays(&problem, &pf.parameters, &plan, super::progress_line(quiet));
    let tracking = plan.settings.tracking.is_some();
    if !quiet {
        print_report(&problem.sc.name, &r, None, tracking, plan.settings.world.dt);
    }
    if let Some(j) = &args.out.json {
        let w = plan.settings.world;
        write_json(
            j,
            &json!({
                "scenario": problem.sc.name,
                "plan_file": args.plan.display().to_string(),
                "plan_status": pf.status,
                "replay": replay_json(&r, w.dt, w.substeps, tracking),
                "metrics": metrics_json(&r),
            }),
        )?;
    }
    Ok(0)
}
