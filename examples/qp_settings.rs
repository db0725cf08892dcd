//! `cargo run --release --example qp_settings -- QP.json`: solves a QP dumped by the
//! planner (`MULTICONTACT_QP_DUMP=DIR` writes DIR/qp_K_retried.json whenever the tight solve fails,
//! DIR/qp_K_both.json when the retry failed too; `MULTICONTACT_QP_DUMP_ALL=DIR` every solved one as DIR/qp_K_solved.json) with variants of Clarabel's settings,
//! printing status, iterations, time and objective of each.
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver};
use multicontact::solver::qp::{robust_settings, settings_at, Qp, TIGHT_TOL};
use std::time::Instant;

fn main() {
    let path = std::env::args().nth(1).expect("QP.json");
    let qp: Qp = serde_json::from_reader(std::io::BufReader::new(
        std::fs::File::open(&path).expect("open"),
    ))
    .expect("parse");
    let (n, m_eq) = (qp.n, qp.b_eq.len());
    let mut qp = qp;
    // `QP_EIG=1`: P's extreme eigenvalues (dense; a few seconds at 2 000 variables).
    if std::env::var("QP_EIG").is_ok() {
        let mut d = nalgebra::DMatrix::<f64>::zeros(n, n);
        for &(i, j, v) in &qp.p {
            d[(i, j)] += v;
            if i != j {
                d[(j, i)] += v;
            }
        }
        let e = d.symmetric_eigenvalues();
        let (lo, hi) = (e.min(), e.max());
        let neg = e.iter().filter(|&&x| x < 0.0).count();
        println!("P eigenvalues: min {lo:.3e}, max {hi:.3e}, {neg} negative");
    }
    // `QP_DIAG=x`: x added to P's diagonal.
    if let Some(x) = std::env::var("QP_DIAG")
        .ok()
        .and_then(|v| v.parse::<f64>().ok())
    {
        qp.p.extend((0..n).map(|i| (i, i, x)));
    }
    let (p, a, b, cones) = qp.clarabel_data();
    println!(
        "{n} variables, {m_eq} equalities, {} inequalities, P nnz {}, A nnz {}",
        qp.b_in.len(),
        p.nnz(),
        a.nnz()
    );
    // `QP_TOL=1e-6`: the first solve at the planner's early tolerance (its trace's `qp tol`).
    let tol: f64 = std::env::var("QP_TOL")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(TIGHT_TOL);
    let tight = || settings_at(tol);
    let variants: Vec<(&str, DefaultSettings<f64>)> = vec![
        ("the planner's first solve", tight()),
        (
            "that at the retry's regularisation (1e-7, 20 refinements)",
            DefaultSettings {
                static_regularization_constant: 1e-7,
                iterative_refinement_max_iter: 20,
                ..tight()
            },
        ),
        (
            "that without equilibration",
            DefaultSettings {
                equilibrate_enable: false,
                ..tight()
            },
        ),
        (
            "that at tolerances of 1e-6",
            DefaultSettings {
                tol_gap_abs: 1e-6,
                tol_gap_rel: 1e-6,
                tol_feas: 1e-6,
                ..tight()
            },
        ),
        (
            "that at tolerances of 1e-7",
            DefaultSettings {
                tol_gap_abs: 1e-7,
                tol_gap_rel: 1e-7,
                tol_feas: 1e-7,
                ..tight()
            },
        ),
        (
            "that at tolerances of 1e-8",
            DefaultSettings {
                tol_gap_abs: 1e-8,
                tol_gap_rel: 1e-8,
                tol_feas: 1e-8,
                ..tight()
            },
        ),
        (
            "tight, equilibration scales 1e-6..1e6, 50 passes",
            DefaultSettings {
                equilibrate_min_scaling: 1e-6,
                equilibrate_max_scaling: 1e6,
                equilibrate_max_iter: 50,
                ..tight()
            },
        ),
        (
            "tight, dynamic regularisation delta 1e-5",
            DefaultSettings {
                dynamic_regularization_delta: 1e-5,
                ..tight()
            },
        ),
        (
            "tight, 50 refinements",
            DefaultSettings {
                iterative_refinement_max_iter: 50,
                ..tight()
            },
        ),
        (
            "tight at static regularisation $QP_REG (default 3e-8)",
            DefaultSettings {
                static_regularization_constant: std::env::var("QP_REG")
                    .ok()
                    .and_then(|v| v.parse().ok())
                    .unwrap_or(3e-8),
                ..tight()
            },
        ),
        ("the planner's retry", robust_settings()),
        (
            "the retry without equilibration",
            DefaultSettings {
                equilibrate_enable: false,
                ..robust_settings()
            },
        ),
        (
            "the retry at regularisation 1e-6",
            DefaultSettings {
                static_regularization_constant: 1e-6,
                ..robust_settings()
            },
        ),
        (
            "the retry at 1e-5, 50 refinements",
            DefaultSettings {
                static_regularization_constant: 1e-5,
                iterative_refinement_max_iter: 50,
                ..robust_settings()
            },
        ),
        (
            "the retry, 1000 iterations",
            DefaultSettings {
                max_iter: 1000,
                ..robust_settings()
            },
        ),
        (
            "tight, gap 1e-14",
            DefaultSettings {
                tol_gap_abs: 1e-14,
                tol_gap_rel: 1e-12,
                tol_feas: 1e-12,
                ..tight()
            },
        ),
        (
            "tight, reg 1e-11",
            DefaultSettings {
                static_regularization_constant: 1e-11,
                tol_gap_abs: 1e-14,
                tol_gap_rel: 1e-12,
                ..tight()
            },
        ),
    ];
    // `-- QP.json verbose`: only the first solve, with Clarabel's iteration log.
    let verbose = std::env::args().nth(2).is_some_and(|a| a == "verbose");
    let take = if verbose { 1 } else { variants.len() };
    // `-- QP.json all 0,3,4`: only those variants.
    let only: Option<Vec<usize>> = std::env::args()
        .nth(3)
        .map(|l| l.split(',').filter_map(|k| k.parse().ok()).collect());
    for (k, (name, mut st)) in variants.into_iter().take(take).enumerate() {
        if only.as_ref().is_some_and(|o| !o.contains(&k)) {
            continue;
        }
        st.verbose = verbose;
        let t = Instant::now();
        let mut s = DefaultSolver::new(&p, &qp.q, &a, &b, &cones, st).expect("solver");
        s.solve();
        let sol = &s.solution;
        println!(
            "{name:55} {:?} in {} iterations, {:.0} ms, objective {:.6e}, attained {:.1e}",
            sol.status,
            sol.iterations,
            t.elapsed().as_secs_f64() * 1e3,
            sol.obj_val,
            multicontact::solver::qp::attained(&s.info)
        );
    }
    // The objective scaled to a unit gradient: Clarabel's absolute gap tolerance then
    // means the same on a small cost as on a large one.
    let sigma = 1.0 / qp.q.iter().fold(1e-300f64, |a, v| a.max(v.abs()));
    let mut ps = p.clone();
    for v in ps.nzval.iter_mut() {
        *v *= sigma;
    }
    let qs: Vec<f64> = qp.q.iter().map(|v| v * sigma).collect();
    let t = Instant::now();
    let mut s = DefaultSolver::new(&ps, &qs, &a, &b, &cones, settings_at(tol)).expect("solver");
    s.solve();
    let sol = &s.solution;
    println!(
        "{:55} {:?} in {} iterations, {:.0} ms, objective {:.6e}",
        format!("the first solve, objective × {sigma:.1e}"),
        sol.status,
        sol.iterations,
        t.elapsed().as_secs_f64() * 1e3,
        sol.obj_val / sigma
    );
}
