//! `cargo run --release --example instability_series -- PLAN [EVERY]`: the model's
//! linearised instability rate λ(t) along a plan (the constrained dynamics under the
//! plan's torques held fixed, as `simulate` reports it at mid-phase) every EVERY
//! seconds (default 0.02), and per 0.2 s window the open-loop amplification
//! exp(∫λ dt) that an error entering at the window's start undergoes by its end.
use multicontact::metrics::linearised::instability_rate;
use multicontact::problem::Problem;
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
    let mut rate = |t: f64| {
        let s = r.sample(t);
        (s.phase, instability_rate(sc, s.phase, &s.q, &s.qd, &s.tau))
    };
    let d = Reference::new(&problem, &pf.parameters).duration();
    let n = (d / every).floor() as usize;
    println!("t phase rate");
    for k in 0..=n {
        let t = k as f64 * every;
        let (p, l) = rate(t);
        println!("{t:.3} {p} {l:.1}");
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
