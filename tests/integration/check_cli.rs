//! `multicontact check` on the repository's scenarios.

use crate::util::{repo, run};

#[test]
fn benchmark_scenarios_are_reachable() {
    let (code, out, err) = run(
        &[
            "check",
            "scenarios/cartwheel.toml",
            "scenarios/climb.toml",
            "scenarios/walk.toml",
            "--json",
            "-",
            "--quiet",
        ],
        &repo(),
    );
    assert_eq!(code, 0, "stderr: {err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("JSON summary");
    let s = v["scenarios"].as_array().unwrap();
    let expect = [
        ("cartwheel", "climber", 15, 3, 10, vec![2, 1, 2]),
        (
            "climb",
            "climber",
            15,
            9,
            34,
            vec![3, 2, 3, 2, 3, 2, 3, 2, 3],
        ),
        ("walk", "walker", 9, 9, 34, vec![2, 1, 2, 1, 2, 1, 2, 1, 2]),
    ];
    for (got, (name, robot, dof, phases, intervals, bodies)) in s.iter().zip(expect.iter()) {
        assert_eq!(got["scenario"], *name);
        assert_eq!(got["robot"], *robot);
        assert_eq!(got["dof"], *dof);
        assert_eq!(got["phases"], *phases);
        assert_eq!(got["intervals"], *intervals);
        let counts: Vec<usize> = got["phase_details"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| p["bodies"].as_array().unwrap().len())
            .collect();
        assert_eq!(&counts, bodies, "{name}: bodies per phase");
        let r = got["posture_residual"].as_f64().unwrap();
        assert!(r < 1e-6, "{name}: posture residual {r}");
        for p in got["phase_details"].as_array().unwrap() {
            assert!(p["clearance_violation"].as_f64().unwrap() <= 1e-6);
        }
    }
    let mass = s[2]["mass"].as_f64().unwrap();
    assert!((45.0..=60.0).contains(&mass), "walker mass {mass}");
}

#[test]
fn climb_slope_is_steeper_than_the_friction_angle() {
    let sc = multicontact::model::Scenario::load(&repo().join("scenarios/climb.toml")).unwrap();
    let slope = sc.surfaces.iter().find(|s| s.name == "slope").unwrap();
    let incline = slope
        .angle()
        .abs()
        .min(std::f64::consts::PI - slope.angle().abs());
    assert!(
        incline > sc.friction.atan(),
        "incline {incline} vs friction angle {}",
        sc.friction.atan()
    );
}

#[test]
fn human_summary_and_help() {
    let (code, out, _) = run(&["check", "scenarios/walk.toml"], &repo());
    assert_eq!(code, 0);
    assert!(
        out.contains("robot walker: 7 links, 6 joints, 9 DoF"),
        "{out}"
    );
    assert!(out.contains("largest posture residual"));
    let (code, out, _) = run(&["check", "--help"], &repo());
    assert_eq!(code, 0);
    assert!(out.contains("--json"));
    let (code, out, _) = run(&["--help"], &repo());
    assert_eq!(code, 0);
    assert!(out.contains("check"));
}
