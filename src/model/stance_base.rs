//! The base pose computed from the joints and the stances (METHOD.md §4, B1-B2), and
//! the closed-chain residuals it leaves.

use super::kinematics::{contact_frame, forward_kinematics};
use super::robot::Model;
use super::scenario::Stance;
use super::workspace::Workspace;
use crate::scalar::Scalar;

/// The base pose `[x, y, θ]` that best matches the stance targets (orientation first),
/// given the joint angles `qj` (length `n`).
pub fn stance_base<S: Scalar>(
    m: &Model,
    ws: &mut Workspace<S>,
    qj: &[S],
    stances: &[Stance],
) -> [S; 3] {
    let mut q = std::mem::take(&mut ws.qbar);
    q[0] = S::zero();
    q[1] = S::zero();
    q[2] = S::zero();
    q[3..].copy_from_slice(qj);
    forward_kinematics(m, ws, &q);
    ws.qbar = q;
    let inv = 1.0 / stances.len() as f64;
    let mut theta = S::zero();
    for s in stances {
        let f = contact_frame(m, ws, s.body);
        theta += (f[2] * -1.0 + s.target[2]) * inv;
    }
    let (sn, cs) = theta.sin_cos();
    let mut p = [S::zero(); 2];
    for s in stances {
        let f = contact_frame(m, ws, s.body);
        // P^e − R(θ) P^q
        p[0] += (-(cs * f[0] - sn * f[1]) + s.target[0]) * inv;
        p[1] += (-(sn * f[0] + cs * f[1]) + s.target[1]) * inv;
    }
    [p[0], p[1], theta]
}

/// Generalised coordinates with the computed base, into `q` (length `dof`), and the
/// closure residuals `X^W_i − X^e_i` of every stance into `residuals` (3 per stance).
/// Leaves the workspace's kinematics at the returned configuration.
pub fn stance_configuration<S: Scalar>(
    m: &Model,
    ws: &mut Workspace<S>,
    qj: &[S],
    stances: &[Stance],
    q: &mut [S],
    residuals: &mut [S],
) {
    let b = stance_base(m, ws, qj, stances);
    q[..3].copy_from_slice(&b);
    q[3..].copy_from_slice(qj);
    forward_kinematics(m, ws, q);
    for (k, s) in stances.iter().enumerate() {
        let f = contact_frame(m, ws, s.body);
        for a in 0..3 {
            residuals[3 * k + a] = f[a] - s.target[a];
        }
    }
}
