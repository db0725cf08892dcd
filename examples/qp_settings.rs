//! `cargo run --release --example qp_settings -- QP.json`: solves a QP dumped by the
//! planner (`MULTICONTACT_QP_DUMP=DIR` writes DIR/qp_K.json whenever the tight solve fails) with
//! variants of Clarabel's settings, printing status, iterations and time of each.
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SupportedConeT};
use multicontact::solver::qp::Qp;
use std::time::Instant;

fn main() {
    let path = std::env::args().nth(1).expect("QP.json");
    let qp: Qp = serde_json::from_reader(std::io::BufReader::new(
        std::fs::File::open(&path).expect("open"),
    ))
    .expect("parse");
    let n = qp.n;
    let trip = |t: &[(usize, usize, f64)], off: usize| {
        let (mut i, mut j, mut v) = (Vec::new(), Vec::new(), Vec::new());
        for &(r, c, x) in t {
            i.push(r + off);
            j.push(c);
            v.push(x);
        }
        (i, j, v)
    };
    let (pi, pj, pv) = trip(&qp.p, 0);
    let p = CscMatrix::new_from_triplets(n, n, pi, pj, pv);
    let m_eq = qp.b_eq.len();
    let (mut ai, mut aj, mut av) = trip(&qp.eq, 0);
    let (bi, bj, bv) = trip(&qp.ineq, m_eq);
    ai.extend(bi);
    aj.extend(bj);
    av.extend(bv);
    let a = CscMatrix::new_from_triplets(m_eq + qp.b_in.len(), n, ai, aj, av);
    let mut b = qp.b_eq.clone();
    b.extend_from_slice(&qp.b_in);
    let cones = [
        SupportedConeT::ZeroConeT(m_eq),
        SupportedConeT::NonnegativeConeT(qp.b_in.len()),
    ];
    println!(
        "{n} variables, {m_eq} equalities, {} inequalities, P nnz {}, A nnz {}",
        qp.b_in.len(),
        p.nnz(),
        a.nnz()
    );
    let tight = || DefaultSettings::<f64> {
        verbose: false,
        max_iter: 200,
        tol_gap_abs: 1e-10,
        tol_gap_rel: 1e-10,
        tol_feas: 1e-10,
        tol_ktratio: 1e-8,
        ..Default::default()
    };
    let variants: Vec<(&str, DefaultSettings<f64>)> = vec![
        ("tight (the planner's first)", tight()),
        (
            "tight, static reg 1e-7, refinement 20",
            DefaultSettings {
                static_regularization_constant: 1e-7,
                iterative_refinement_max_iter: 20,
                ..tight()
            },
        ),
        (
            "tight, no equilibration",
            DefaultSettings {
                equilibrate_enable: false,
                ..tight()
            },
        ),
        (
            "tight, equilibration 50 iterations",
            DefaultSettings {
                equilibrate_max_iter: 50,
                ..tight()
            },
        ),
        (
            "tight at 1e-8",
            DefaultSettings {
                tol_gap_abs: 1e-8,
                tol_gap_rel: 1e-8,
                tol_feas: 1e-8,
                ..tight()
            },
        ),
        (
            "defaults, static reg 1e-7, refinement 20 (the retry)",
            DefaultSettings {
                verbose: false,
                max_iter: 400,
                static_regularization_constant: 1e-7,
                iterative_refinement_max_iter: 20,
                ..Default::default()
            },
        ),
        (
            "tight, verbose",
            DefaultSettings {
                verbose: std::env::var_os("VERBOSE").is_some(),
                ..tight()
            },
        ),
    ];
    for (name, st) in variants {
        let t = Instant::now();
        let mut s = DefaultSolver::new(&p, &qp.q, &a, &b, &cones, st).expect("solver");
        s.solve();
        let sol = &s.solution;
        println!(
            "{name:55} {:?} in {} iterations, {:.0} ms, objective {:.6e}",
            sol.status,
            sol.iterations,
            t.elapsed().as_secs_f64() * 1e3,
            sol.obj_val
        );
    }
}
