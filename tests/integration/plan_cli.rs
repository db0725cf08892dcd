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
    // Not stopped by Ctrl-C (an interrupted run says "interrupted" here).
    assert_eq!(v["ended"], "finished");
    assert_eq!(v["scenario"], "balance");
    assert!(v["iterations"].as_u64().unwrap() > 0);
    // Eight iterations: far too few for a stall to restart the solve.
    assert_eq!(v["restarts"], 0);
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
    let ev = pb.evaluate(&pb.variables(&pf.parameters), false);
    assert!(
        (ev.cost - cost).abs() <= 1e-9 * cost,
        "{} vs {cost}",
        ev.cost
    );
    // Started from its own converged plan, the solve has nothing left to do.
    let again = dir.join("again.plan.json");
    let (code, stdout, err) = run(
        &[
            "plan",
            fixture.to_str().unwrap(),
            "--warm-start",
            out.to_str().unwrap(),
            "-o",
            again.to_str().unwrap(),
            "--json",
            "-",
            "-q",
        ],
        &dir,
    );
    assert_eq!(code, 0, "stderr: {err}");
    let w: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(w["status"], "converged");
    assert_eq!(w["warm_start"], out.to_str().unwrap());
    let (cold, warm) = (
        v["iterations"].as_u64().unwrap(),
        w["iterations"].as_u64().unwrap(),
    );
    assert!(
        warm * 2 <= cold,
        "warm start took {warm} iterations, cold {cold}"
    );
    assert!((w["cost"].as_f64().unwrap() - cost).abs() <= 1e-6 * cost);
    // A log holds the same plan, so it warm-starts as well as the plan file does.
    let log = dir.join("again.mcap");
    let (code, _, err) = run(
        &[
            "plan",
            fixture.to_str().unwrap(),
            "--warm-start",
            out.to_str().unwrap(),
            "-o",
            log.to_str().unwrap(),
            "-q",
        ],
        &dir,
    );
    assert_eq!(code, 0, "stderr: {err}");
    let (code, stdout, err) = run(
        &[
            "plan",
            fixture.to_str().unwrap(),
            "--warm-start",
            log.to_str().unwrap(),
            "-o",
            dir.join("from-log.plan.json").to_str().unwrap(),
            "--json",
            "-",
            "-q",
        ],
        &dir,
    );
    assert_eq!(code, 0, "stderr: {err}");
    let l: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(l["status"], "converged");
    assert!(l["iterations"].as_u64().unwrap() * 2 <= cold);
    assert!((l["cost"].as_f64().unwrap() - cost).abs() <= 1e-6 * cost);
    // A plan of another force-weight case starts this one, its weights carried over
    // (one fewer parameter per phase here: one foot, one body weight, fixed).
    let case2 = dir.join("case2.plan.json");
    let (code, stdout, err) = run(
        &[
            "plan",
            fixture.to_str().unwrap(),
            "--case",
            "2",
            "--warm-start",
            out.to_str().unwrap(),
            "-o",
            case2.to_str().unwrap(),
            "--json",
            "-",
            "-q",
        ],
        &dir,
    );
    assert_eq!(code, 0, "stderr: {err}");
    let c: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(c["status"], "converged");
    assert_eq!(c["warm_start"], out.to_str().unwrap());
    let params = |j: &serde_json::Value| j["problem"]["parameters"].as_u64().unwrap();
    assert!(params(&c) < params(&v), "{} vs {}", params(&c), params(&v));
    // A plan of other spline settings has another parameter count: bad input.
    let (code, _, err) = run(
        &[
            "plan",
            fixture.to_str().unwrap(),
            "--warm-start",
            out.to_str().unwrap(),
            "--degree",
            "7",
            "-q",
        ],
        &dir,
    );
    assert_eq!(code, 2, "stderr: {err}");
    assert!(
        err.contains("balance.plan.json") && err.contains("parameters"),
        "{err}"
    );
}

