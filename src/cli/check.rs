//! `multicontact check`: validate files, solve a posture per phase, summarise.

use super::output::write_json;
use super::CheckArgs;
use crate::error::Error;
use crate::model::posture::{solve_posture, Posture};
use crate::model::reach::{barred_message, barred_swings, BarredWay};
use crate::model::Scenario;
use crate::problem::handover::{handovers, warn_of_free_falls};
use serde_json::json;

/// Largest posture residual (m, rad) and clearance violation (m) that `check` accepts.
pub const POSTURE_ACCEPT: f64 = 1e-6;

struct Report {
    scenario: Scenario,
    postures: Vec<Posture>,
    /// Per phase: the swing's barred base angles, both ways round, if it has them.
    barred: Vec<Option<[BarredWay; 2]>>,
}

pub fn run(args: &CheckArgs) -> Result<i32, Error> {
    let mut reports = Vec::new();
    let mut failures: Vec<String> = Vec::new();
    for path in &args.scenarios {
        let scenario = match Scenario::load(path) {
            Ok(s) => s,
            Err(e) => {
                if args.scenarios.len() == 1 {
                    return Err(e);
                }
                failures.push(e.to_string());
                continue;
            }
        };
        let mut postures: Vec<Posture> = Vec::new();
        for (k, phase) in scenario.phases.iter().enumerate() {
            let seed = postures.last().map(|p| p.q[3..].to_vec());
            let p = solve_posture(&scenario, phase, seed.as_deref());
            if p.residual > POSTURE_ACCEPT || p.clearance_violation > POSTURE_ACCEPT {
                failures.push(format!(
                    "{}: phases[{k}].stances: no posture meets these stances within the joint \
                     bounds and clearances (best: closure residual {:.3e}, clearance violation \
                     {:.3e} m)",
                    path.display(),
                    p.residual,
                    p.clearance_violation
                ));
            }
            postures.push(p);
        }
        warn_of_free_falls(&scenario);
        let barred = barred_swings(&scenario, &postures);
        for (k, b) in barred.iter().enumerate() {
            if let Some(ways) = b {
                eprintln!("warning: {}", barred_message(&scenario, k, ways));
            }
        }
        if !args.out.quiet {
            print_report(&scenario, &postures);
        }
        reports.push(Report {
            scenario,
            postures,
            barred,
        });
    }
    if let Some(json_path) = &args.out.json {
        write_json(json_path, &summary(&reports))?;
    }
    if failures.is_empty() {
        return Ok(0);
    }
    for f in &failures {
        eprintln!("error: {f}");
    }
    Ok(2)
}

fn max_residual(postures: &[Posture]) -> f64 {
    postures.iter().map(|p| p.residual).fold(0.0, f64::max)
}

fn summary(reports: &[Report]) -> serde_json::Value {
    let scenarios: Vec<_> = reports
        .iter()
        .map(|r| {
            let s = &r.scenario;
            let m = &s.model;
            let phases: Vec<_> = s
                .phases
                .iter()
                .zip(&r.postures)
                .zip(&r.barred)
                .map(|((ph, p), b)| {
                    let barred = b.as_ref().map(|[direct, other]| {
                        json!({"from": direct.from, "to": direct.to, "band": [direct.band.0, direct.band.1],
                               "other_way": {"to": other.to, "band": [other.band.0, other.band.1]}})
                    });
                    json!({
                        "bodies": ph.stances.iter().map(|st| m.contacts[st.body].name.clone()).collect::<Vec<_>>(),
                        "intervals": ph.intervals,
                        "duration": {"min": ph.duration.min, "max": ph.duration.max, "initial": ph.duration.initial},
                        "posture_residual": p.residual,
                        "clearance_violation": p.clearance_violation,
                        "posture": p.q,
                        "barred_swing": barred,
                    })
                })
                .collect();
            json!({
                "scenario": s.name,
                "file": s.file.display().to_string(),
                "robot": m.name,
                "links": m.links.len(),
                "joints": m.n_joints(),
                "dof": m.dof(),
                "mass": m.total_mass(),
                "phases": s.phases.len(),
                "intervals": s.total_intervals(),
                "posture_residual": max_residual(&r.postures),
                "case_one_handovers": case_one_handovers(s),
                "phase_details": phases,
            })
        })
        .collect();
    json!({ "scenarios": scenarios })
}

/// Per boundary, the best least cone margin a case-1 plan can have there (negative:
/// only in free fall) and the point that binds.
fn case_one_handovers(s: &Scenario) -> Vec<serde_json::Value> {
    handovers(s)
        .into_iter()
        .flatten()
        .map(|h| {
            let (phase, body, point) = h.worst;
            json!({"phase": h.phase, "margin": h.margin,
                   "binding": format!("{}[{point}]", s.model.contacts[body].name),
                   "binding_phase": phase})
        })
        .collect()
}

fn print_report(s: &Scenario, postures: &[Posture]) {
    let m = &s.model;
    println!("{} ({}): {}", s.name, s.file.display(), s.description);
    let bodies: Vec<String> = m
        .contacts
        .iter()
        .map(|c| format!("{} ({} points)", c.name, c.points.len()))
        .collect();
    println!(
        "  robot {}: {} links, {} joints, {} DoF, {:.2} kg; contact bodies: {}",
        m.name,
        m.links.len(),
        m.n_joints(),
        m.dof(),
        m.total_mass(),
        bodies.join(", ")
    );
    println!(
        "  environment: g = {} m/s², μ = {}, surfaces: {}",
        m.gravity,
        s.friction,
        s.surfaces
            .iter()
            .map(|x| x.name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    );
    println!(
        "  {} phases, {} intervals; posture per phase:",
        s.phases.len(),
        s.total_intervals()
    );
    println!(
        "    {:>5}  {:<34} {:>9}  {:<22} {:>10}  {:>9}",
        "phase", "bodies in stance", "intervals", "duration [min,max] s", "residual", "clearance"
    );
    for (k, (ph, p)) in s.phases.iter().zip(postures).enumerate() {
        let names: Vec<&str> = ph
            .stances
            .iter()
            .map(|st| m.contacts[st.body].name.as_str())
            .collect();
        let clear = if p.clearance_violation <= POSTURE_ACCEPT {
            "ok".to_string()
        } else {
            format!("-{:.1e}", p.clearance_violation)
        };
        println!(
            "    {:>5}  {:<34} {:>9}  {:<22} {:>10.1e}  {:>9}",
            k,
            names.join(", "),
            ph.intervals,
            format!(
                "[{}, {}] ({})",
                ph.duration.min, ph.duration.max, ph.duration.initial
            ),
            p.residual,
            clear
        );
    }
    println!("  largest posture residual: {:.1e}", max_residual(postures));
}
