//! The dynamics against independent references: the mass matrix, a hand-derived
//! double pendulum, conservation laws and the momentum balance.

use crate::util::{robot, Rng};
use multicontact::model::dynamics::{
    forward_dynamics, kinetic_energy, mass_matrix, momentum, potential_energy, rnea,
};
use multicontact::model::kinematics::{forward_kinematics, forward_velocities};
use multicontact::model::{Model, Workspace};
use multicontact::scalar::{Scalar, Taylor};

fn random_state(m: &Model, rng: &mut Rng) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let dof = m.dof();
    let mut q = rng.vec(dof, 1.2);
    q[0] += 0.5;
    q[1] += 1.0;
    (q, rng.vec(dof, 2.0), rng.vec(dof, 5.0))
}

#[test]
fn rnea_equals_mass_matrix_times_acceleration_plus_bias() {
    for name in ["walker", "climber"] {
        let m = robot(name);
        let dof = m.dof();
        let mut ws = Workspace::new(&m);
        let mut rng = Rng::new(7);
        for _ in 0..20 {
            let (q, qd, qdd) = random_state(&m, &mut rng);
            let mut d = vec![0.0; dof];
            let mut h = vec![0.0; dof];
            let mut mm = vec![0.0; dof * dof];
            rnea(&m, &mut ws, &q, &qd, &qdd, &mut d);
            rnea(&m, &mut ws, &q, &qd, &vec![0.0; dof], &mut h);
            mass_matrix(&m, &mut ws, &q, &mut mm);
            let scale = d.iter().fold(1.0f64, |a, x| a.max(x.abs()));
            for r in 0..dof {
                let mq: f64 = (0..dof).map(|c| mm[r * dof + c] * qdd[c]).sum();
                let err = (d[r] - (mq + h[r])).abs();
                assert!(
                    err < 1e-11 * scale,
                    "{name} row {r}: {} vs {}",
                    d[r],
                    mq + h[r]
                );
            }
            let mat = nalgebra::DMatrix::from_row_slice(dof, dof, &mm);
            assert!(
                (&mat - mat.transpose()).amax() < 1e-14,
                "{name}: M not symmetric"
            );
            let eig = mat.symmetric_eigen().eigenvalues;
            assert!(
                eig.min() > 1e-6,
                "{name}: M not positive definite ({})",
                eig.min()
            );
        }
    }
}

const PENDULUM: &str = r#"
name = "pendulum"
base = "anchor"
[[links]]
name = "anchor"
mass = 1.0
com = [0.0, 0.0]
inertia = 1.0
[[links]]
name = "upper"
parent = "anchor"
mass = 2.0
com = [0.0, -0.3]
inertia = 0.05
joint = { name = "j1", origin = [0.0, 0.0], position = [-3.0, 3.0], velocity = 10.0, torque = 100.0 }
[[links]]
name = "lower"
parent = "upper"
mass = 1.5
com = [0.0, -0.25]
inertia = 0.03
joint = { name = "j2", origin = [0.0, -0.7], position = [-3.0, 3.0], velocity = 10.0, torque = 100.0 }
"#;

