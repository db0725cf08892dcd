//! A window of the plan replayed by the model's own constrained dynamics instead of
//! Rapier: the stance bodies of each instant held by bilateral constraints, the plan's
//! torques, no contact model. It is the yardstick for the engine's replay.
//!
//! - [`Integrator::Rk4`], with the torque at the exact times, measures the plan's
//!   consistency with its own dynamics (walk's converged plan: 5e-8 rad after 0.2 s).
//! - [`Integrator::Engine`] is an *ideal* time-stepping engine: semi-implicit Euler with
//!   the torque sampled at each step's start and the velocity started half a step back,
//!   as `simulate` feeds Rapier, but with exact contacts. What it drifts, any such
//!   engine drifts; what Rapier drifts beyond it is Rapier's.
//! - [`Integrator::EngineLagCorrected`] is that engine fed [`lag_corrected_torque`].
//! - [`Integrator::EngineVelocityContact`] has contacts at the velocity level, as
//!   Rapier's, and [`Integrator::EngineVelocityContactTargeted`] the same contacts
//!   aimed at the velocity the plan's stance frames have through the step's start
//!   Jacobian: what a velocity-level contact costs, and what removes it.

use super::reference::Reference;
use crate::metrics::step::{drift, Drift};
use crate::model::constrained::{
    constrained_acceleration, constraint_jacobian, contact_projected_velocity,
};
use nalgebra::{DMatrix, DVector};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Integrator {
    /// Classical Runge-Kutta, the torque at the stage times.
    Rk4,
    /// Semi-implicit Euler: `v⁺ = v + h a(q, v, τ(t))`, `q⁺ = q + h v⁺`, started at
    /// `q̇(t₀) − h/2·q̈(t₀)`.
    Engine,
    /// As `Engine`, fed [`lag_corrected_torque`].
    EngineLagCorrected,
    /// As `Engine`, but its contacts at the velocity level as Rapier's are: each step
    /// brings the stance bodies to rest at the step's start configuration
    /// (`J(q) v⁺ = 0`), with no position correction.
    EngineVelocityContact,
    /// As `EngineVelocityContact`, each step bringing the stance frames to the velocity
    /// the plan gives them at the step's middle through the Jacobian at its start,
    /// `J(q_k) q̇(t_k + h/2)`, instead of to rest.
    EngineVelocityContactTargeted,
}

/// The stance bodies of the phase at `t`.
fn stance_bodies(reference: &Reference, t: f64) -> Vec<usize> {
    let sc = reference.scenario();
    sc.phases[reference.phase_at(t)]
        .stances
        .iter()
        .map(|s| s.body)
        .collect()
}

fn acceleration(reference: &mut Reference, t: f64, q: &[f64], v: &[f64], tau: &[f64]) -> Vec<f64> {
    let bodies = stance_bodies(reference, t);
    constrained_acceleration(reference.scenario(), &bodies, q, v, tau)
        .iter()
        .copied()
        .collect()
}

