//! Convexifying a block's computed curvature along its rows' normals before clipping.
//!
//! The QP needs a positive semidefinite model, but an SQP step only needs the
//! Lagrangian's curvature on the null space of the rows it holds (Nocedal & Wright
//! §18.1). Clipping a block's negative eigenvalues adds curvature on that null space
//! too wherever the negative eigenvectors are not normals of the held rows, and the
//! steps shrink: on `step` the accepted steps achieved ρ ≈ 1.9, a model about ten times
//! too stiff along them. Adding `σ Σ âᵣ âᵣᵀ` (unit normals of the block's equality and
//! QP-active rows) first moves the negative curvature onto those normals (Debreu's
//! lemma: for σ large enough the sum is definite whenever the reduced Hessian is), so
//! clipping takes what is left. The QP carries the addition as `½ σᵣ (aᵣ·d + cᵣ)²`,
//! which vanishes where the linearised row holds; so the addition does not move the
//! QP's solution among the points that hold the rows, and the predicted cost decrease
//! leaves it out.

/// Ladder of σ, relative to the block's spectral radius: the first that makes the
/// block definite is taken (the eigenvalues of `H + σN` rise with σ), else the last.
const SIGMA_LADDER: [f64; 5] = [1e-2, 1e-1, 1.0, 1e1, 1e2];

/// A block whose smallest eigenvalue is above `−DEFINITE · radius` needs no addition.
const DEFINITE: f64 = 1e-10;

/// A block's curvature over `vars` (its locals, then the columns outside them that its
/// rows' normals touch), row-major, before clipping; and for each row its weight
/// `σᵣ = σ / |aᵣ|²` in `½ σᵣ (aᵣ·d + cᵣ)²`.
#[derive(Debug, Clone, PartialEq)]
pub struct Augmented {
    pub vars: Vec<usize>,
    pub matrix: Vec<f64>,
    pub rows: Vec<(usize, f64)>,
}

