//! Discretisation-consistent feed-forward: the torque for each engine step computed
//! from the plan's own samples so that the engine's discrete update, not the continuous
//! dynamics, reproduces them.
//!
//! Rapier integrates a multibody by symplectic Euler in its own coordinates
//! `χ = (base centre of mass, base angle, joint angles)`: `v⁺ = v + h a`, `χ⁺ = χ + h v⁺`,
//! with the velocity-product (Coriolis) forces `c` taken at the step's start velocity
//! (the replay's default, `WorldSettings::implicit_coriolis` off) or, in stock Rapier,
//! made linearly implicit, i.e. roughly at `v⁺` (`(M + h ∂c/∂v) a = τ − c(χ, v)`). Fed
//! the plan's torque sampled at `t_k`, that scheme is first order: its velocities are
//! the plan's half a step back only to first order. Here every step instead gets the
//! torque of inverse dynamics at the plan's sample `χ_k`, with the velocity the engine
//! evaluates `c` at and the acceleration the engine must produce:
//!
//! `v⁻ = (χ_k − χ_{k−1}) / h`, `v⁺ = (χ_{k+1} − χ_k) / h`, `a = (v⁺ − v⁻) / h`,
//! `τ_k = D_joints(χ_k, v⁻, a) − J_jointsᵀ f_k` (`v⁺` in place of `v⁻` for implicit `c`),
//!
//! where `f_k` are the plan's contact forces at `t_k` corrected, least-norm, so that the
//! base rows `D_base = Σ G f` hold with these discrete quantities. A replay started at
//! `v⁻` of its first step then meets every plan sample exactly when nothing but the
//! multibody acts (with explicit `c`; Rapier's implicit term is its own approximation
//! of `∂c/∂v`, so `v⁺` meets it only to first order); what it still misses is the
//! plan's inconsistency with physics and the contacts' velocity-level rows (which hold
//! `J(χ_k) v⁺ = 0` where the plan has `O(h)`), not the integrator's order. The torques
//! depend on the plan alone, never on the simulated state: the replay stays open-loop.

use super::reference::{Reference, Sample};
use super::world::{origin_velocity, rot};
use crate::model::dynamics::rnea;
use crate::model::kinematics::{cross, sub};
use crate::model::{Model, Workspace};
use crate::problem::motion::{joint_torques, solve3};

/// What each replay step applies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FeedForward {
    /// The plan's torque at the start of the step.
    Sampled,
    /// The torque that makes the engine's discrete update meet the plan's samples.
    Consistent,
}

impl FeedForward {
    pub fn name(self) -> &'static str {
        match self {
            FeedForward::Sampled => "sampled",
            FeedForward::Consistent => "consistent",
        }
    }
}

/// Rapier's coordinates of model configuration `q`: the base's centre of mass instead
/// of its frame origin.
pub fn engine_coordinates(m: &Model, q: &[f64]) -> Vec<f64> {
    let c = rot(q[2], m.links[m.base].com);
    let mut chi = q.to_vec();
    chi[0] += c[0];
    chi[1] += c[1];
    chi
}

/// The plan's configuration at `t` in engine coordinates; outside the plan's span, its
/// second-order Taylor extrapolation from the nearer end (only the first and last steps
/// look there).
pub fn chi_at(reference: &mut Reference, t: f64) -> Vec<f64> {
    let end = reference.duration();
    let tb = t.clamp(0.0, end);
    let s = reference.sample(tb);
    let d = t - tb;
    let q: Vec<f64> = (0..s.q.len())
        .map(|i| s.q[i] + d * s.qd[i] + 0.5 * d * d * s.qdd[i])
        .collect();
    engine_coordinates(&reference.scenario().model, &q)
}

/// Model-convention velocity at configuration `q` of engine velocity `v` (the inverse
/// of what `World::set_state` does to a velocity).
fn model_velocity(m: &Model, q: &[f64], v: &[f64]) -> Vec<f64> {
    let mut qd = v.to_vec();
    let o = origin_velocity(q[2], m.links[m.base].com, [v[0], v[1], v[2]]);
    qd[..2].copy_from_slice(&o);
    qd
}

/// Model-convention acceleration of engine acceleration `a` at `q` moving with `v`
/// (engine coordinates): `p̈ = c̈ − α × Rc − ω × (ω × Rc)`.
fn model_acceleration(m: &Model, q: &[f64], v: &[f64], a: &[f64]) -> Vec<f64> {
    let c = rot(q[2], m.links[m.base].com);
    let (w, al) = (v[2], a[2]);
    let mut qdd = a.to_vec();
    qdd[0] = a[0] + al * c[1] + w * w * c[0];
    qdd[1] = a[1] - al * c[0] + w * w * c[1];
    qdd
}

/// The engine velocity a replay of steps `h` starting at `t0` should start with (model
/// convention): the backward difference of the plan's samples, `v⁻` of the first step.
pub fn start_velocity(reference: &mut Reference, t0: f64, h: f64) -> Vec<f64> {
    let now = chi_at(reference, t0);
    let before = chi_at(reference, t0 - h);
    let v: Vec<f64> = now.iter().zip(&before).map(|(a, b)| (a - b) / h).collect();
    let q = reference.sample(t0).q;
    model_velocity(&reference.scenario().model, &q, &v)
}

