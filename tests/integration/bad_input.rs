//! Every kind of bad input: exit code 2 and a one-line error naming the file and field.

use crate::util::{repo, run, temp_dir, TempDir};
use std::path::Path;

/// A copy of the repository's scenarios with `edit` applied to one file's text.
fn broken(test: &str, file: &str, edit: impl Fn(&str) -> String) -> TempDir {
    let dir = temp_dir(test);
    std::fs::create_dir_all(dir.join("robots")).unwrap();
    for f in [
        "walk.toml",
        "climb.toml",
        "robots/walker.toml",
        "robots/climber.toml",
    ] {
        let text = std::fs::read_to_string(repo().join("scenarios").join(f)).unwrap();
        let text = if f == file { edit(&text) } else { text };
        assert!(
            f != file || text != std::fs::read_to_string(repo().join("scenarios").join(f)).unwrap(),
            "edit changed nothing in {f}"
        );
        std::fs::write(dir.join(f), text).unwrap();
    }
    dir
}

/// Runs `check` on `scenario` in `dir`; asserts exit 2, one line, naming `file` and `needles`.
fn expect_error(dir: &Path, scenario: &str, file: &str, needles: &[&str]) {
    expect_errors(dir, scenario, file, needles, 1);
}

/// As [`expect_error`] for `count` errors, one line each; the first must match.
fn expect_errors(dir: &Path, scenario: &str, file: &str, needles: &[&str], count: usize) {
    let (code, _out, err) = run(&["check", scenario], dir);
    assert_eq!(code, 2, "exit code, stderr: {err}");
    assert_eq!(
        err.trim().lines().count(),
        count,
        "one line per error: {err}"
    );
    assert!(err.lines().all(|l| l.starts_with("error: ")), "{err}");
    let line = err.lines().next().unwrap_or("");
    assert!(line.contains(file), "names the file {file}: {line}");
    for n in needles {
        assert!(line.contains(n), "mentions '{n}': {line}");
    }
    assert!(!line.contains("panicked"), "{line}");
}

fn replace_once(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "fixture lacks '{from}'");
    text.replacen(from, to, 1)
}

const WALKER: &str = "robots/walker.toml";
const WALK: &str = "walk.toml";

#[test]
fn toml_syntax_error_gives_line_and_column() {
    let d = broken("syntax", WALKER, |t| {
        replace_once(t, "mass = 37.30", "mass = = 37.30")
    });
    expect_error(&d, WALK, "walker.toml:16:8:", &["expected"]);
}

#[test]
fn unknown_robot_field() {
    let d = broken("unknown-robot", WALKER, |t| {
        replace_once(t, "mass = 37.30", "mass = 37.30\nmas = 1.0")
    });
    expect_error(&d, WALK, "walker.toml", &["links[0].mas", "unknown field"]);
}

#[test]
fn unknown_scenario_field() {
    let d = broken("unknown-scenario", WALK, |t| {
        replace_once(t, "taylor_order = 8", "taylor_order = 8\ntaylor = 3")
    });
    expect_error(&d, WALK, "walk.toml", &["planner.taylor", "unknown field"]);
}

#[test]
fn wrong_type() {
    let d = broken("type", WALKER, |t| {
        replace_once(t, "torque = 180.0", "torque = \"strong\"")
    });
    expect_error(
        &d,
        WALK,
        "walker.toml",
        &["links[1].joint.torque", "invalid type"],
    );
}

#[test]
fn base_not_a_link() {
    let d = broken("base", WALKER, |t| {
        replace_once(t, "base = \"torso\"", "base = \"trunk\"")
    });
    expect_error(
        &d,
        WALK,
        "walker.toml",
        &["base", "no link 'trunk'", "torso"],
    );
}

#[test]
fn second_root_is_rejected() {
    let d = broken("two-roots", WALKER, |t| {
        replace_once(t, "parent = \"left_thigh\"\n", "")
    });
    expect_error(
        &d,
        WALK,
        "walker.toml",
        &["links[2].parent", "only the base"],
    );
}

#[test]
fn disconnected_cycle_is_rejected() {
    // left_thigh's parent becomes left_foot: thigh → shank → foot → thigh, cut off.
    let d = broken("cycle", WALKER, |t| {
        replace_once(t, "parent = \"torso\"", "parent = \"left_foot\"")
    });
    expect_error(&d, WALK, "walker.toml", &["not connected to the base"]);
}

#[test]
fn unknown_parent() {
    let d = broken("parent", WALKER, |t| {
        replace_once(t, "parent = \"left_thigh\"", "parent = \"left_thig\"")
    });
    expect_error(
        &d,
        WALK,
        "walker.toml",
        &["links[2].parent", "no link 'left_thig'", "left_thigh"],
    );
}