/// `--convexify sum` (the computed blocks whole, their sum made semidefinite; it acts
/// on the computed curvature, hence `--curvature computed`) plans the short motion to
/// the same optimum as each block's own semidefinite part, and the plan records it; an
/// unknown value is bad input.
#[test]
fn the_whole_sum_curvature_model_plans_the_short_motion_to_the_same_cost() {
    let dir = temp_dir("plan-convexify");
    let fixture = repo().join("tests/fixtures/balance.toml");
    let plan = |convexify: &str| {
        let out = dir.join(format!("{convexify}.plan.json"));
        let (code, stdout, err) = run(
            &[
                "plan",
                fixture.to_str().unwrap(),
                "--curvature",
                "computed",
                "--convexify",
                convexify,
                "-o",
                out.to_str().unwrap(),
                "--json",
                "-",
                "-q",
            ],
            &dir,
        );
        assert_eq!(code, 0, "{convexify}: {err}");
        let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
        assert_eq!(v["status"], "converged", "{convexify}");
        (v["cost"].as_f64().unwrap(), out)
    };
    let ((blocks, _), (sum, out)) = (plan("blocks"), plan("sum"));
    assert!(
        (sum - blocks).abs() <= 1e-6 * blocks,
        "{sum} against {blocks}"
    );
    let (_, sc) = PlanFile::load(&out).unwrap();
    assert_eq!(
        sc.planner.convexify,
        multicontact::model::scenario::Convexify::Sum
    );
    let (code, _, err) = run(
        &[
            "plan",
            fixture.to_str().unwrap(),
            "--convexify",
            "whole",
            "-q",
        ],
        &dir,
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("whole") && err.contains("convexify"), "{err}");
}