#[test]
fn fixed_base_double_pendulum_matches_hand_derived_equations() {
    let m = Model::from_str("pendulum.toml", PENDULUM).unwrap();
    let (m1, lc1, i1, l1) = (2.0, 0.3, 0.05, 0.7);
    let (m2, lc2, i2) = (1.5, 0.25, 0.03);
    let g = m.gravity;
    let mut ws = Workspace::new(&m);
    let mut rng = Rng::new(3);
    for _ in 0..20 {
        let (q1, q2) = (rng.next() * 3.0, rng.next() * 3.0);
        let (v1, v2) = (rng.next() * 4.0, rng.next() * 4.0);
        let (a1, a2) = (rng.next() * 9.0, rng.next() * 9.0);
        // A fixed base: its coordinates and their derivatives are zero.
        let q = [0.0, 0.0, 0.0, q1, q2];
        let mut d = [0.0; 5];
        rnea(
            &m,
            &mut ws,
            &q,
            &[0.0, 0.0, 0.0, v1, v2],
            &[0.0, 0.0, 0.0, a1, a2],
            &mut d,
        );
        // Angles from the downward vertical, counter-clockwise (Spong et al., §7.3).
        let c2 = q2.cos();
        let m11 = i1 + i2 + m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2 + 2.0 * l1 * lc2 * c2);
        let m12 = i2 + m2 * (lc2 * lc2 + l1 * lc2 * c2);
        let m22 = i2 + m2 * lc2 * lc2;
        let hc = m2 * l1 * lc2 * q2.sin();
        let g1 = (m1 * lc1 + m2 * l1) * g * q1.sin() + m2 * lc2 * g * (q1 + q2).sin();
        let g2 = m2 * lc2 * g * (q1 + q2).sin();
        let tau1 = m11 * a1 + m12 * a2 - hc * (2.0 * v1 * v2 + v2 * v2) + g1;
        let tau2 = m12 * a1 + m22 * a2 + hc * v1 * v1 + g2;
        assert!(
            (d[3] - tau1).abs() < 1e-12 * (1.0 + tau1.abs()),
            "{} vs {tau1}",
            d[3]
        );
        assert!(
            (d[4] - tau2).abs() < 1e-12 * (1.0 + tau2.abs()),
            "{} vs {tau2}",
            d[4]
        );
    }
}

type State = (Vec<f64>, Vec<f64>);

fn rk4_step(m: &Model, ws: &mut Workspace<f64>, (q, v): &State, dt: f64) -> State {
    let tau = vec![0.0; m.dof()];
    let f = |ws: &mut Workspace<f64>, q: &[f64], v: &[f64]| forward_dynamics(m, ws, q, v, &tau);
    let axpy = |x: &[f64], a: f64, y: &[f64]| -> Vec<f64> {
        x.iter().zip(y).map(|(x, y)| x + a * y).collect()
    };
    let a1 = f(ws, q, v);
    let (q2, v2) = (axpy(q, dt / 2.0, v), axpy(v, dt / 2.0, &a1));
    let a2 = f(ws, &q2, &v2);
    let (q3, v3) = (axpy(q, dt / 2.0, &v2), axpy(v, dt / 2.0, &a2));
    let a3 = f(ws, &q3, &v3);
    let (q4, v4) = (axpy(q, dt, &v3), axpy(v, dt, &a3));
    let a4 = f(ws, &q4, &v4);
    let n = q.len();
    let mut qn = q.clone();
    let mut vn = v.clone();
    for i in 0..n {
        qn[i] += dt / 6.0 * (v[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i]);
        vn[i] += dt / 6.0 * (a1[i] + 2.0 * a2[i] + 2.0 * a3[i] + a4[i]);
    }
    (qn, vn)
}

fn energy(m: &Model, ws: &mut Workspace<f64>, (q, v): &State) -> f64 {
    forward_kinematics(m, ws, q);
    forward_velocities(m, ws, v);
    kinetic_energy(m, ws) + potential_energy(m, ws)
}

/// Linear momentum and angular momentum about the world origin (a fixed point).
fn world_momentum(m: &Model, ws: &mut Workspace<f64>, (q, v): &State) -> [f64; 3] {
    forward_kinematics(m, ws, q);
    forward_velocities(m, ws, v);
    let (l, kb) = momentum(m, ws);
    let pb = ws.links[m.base].pos;
    [l[0], l[1], kb + pb[0] * l[1] - pb[1] * l[0]]
}

fn free_flight_initial(m: &Model) -> State {
    let mut rng = Rng::new(11);
    let mut q = rng.vec(m.dof(), 0.8);
    q[1] += 1.5;
    (q, rng.vec(m.dof(), 1.5))
}

