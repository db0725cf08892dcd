//! `cargo run --release --example eq_newton -- PLAN.json [ITERATIONS]`: minimum-norm
//! Newton steps on the scaled equality rows alone from a saved plan (inequalities
//! ignored), printing the worst equality each step: quadratic decrease says the
//! equalities are regular there; a fixed ratio says their Jacobian is singular along
//! the correction (a double root), and any solver's steps will only halve them.
use multicontact::planner::PlanFile;
use multicontact::problem::Problem;
use nalgebra::DVector;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let path = args
        .get(1)
        .expect("usage: eq_newton PLAN.json [ITERATIONS]");
    let its: usize = args.get(2).map_or(6, |s| s.parse().expect("ITERATIONS"));
    let (pf, sc) = PlanFile::load(std::path::Path::new(path)).expect("plan");
    let pb = Problem::new(sc).expect("problem");
    let eq: Vec<usize> = (0..pb.rows.len())
        .filter(|&i| pb.rows[i].equality)
        .collect();
    let mut p = pf.parameters.clone();
    let np = pb.n_params();
    for it in 0..=its {
        let ev = pb.evaluate(&pb.variables(&p), true);
        let g = DVector::from_iterator(
            eq.len(),
            eq.iter().map(|&i| ev.values[i] / pb.rows[i].scale),
        );
        let (worst, wi) = eq
            .iter()
            .map(|&i| (ev.values[i].abs() / pb.rows[i].scale, i))
            .fold((0.0, 0), |a, b| if b.0 > a.0 { b } else { a });
        println!(
            "{it}: worst {worst:.3e} ({} {}), cost {:.8}",
            pb.rows[wi].family.name(),
            pb.rows[wi].label,
            ev.cost
        );
        if it == its {
            break;
        }
        let (_, j) = pb.scaled_equality_jacobian(&ev);
        let svd = j.svd(true, true);
        let d = svd.solve(&(-g), 1e-10).expect("svd");
        for k in 0..np {
            p[k] += d[k];
        }
    }
}