/// `--remainder-trust` overrides the scenario's `[planner] remainder_trust`: the plan
/// records it, and a value that is not positive is bad input naming the setting.
#[test]
fn the_remainder_trust_flag_reaches_the_plan() {
    let dir = temp_dir("plan-remainder-trust");
    let fixture = repo().join("tests/fixtures/balance.toml");
    let out = dir.join("trust.plan.json");
    let (code, _, err) = run(
        &[
            "plan",
            fixture.to_str().unwrap(),
            "--remainder-trust",
            "7.5",
            "--max-iterations",
            "1",
            "-o",
            out.to_str().unwrap(),
            "-q",
        ],
        &dir,
    );
    assert!(code == 0 || code == 1, "{err}");
    let (_, sc) = multicontact::planner::PlanFile::load(&out).unwrap();
    assert_eq!(sc.planner.remainder_trust, 7.5);
    for bad in ["0", "-1", "nan"] {
        let (code, _, err) = run(
            &[
                "plan",
                fixture.to_str().unwrap(),
                "--remainder-trust",
                bad,
                "-q",
            ],
            &dir,
        );
        assert_eq!(code, 2, "{bad}: {err}");
        assert!(err.contains("remainder_trust"), "{bad}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{bad}: {err}");
    }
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

#[test]
fn simulate_replays_a_saved_plan_and_validate_judges_it() {
    let dir = temp_dir("simulate");
    let fixture = repo().join("tests/fixtures/balance.toml");
    let thresholds = dir.join("thresholds.toml");
    // Generous limits except one that must fail: a motion of 0.5 s cannot survive 10 s.
    std::fs::write(
        &thresholds,
        "[default]\nsegment_base_position_drift = 0.01\nsegment_base_angle_drift = 0.01\n\
         segment_joint_drift = 0.1\nslip = 0.01\nseparation = 0.01\nmin_simulated_margin = 0.0\n\
         time_to_divergence = 0.1\n[balance]\ntime_to_divergence = 10\n",
    )
    .unwrap();
    let junit = dir.join("report.xml");
    let (code, stdout, err) = run(
        &[
            "validate",
            fixture.to_str().unwrap(),
            "-o",
            dir.to_str().unwrap(),
            "--thresholds",
            thresholds.to_str().unwrap(),
            "--junit",
            junit.to_str().unwrap(),
            "--json",
            "-",
            "--quiet",
        ],
        &dir,
    );
    assert_eq!(code, 1, "a broken threshold exits 1; stderr: {err}");
    let v: serde_json::Value = serde_json::from_str(&stdout).expect("JSON summary");
    assert_eq!(v["verdict"], "fail");
    let s = &v["scenarios"][0];
    assert_eq!(s["plan"]["status"], "converged");
    assert_eq!(s["failed"], serde_json::json!(["time_to_divergence"]));
    for key in [
        "segment_base_position_drift",
        "segment_base_angle_drift",
        "segment_joint_drift",
        "base_position_drift",
        "base_angle_drift",
        "joint_drift",
        "time_to_divergence",
        "slip",
        "separation",
        "min_planned_margin",
        "min_simulated_margin",
    ] {
        assert!(
            s["metrics"][key].is_number(),
            "metrics.{key}: {}",
            s["metrics"]
        );
    }
    // A growth rate is fitted only to a drift that grew: with rigid contacts the
    // standing robot's replay stays within 1e-5 rad over its 0.5 s, and the key is
    // then absent.
    assert!(
        s["metrics"]["growth_rate"].is_number() || s["metrics"]["diverged"] == false,
        "metrics: {}",
        s["metrics"]
    );
    assert!(
        s["metrics"]["segment_base_position_drift"]
            .as_f64()
            .unwrap()
            < 1e-3
    );
    assert_eq!(s["thresholds"]["time_to_divergence"], 10.0);
    let xml = std::fs::read_to_string(&junit).unwrap();
    assert_eq!(xml.matches("<testcase ").count(), 8, "{xml}");
    assert_eq!(xml.matches("<failure ").count(), 1, "{xml}");
    assert!(
        xml.contains("name=\"time_to_divergence\"><failure"),
        "{xml}"
    );

    // The plan validate wrote replays the same through `simulate`.
    let plan = dir.join("balance.mcap");
    let (code, stdout, err) = run(
        &["simulate", plan.to_str().unwrap(), "--json", "-", "--quiet"],
        &dir,
    );
    assert_eq!(code, 0, "stderr: {err}");
    let w: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(
        w["metrics"], s["metrics"],
        "simulate and validate replay identically"
    );
    assert_eq!(w["replay"]["mode"], "open_loop");
    assert_eq!(w["replay"]["sticking"], "displacement");
    // Stock Rapier's friction rows are one flag away, and the JSON says so.
    let (code, stdout, err) = run(
        &[
            "simulate",
            plan.to_str().unwrap(),
            "--sticking",
            "velocity",
            "--no-phases",
            "--json",
            "-",
            "--quiet",
        ],
        &dir,
    );
    assert_eq!(code, 0, "stderr: {err}");
    let stock: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(stock["replay"]["sticking"], "velocity");

    // PD tracking is labelled and reports its effort. Open-loop, the defaults replay
    // this exact statics to round-off, so the comparison runs on soft 1 kHz contacts,
    // whose sag the open-loop replay cannot recover from and tracking can.
    let soft = |extra: &[&str]| {
        let mut args = vec![
            "simulate",
            plan.to_str().unwrap(),
            "--contact-frequency",
            "1000",
            "--json",
            "-",
            "--quiet",
        ];
        args.extend_from_slice(extra);
        let (code, stdout, err) = run(&args, &dir);
        assert_eq!(code, 0, "stderr: {err}");
        serde_json::from_str::<serde_json::Value>(&stdout).unwrap()
    };
    let open = soft(&[]);
    let t = soft(&["--tracking", "pd"]);
    assert_eq!(t["replay"]["mode"], "pd_tracking");
    let ratio = t["metrics"]["feedback_ratio"].as_f64().unwrap();
    assert!(
        ratio > 0.0 && ratio < 0.5,
        "a consistent plan needs little feedback: {ratio}"
    );
    let drift = |v: &serde_json::Value| v["metrics"]["base_position_drift"].as_f64().unwrap();
    assert!(
        drift(&t) < drift(&open),
        "tracking drifts less than open loop: {} against {}",
        drift(&t),
        drift(&open)
    );
}

#[test]
fn committed_thresholds_give_every_metric() {
    use multicontact::metrics::thresholds::{Metric, Thresholds};
    let t = Thresholds::load(&repo().join("validation/thresholds.toml")).expect("thresholds parse");
    for name in ["walk", "climb", "cartwheel", "balance"] {
        assert_eq!(t.for_scenario(name).len(), Metric::ALL.len(), "{name}");
    }
}

#[test]
fn reproduce_writes_a_report_with_a_status_on_every_row() {
    let dir = temp_dir("reproduce");
    let out = dir.join("REPRODUCTION.md");
    let (code, stdout, err) = run(
        &[
            "reproduce",
            "--table",
            "II",
            "--motion",
            "cartwheel",
            "--budget",
            "2",
            "--scenarios",
            repo().join("scenarios").to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--json",
            "-",
            "--quiet",
        ],
        &dir,
    );
    assert_eq!(code, 0, "stderr: {err}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let runs = v["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 4, "N_eq 0..3");
    let statuses = [
        "converged",
        "infeasible",
        "iteration_limit",
        "failed",
        "time_limit",
    ];
    for r in runs {
        assert!(statuses.contains(&r["status"].as_str().unwrap()), "{r}");
        assert!(r["parameters"].as_u64().unwrap() > 0 && r["constraints"].as_u64().unwrap() > 0);
    }
    let md = std::fs::read_to_string(&out).unwrap();
    assert!(md.starts_with("# Reproducing the paper's experiments"));
    assert!(
        md.contains("at commit `") && md.contains("multicontact reproduce --table II"),
        "{md}"
    );
    assert!(md.contains("## Table II: computed base"));
    let rows: Vec<&str> = md
        .lines()
        .filter(|l| l.starts_with("| cartwheel |"))
        .collect();
    assert_eq!(rows.len(), 4, "{md}");
    for r in rows {
        assert!(
            statuses.iter().any(|s| r.contains(&format!("| {s} |"))),
            "row without a status: {r}"
        );
        assert!(
            r.contains(" / ok |") || r.contains("/ ? |") || r.contains(" ok |"),
            "paper column: {r}"
        );
    }
    assert!(
        md.contains("## Findings\n\n- *Computed base converges"),
        "{md}"
    );
}

#[test]
fn findings_follow_the_numbers() {
    use multicontact::reproduce::{findings, Outcome, Run, Table};
    let outcome =
        |table: Table, motion: &str, label: &str, status: &str, cost: Option<f64>| Outcome {
            run: Run {
                table,
                motion: motion.into(),
                label: label.into(),
                overrides: Default::default(),
                paper: String::new(),
            },
            status: status.into(),
            parameters: 1,
            constraints: 1,
            iterations: 1,
            seconds: 1.0,
            cost,
            max_inequality: 0.0,
            closure_position: 0.0,
            closure_angle: 0.0,
            solver_violation: 0.0,
            replay_drift: None,
            replay_margin: None,
            error: None,
        };
    let none = vec![
        outcome(Table::I, "walk", "N_eq 0", "time_limit", None),
        outcome(Table::II, "walk", "N_eq 0", "time_limit", None),
    ];
    assert!(
        findings(&none)[0].contains("undecided"),
        "{:?}",
        findings(&none)
    );
    let some = vec![
        outcome(Table::I, "walk", "N_eq 0", "failed", None),
        outcome(Table::II, "walk", "N_eq 0", "converged", None),
        outcome(Table::IV, "walk", "case 1", "converged", Some(300.0)),
        outcome(Table::IV, "walk", "case 2", "converged", Some(200.0)),
        outcome(Table::IV, "walk", "case 3", "converged", Some(250.0)),
    ];
    let f = findings(&some);
    assert!(
        f[0].contains("confirmed") && !f[0].contains("not confirmed"),
        "{f:?}"
    );
    let costs = f.iter().find(|l| l.contains("in cost* on walk")).unwrap();
    assert!(
        costs.contains("not confirmed"),
        "case 3 above case 2: {costs}"
    );
}

#[test]
fn validate_warm_starts_a_scenario_from_its_saved_plan_and_checks_warm_starts_first() {
    let dir = temp_dir("validate_warm");
    let fixture = repo().join("tests/fixtures/balance.toml");
    let fx = fixture.to_str().unwrap();
    let thresholds = repo().join("validation/thresholds.toml");
    let validate = |out: &str, extra: &[&str]| {
        let out = dir.join(out);
        let mut args = vec!["validate", fx, "-o", out.to_str().unwrap(), "--json", "-"];
        args.extend(["--thresholds", thresholds.to_str().unwrap()]);
        args.extend_from_slice(extra);
        let (code, stdout, err) = run(&args, &dir);
        (code, stdout, err, out)
    };
    let (code, stdout, err, cold_dir) = validate("cold", &["--quiet"]);
    assert_eq!(code, 0, "stderr: {err}");
    let cold: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let cold_log = cold_dir.join("balance.mcap");
    // From the log of that run: the same plan after far fewer iterations, said so in the
    // report and in the JSON.
    let (code, stdout, err, _) = validate("warm", &["--warm-start", cold_log.to_str().unwrap()]);
    assert_eq!(code, 0, "stderr: {err}");
    let (report, json) = stdout.split_at(stdout.find("\n{").expect("JSON after the report"));
    assert!(
        report.contains("balance: plan converged after ")
            && report.contains(&format!("warm-started from {}", cold_log.display())),
        "{report}"
    );
    let warm: serde_json::Value = serde_json::from_str(json).unwrap();
    let (c, w) = (&cold["scenarios"][0]["plan"], &warm["scenarios"][0]["plan"]);
    assert_eq!(w["status"], "converged");
    assert_eq!(w["warm_start"], cold_log.to_str().unwrap());
    assert!(c.get("warm_start").is_none(), "{c}");
    let (ci, wi) = (
        c["iterations"].as_u64().unwrap(),
        w["iterations"].as_u64().unwrap(),
    );
    assert!(wi * 2 <= ci, "warm {wi} iterations, cold {ci}");
    let (cc, wc) = (c["cost"].as_f64().unwrap(), w["cost"].as_f64().unwrap());
    assert!((wc - cc).abs() <= 1e-6 * cc, "cost {wc} against {cc}");

    // Wrong warm starts fail with exit 2 before any planning: no log is written.
    let walk_plan = repo().join("validation/plans/walk.plan.json");
    let bad = [
        (
            vec![walk_plan.clone()],
            "scenario: is 'walk', not one of the scenarios to validate (balance)",
        ),
        (
            vec![cold_log.clone(), cold_log.clone()],
            "scenario: 'balance' already has a warm start",
        ),
        (vec![fixture.clone()], "not a multicontact plan file"),
    ];
    // A balance plan one parameter short.
    let plan_file = dir.join("short.plan.json");
    let (code, _, err) = run(&["plan", fx, "-o", plan_file.to_str().unwrap(), "-q"], &dir);
    assert_eq!(code, 0, "stderr: {err}");
    let mut short: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&plan_file).unwrap()).unwrap();
    short["parameters"].as_array_mut().unwrap().pop();
    std::fs::write(&plan_file, short.to_string()).unwrap();
    let mut bad = bad.to_vec();
    bad.push((vec![plan_file.clone()], "parameters: has "));
    for (k, (files, message)) in bad.iter().enumerate() {
        let out = format!("bad{k}");
        let mut extra = vec!["--quiet"];
        for f in files {
            extra.extend(["--warm-start", f.to_str().unwrap()]);
        }
        let (code, _, err, out) = validate(&out, &extra);
        assert_eq!(code, 2, "{files:?}: stderr {err}");
        assert!(err.contains(message), "{files:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
        assert!(
            !out.join("balance.mcap").exists(),
            "{files:?} planned anyway"
        );
    }
}

