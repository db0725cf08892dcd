//! The model's own instability rate at an instant: the largest real part of the
//! eigenvalues of the dynamics linearised under fixed torques, with the stance bodies
//! held by bilateral contact constraints. Open-loop drift can grow no slower than this;
//! a fitted growth rate far above it points at the engine or the plan, not at physics.

use crate::model::dynamics::{mass_matrix, rnea};
use crate::model::kinematics::{angle_jacobian, contact_frame, forward_kinematics, point_jacobian};
use crate::model::{Scenario, Workspace};
use crate::scalar::Taylor;
use nalgebra::{DMatrix, DVector};

/// Constrained accelerations: `[M Jᵀ; J 0] [q̈; −λ] = [Sᵀτ − h; −J̇q̇]`.
pub fn constrained_acceleration(
    sc: &Scenario,
    bodies: &[usize],
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> DVector<f64> {
    let m = &sc.model;
    let dof = m.dof();
    let mut ws = Workspace::<f64>::new(m);
    let mut h = vec![0.0; dof];
    rnea(m, &mut ws, q, qd, &vec![0.0; dof], &mut h);
    let mut mm = vec![0.0; dof * dof];
    mass_matrix(m, &mut ws, q, &mut mm);
    let jac = constraint_jacobian(sc, bodies, q);
    let jdqd = constraint_bias(sc, bodies, q, qd);
    let r = jac.nrows();
    let mut kkt = DMatrix::<f64>::zeros(dof + r, dof + r);
    let mut rhs = DVector::<f64>::zeros(dof + r);
    for i in 0..dof {
        for j in 0..dof {
            kkt[(i, j)] = mm[i * dof + j];
        }
        rhs[i] = -h[i] + if i >= 3 { tau[i - 3] } else { 0.0 };
    }
    for a in 0..r {
        for j in 0..dof {
            kkt[(dof + a, j)] = jac[(a, j)];
            kkt[(j, dof + a)] = jac[(a, j)];
        }
        rhs[dof + a] = -jdqd[a];
    }
    // Redundant constraints (a closed chain's) make the KKT matrix singular: least
    // squares through the SVD gives the same accelerations.
    let x = kkt.svd(true, true).solve(&rhs, 1e-10).expect("SVD solve");
    x.rows(0, dof).into_owned()
}

/// Rows: x, y, θ of every stance body's contact frame.
fn constraint_jacobian(sc: &Scenario, bodies: &[usize], q: &[f64]) -> DMatrix<f64> {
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
fn constraint_bias(sc: &Scenario, bodies: &[usize], q: &[f64], qd: &[f64]) -> Vec<f64> {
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

/// Largest real part (1/s) of the eigenvalues of the constrained dynamics linearised
/// about `(q, q̇)` with `τ` held, in coordinates tangent to the constraints.
pub fn instability_rate(sc: &Scenario, phase: usize, q: &[f64], qd: &[f64], tau: &[f64]) -> f64 {
    let m = &sc.model;
    let dof = m.dof();
    let bodies: Vec<usize> = sc.phases[phase].stances.iter().map(|s| s.body).collect();
    let jac = constraint_jacobian(sc, &bodies, q);
    // Null space of J: eigenvectors of JᵀJ with (numerically) zero eigenvalues.
    let basis: DMatrix<f64> = if jac.nrows() == 0 {
        DMatrix::identity(dof, dof)
    } else {
        let eig = (jac.transpose() * &jac).symmetric_eigen();
        let top = eig.eigenvalues.max();
        let cols: Vec<DVector<f64>> = (0..dof)
            .filter(|&i| eig.eigenvalues[i] < 1e-10 * top)
            .map(|i| eig.eigenvectors.column(i).into_owned())
            .collect();
        DMatrix::from_columns(&cols)
    };
    let r = basis.ncols();
    let f = |dq: &DVector<f64>, dv: &DVector<f64>| -> DVector<f64> {
        let q1: Vec<f64> = (0..dof).map(|i| q[i] + (&basis * dq)[i]).collect();
        let v1: Vec<f64> = (0..dof).map(|i| qd[i] + (&basis * dv)[i]).collect();
        basis.transpose() * constrained_acceleration(sc, &bodies, &q1, &v1, tau)
    };
    let h = 1e-6;
    let mut a = DMatrix::<f64>::zeros(2 * r, 2 * r);
    for i in 0..r {
        a[(i, r + i)] = 1.0;
    }
    let zero = DVector::<f64>::zeros(r);
    for c in 0..r {
        let mut e = DVector::<f64>::zeros(r);
        e[c] = h;
        let dq = (f(&e, &zero) - f(&(-&e), &zero)) / (2.0 * h);
        let dv = (f(&zero, &e) - f(&zero, &(-&e))) / (2.0 * h);
        for i in 0..r {
            a[(r + i, c)] = dq[i];
            a[(r + i, r + c)] = dv[i];
        }
    }
    a.complex_eigenvalues()
        .iter()
        .map(|z| z.re)
        .fold(f64::NEG_INFINITY, f64::max)
}
