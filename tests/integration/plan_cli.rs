//! `multicontact plan` end to end on a short motion.

use crate::util::{repo, run, temp_dir};
use multicontact::planner::PlanFile;
use multicontact::problem::Problem;

#[test]
fn plans_a_short_motion_and_saves_a_plan_that_rebuilds_exactly() {
    let dir = temp_dir("plan");
    let out = dir.join("balance.plan.json");
    let fixture = repo().join("tests/fixtures/balance.toml");
    let (code, stdout, err) = run(
        &[
            "plan",
            fixture.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--json",
            "-",
            "--quiet",
        ],
        &dir,
    );
    assert_eq!(code, 0, "stderr: {err}");
    let v: serde_json::Value = serde_json::from_str(&stdout).expect("JSON summary");
    assert_eq!(v["status"], "converged");
    assert_eq!(v["scenario"], "balance");
    assert!(v["iterations"].as_u64().unwrap() > 0);
    assert!(v["problem"]["parameters"].as_u64().unwrap() > 0);
    for fam in [
        "joint_position",
        "joint_velocity",
        "torque",
        "friction",
        "clearance",
    ] {
        let x = v["verification"]["max_violation"][fam].as_f64().unwrap();
        assert!(x <= 1e-6, "{fam} violated by {x}");
    }
    assert_eq!(v["verification"]["samples_per_interval"], 201);
    let cost = v["cost"].as_f64().unwrap();
    // Standing on one foot needs little torque once the centre of mass is over it.
    assert!(cost > 0.0 && cost < 10.0, "cost {cost}");
    // The plan rebuilds from its own texts and re-evaluates to the same cost.
    let (pf, sc) = PlanFile::load(&out).unwrap();
    let pb = Problem::new(sc).unwrap();
    let ev = pb.evaluate(&pf.parameters, false);
    assert!(
        (ev.cost - cost).abs() <= 1e-9 * cost,
        "{} vs {cost}",
        ev.cost
    );
}

#[test]
fn a_plan_that_does_not_converge_exits_one_and_is_still_written() {
    let dir = temp_dir("plan-limit");
    let out = dir.join("p.json");
    let fixture = repo().join("tests/fixtures/balance.toml");
    let (code, stdout, _) = run(
        &[
            "plan",
            fixture.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--max-iterations",
            "1",
            "--init",
            "zero",
            "--json",
            "-",
            "-q",
        ],
        &dir,
    );
    assert_eq!(code, 1);
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["status"], "iteration_limit");
    assert!(out.is_file());
    let (code, _, err) = run(&["plan", fixture.to_str().unwrap(), "--case", "4"], &dir);
    assert_eq!(code, 2, "{err}");
    let bad = dir.join("bad.json");
    std::fs::write(&bad, "{\"format\": 1}").unwrap();
    let e = PlanFile::load(&bad).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    assert!(e.to_string().contains("bad.json"), "{e}");
}