#[test]
fn duplicate_link_name() {
    let d = broken("dup-link", WALKER, |t| {
        replace_once(t, "name = \"right_thigh\"", "name = \"left_thigh\"")
    });
    expect_error(
        &d,
        WALK,
        "walker.toml",
        &["links[4].name", "duplicate link name"],
    );
}

#[test]
fn duplicate_joint_name() {
    let d = broken("dup-joint", WALKER, |t| {
        replace_once(t, "name = \"right_hip\"", "name = \"left_hip\"")
    });
    expect_error(
        &d,
        WALK,
        "walker.toml",
        &["links[4].joint.name", "duplicate joint name"],
    );
}

#[test]
fn duplicate_contact_name() {
    let d = broken("dup-contact", WALKER, |t| {
        replace_once(
            t,
            "name = \"right_foot\"\nlink",
            "name = \"left_foot\"\nlink",
        )
    });
    expect_error(
        &d,
        WALK,
        "walker.toml",
        &["contacts[1].name", "duplicate contact body name"],
    );
}

#[test]
fn non_positive_mass() {
    let d = broken("mass", WALKER, |t| {
        replace_once(t, "mass = 2.56", "mass = 0.0")
    });
    expect_error(&d, WALK, "walker.toml", &["links[2].mass", "positive"]);
}

#[test]
fn non_positive_inertia() {
    let d = broken("inertia", WALKER, |t| {
        replace_once(t, "inertia = 1.94", "inertia = -1.94")
    });
    expect_error(&d, WALK, "walker.toml", &["links[0].inertia", "positive"]);
}

#[test]
fn unordered_joint_bounds() {
    let d = broken("bounds", WALKER, |t| {
        replace_once(t, "position = [-0.50, 1.90]", "position = [1.90, -0.50]")
    });
    expect_error(
        &d,
        WALK,
        "walker.toml",
        &["links[1].joint.position", "ordered"],
    );
}

#[test]
fn non_positive_velocity_limit() {
    let d = broken("velocity", WALKER, |t| {
        replace_once(t, "velocity = 8.0", "velocity = 0.0")
    });
    expect_error(
        &d,
        WALK,
        "walker.toml",
        &["links[1].joint.velocity", "positive"],
    );
}

#[test]
fn nan_is_rejected() {
    let d = broken("nan", WALKER, |t| {
        replace_once(t, "com = [0.0, -0.173]", "com = [0.0, nan]")
    });
    expect_error(&d, WALK, "walker.toml", &["links[2].com[1]", "finite"]);
}

#[test]
fn infinity_is_rejected() {
    let d = broken("inf", WALK, |t| {
        replace_once(t, "friction = 2.0", "friction = inf")
    });
    expect_error(&d, WALK, "walk.toml", &["environment.friction", "finite"]);
}

#[test]
fn contact_on_missing_link() {
    let d = broken("contact-link", WALKER, |t| {
        replace_once(t, "link = \"right_foot\"", "link = \"right_paw\"")
    });
    expect_error(
        &d,
        WALK,
        "walker.toml",
        &["contacts[1].link", "no link 'right_paw'"],
    );
}

#[test]
fn contact_needs_two_points() {
    let d = broken("one-point", WALKER, |t| {
        replace_once(
            t,
            "points = [-0.05, 0.19]        # heel, toe",
            "points = [0.1]",
        )
    });
    expect_error(
        &d,
        WALK,
        "walker.toml",
        &["contacts[0].points", "at least 2"],
    );
}

#[test]
fn contact_points_distinct() {
    let d = broken("same-points", WALKER, |t| {
        replace_once(
            t,
            "points = [-0.05, 0.19]        # heel, toe",
            "points = [0.1, 0.1]",
        )
    });
    expect_error(
        &d,
        WALK,
        "walker.toml",
        &["contacts[0].points[1]", "distinct"],
    );
}

#[test]
fn stance_names_missing_body() {
    let d = broken("stance-body", WALK, |t| {
        replace_once(t, "left_foot = [0.0,", "left_fot = [0.0,")
    });
    expect_error(
        &d,
        WALK,
        "walk.toml",
        &[
            "phases[0].stances.left_fot",
            "no contact body 'left_fot'",
            "left_foot, right_foot",
        ],
    );
}

