//! Forward kinematics of every link and contact frame, contact-point positions and
//! Jacobians, for any [`Scalar`].
//!
//! Generalised coordinates `q̄ = (x, y, θ, q₁ … qₙ)`: the base pose, then the joints in
//! the robot file's order. Velocities and accelerations are their time derivatives.

use super::robot::Model;
use super::workspace::Workspace;
use crate::scalar::Scalar;

/// `v^⊥ = (−v_y, v_x)`: the velocity of a point at `v` from a unit-rate rotation.
#[inline]
pub fn perp<S: Scalar>(v: [S; 2]) -> [S; 2] {
    [-v[1], v[0]]
}

#[inline]
pub fn cross<S: Scalar>(a: [S; 2], b: [S; 2]) -> S {
    a[0] * b[1] - a[1] * b[0]
}

#[inline]
pub fn sub<S: Scalar>(a: [S; 2], b: [S; 2]) -> [S; 2] {
    [a[0] - b[0], a[1] - b[1]]
}

/// Link poses from `q̄` (length `dof`).
pub fn forward_kinematics<S: Scalar>(m: &Model, ws: &mut Workspace<S>, q: &[S]) {
    debug_assert_eq!(q.len(), m.dof());
    for &i in &m.order {
        let (angle, pos) = match m.links[i].joint {
            None => (q[2], [q[0], q[1]]),
            Some(j) => {
                let joint = &m.joints[j];
                let parent = &ws.links[joint.parent];
                (
                    parent.angle + q[3 + j] + joint.offset,
                    parent.transform(joint.origin),
                )
            }
        };
        let (sin, cos) = angle.sin_cos();
        let l = &mut ws.links[i];
        l.angle = angle;
        l.sin = sin;
        l.cos = cos;
        l.pos = pos;
    }
}

/// Link angular and origin velocities from `q̄̇`; needs [`forward_kinematics`].
pub fn forward_velocities<S: Scalar>(m: &Model, ws: &mut Workspace<S>, qd: &[S]) {
    for &i in &m.order {
        let (omega, vel) = match m.links[i].joint {
            None => (qd[2], [qd[0], qd[1]]),
            Some(j) => {
                let p = &ws.links[m.joints[j].parent];
                let r = sub(ws.links[i].pos, p.pos);
                let w = perp(r);
                (
                    p.omega + qd[3 + j],
                    [p.vel[0] + p.omega * w[0], p.vel[1] + p.omega * w[1]],
                )
            }
        };
        ws.links[i].omega = omega;
        ws.links[i].vel = vel;
    }
}

/// Link angular and origin accelerations from `q̄̈`; needs [`forward_velocities`].
pub fn forward_accelerations<S: Scalar>(m: &Model, ws: &mut Workspace<S>, qdd: &[S]) {
    for &i in &m.order {
        let (alpha, acc) = match m.links[i].joint {
            None => (qdd[2], [qdd[0], qdd[1]]),
            Some(j) => {
                let p = &ws.links[m.joints[j].parent];
                let r = sub(ws.links[i].pos, p.pos);
                let w = perp(r);
                let w2 = p.omega * p.omega;
                (
                    p.alpha + qdd[3 + j],
                    [
                        p.acc[0] + p.alpha * w[0] - w2 * r[0],
                        p.acc[1] + p.alpha * w[1] - w2 * r[1],
                    ],
                )
            }
        };
        ws.links[i].alpha = alpha;
        ws.links[i].acc = acc;
    }
}

/// World pose `[x, y, θ]` of a link frame; needs [`forward_kinematics`].
pub fn link_pose<S: Scalar>(ws: &Workspace<S>, link: usize) -> [S; 3] {
    let l = &ws.links[link];
    [l.pos[0], l.pos[1], l.angle]
}

/// World pose `[x, y, θ]` of a contact body's frame; needs [`forward_kinematics`].
pub fn contact_frame<S: Scalar>(m: &Model, ws: &Workspace<S>, body: usize) -> [S; 3] {
    let c = &m.contacts[body];
    let l = &ws.links[c.link];
    let p = l.transform([c.frame[0], c.frame[1]]);
    [p[0], p[1], l.angle + c.frame[2]]
}

/// World position of a contact point (`point` indexes the body's `points`).
pub fn contact_point<S: Scalar>(m: &Model, ws: &Workspace<S>, body: usize, point: usize) -> [S; 2] {
    let c = &m.contacts[body];
    let l = &ws.links[c.link];
    let (s, co) = c.frame[2].sin_cos();
    let x = c.points[point];
    // The point in the link frame: frame origin + R(frame angle)·(x, 0).
    l.transform([c.frame[0] + co * x, c.frame[1] + s * x])
}

/// `∂p/∂q̄` of a world point `p` fixed to `link`, one `[x, y]` column per coordinate;
/// needs [`forward_kinematics`].
pub fn point_jacobian<S: Scalar>(
    m: &Model,
    ws: &Workspace<S>,
    link: usize,
    p: [S; 2],
    out: &mut [[S; 2]],
) {
    let z = S::zero();
    out.iter_mut().for_each(|c| *c = [z, z]);
    out[0] = [S::one(), z];
    out[1] = [z, S::one()];
    out[2] = perp(sub(p, ws.links[m.base].pos));
    for &j in &m.support[link] {
        out[3 + j] = perp(sub(p, ws.links[m.joints[j].child].pos));
    }
}

/// `∂θ/∂q̄` of any frame fixed to `link`: one for the base angle and each supporting joint.
pub fn angle_jacobian<S: Scalar>(m: &Model, link: usize, out: &mut [S]) {
    out.iter_mut().for_each(|c| *c = S::zero());
    out[2] = S::one();
    for &j in &m.support[link] {
        out[3 + j] = S::one();
    }
}
