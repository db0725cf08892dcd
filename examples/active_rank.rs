//! `cargo run --release --example active_rank -- PLAN.json [TOL]`: whether the rows
//! active at a saved plan (the equalities, and the inequalities within TOL of their
//! bound, scaled; default 1e-7) can be met to first order by a short step: the
//! singular values of their scaled Jacobian over the variables off their bounds, the
//! least-squares step that zeroes every active row, and the rows of the weakest
//! directions. A solver whose QP keeps the whole violation as slack at small radii,
//! while a large region removes it, sits where these rows are nearly dependent.

use multicontact::planner::PlanFile;
use multicontact::problem::Problem;
use nalgebra::DVector;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let Some(path) = args.get(1) else {
        eprintln!("usage: active_rank PLAN.json [TOL]");
        std::process::exit(2);
    };
    let tol: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1e-7);
    let (pf, sc) = PlanFile::load(std::path::Path::new(path)).expect("plan");
    let pb = Problem::new(sc).expect("problem");
    let x = pb.variables(&pf.parameters);
    let ev = pb.evaluate(&x, true);
    let scaled = |i: usize| ev.values[i] / pb.rows[i].scale;
    let active: Vec<usize> = (0..pb.rows.len())
        .filter(|&i| pb.rows[i].equality || scaled(i) > -tol)
        .collect();
    let (lo, hi) = (pb.lower(), pb.upper());
    let free: Vec<usize> = (0..x.len())
        .filter(|&c| {
            x[c] - lo[c] > 1e-9 * (1.0 + lo[c].abs()) && hi[c] - x[c] > 1e-9 * (1.0 + hi[c].abs())
        })
        .collect();
    let j = pb.scaled_jacobian(&ev, &active, &free);
    let g = DVector::from_iterator(active.len(), active.iter().map(|&i| scaled(i)));
    let n_eq = active.iter().filter(|&&i| pb.rows[i].equality).count();
    println!(
        "{} active rows ({n_eq} equalities), {} free variables of {}, largest |g| {:.3e}",
        active.len(),
        free.len(),
        x.len(),
        g.amax()
    );
    let svd = j.clone().svd(true, true);
    let smax = svd.singular_values.max();
    let mut order: Vec<usize> = (0..svd.singular_values.len()).collect();
    order.sort_by(|&a, &b| svd.singular_values[a].total_cmp(&svd.singular_values[b]));
    println!(
        "σmax {smax:.3e}; smallest: {}",
        order
            .iter()
            .take(8)
            .map(|&k| format!("{:.2e}", svd.singular_values[k]))
            .collect::<Vec<_>>()
            .join(" ")
    );
    for cut in [1e-12, 1e-8, 1e-6, 1e-4] {
        let d = svd.solve(&(-&g), cut * smax).expect("svd with u and v");
        let res = &j * &d + &g;
        let k = res.iamax();
        println!(
            "cut {cut:.0e} of σmax: |d|∞ {:.3e}, residual |J d + g|∞ {:.3e} at {}",
            d.amax(),
            res[k].abs(),
            pb.rows[active[k]].label
        );
    }
    let u = svd.u.as_ref().expect("u");
    for &k in order.iter().take(4) {
        let mut w: Vec<(f64, usize)> = (0..active.len()).map(|r| (u[(r, k)].abs(), r)).collect();
        w.sort_by(|a, b| b.0.total_cmp(&a.0));
        println!(
            "σ = {:.2e} (g along it {:.2e}):",
            svd.singular_values[k],
            u.column(k).dot(&g)
        );
        for (v, r) in w.iter().take(6) {
            let info = &pb.rows[active[*r]];
            println!(
                "  {v:.3}  {:<9} phase {} interval {:?}  {}  ({:.2e})",
                info.family.name(),
                info.phase,
                info.interval,
                info.label,
                g[*r]
            );
        }
    }
}