#[test]
fn body_kept_in_stance_keeps_its_target() {
    // Phase 1 keeps right_foot from phase 0 but moves it.
    let d = broken("moved", WALK, |t| {
        let i = t
            .find("stances = { right_foot = [0.3, 0.0, 0.0] }")
            .expect("phase 1");
        format!(
            "{}stances = {{ right_foot = [0.4, 0.0, 0.0] }}{}",
            &t[..i],
            &t[i + 43..]
        )
    });
    expect_error(
        &d,
        WALK,
        "walk.toml",
        &["phases[1].stances.right_foot", "cannot slide"],
    );
}

#[test]
fn duration_bounds_ordered() {
    let d = broken("duration", WALK, |t| {
        replace_once(
            t,
            "min = 0.2, max = 2.0, initial = 1.0",
            "min = 2.5, max = 2.0, initial = 1.0",
        )
    });
    expect_error(&d, WALK, "walk.toml", &["phases[0].duration", "ordered"]);
}

#[test]
fn duration_initial_within_bounds() {
    let d = broken("initial", WALK, |t| {
        replace_once(
            t,
            "min = 0.2, max = 2.0, initial = 1.0",
            "min = 0.2, max = 2.0, initial = 3.0",
        )
    });
    expect_error(&d, WALK, "walk.toml", &["phases[0].duration.initial"]);
}

#[test]
fn stance_off_every_surface() {
    let d = broken("off-surface", WALK, |t| {
        replace_once(
            t,
            "left_foot = [0.0, 0.0, 0.0]",
            "left_foot = [0.0, 0.2, 0.0]",
        )
    });
    expect_error(
        &d,
        WALK,
        "walk.toml",
        &[
            "phases[0].stances.left_foot",
            "off the nearest surface 'ground'",
        ],
    );
}

#[test]
fn stance_angle_must_match_surface() {
    let d = broken("angle", WALK, |t| {
        replace_once(
            t,
            "left_foot = [0.0, 0.0, 0.0]",
            "left_foot = [0.5, 0.0, 3.141592653589793]",
        )
    });
    expect_error(
        &d,
        WALK,
        "walk.toml",
        &["phases[0].stances.left_foot", "does not match surface"],
    );
}

#[test]
fn unreachable_stances_are_reported() {
    // Feet 3 m apart: no posture of a 0.86 m leg reaches both.
    let d = broken("unreachable", WALK, |t| {
        let t = replace_once(
            t,
            "right_foot = [0.3, 0.0, 0.0] }",
            "right_foot = [2.5, 0.0, 0.0] }",
        );
        t.replace(
            "right_foot = [0.3, 0.0, 0.0]",
            "right_foot = [2.5, 0.0, 0.0]",
        )
    });
    // Phases 0 and 2 hold both feet; phase 1 holds the right foot alone and is fine.
    expect_errors(
        &d,
        WALK,
        "walk.toml",
        &["phases[0].stances", "no posture"],
        2,
    );
}

#[test]
fn bad_planner_setting() {
    let d = broken("case", WALK, |t| replace_once(t, "case = 3", "case = 5"));
    expect_error(&d, WALK, "walk.toml", &["planner.case", "1, 2 or 3"]);
}

#[test]
fn friction_margin_must_leave_a_cone() {
    let d = broken("margin", WALK, |t| {
        replace_once(t, "case = 3", "case = 3\nfriction_margin = 1.0")
    });
    expect_error(
        &d,
        WALK,
        "walk.toml",
        &["planner.friction_margin", "[0, 1)"],
    );
}

#[test]
fn remainder_trust_must_be_positive() {
    let d = broken("remainder-trust", WALK, |t| {
        replace_once(t, "case = 3", "case = 3\nremainder_trust = 0.0")
    });
    expect_error(
        &d,
        WALK,
        "walk.toml",
        &["planner.remainder_trust", "must be positive"],
    );
}

#[test]
fn exact_instants_must_fit_the_phases() {
    let d = broken("instant-phase", WALK, |t| {
        replace_once(
            t,
            "case = 3",
            "case = 3\nexact_instants = [{ phase = 9, interval = 0, u = 0.5 }]",
        )
    });
    expect_error(
        &d,
        WALK,
        "walk.toml",
        &["planner.exact_instants[0].phase", "no phase 9"],
    );
    let d = broken("instant-u", WALK, |t| {
        replace_once(
            t,
            "case = 3",
            "case = 3\nexact_instants = [{ phase = 1, interval = 2, u = 0.5 }, { phase = 0, interval = 0, u = -1.0 }]",
        )
    });
    expect_error(
        &d,
        WALK,
        "walk.toml",
        &["planner.exact_instants[1].u", "(-1, 1)"],
    );
    let d = broken("instant-nan", WALK, |t| {
        replace_once(
            t,
            "case = 3",
            "case = 3\nexact_instants = [{ phase = 1, interval = 4, u = 0.5 }]",
        )
    });
    expect_error(
        &d,
        WALK,
        "walk.toml",
        &["planner.exact_instants[0].interval", "4 intervals"],
    );
}

