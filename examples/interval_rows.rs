//! `cargo run --release --example interval_rows -- PLAN.json PHASE INTERVAL LABEL`: the
//! inequality rows of one interval whose label contains LABEL (Bernstein rows with the
//! remainder estimate, then the exact end values), beside 41 dense samples of the
//! function, to see where the Taylor model misses what the dense verifier finds.
use multicontact::planner::PlanFile;
use multicontact::problem::motion::At;
use multicontact::problem::{BlockKind, Problem};
fn main() {
    let a: Vec<String> = std::env::args().collect();
    if a.len() < 5 {
        eprintln!("usage: interval_rows PLAN.json PHASE INTERVAL LABEL");
        std::process::exit(2);
    }
    let (pf, sc) = PlanFile::load(std::path::Path::new(&a[1])).unwrap_or_else(|e| {
        eprintln!("error: {e}");
        std::process::exit(e.exit_code())
    });
    let pb = Problem::new(sc).unwrap();
    let p = &pb.variables(&pf.parameters);
    let phase: usize = a[2].parse().unwrap();
    let interval: usize = a[3].parse().unwrap();
    let want = &a[4];
    let ev = pb.evaluate(p, false);
    let b = pb
        .blocks
        .iter()
        .find(|b| b.kind == BlockKind::Interval { phase, interval })
        .unwrap();
    let (s0, s1) = pb.map.phases[phase].spline.interval_bounds(interval);
    for (f, rows) in pb.inequality_function_rows(b).into_iter().enumerate() {
        let rows: Vec<usize> = rows.collect();
        let label = &pb.rows[rows[0]].label;
        if !label.contains(want.as_str()) {
            continue;
        }
        let vals: Vec<String> = rows
            .iter()
            .map(|&r| format!("{:+.2}", ev.values[r]))
            .collect();
        let mut dense = Vec::new();
        for j in 0..=40 {
            let s = s0 + (s1 - s0) * j as f64 / 40.0;
            let (g, _) = pb.functions_at(
                p,
                At {
                    phase,
                    interval,
                    s0: s,
                    half: 0.0,
                },
            );
            dense.push(g[f]);
        }
        let dmax = dense.iter().cloned().fold(f64::MIN, f64::max);
        println!("{label}: rows [{}]", vals.join(" "));
        println!(
            "   dense max {dmax:+.3}; samples {:?}",
            dense
                .iter()
                .step_by(4)
                .map(|x| format!("{x:+.2}"))
                .collect::<Vec<_>>()
        );
    }
}
