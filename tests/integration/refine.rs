//! The planner's exchange step: a converged plan refined with exact rows where the dense
//! verifier finds its inequalities off between the Taylor rows.

use crate::util::{repo, run, temp_dir};
use multicontact::model::Scenario;
use multicontact::planner::{plan_refined, PlanFile, VERIFY_SAMPLES};
use multicontact::problem::init::Init;
use multicontact::problem::Problem;
use multicontact::solver::Status;

/// The exchange's plumbing on the balance fixture, whose dense check is clean: with a
/// trigger below zero, rows go where functions come within it of their bounds. The
/// re-solves continue the first solve's count, the plan keeps its instants and holds
/// their rows, a plan file stores them, and `plan --warm-start` from that file solves
/// the refined problem (the same rows, converged at once).
#[test]
fn a_refined_plan_holds_its_new_rows_and_keeps_them_through_a_plan_file() {
    let fixture = repo().join("tests/fixtures/balance.toml");
    let pb = Problem::new(Scenario::load(&fixture).unwrap()).unwrap();
    let rows = pb.rows.len();
    let r = plan_refined(pb, Init::Posture, None, None, -0.05, |_| true).unwrap();
    assert_eq!(r.status(), Status::Converged);
    assert!(!r.refinements.is_empty());
    let added: usize = r.refinements.iter().map(|f| f.instants.len()).sum();
    assert!(added > 0);
    assert_eq!(r.problem.sc.planner.exact_instants.len(), added);
    assert!(r.problem.rows.len() > rows);
    // One solve's numbering: the refinements' iterations follow the first solve's.
    let first = r.refinements[0].after_iterations;
    assert!(
        first > 0 && first < r.solve.iterations,
        "{first} of {}",
        r.solve.iterations
    );
    let numbers: Vec<usize> = r.solve.history.iter().map(|it| it.iteration).collect();
    assert!(numbers.windows(2).all(|w| w[0] <= w[1]), "{numbers:?}");
    assert!(numbers.last().is_some_and(|&n| n + 1 >= r.solve.iterations));
    // The new rows hold at the plan.
    let pbr = &r.problem;
    let ev = pbr.evaluate(&pbr.variables(&r.solve.x), false);
    let new: Vec<usize> = (0..pbr.rows.len())
        .filter(|&i| pbr.rows[i].label.contains("at u="))
        .collect();
    assert!(new.len() >= added);
    for &i in &new {
        assert!(
            ev.values[i] <= 1e-6 * pbr.rows[i].scale,
            "{}: {}",
            pbr.rows[i].label,
            ev.values[i]
        );
    }
    // Through a plan file and back: the instants come with the warm start.
    let dir = temp_dir("refined");
    let file = dir.join("refined.json");
    multicontact::cli::plan::save_plan(&r, &file).unwrap();
    let (pf, sc) = PlanFile::load(&file).unwrap();
    assert_eq!(
        pf.planner.exact_instants.as_deref(),
        Some(&r.problem.sc.planner.exact_instants[..])
    );
    assert_eq!(Problem::new(sc).unwrap().rows.len(), pbr.rows.len());
    let (code, stdout, err) = run(
        &[
            "plan",
            fixture.to_str().unwrap(),
            "--warm-start",
            file.to_str().unwrap(),
            "-o",
            dir.join("again.json").to_str().unwrap(),
            "--json",
            "-",
            "-q",
        ],
        &dir,
    );
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["status"], "converged");
    assert_eq!(v["problem"]["constraints"], pbr.rows.len());
    assert!(
        v["iterations"].as_u64().unwrap() <= 3,
        "{}",
        v["iterations"]
    );
    // The real trigger (1e-6) finds nothing to refine on this clean plan.
    assert_eq!(v["refinements"].as_array().map(Vec::len), Some(0));
    assert!(r.verification.samples_per_interval == VERIFY_SAMPLES);
}
