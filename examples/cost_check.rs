//! `cargo run --release --example cost_check -- PLAN.json`: the plan's cost ∫Στ² dt per
//! interval by the planner's Gauss-Legendre rule (`GAUSS_LEGENDRE`) against Simpson's
//! rule on 2 000 panels (the integrand sampled from the plan itself); prints the intervals where the
//! two differ by more than 0.1 % and the totals. Shows how far the solver's quadrature
//! is from the integral it stands for (docs/planner.md, session 22).
use multicontact::planner::PlanFile;
use multicontact::problem::transcription::GAUSS_LEGENDRE;
use multicontact::problem::Problem;
use multicontact::sim::reference::Reference;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let path = args.get(1).expect("usage: cost_check PLAN.json");
    let (pf, sc) = PlanFile::load(std::path::Path::new(path)).expect("plan");
    let problem = Problem::new(sc).expect("problem");
    let mut r = Reference::new(&problem, &pf.parameters);
    let starts = r.phase_starts().to_vec();
    let durs = r.phase_durations().to_vec();
    let (mut tg, mut ts) = (0.0, 0.0);
    for (k, (&t0, &d)) in starts.iter().zip(&durs).enumerate() {
        let sp = &problem.map.phases[k].spline;
        for i in 0..problem.sc.phases[k].intervals {
            let (s0, s1) = sp.interval_bounds(i);
            let (a, b) = (t0 + s0 * d, t0 + s1 * d);
            let mut f = |t: f64| {
                let s = r.sample(t.min(r.duration() - 1e-12));
                s.tau.iter().map(|x| x * x).sum::<f64>()
            };
            let g: f64 = GAUSS_LEGENDRE
                .iter()
                .map(|(x, w)| 0.5 * w * (b - a) * f(a + 0.5 * (x + 1.0) * (b - a)))
                .sum();
            let n = 2000;
            let h = (b - a) / n as f64;
            let mut simp = f(a) + f(b - 1e-12);
            for j in 1..n {
                simp += if j % 2 == 1 { 4.0 } else { 2.0 } * f(a + j as f64 * h);
            }
            simp *= h / 3.0;
            tg += g;
            ts += simp;
            if (g - simp).abs() > 1e-3 * simp.abs().max(1.0) {
                println!(
                    "phase {k} interval {i} [{a:.3},{b:.3}] Gauss-Legendre {g:.4} ({:+.2e}) Simpson {simp:.4}",
                    (g - simp) / simp
                );
            }
        }
    }
    println!(
        "total: Gauss-Legendre {tg:.4} ({:+.3e}) Simpson {ts:.4}",
        (tg - ts) / ts
    );
}
