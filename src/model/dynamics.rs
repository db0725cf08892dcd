//! Floating-base inverse dynamics (RNEA), mass matrix, centre of mass, momentum and
//! energy, for any [`Scalar`].
//!
//! Everything is in the world frame, where a planar rigid body's spatial algebra is a
//! handful of scalar products. `D = M q̄̈ + h` has the base rows first: the force and
//! the moment about the base origin that the rest of the world must supply (METHOD.md
//! E2), then one torque per joint (E3 without contacts).

use super::kinematics::{
    cross, forward_accelerations, forward_kinematics, forward_velocities, perp, point_jacobian, sub,
};
use super::robot::Model;
use super::workspace::Workspace;
use crate::scalar::Scalar;

/// World offset from a link's frame origin to its centre of mass.
#[inline]
fn com_offset<S: Scalar>(m: &Model, ws: &Workspace<S>, i: usize) -> [S; 2] {
    ws.links[i].rotate(m.links[i].com)
}

/// Inverse dynamics `D = M(q̄) q̄̈ + h(q̄, q̄̇)` into `out` (length `dof`).
pub fn rnea<S: Scalar>(
    m: &Model,
    ws: &mut Workspace<S>,
    q: &[S],
    qd: &[S],
    qdd: &[S],
    out: &mut [S],
) {
    forward_kinematics(m, ws, q);
    forward_velocities(m, ws, qd);
    forward_accelerations(m, ws, qdd);
    rnea_backward(m, ws, m.gravity, out);
}

/// The backward pass of [`rnea`], on link kinematics already in `ws`.
pub fn rnea_backward<S: Scalar>(m: &Model, ws: &mut Workspace<S>, gravity: f64, out: &mut [S]) {
    for &i in &m.order {
        let link = &m.links[i];
        let rc = com_offset(m, ws, i);
        let l = &ws.links[i];
        let w2 = l.omega * l.omega;
        let t = perp(rc);
        // Centre-of-mass acceleration; gravity enters as an upward acceleration.
        let ac = [
            l.acc[0] + l.alpha * t[0] - w2 * rc[0],
            l.acc[1] + l.alpha * t[1] - w2 * rc[1] + gravity,
        ];
        let f = [ac[0] * link.mass, ac[1] * link.mass];
        let n = l.alpha * link.inertia + cross(rc, f);
        let l = &mut ws.links[i];
        l.force = f;
        l.moment = n;
    }
    for &i in m.order.iter().skip(1).rev() {
        let parent = m.links[i].parent.expect("non-base link has a parent");
        let (f, n, p) = (ws.links[i].force, ws.links[i].moment, ws.links[i].pos);
        let r = sub(p, ws.links[parent].pos);
        let pl = &mut ws.links[parent];
        pl.force[0] += f[0];
        pl.force[1] += f[1];
        pl.moment += n + cross(r, f);
        out[3 + m.links[i].joint.expect("non-base link has a joint")] = n;
    }
    let b = &ws.links[m.base];
    out[0] = b.force[0];
    out[1] = b.force[1];
    out[2] = b.moment;
}

/// Joint-space mass matrix, row-major `dof × dof`, as `Σ m Jcᵀ Jc + I Jωᵀ Jω`:
/// independent of [`rnea`], so each checks the other.
pub fn mass_matrix<S: Scalar>(m: &Model, ws: &mut Workspace<S>, q: &[S], out: &mut [S]) {
    let dof = m.dof();
    forward_kinematics(m, ws, q);
    out.iter_mut().for_each(|x| *x = S::zero());
    let mut jac = std::mem::take(&mut ws.jac);
    for (i, link) in m.links.iter().enumerate() {
        let c = ws.links[i].transform(link.com);
        point_jacobian(m, ws, i, c, &mut jac);
        let active = |k: usize| k < 3 || m.support[i].contains(&(k - 3));
        for a in (0..dof).filter(|&a| active(a)) {
            let wa = a == 2 || a >= 3;
            for b in (a..dof).filter(|&b| active(b)) {
                let wb = b == 2 || b >= 3;
                let mut v = (jac[a][0] * jac[b][0] + jac[a][1] * jac[b][1]) * link.mass;
                if wa && wb {
                    v += S::cst(link.inertia);
                }
                out[a * dof + b] += v;
            }
        }
    }
    ws.jac = jac;
    for a in 0..dof {
        for b in 0..a {
            out[a * dof + b] = out[b * dof + a];
        }
    }
}

