//! The model's own instability rate at an instant: the largest real part of the
//! eigenvalues of the dynamics linearised under fixed torques, with the stance bodies
//! held by bilateral contact constraints. Open-loop drift can grow no slower than this;
//! a fitted growth rate far above it points at the engine or the plan, not at physics.

use crate::model::constrained::{constrained_acceleration, constraint_jacobian};
use crate::model::Scenario;
use nalgebra::{DMatrix, DVector};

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
