//! `cargo run --release --example swing_reach -- SCENARIO PHASE LO HI [STARTS]`: at every
//! 0.05 rad from LO to HI, whether `PHASE` has a posture with its base at that angle
//! (stances met, joints in bounds, every other link clear of the surfaces), from the
//! last posture found and up to STARTS random starts (default `reach::STARTS`). Shows
//! which base angles a phase can take: `check` reports a swing whose neighbours'
//! postures cannot be joined (docs/cartwheel.md).
use multicontact::model::reach::{posture_at_angle, Starts, ANGLE_STEP, STARTS};
use multicontact::model::Scenario;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let arg = |i: usize, what: &str| -> String {
        args.get(i).cloned().unwrap_or_else(|| {
            eprintln!("usage: swing_reach SCENARIO PHASE LO HI [STARTS] (missing {what})");
            std::process::exit(2)
        })
    };
    let sc = Scenario::load(std::path::Path::new(&arg(1, "SCENARIO"))).unwrap_or_else(|e| {
        eprintln!("error: {e}");
        std::process::exit(2)
    });
    let num = |i: usize, what: &str| -> f64 { arg(i, what).parse().expect(what) };
    let phase = &sc.phases[num(2, "PHASE") as usize];
    let (lo, hi) = (num(3, "LO"), num(4, "HI"));
    let starts = args.get(5).map_or(STARTS, |s| s.parse().expect("STARTS"));
    let mut rng = Starts::new(1);
    let mut last: Option<Vec<f64>> = None;
    let n = ((hi - lo) / ANGLE_STEP).ceil().max(1.0) as usize;
    let mut barred = Vec::new();
    for i in 0..=n {
        let angle = lo + (hi - lo) * i as f64 / n as f64;
        let seeds: Vec<&[f64]> = last.iter().map(|q| &q[3..]).collect();
        match posture_at_angle(&sc, phase, angle, 0.0, &seeds, starts, &mut rng) {
            Some(q) => {
                println!(
                    "{angle:+.3} rad: posture, base ({:+.3}, {:+.3})",
                    q[0], q[1]
                );
                last = Some(q);
            }
            None => {
                println!("{angle:+.3} rad: none in {starts} starts");
                barred.push(angle);
            }
        }
    }
    println!(
        "{} of {} angles without a posture: {barred:.3?}",
        barred.len(),
        n + 1
    );
}
