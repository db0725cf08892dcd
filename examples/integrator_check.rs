//! `cargo run --release --example integrator_check -- [DT] [SPEED]`: how closely Rapier's
//! multibody step follows a prescribed smooth joint motion of the walker with its base
//! pinned (no contact), fed (a) inverse dynamics sampled at each step's start, with the
//! velocity half a step back, or (b) the discretisation-consistent torque of
//! `--feed-forward consistent` (inverse dynamics at the sample with the forward
//! difference as velocity and the second difference as acceleration, backward-difference
//! start), or (c) the same with the backward difference as velocity. Prints the largest
//! joint error over 0.2 s. The world has the replay's default explicit velocity-product
//! forces (session 29), for which (c) is the consistent torque and meets every sample to
//! round-off; `MULTICONTACT_IMPLICIT_CORIOLIS=1` gives stock Rapier's implicit ones,
//! which (b) was written for (1.46e-3 rad at 3 rad/s, 1 ms). `integrator_check DT SPEED one|one-vplus`: one step's
//! acceleration error per joint instead.
use multicontact::model::dynamics::rnea;
use multicontact::model::{Model, Workspace};
use multicontact::sim::world::{World, WorldSettings};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let h: f64 = args.get(1).map_or(1e-3, |s| s.parse().expect("DT"));
    let speed: f64 = args.get(2).map_or(3.0, |s| s.parse().expect("SPEED"));
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/robots/walker.toml");
    let m = Model::load(std::path::Path::new(path)).unwrap();
    let (dof, nj) = (m.dof(), m.n_joints());
    // q_j(t) = c_j + a_j sin(w_j t + p_j), with peak rates `speed`.
    let w: Vec<f64> = (0..nj).map(|j| 6.0 + 2.0 * j as f64).collect();
    let q = |t: f64, d: usize| -> Vec<f64> {
        let mut out = vec![0.0; dof];
        out[1] = 1.0;
        for j in 0..nj {
            let (a, wj, p) = (speed / w[j], w[j], 0.7 * j as f64);
            let x = wj * t + p;
            out[3 + j] = match d {
                0 => 0.2 * (j as f64 - 2.5) / 3.0 + a * x.sin(),
                1 => a * wj * x.cos(),
                _ => -a * wj * wj * x.sin(),
            };
            if d > 0 {
                out[1] = 0.0;
            }
        }
        out
    };
    let implicit_coriolis = std::env::var_os("MULTICONTACT_IMPLICIT_CORIOLIS").is_some();
    let settings = WorldSettings {
        dt: h,
        substeps: 1,
        fixed_base: true,
        implicit_coriolis,
        ..Default::default()
    };
    let mut ws = Workspace::<f64>::new(&m);
    let n = (0.2 / h).round() as usize;
    if let Some(mode) = args.get(3).filter(|a| a.starts_with("one")) {
        let t = 0.05;
        one_step(&m, h, &q(t, 0), &q(t, 1), &q(t, 2), mode == "one-vplus");
        return;
    }
    for variant in ["sampled", "consistent", "backward"] {
        let consistent = variant != "sampled";
        let mut world = World::new(&m, &[], 1.0, settings);
        let v0: Vec<f64> = if consistent {
            let (a, b) = (q(0.0, 0), q(-h, 0));
            (0..dof).map(|i| (a[i] - b[i]) / h).collect()
        } else {
            let (v, a) = (q(0.0, 1), q(0.0, 2));
            (0..dof).map(|i| v[i] - 0.5 * h * a[i]).collect()
        };
        world.set_state(&q(0.0, 0), &v0);
        let mut worst = 0.0f64;
        for k in 0..n {
            let t = k as f64 * h;
            let (qq, qd, qdd) = if consistent {
                let (p, c, x) = (q(t - h, 0), q(t, 0), q(t + h, 0));
                let vp: Vec<f64> = if variant == "backward" {
                    (0..dof).map(|i| (c[i] - p[i]) / h).collect()
                } else {
                    (0..dof).map(|i| (x[i] - c[i]) / h).collect()
                };
                let a: Vec<f64> = (0..dof)
                    .map(|i| (x[i] - 2.0 * c[i] + p[i]) / (h * h))
                    .collect();
                (c, vp, a)
            } else {
                (q(t, 0), q(t, 1), q(t, 2))
            };
            let mut d = vec![0.0; dof];
            rnea(&m, &mut ws, &qq, &qd, &qdd, &mut d);
            world.set_torques(&m, &d[3..]);
            world.step();
            let got = world.positions();
            let want = q(t + h, 0);
            for j in 0..nj {
                worst = worst.max((got[3 + j] - want[3 + j]).abs());
            }
        }
        println!(
            "dt {h:e}, peak rate {speed} rad/s, {}: largest joint error over 0.2 s {worst:.3e} rad",
            variant
        );
    }
}

/// One step from an exact state `(q, v)` fed `τ = M a + c(q, v) + g(q)` (or with `c` at
/// `v + h a`, the linearly implicit form): Rapier's acceleration `(v⁺ − v)/h` against
/// `a`, beside the Coriolis acceleration `M⁻¹c`.
pub fn one_step(m: &Model, h: f64, q: &[f64], v: &[f64], a: &[f64], at_v_plus: bool) {
    use multicontact::model::dynamics::mass_matrix;
    let (dof, nj) = (m.dof(), m.n_joints());
    let mut ws = Workspace::<f64>::new(m);
    let settings = WorldSettings {
        dt: h,
        substeps: 1,
        fixed_base: true,
        ..Default::default()
    };
    let mut world = World::new(m, &[], 1.0, settings);
    world.set_state(q, v);
    let mut d = vec![0.0; dof];
    let at: Vec<f64> = if at_v_plus {
        (0..dof).map(|i| v[i] + h * a[i]).collect()
    } else {
        v.to_vec()
    };
    rnea(m, &mut ws, q, &at, a, &mut d);
    world.set_torques(m, &d[3..]);
    world.step();
    let vp = world.velocities();
    let mut c = vec![0.0; dof];
    let mut g = vec![0.0; dof];
    rnea(m, &mut ws, q, v, &vec![0.0; dof], &mut c);
    rnea(m, &mut ws, q, &vec![0.0; dof], &vec![0.0; dof], &mut g);
    let mut mm = vec![0.0; dof * dof];
    mass_matrix(m, &mut ws, q, &mut mm);
    let mj = nalgebra::DMatrix::from_fn(nj, nj, |r, cc| mm[(3 + r) * dof + 3 + cc]);
    let cor = nalgebra::DVector::from_fn(nj, |r, _| c[3 + r] - g[3 + r]);
    let mc = mj.cholesky().unwrap().solve(&cor);
    for j in 0..nj {
        let ar = (vp[3 + j] - v[3 + j]) / h;
        println!(
            "joint {j}: rapier a {ar:+.5} plan a {:+.5} error {:+.3e}  M⁻¹c {:+.3e}",
            a[3 + j],
            ar - a[3 + j],
            mc[j]
        );
    }
}
