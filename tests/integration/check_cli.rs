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
    // Every swing of every benchmark joins its neighbours' postures: cartwheel's since it
    // lands the foot after a full turn (docs/cartwheel.md).
    for got in s {
        for (k, p) in got["phase_details"].as_array().unwrap().iter().enumerate() {
            let barred = &p["barred_swing"];
            assert!(barred.is_null(), "{}: phase {k}: {barred}", got["scenario"]);
        }
    }
    assert!(!err.contains("warning:"), "stderr: {err}");
}

/// Session 22's cartwheel lands the right foot at angle 0, so its swing must bring the
/// torso upright over the hand, where no posture clears the ground; the other way round
/// (through the handstand) ends where the leg cannot reach the foot's angle.
#[test]
fn a_swing_that_cannot_join_its_neighbours_postures_is_warned_of() {
    let (code, out, err) = run(
        &[
            "check",
            "tests/fixtures/cartwheel_back.toml",
            "--json",
            "-",
            "--quiet",
        ],
        &repo(),
    );
    assert_eq!(code, 0, "a warning, not an error: {err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("JSON summary");
    let details = v["scenarios"][0]["phase_details"].as_array().unwrap();
    for (k, p) in details.iter().enumerate() {
        let barred = &p["barred_swing"];
        if k == 1 {
            let band = barred["band"].as_array().expect("the swing barred");
            let (a, b) = (band[0].as_f64().unwrap(), band[1].as_f64().unwrap());
            assert!(-0.8 < a && a <= b && b < -0.4, "barred band {a} to {b}");
            let other = barred["other_way"]["band"].as_array().unwrap();
            assert!(
                other[0].as_f64().unwrap() < -4.0,
                "the other way round: {other:?}"
            );
        } else {
            assert!(barred.is_null(), "phase {k}: {barred}");
        }
    }
    assert_eq!(err.matches("warning:").count(), 1, "stderr: {err}");
    assert!(
        err.contains("tests/fixtures/cartwheel_back.toml: phases[1].stances: on right_hand alone"),
        "{err}"
    );
}

/// In case 1 the cartwheel's foot lands where the palm alone still carries the load, and
/// no wrench but zero holds both sides' cones there (`problem::handover`): `check` says so
/// once, naming the boundary and the binding point, and its JSON has every boundary's
/// margin.
#[test]
fn a_case_one_landing_that_needs_free_fall_is_warned_of() {
    let (code, out, err) = run(
        &[
            "check",
            "tests/fixtures/cartwheel_case1.toml",
            "--json",
            "-",
            "--quiet",
        ],
        &repo(),
    );
    assert_eq!(code, 0, "a warning, not an error: {err}");
    assert_eq!(err.matches("warning:").count(), 1, "stderr: {err}");
    assert!(
        err.contains("tests/fixtures/cartwheel_case1.toml: case 1: at the start of phase 2 (right_foot arrives)")
            && err.contains("at right_foot[1] in phase 2"),
        "{err}"
    );
    let v: serde_json::Value = serde_json::from_str(&out).expect("JSON summary");
    let h = v["scenarios"][0]["case_one_handovers"].as_array().unwrap();
    assert_eq!(h.len(), 2);
    assert!(h[0]["margin"].as_f64().unwrap() > 0.0, "{h:?}");
    assert!(h[1]["margin"].as_f64().unwrap() < 0.0, "{h:?}");
    assert_eq!(h[1]["binding"], "right_foot[1]");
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
