//! The stance-constrained dynamics: the stance bodies' contact frames held by bilateral
//! constraints, as the linearised instability rate and the ideal replay (`sim::ideal`)
//! need them.

use super::dynamics::{mass_matrix, rnea};
use super::kinematics::{angle_jacobian, contact_frame, forward_kinematics, point_jacobian};
use super::{Scenario, Workspace};
use crate::scalar::Taylor;
use nalgebra::{DMatrix, DVector};

/// What both contact models solve with at `(q, q̇)`: the KKT matrix `[M Jᵀ; J 0]` of
/// the stance `bodies`, the generalised forces `Sᵀτ − h(q, q̇)`, and `M` (row-major).
fn stance_system(
    sc: &Scenario,
    bodies: &[usize],
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> (DMatrix<f64>, Vec<f64>, Vec<f64>) {
    let m = &sc.model;
    let dof = m.dof();
    let mut ws = Workspace::<f64>::new(m);
    let mut h = vec![0.0; dof];
    rnea(m, &mut ws, q, qd, &vec![0.0; dof], &mut h);
    let mut mm = vec![0.0; dof * dof];
    mass_matrix(m, &mut ws, q, &mut mm);
    let jac = constraint_jacobian(sc, bodies, q);
    let r = jac.nrows();
    let mut kkt = DMatrix::<f64>::zeros(dof + r, dof + r);
    for i in 0..dof {
        for j in 0..dof {
            kkt[(i, j)] = mm[i * dof + j];
        }
    }
    for a in 0..r {
        for j in 0..dof {
            kkt[(dof + a, j)] = jac[(a, j)];
            kkt[(j, dof + a)] = jac[(a, j)];
        }
    }
    let force = (0..dof)
        .map(|i| -h[i] + if i >= 3 { tau[i - 3] } else { 0.0 })
        .collect();
    (kkt, force, mm)
}

/// The first `dof` unknowns of `kkt x = rhs`. Redundant constraints (a closed chain's)
/// make the KKT matrix singular: least squares through the SVD gives the same motion.
fn solve_stance(kkt: DMatrix<f64>, rhs: DVector<f64>, dof: usize) -> DVector<f64> {
    let x = kkt.svd(true, true).solve(&rhs, 1e-10).expect("SVD solve");
    x.rows(0, dof).into_owned()
}

/// Constrained accelerations: `[M Jᵀ; J 0] [q̈; −λ] = [Sᵀτ − h; −J̇q̇]`, the stance
/// `bodies` held.
pub fn constrained_acceleration(
    sc: &Scenario,
    bodies: &[usize],
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> DVector<f64> {
    let dof = sc.model.dof();
    let (kkt, force, _) = stance_system(sc, bodies, q, qd, tau);
    let jdqd = constraint_bias(sc, bodies, q, qd);
    let rhs = DVector::from_iterator(
        kkt.nrows(),
        force.into_iter().chain(jdqd.iter().map(|b| -b)),
    );
    solve_stance(kkt, rhs, dof)
}

/// One step of a velocity-level contact (as Rapier's): the velocity `v⁺` after a step
/// `h` from `(q, v)`, with `[M Jᵀ; J 0] [v⁺; −λ] = [M v + h (Sᵀτ − h(q, v)); target]`,
/// the stance `bodies` brought to the frame velocities `target` (x, y, θ per body;
/// empty: rest) at `q` rather than held at zero acceleration.
pub fn contact_projected_velocity(
    sc: &Scenario,
    bodies: &[usize],
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    step: f64,
    target: &[f64],
) -> DVector<f64> {
    let dof = sc.model.dof();
    let (kkt, force, mm) = stance_system(sc, bodies, q, qd, tau);
    let momentum =
        (0..dof).map(|i| (0..dof).map(|j| mm[i * dof + j] * qd[j]).sum::<f64>() + step * force[i]);
    let rhs = DVector::from_iterator(
        kkt.nrows(),
        momentum
            .chain(target.iter().copied().chain(std::iter::repeat(0.0)))
            .take(kkt.nrows()),
    );
    solve_stance(kkt, rhs, dof)
}

/// Rows: x, y, θ of every stance body's contact frame.
pub fn constraint_jacobian(sc: &Scenario, bodies: &[usize], q: &[f64]) -> DMatrix<f64> {
    let m = &sc.model;
    let dof = m.dof();
    let mut ws = Workspace::<f64>::new(m);
    forward_kinematics(m, &mut ws, q);
    let mut jac = DMatrix::zeros(3 * bodies.len(), dof);
    let mut cols = vec![[0.0; 2]; dof];
    let mut ang = vec![0.0; dof];
    for (k, &b) in bodies.iter().enumerate() {
        let f = contact_frame(m, &ws, b);
        let link = m.contacts[b].link;
        point_jacobian(m, &ws, link, [f[0], f[1]], &mut cols);
        angle_jacobian(m, link, &mut ang);
        for j in 0..dof {
            jac[(3 * k, j)] = cols[j][0];
            jac[(3 * k + 1, j)] = cols[j][1];
            jac[(3 * k + 2, j)] = ang[j];
        }
    }
    jac
}

/// `J̇q̇`: the frames' acceleration when `q̈ = 0`, from a second-order Taylor expansion
/// along `q + q̇ t`.
pub fn constraint_bias(sc: &Scenario, bodies: &[usize], q: &[f64], qd: &[f64]) -> Vec<f64> {
    let m = &sc.model;
    let mut ws = Workspace::<Taylor<f64, 3>>::new(m);
    let qt: Vec<Taylor<f64, 3>> = q
        .iter()
        .zip(qd)
        .map(|(&a, &b)| Taylor::from_coeffs([a, b, 0.0]))
        .collect();
    forward_kinematics(m, &mut ws, &qt);
    let mut out = Vec::with_capacity(3 * bodies.len());
    for &b in bodies {
        let f = contact_frame(m, &ws, b);
        out.extend(f.iter().map(|x| 2.0 * x.c[2]));
    }
    out
}