/// World centre of mass; needs [`forward_kinematics`].
pub fn center_of_mass<S: Scalar>(m: &Model, ws: &Workspace<S>) -> [S; 2] {
    let mut c = [S::zero(); 2];
    for (i, link) in m.links.iter().enumerate() {
        let p = ws.links[i].transform(link.com);
        c[0] += p[0] * link.mass;
        c[1] += p[1] * link.mass;
    }
    let mt = m.total_mass();
    [c[0] / mt, c[1] / mt]
}

/// Linear momentum and angular momentum about the base origin; needs
/// [`forward_velocities`].
pub fn momentum<S: Scalar>(m: &Model, ws: &Workspace<S>) -> ([S; 2], S) {
    let pb = ws.links[m.base].pos;
    let mut lin = [S::zero(); 2];
    let mut ang = S::zero();
    for (i, link) in m.links.iter().enumerate() {
        let l = &ws.links[i];
        let rc = com_offset(m, ws, i);
        let t = perp(rc);
        let vc = [l.vel[0] + l.omega * t[0], l.vel[1] + l.omega * t[1]];
        let mv = [vc[0] * link.mass, vc[1] * link.mass];
        lin[0] += mv[0];
        lin[1] += mv[1];
        let c = [l.pos[0] + rc[0], l.pos[1] + rc[1]];
        ang += l.omega * link.inertia + cross(sub(c, pb), mv);
    }
    (lin, ang)
}

/// Kinetic energy; needs [`forward_velocities`].
pub fn kinetic_energy<S: Scalar>(m: &Model, ws: &Workspace<S>) -> S {
    let mut e = S::zero();
    for (i, link) in m.links.iter().enumerate() {
        let l = &ws.links[i];
        let t = perp(com_offset(m, ws, i));
        let vc = [l.vel[0] + l.omega * t[0], l.vel[1] + l.omega * t[1]];
        e += (vc[0] * vc[0] + vc[1] * vc[1]) * (0.5 * link.mass)
            + l.omega * l.omega * (0.5 * link.inertia);
    }
    e
}

/// Gravitational potential energy (zero at y = 0); needs [`forward_kinematics`].
pub fn potential_energy<S: Scalar>(m: &Model, ws: &Workspace<S>) -> S {
    center_of_mass(m, ws)[1] * (m.total_mass() * m.gravity)
}

/// Forward dynamics without contact: `q̄̈ = M⁻¹(τ̄ − h)` for generalised forces `tau`
/// (zero on the base rows for a free-floating robot). For tests and simulation checks;
/// the planner never needs it.
pub fn forward_dynamics(
    m: &Model,
    ws: &mut Workspace<f64>,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> Vec<f64> {
    let dof = m.dof();
    let zero = vec![0.0; dof];
    let mut h = vec![0.0; dof];
    rnea(m, ws, q, qd, &zero, &mut h);
    let mut mm = vec![0.0; dof * dof];
    mass_matrix(m, ws, q, &mut mm);
    let mm = nalgebra::DMatrix::from_row_slice(dof, dof, &mm);
    let rhs = nalgebra::DVector::from_iterator(dof, tau.iter().zip(&h).map(|(t, h)| t - h));
    let chol = mm.cholesky().expect("mass matrix is positive definite");
    chol.solve(&rhs).iter().copied().collect()
}