/// `inspect` on a plan file rebuilds it and verifies it densely: the cost and the dense
/// findings are what `plan` reported when it wrote the file. A plan file whose
/// parameters do not fit its scenario, or JSON that is no plan, exits 2 with one line
/// naming the file.
#[test]
fn inspect_reports_a_plan_file_as_plan_verified_it() {
    let dir = temp_dir("inspect-plan");
    let fixture = repo().join("tests/fixtures/balance.toml");
    let out = dir.join("balance.plan.json");
    let (code, planned, err) = run(
        &[
            "plan",
            fixture.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--json",
            "-",
            "-q",
        ],
        &dir,
    );
    assert_eq!(code, 0, "{err}");
    let planned: serde_json::Value = serde_json::from_str(&planned).unwrap();
    let (code, inspected, err) = run(&["inspect", out.to_str().unwrap(), "--json", "-"], &dir);
    assert_eq!(code, 0, "{err}");
    // The printed report comes first, then the JSON summary.
    let text_end = inspected
        .find("\n{")
        .expect("a JSON summary after the report");
    let (text, json) = inspected.split_at(text_end + 1);
    assert!(text.contains("plan of balance"), "{text}");
    assert!(
        text.contains("dense verification (201 samples per interval)"),
        "{text}"
    );
    let s: serde_json::Value = serde_json::from_str(json).unwrap();
    assert_eq!(s["kind"], "plan");
    assert_eq!(s["scenario"], "balance");
    assert_eq!(s["status"], "converged");
    let (c, p) = (
        s["cost"].as_f64().unwrap(),
        planned["cost"].as_f64().unwrap(),
    );
    assert!((c - p).abs() <= 1e-9 * p.abs().max(1.0), "{c} against {p}");
    assert_eq!(s["verification"], planned["verification"]);
    assert_eq!(s["problem"]["parameters"], planned["problem"]["parameters"]);

    let mut pf: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    pf["parameters"].as_array_mut().unwrap().pop();
    let short = dir.join("short.plan.json");
    std::fs::write(&short, pf.to_string()).unwrap();
    let not_a_plan = dir.join("other.json");
    std::fs::write(&not_a_plan, "{\"hello\": 1}").unwrap();
    // A stored text that no longer parses: named by the plan file and its field, not
    // only by the scenario or robot file it was once read from.
    let broken = |field: &str, name: &str| {
        let mut pf: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
        pf[field] = serde_json::json!("[[[ not toml");
        let path = dir.join(name);
        std::fs::write(&path, pf.to_string()).unwrap();
        path
    };
    let bad_scenario = broken("scenario_text", "bad-scenario.plan.json");
    let bad_robot = broken("robot_text", "bad-robot.plan.json");
    for (path, needle) in [
        (&short, "parameters"),
        (&not_a_plan, "not a multicontact plan"),
        (&bad_scenario, "scenario_text"),
        (&bad_robot, "robot_text"),
    ] {
        let (code, _, err) = run(&["inspect", path.to_str().unwrap()], &dir);
        assert_eq!(code, 2, "{err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(
            err.contains(path.file_name().unwrap().to_str().unwrap()),
            "{err}"
        );
        assert!(err.contains(needle), "{err}");
    }
}