/// Replays `[t0, t1]` in steps of `h` from the plan's state at `t0`, calling `each` with
/// the time and the drift after every step (as `simulate` judges a segment's end);
/// returns the drift at the end. Meant for
/// windows inside one phase: at a touchdown the arriving body is constrained from that
/// instant on, with whatever velocity it has.
pub fn replay_window(
    reference: &mut Reference,
    t0: f64,
    t1: f64,
    h: f64,
    integrator: Integrator,
    mut each: impl FnMut(f64, &Drift),
) -> Drift {
    let start = reference.sample(t0);
    let mut q = start.q.clone();
    let mut v: Vec<f64> = match integrator {
        Integrator::Rk4 => start.qd.clone(),
        _ => start
            .qd
            .iter()
            .zip(&start.qdd)
            .map(|(a, b)| a - 0.5 * h * b)
            .collect(),
    };
    let dof = q.len();
    let n = ((t1 - t0) / h).round().max(0.0) as usize;
    let mut last = drift(&q, &start.q);
    for k in 0..n {
        let t = t0 + k as f64 * h;
        match integrator {
            Integrator::Rk4 => {
                let tau = |r: &mut Reference, s: f64| r.sample(s).tau;
                let axpy = |x: &[f64], d: &[f64], c: f64| -> Vec<f64> {
                    x.iter().zip(d).map(|(a, b)| a + c * b).collect()
                };
                let (t0_, tm, t1_) = (
                    tau(reference, t),
                    tau(reference, t + 0.5 * h),
                    tau(reference, t + h),
                );
                let k1 = acceleration(reference, t, &q, &v, &t0_);
                let (q2, v2) = (axpy(&q, &v, 0.5 * h), axpy(&v, &k1, 0.5 * h));
                let k2 = acceleration(reference, t + 0.5 * h, &q2, &v2, &tm);
                let (q3, v3) = (axpy(&q, &v2, 0.5 * h), axpy(&v, &k2, 0.5 * h));
                let k3 = acceleration(reference, t + 0.5 * h, &q3, &v3, &tm);
                let (q4, v4) = (axpy(&q, &v3, h), axpy(&v, &k3, h));
                let k4 = acceleration(reference, t + h, &q4, &v4, &t1_);
                for i in 0..dof {
                    q[i] += h / 6.0 * (v[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i]);
                    v[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
                }
            }
            Integrator::EngineVelocityContact | Integrator::EngineVelocityContactTargeted => {
                let now = reference.sample(t);
                let bodies = stance_bodies(reference, t);
                let target = if integrator == Integrator::EngineVelocityContactTargeted {
                    let mid = reference.sample(t + 0.5 * h);
                    let jac = constraint_jacobian(reference.scenario(), &bodies, &now.q);
                    (jac * DVector::from_column_slice(&mid.qd))
                        .iter()
                        .copied()
                        .collect()
                } else {
                    Vec::new()
                };
                let vn = contact_projected_velocity(
                    reference.scenario(),
                    &bodies,
                    &q,
                    &v,
                    &now.tau,
                    h,
                    &target,
                );
                for i in 0..dof {
                    v[i] = vn[i];
                    q[i] += h * v[i];
                }
            }
            Integrator::Engine | Integrator::EngineLagCorrected => {
                let mut tau = reference.sample(t).tau;
                if integrator == Integrator::EngineLagCorrected {
                    lag_corrected_torque(reference, t, h, &mut tau);
                }
                let a = acceleration(reference, t, &q, &v, &tau);
                for i in 0..dof {
                    v[i] += h * a[i];
                    q[i] += h * v[i];
                }
            }
        }
        let plan = reference.sample(t + h);
        last = drift(&q, &plan.q);
        each(t + h, &last);
    }
    last
}

/// The torque of the engine step `[t, t + h]` with which a time-stepping engine, whose
/// velocity lives half a step back (`v − h/2·a`), still reaches the plan's constrained
/// acceleration at `t`, written into `tau`: the plan's torque plus the least-squares
/// change of joint accelerations that cancels what the lag changes in the stance
/// contacts' `J̇q̇` and the velocity-product forces. A function of the plan alone.
pub fn lag_corrected_torque(reference: &mut Reference, t: f64, h: f64, tau: &mut [f64]) {
    let s = reference.sample(t);
    let dof = s.q.len();
    let n = dof - 3;
    let lag: Vec<f64> = (0..dof).map(|i| s.qd[i] - 0.5 * h * s.qdd[i]).collect();
    let bodies = stance_bodies(reference, t);
    let sc = reference.scenario();
    let acc = |v: &[f64], tau: &[f64]| constrained_acceleration(sc, &bodies, &s.q, v, tau);
    let a0 = acc(&lag, &s.tau);
    // What the lag changes, not the plan's own acceleration against the model's: those
    // also differ by a closed chain's closure residual, which no torque removes.
    let exact = acc(&s.qd, &s.tau);
    // Joint rows of ∂a/∂τ (the acceleration is affine in τ).
    let mut b = DMatrix::<f64>::zeros(n, n);
    for j in 0..n {
        let mut tj = s.tau.clone();
        tj[j] += 1.0;
        let aj = acc(&lag, &tj);
        for i in 0..n {
            b[(i, j)] = aj[3 + i] - a0[3 + i];
        }
    }
    let want = DVector::from_iterator(n, (0..n).map(|i| exact[3 + i] - a0[3 + i]));
    let svd = b.svd(true, true);
    // A closed chain leaves ∂a/∂τ rank-deficient (internal forces move nothing).
    let cut = 1e-8 * svd.singular_values.max();
    let d = svd.solve(&want, cut).expect("SVD with both factors");
    for j in 0..n {
        tau[j] = s.tau[j] + d[j];
    }
}
