//! `cargo run --release --example instability_series -- PLAN [EVERY]`: the model's
//! linearised instability rate λ(t) along a plan (the constrained dynamics under the
//! plan's torques held fixed, as `simulate` reports it at mid-phase) every EVERY
//! seconds (default 0.02), and per 0.2 s window the open-loop amplification
//! exp(∫λ dt) that an error entering at the window's start undergoes by its end.
//! Beside λ: the stance bodies' drift per engine step of 1 ms, |FK(χ + h v) − FK(χ)|
//! with the plan's velocity `v` in Rapier's coordinates `χ` (base centre of mass,
//! angles), which Rapier integrates linearly (m, worst stance body). It peaks where
//! walk's bad windows take in their error (docs/replay.md, session 23), but
//! rooting the multibody at the stance foot, which removes it, made those windows
//! worse: a measure of how fast the stance chain moves, not a proven cause.
use multicontact::metrics::linearised::instability_rate;
use multicontact::model::kinematics::{contact_frame, forward_kinematics};
use multicontact::model::{Model, Workspace};
use multicontact::problem::Problem;
use multicontact::scalar::{Scalar, Taylor};
use multicontact::sim::reference::Reference;
use multicontact::sim::replay::windows;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let path = args.get(1).expect("PLAN");
    let every: f64 = args.get(2).map_or(0.02, |s| s.parse().expect("EVERY"));
    let (pf, sc) = multicontact::log::read::load_plan(std::path::Path::new(path)).expect("plan");
    let problem = Problem::new(sc).expect("problem");
    let mut r = Reference::new(&problem, &pf.parameters);
    let sc = &problem.sc;
    let mut ws = Workspace::<Taylor<f64, 3>>::new(&sc.model);
    let mut drift = |q: &[f64], qd: &[f64], phase: usize| -> f64 {
        let m: &Model = &sc.model;
        let c = m.links[m.base].com;
        // χ(s) = χ + s·v_χ, linear in s, then back to the base frame origin.
        let (sn, cs) = q[2].sin_cos();
        let rc = [cs * c[0] - sn * c[1], sn * c[0] + cs * c[1]];
        let vchi = [qd[0] - qd[2] * rc[1], qd[1] + qd[2] * rc[0]];
        let th = Taylor::from_coeffs([q[2], qd[2], 0.0]);
        let (st, ct) = th.sin_cos();
        let cx = Taylor::from_coeffs([q[0] + rc[0], vchi[0], 0.0]);
        let cy = Taylor::from_coeffs([q[1] + rc[1], vchi[1], 0.0]);
        let mut qt: Vec<Taylor<f64, 3>> = q
            .iter()
            .zip(qd)
            .map(|(&a, &b)| Taylor::from_coeffs([a, b, 0.0]))
            .collect();
        qt[0] = cx - (ct * Taylor::cst(c[0]) - st * Taylor::cst(c[1]));
        qt[1] = cy - (st * Taylor::cst(c[0]) + ct * Taylor::cst(c[1]));
        qt[2] = th;
        forward_kinematics(m, &mut ws, &qt);
        let h = 1e-3;
        sc.phases[phase]
            .stances
            .iter()
            .map(|s| {
                let f = contact_frame(m, &ws, s.body);
                // The second-order term of the step, h²·c₂ (angles integrate exactly).
                f[0].c[2].hypot(f[1].c[2]) * h * h
            })
            .fold(0.0, f64::max)
    };
    let mut rate = |t: f64| {
        let s = r.sample(t);
        (
            s.phase,
            instability_rate(sc, s.phase, &s.q, &s.qd, &s.tau),
            drift(&s.q, &s.qd, s.phase),
        )
    };
    let d = Reference::new(&problem, &pf.parameters).duration();
    let n = (d / every).floor() as usize;
    println!("t phase rate drift_per_step");
    for k in 0..=n {
        let t = k as f64 * every;
        let (p, l, d) = rate(t);
        println!("{t:.3} {p} {l:.1} {d:.2e}");
    }
    println!("window amplification (exp ∫λ dt, trapezoids at 5 ms)");
    for (a, b) in windows(d, 0.2) {
        let m = ((b - a) / 0.005).ceil() as usize;
        let h = (b - a) / m as f64;
        let ls: Vec<f64> = (0..=m).map(|i| rate(a + i as f64 * h).1.max(0.0)).collect();
        let integral: f64 = ls.windows(2).map(|w| 0.5 * (w[0] + w[1]) * h).sum();
        println!("{a:.1}-{b:.1} {:.0}", integral.exp());
    }
}
