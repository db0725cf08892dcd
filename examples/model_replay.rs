//! `cargo run --release --example model_replay -- PLAN T0 T1 [H] [rk4|engine|lag|velocity|targeted]`:
//! the plan's window `[T0, T1]` replayed by the model's own constrained dynamics instead
//! of Rapier (`multicontact::sim::ideal`), printing the drift from the plan every 10 ms.
//! `rk4` (the default) measures the plan's consistency with its own dynamics; `engine`
//! is an ideal time-stepping engine (semi-implicit Euler, the torque sampled at each
//! step's start, the velocity started half a step back, exact contacts); `lag` that
//! engine fed the lag-corrected torque; `velocity` that engine with Rapier's kind of
//! contact (velocity level: each step brings the stance bodies to rest); `targeted` that
//! contact aimed at the plan's `J(q_k) q̇(t_k + h/2)` instead of rest. Against
//! `simulate`'s windows they separate what the discretisation costs any such engine
//! from what Rapier adds (docs/replay.md, sessions 24, 25 and 27).
use multicontact::problem::Problem;
use multicontact::sim::ideal::{replay_window, Integrator};
use multicontact::sim::reference::Reference;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let path = args.get(1).expect("PLAN");
    let t0: f64 = args.get(2).expect("T0").parse().expect("T0");
    let t1: f64 = args.get(3).expect("T1").parse().expect("T1");
    let h: f64 = args.get(4).map_or(1e-3, |s| s.parse().expect("H"));
    let integrator = match args.get(5).map_or("rk4", |s| s.as_str()) {
        "rk4" => Integrator::Rk4,
        "engine" => Integrator::Engine,
        "lag" => Integrator::EngineLagCorrected,
        "velocity" => Integrator::EngineVelocityContact,
        "targeted" => Integrator::EngineVelocityContactTargeted,
        other => panic!("unknown integrator {other}: rk4, engine, lag, velocity or targeted"),
    };
    let (pf, sc) = multicontact::log::read::load_plan(std::path::Path::new(path)).expect("plan");
    let problem = Problem::new(sc).expect("problem");
    let mut r = Reference::new(&problem, &pf.parameters);
    let every = ((0.01 / h).round() as usize).max(1);
    let mut k = 0;
    let end = replay_window(&mut r, t0, t1, h, integrator, |t, d| {
        k += 1;
        if k % every == 0 {
            println!(
                "{t:.3} base {:.3e} m angle {:.3e} rad joints {:.3e} rad",
                d.base_position, d.base_angle, d.joint
            );
        }
    });
    println!(
        "end: base {:.3e} m angle {:.3e} rad joints {:.3e} rad",
        end.base_position, end.base_angle, end.joint
    );
}