/// `h` (row-major over `locals`) plus `σ Σ âᵣ âᵣᵀ` for the `rows`, each a row index with
/// its sparse gradient `(column, value)` in the QP's scaling. Returns `h` unchanged
/// (and no rows) when it is already semidefinite or has no rows to use.
pub fn augment(locals: &[usize], h: &[f64], rows: &[(usize, Vec<(usize, f64)>)]) -> Augmented {
    let n0 = locals.len();
    assert_eq!(h.len(), n0 * n0);
    let unchanged = || Augmented {
        vars: locals.to_vec(),
        matrix: h.to_vec(),
        rows: Vec::new(),
    };
    if n0 == 0 || rows.is_empty() || h.iter().any(|v| !v.is_finite()) {
        return unchanged();
    }
    let hm = nalgebra::DMatrix::from_row_slice(n0, n0, h);
    let eig = nalgebra::SymmetricEigen::new(hm);
    let radius = eig.eigenvalues.iter().fold(0.0f64, |a, l| a.max(l.abs()));
    if radius == 0.0 || eig.eigenvalues.min() >= -DEFINITE * radius {
        return unchanged();
    }
    let mut vars = locals.to_vec();
    for (_, a) in rows {
        for &(c, _) in a {
            if !vars.contains(&c) {
                vars.push(c);
            }
        }
    }
    let n = vars.len();
    let index = |c: usize| vars.iter().position(|&v| v == c).expect("column in vars");
    let mut normals = nalgebra::DMatrix::<f64>::zeros(n, n);
    let mut norms2 = Vec::with_capacity(rows.len());
    for (_, a) in rows {
        let nn: f64 = a.iter().map(|(_, v)| v * v).sum();
        norms2.push(nn);
        if nn == 0.0 || !nn.is_finite() {
            continue;
        }
        // Local indices once per row, not once per entry pair.
        let local: Vec<(usize, f64)> = a.iter().map(|&(c, v)| (index(c), v)).collect();
        for &(i, vi) in &local {
            for &(j, vj) in &local {
                normals[(i, j)] += vi * vj / nn;
            }
        }
    }
    let mut base = nalgebra::DMatrix::<f64>::zeros(n, n);
    base.view_mut((0, 0), (n0, n0))
        .copy_from(&nalgebra::DMatrix::from_row_slice(n0, n0, h));
    let mut sigma = 0.0;
    for rel in SIGMA_LADDER {
        sigma = rel * radius;
        let m = &base + &normals * sigma;
        if nalgebra::SymmetricEigen::new(m).eigenvalues.min() >= -DEFINITE * radius {
            break;
        }
    }
    let m = &base + &normals * sigma;
    let mut matrix = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            matrix[i * n + j] = 0.5 * (m[(i, j)] + m[(j, i)]);
        }
    }
    let weights = rows
        .iter()
        .zip(&norms2)
        .filter(|(_, &nn)| nn > 0.0 && nn.is_finite())
        .map(|((r, _), &nn)| (*r, sigma / nn))
        .collect();
    Augmented {
        vars,
        matrix,
        rows: weights,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn min_eig(m: &[f64], n: usize) -> f64 {
        nalgebra::SymmetricEigen::new(nalgebra::DMatrix::from_row_slice(n, n, m))
            .eigenvalues
            .min()
    }

    #[test]
    fn a_definite_block_is_left_alone() {
        let h = [2.0, 0.0, 0.0, 1.0];
        let a = augment(&[3, 4], &h, &[(0, vec![(3, 1.0)])]);
        assert_eq!(a.matrix, h.to_vec());
        assert!(a.rows.is_empty());
    }

    #[test]
    fn negative_curvature_along_a_normal_is_moved_onto_it() {
        // H = diag(1, −1); the row's normal is the second axis: on its null space (the
        // first axis) the curvature is 1, and the sum must keep exactly that there.
        let h = [1.0, 0.0, 0.0, -1.0];
        let a = augment(&[0, 1], &h, &[(7, vec![(1, 2.0)])]);
        assert!(min_eig(&a.matrix, 2) >= 0.0, "{:?}", a.matrix);
        assert_eq!(a.matrix[0], 1.0);
        assert_eq!(a.vars, vec![0, 1]);
        // σᵣ |a|² = σ, the weight on the unit normal.
        let (row, w) = a.rows[0];
        assert_eq!(row, 7);
        assert!((w * 4.0 - (a.matrix[3] + 1.0)).abs() < 1e-12);
    }

    #[test]
    fn a_normal_outside_the_locals_extends_the_block() {
        // A row linear in an outside column (an epigraph variable) joins it to the block.
        let h = [1.0, 0.0, 0.0, -1.0];
        let a = augment(&[0, 1], &h, &[(0, vec![(1, 1.0), (9, 1.0)])]);
        assert_eq!(a.vars, vec![0, 1, 9]);
        assert_eq!(a.matrix.len(), 9);
        // The normal's outer product reaches the outside column: σ/2 = σᵣ at (1, 9)
        // (entry 5 of the 3 × 3 row-major block) and (9, 9) (entry 8), since |a|² = 2.
        let (_, w) = a.rows[0];
        assert!(w > 0.0);
        assert!((a.matrix[5] - w).abs() < 1e-12);
        assert!((a.matrix[8] - w).abs() < 1e-12);
    }

    #[test]
    fn negative_curvature_on_the_null_space_stays_for_the_clip() {
        // The normal is the first axis, the negative curvature the second: no σ helps.
        let h = [1.0, 0.0, 0.0, -1.0];
        let a = augment(&[0, 1], &h, &[(0, vec![(0, 1.0)])]);
        assert_eq!(a.matrix[3], -1.0);
        assert!((a.matrix[0] - (1.0 + SIGMA_LADDER[SIGMA_LADDER.len() - 1])).abs() < 1e-12);
    }
}
