//! `cargo run --release --example eq_rank -- PLAN.json`: singular values of the scaled
//! equality Jacobian at a saved plan, to see whether the equalities are independent, and
//! whether their linearisation can be met: the least-squares step with singular values
//! below a cut dropped, its length and the residual it leaves.

use multicontact::planner::PlanFile;
use multicontact::problem::Problem;

fn main() {
    let path = std::env::args().nth(1).expect("usage: eq_rank PLAN.json");
    let (x, pb) = if path.ends_with(".toml") {
        let sc =
            multicontact::model::Scenario::load(std::path::Path::new(&path)).expect("scenario");
        let pb = Problem::new(sc).expect("problem");
        (
            pb.initial_guess(multicontact::problem::init::Init::Posture),
            pb,
        )
    } else {
        let (pf, sc) = PlanFile::load(std::path::Path::new(&path)).expect("plan");
        (pf.parameters, Problem::new(sc).expect("problem"))
    };
    let ev = pb.evaluate(&pb.variables(&x), true);
    let (eq, j) = pb.scaled_equality_jacobian(&ev);
    let svd = j.clone().svd(false, true);
    let mut s: Vec<f64> = svd.singular_values.iter().copied().collect();
    s.sort_by(|a, b| b.total_cmp(a));
    println!("{} equality rows, {} parameters", eq.len(), pb.n_params());
    let smax = s[0];
    for (k, v) in s.iter().enumerate() {
        if k < 3 || k + 40 >= s.len() {
            println!("σ[{k}] = {v:.3e}  ({:.1e} of σmax)", v / smax);
        }
    }
    let g = nalgebra::DVector::from_iterator(
        eq.len(),
        eq.iter().map(|&i| ev.values[i] / pb.rows[i].scale),
    );
    let full = j.clone().svd(true, true);
    for cut in [1e-10, 1e-6, 1e-4] {
        let d = full.solve(&(-&g), cut * smax).expect("svd with u and v");
        let res = &j * &d + &g;
        println!(
            "cut {cut:.0e} of σmax: step |d|∞ {:.3e}, residual |J d + g|∞ {:.3e} (|g|∞ {:.3e})",
            d.amax(),
            res.amax(),
            g.amax()
        );
    }
    // Rows that take part in the weakest directions: left singular vectors of J.
    let svd_u = j.svd(true, false);
    let u = svd_u.u.unwrap();
    let mut order: Vec<usize> = (0..svd_u.singular_values.len()).collect();
    order.sort_by(|&a, &b| svd_u.singular_values[a].total_cmp(&svd_u.singular_values[b]));
    for &k in order.iter().take(10) {
        let mut w: Vec<(f64, usize)> = (0..eq.len()).map(|r| (u[(r, k)].abs(), eq[r])).collect();
        w.sort_by(|a, b| b.0.total_cmp(&a.0));
        println!("σ = {:.2e}:", svd_u.singular_values[k]);
        for (v, i) in w.iter().take(5) {
            let row = &pb.rows[*i];
            println!(
                "  {v:.3}  phase {} interval {:?}  {} {}",
                row.phase,
                row.interval,
                row.family.name(),
                row.label
            );
        }
    }
}