#[test]
fn missing_robot_file() {
    let d = broken("robot-path", WALK, |t| {
        replace_once(t, "robots/walker.toml", "robots/walkr.toml")
    });
    expect_error(&d, WALK, "walk.toml", &["robot", "not found"]);
}

#[test]
fn missing_scenario_file_and_usage_errors() {
    let d = temp_dir("usage");
    expect_error(&d, "nothere.toml", "nothere.toml", &["cannot read"]);
    let (code, _, _) = run(&["check"], &d);
    assert_eq!(code, 2, "missing argument is a usage error");
    let (code, _, _) = run(&["frobnicate"], &d);
    assert_eq!(code, 2, "unknown command is a usage error");
}

const GOOD_THRESHOLDS: &str = "[default]\nsegment_base_position_drift = 0.001\nsegment_base_angle_drift = 0.002\n\
segment_joint_drift = 0.005\nslip = 0.0005\nseparation = 0.001\nmin_simulated_margin = 0.0\ntime_to_divergence = 0.2\n";

/// `validate` with a thresholds file: exit 2 and one line naming the file and field,
/// before any planning starts.
fn expect_thresholds_error(test: &str, text: &str, needles: &[&str]) {
    let dir = temp_dir(test);
    let path = dir.join("thresholds.toml");
    std::fs::write(&path, text).unwrap();
    let walk = repo().join("scenarios/walk.toml");
    let (code, _out, err) = run(
        &[
            "validate",
            walk.to_str().unwrap(),
            "--thresholds",
            path.to_str().unwrap(),
            "-o",
            dir.to_str().unwrap(),
        ],
        &dir,
    );
    assert_eq!(code, 2, "exit code, stderr: {err}");
    assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
    assert!(err.contains("thresholds.toml"), "names the file: {err}");
    for n in needles {
        assert!(err.contains(n), "mentions '{n}': {err}");
    }
}

#[test]
fn thresholds_with_an_unknown_metric() {
    let text = GOOD_THRESHOLDS.replace("slip =", "slipp =");
    expect_thresholds_error(
        "th-unknown",
        &text,
        &["default.slipp", "unknown metric", "slip"],
    );
}

#[test]
fn thresholds_missing_a_default_value() {
    let text = GOOD_THRESHOLDS.replace("separation = 0.001\n", "");
    expect_thresholds_error("th-missing", &text, &["default.separation", "missing"]);
}

#[test]
fn thresholds_with_a_non_numeric_value() {
    let text = format!("{GOOD_THRESHOLDS}[walk]\nslip = \"small\"\n");
    expect_thresholds_error(
        "th-string",
        &text,
        &["walk.slip", "expected a number", "string"],
    );
}

#[test]
fn thresholds_that_are_not_toml() {
    expect_thresholds_error("th-syntax", "[default\nslip = ", &["not valid TOML"]);
}

#[test]
fn simulate_rejects_a_file_that_is_not_a_plan() {
    let dir = temp_dir("not-a-plan");
    let path = dir.join("x.plan.json");
    std::fs::write(&path, "{\"hello\": 1}").unwrap();
    let (code, _out, err) = run(&["simulate", path.to_str().unwrap()], &dir);
    assert_eq!(code, 2, "stderr: {err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(
        err.contains("x.plan.json") && err.contains("not a multicontact plan"),
        "{err}"
    );
}

#[test]
fn simulate_rejects_bad_replay_settings() {
    let dir = temp_dir("bad-dt");
    // A valid plan, so that only the setting can be what is refused.
    let path = dir.join("x.plan.json");
    let fixture = repo().join("tests/fixtures/balance.toml");
    let (code, _out, err) = run(
        &[
            "plan",
            fixture.to_str().unwrap(),
            "-o",
            path.to_str().unwrap(),
            "-q",
        ],
        &dir,
    );
    assert_eq!(code, 0, "stderr: {err}");
    for (flag, value) in [
        ("--dt", "-1"),
        ("--substeps", "0"),
        ("--pgs-iterations", "0"),
        ("--contact-frequency", "1e9"),
        ("--contact-frequency", "-5"),
    ] {
        let arg = format!("{flag}={value}");
        let (code, _out, err) = run(&["simulate", path.to_str().unwrap(), &arg], &dir);
        assert_eq!(code, 2, "{flag} {value}: stderr: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(err.contains(flag), "{flag}: {err}");
    }
}