/// The consistent torque of the engine step `[t, t + h]`, written into `tau`, for an
/// engine whose velocity-product forces are explicit (`implicit_coriolis` false) or
/// linearly implicit.
pub fn consistent_torque(
    reference: &mut Reference,
    ws: &mut Workspace<f64>,
    t: f64,
    h: f64,
    implicit_coriolis: bool,
    tau: &mut [f64],
) {
    let prev = chi_at(reference, t - h);
    let next = chi_at(reference, t + h);
    let sample = reference.sample(t);
    let m = &reference.scenario().model;
    let step = ConsistentStep {
        prev: &prev,
        sample: &sample,
        next: &next,
        h,
        implicit_coriolis,
    };
    step.torque(m, ws, tau);
}

/// What the consistent torque of the step `[t_k, t_k + h]` is computed from: a replay
/// holds the plan's samples one step ahead, so each step costs one plan evaluation.
pub struct ConsistentStep<'a> {
    /// `χ_{k−1}`.
    pub prev: &'a [f64],
    /// The plan at `t_k`.
    pub sample: &'a Sample,
    /// `χ_{k+1}`.
    pub next: &'a [f64],
    pub h: f64,
    pub implicit_coriolis: bool,
}

impl ConsistentStep<'_> {
    /// The step's torque, written into `tau`.
    pub fn torque(&self, m: &Model, ws: &mut Workspace<f64>, tau: &mut [f64]) {
        let (prev, sample, next, h) = (self.prev, self.sample, self.next, self.h);
        let implicit_coriolis = self.implicit_coriolis;
        let now = engine_coordinates(m, &sample.q);
        let n = now.len();
        let a: Vec<f64> = (0..n)
            .map(|i| (next[i] - 2.0 * now[i] + prev[i]) / (h * h))
            .collect();
        let v: Vec<f64> = if implicit_coriolis {
            (0..n).map(|i| (next[i] - now[i]) / h).collect()
        } else {
            (0..n).map(|i| (now[i] - prev[i]) / h).collect()
        };
        // The base's conversion takes the velocity the engine's update sees too (its
        // `ω × (ω × Rc)` term belongs to the same velocity-product forces).
        let qd = model_velocity(m, &sample.q, &v);
        let qdd = model_acceleration(m, &sample.q, &v, &a);
        let mut d = vec![0.0; n];
        rnea(m, ws, &sample.q, &qd, &qdd, &mut d);

        let pb = [sample.q[0], sample.q[1]];
        let mut forces: Vec<[f64; 2]> = sample.points.iter().map(|p| p.force).collect();
        if !forces.is_empty() {
            // Base rows' residual with the discrete quantities, removed by the least-norm
            // force change (its split between points is the plan's up to O(h)).
            let mut r = [d[0], d[1], d[2]];
            let mut ggt = [[0.0; 3]; 3];
            for (pf, f) in sample.points.iter().zip(&forces) {
                let arm = sub(pf.pos, pb);
                r[0] -= f[0];
                r[1] -= f[1];
                r[2] -= cross(arm, *f);
                // Columns of G for this point: (1, 0, −arm_y) and (0, 1, arm_x).
                let cols = [[1.0, 0.0, -arm[1]], [0.0, 1.0, arm[0]]];
                for col in cols {
                    for i in 0..3 {
                        for j in 0..3 {
                            ggt[i][j] += col[i] * col[j];
                        }
                    }
                }
            }
            // One point leaves G rank 2 (no moment about it): regularise the solve.
            let eps = 1e-12 * (ggt[0][0] + ggt[1][1] + ggt[2][2]);
            for (i, row) in ggt.iter_mut().enumerate() {
                row[i] += eps;
            }
            let y = solve3(ggt, r);
            for (pf, f) in sample.points.iter().zip(forces.iter_mut()) {
                let arm = sub(pf.pos, pb);
                f[0] += y[0] - arm[1] * y[2];
                f[1] += y[1] + arm[0] * y[2];
            }
        }
        let points = sample
            .points
            .iter()
            .zip(&forces)
            .map(|(pf, f)| (pf.body, pf.pos, *f));
        joint_torques(m, ws, &d, points, tau);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn engine_coordinates_round_trip_velocity_and_acceleration() {
        // A finite difference of the base origin must match the converted engine rates.
        // The walker's torso has its centre of mass 0.3 m from its frame.
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/robots/walker.toml");
        let m = Model::load(std::path::Path::new(path)).unwrap();
        let n = m.dof();
        let q = |t: f64| {
            let mut q = vec![0.1; n];
            q[0] = 0.3 * t;
            q[1] = 1.0 - 0.2 * t * t;
            q[2] = 0.5 + 1.5 * t + 0.7 * t * t;
            q
        };
        let h = 1e-4;
        let t = 0.4;
        let chi = |t: f64| engine_coordinates(&m, &q(t));
        let (c0, c1, c2) = (chi(t - h), chi(t), chi(t + h));
        let v: Vec<f64> = (0..n).map(|i| (c2[i] - c0[i]) / (2.0 * h)).collect();
        let a: Vec<f64> = (0..n)
            .map(|i| (c2[i] - 2.0 * c1[i] + c0[i]) / (h * h))
            .collect();
        let qd = model_velocity(&m, &q(t), &v);
        let qdd = model_acceleration(&m, &q(t), &v, &a);
        let mut want_qd = vec![0.0; n];
        want_qd[..3].copy_from_slice(&[0.3, -0.4 * t, 1.5 + 1.4 * t]);
        let mut want_qdd = vec![0.0; n];
        want_qdd[..3].copy_from_slice(&[0.0, -0.4, 1.4]);
        for i in 0..n {
            assert!((qd[i] - want_qd[i]).abs() < 1e-6, "qd[{i}] {}", qd[i]);
            assert!((qdd[i] - want_qdd[i]).abs() < 1e-4, "qdd[{i}] {}", qdd[i]);
        }
    }
}