#[test]
fn free_floating_climber_conserves_energy() {
    let m = robot("climber");
    let mut ws = Workspace::new(&m);
    let mut s = free_flight_initial(&m);
    let e0 = energy(&m, &mut ws, &s);
    let dt = 2e-4;
    let mut worst: f64 = 0.0;
    for _ in 0..(2.0 / dt) as usize {
        s = rk4_step(&m, &mut ws, &s, dt);
        worst = worst.max((energy(&m, &mut ws, &s) - e0).abs());
    }
    assert!(
        worst / e0.abs() < 1e-8,
        "relative energy drift {:.3e} (E0 = {e0})",
        worst / e0.abs()
    );
}

#[test]
fn free_floating_climber_without_gravity_conserves_momentum() {
    let m = robot("climber").with_gravity(0.0);
    let mut ws = Workspace::new(&m);
    let mut s = free_flight_initial(&m);
    let e0 = energy(&m, &mut ws, &s);
    let p0 = world_momentum(&m, &mut ws, &s);
    let dt = 2e-4;
    for _ in 0..(2.0 / dt) as usize {
        s = rk4_step(&m, &mut ws, &s, dt);
    }
    let p1 = world_momentum(&m, &mut ws, &s);
    let e1 = energy(&m, &mut ws, &s);
    for k in 0..3 {
        assert!(
            (p1[k] - p0[k]).abs() < 1e-9 * (1.0 + p0[k].abs()),
            "momentum[{k}]: {} -> {}",
            p0[k],
            p1[k]
        );
    }
    assert!(
        (e1 - e0).abs() < 1e-8 * e0.abs(),
        "kinetic energy {e0} -> {e1}"
    );
    // Not a vacuous check: the motion really moved the joints and the base.
    assert!((s.0[5] - free_flight_initial(&m).0[5]).abs() > 0.1);
}

/// `D_b = dL/dt + M g ŷ` and `D_b[θ] = dK_b/dt + v_b × L + g Σ mᵢ (cᵢ − p_b)ₓ`, with the
/// time derivatives taken by Taylor-mode AD along a polynomial trajectory.
#[test]
fn base_rows_are_the_momentum_balance() {
    const N: usize = 4;
    type T = Taylor<f64, N>;
    for name in ["walker", "climber"] {
        let m = robot(name);
        let dof = m.dof();
        let mut rng = Rng::new(5);
        let c0 = rng.vec(dof, 1.0);
        let c1 = rng.vec(dof, 1.5);
        let c2 = rng.vec(dof, 2.0);
        // q(t) = c0 + c1 t + c2 t², expanded at t = 0.
        let q: Vec<T> = (0..dof)
            .map(|i| T::from_coeffs([c0[i], c1[i], c2[i], 0.0]))
            .collect();
        let qd: Vec<T> = q.iter().map(|x| x.d_dt()).collect();
        let mut wt = Workspace::<T>::new(&m);
        forward_kinematics(&m, &mut wt, &q);
        forward_velocities(&m, &mut wt, &qd);
        let (l, kb) = momentum(&m, &wt);
        let com = multicontact::model::dynamics::center_of_mass(&m, &wt);
        let pb = [q[0].c[0], q[1].c[0]];
        let vb = [c1[0], c1[1]];
        let mt = m.total_mass();
        let want = [
            l[0].c[1],
            l[1].c[1] + mt * m.gravity,
            kb.c[1]
                + (vb[0] * l[1].c[0] - vb[1] * l[0].c[0])
                + m.gravity * mt * (com[0].c[0] - pb[0]),
        ];
        let mut d = vec![0.0; dof];
        let mut ws = Workspace::new(&m);
        let qdd: Vec<f64> = c2.iter().map(|c| 2.0 * c).collect();
        rnea(&m, &mut ws, &c0, &c1, &qdd, &mut d);
        for k in 0..3 {
            assert!(
                (d[k] - want[k]).abs() < 1e-10 * (1.0 + want[k].abs()),
                "{name} base row {k}: {} vs {}",
                d[k],
                want[k]
            );
        }
        assert!(want.iter().all(|w| w.re().is_finite()));
    }
}
