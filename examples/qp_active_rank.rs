//! `cargo run --release --example qp_active_rank -- QP.json [THRESHOLD]`: solves a QP
//! dumped by the planner (`MULTICONTACT_QP_DUMP=DIR`, see `qp_settings.rs`) with the
//! planner's robust settings, takes the equality rows and the active inequality rows at
//! the solution, and prints the smallest singular values of those rows (each scaled to
//! unit length) and the labels of the rows in the near-null combinations (singular
//! values below THRESHOLD, default 1e-10). A dependent active set is what made Clarabel
//! fail on walk's QPs: a two-sided bound's two copies of one remainder, a stance point's
//! unilateral row beside its cone rows (session 12).
use clarabel::solver::{DefaultSolver, IPSolver};
use multicontact::solver::qp::{robust_settings, Qp};
use nalgebra::DMatrix;

fn main() {
    let mut args = std::env::args().skip(1);
    let path = args.next().expect("QP.json");
    let threshold: f64 = args.next().map_or(1e-10, |t| t.parse().expect("THRESHOLD"));
    let qp: Qp = serde_json::from_reader(std::io::BufReader::new(
        std::fs::File::open(&path).expect("open"),
    ))
    .expect("parse");
    let (n, m_eq, m_in) = (qp.n, qp.b_eq.len(), qp.b_in.len());
    let (p, a, b, cones) = qp.clarabel_data();
    let mut s = DefaultSolver::new(&p, &qp.q, &a, &b, &cones, robust_settings()).expect("solver");
    s.solve();
    let x = &s.solution.x;
    let z = &s.solution.z;
    println!(
        "{n} variables, {m_eq} equalities, {m_in} inequalities: {:?} in {} iterations",
        s.solution.status, s.solution.iterations
    );
    // Rows as sparse lists, inequality slacks at the solution.
    let mut rows: Vec<Vec<(usize, f64)>> = vec![Vec::new(); m_eq + m_in];
    for &(r, c, v) in &qp.eq {
        rows[r].push((c, v));
    }
    for &(r, c, v) in &qp.ineq {
        rows[m_eq + r].push((c, v));
    }
    let mut picked: Vec<usize> = (0..m_eq).collect();
    for k in 0..m_in {
        let ax: f64 = rows[m_eq + k].iter().map(|&(c, v)| v * x[c]).sum();
        if qp.b_in[k] - ax < 1e-7 * (1.0 + qp.b_in[k].abs()) {
            picked.push(m_eq + k);
        }
    }
    println!("{} active inequalities", picked.len() - m_eq);
    let mut mat = DMatrix::<f64>::zeros(picked.len(), n);
    for (i, &r) in picked.iter().enumerate() {
        for &(c, v) in &rows[r] {
            mat[(i, c)] += v;
        }
        let norm = mat.row(i).norm();
        if norm > 0.0 {
            mat.row_mut(i).scale_mut(1.0 / norm);
        }
    }
    // Left singular vectors of the rows: the SVD of the transpose has them as V.
    let svd = mat.transpose().svd(false, true);
    let vt = svd.v_t.expect("singular vectors");
    let mut order: Vec<usize> = (0..svd.singular_values.len()).collect();
    order.sort_by(|&i, &j| svd.singular_values[i].total_cmp(&svd.singular_values[j]));
    let smallest: Vec<String> = order
        .iter()
        .take(10)
        .map(|&i| format!("{:.2e}", svd.singular_values[i]))
        .collect();
    println!("smallest singular values: {}", smallest.join(" "));
    let label = |r: usize| -> String {
        if r < m_eq {
            format!("EQ {}", qp.eq_labels.get(r).map_or("?", |s| s.as_str()))
        } else {
            let k = r - m_eq;
            format!(
                "IN {} (multiplier {:.2e})",
                qp.in_labels.get(k).map_or("?", |s| s.as_str()),
                z[r]
            )
        }
    };
    for &i in order
        .iter()
        .take_while(|&&i| svd.singular_values[i] < threshold)
    {
        println!("combination at {:.2e}:", svd.singular_values[i]);
        let u = vt.row(i);
        let mut terms: Vec<(usize, f64)> = u
            .iter()
            .enumerate()
            .filter(|(_, w)| w.abs() > 1e-3)
            .map(|(k, &w)| (k, w))
            .collect();
        terms.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
        for (k, w) in terms.into_iter().take(12) {
            println!("  {w:+.3}  {}", label(picked[k]));
        }
    }
}
