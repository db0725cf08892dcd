//! Making the sum of the computed blocks definite as a whole.
//!
//! Each computed block is made semidefinite on its own (see `augment`, `bfgs`), but the
//! blocks overlap (a phase's intervals share its control points, duration and force
//! weights, and the cost's share of each interval its torques), so one block's negative
//! curvature is often another's positive, and clipping each part stiffens the model
//! along the steps: on climb (session 34) 10-54 times the unclipped Lagrangian along
//! them, each step 1e-3 with the trust region at 0.5-1, and on session 30's cartwheel 12
//! times (see `restart`). With `convexify = "sum"` the blocks enter the model whole and
//! their sum `S` is mended where it is indefinite: `S = L D Lᵀ` (QDLDL's fill-reducing
//! order, equilibrated) becomes `L D₊ Lᵀ`, `D₊ = max(D, 0)`, which adds curvature only
//! along the columns of L whose pivots were negative, and just enough to make it flat
//! there (a modified Cholesky factorisation in the sense of Gill, Murray and Wright);
//! the QP's diagonal and the trust region bound the step along them.
//!
//! Measured (docs/planner.md, session 36), and not kept: mirroring the
//! pivots (`L |D| Lᵀ`, twice the correction) made walk's model 200 times the unclipped
//! Lagrangian along its late steps; shares θᵢ ∈ [0, 1] of each block's negative part,
//! cut where the sum's pivots failed, kept a mean of 0.04 on climb (the whole sum has
//! 125-198 negative pivots of 4 534) and its steps stayed 1e-3.

use super::bfgs::BlockBfgs;
use super::eqp::equilibrated_ldl;
use super::subproblem::push_blocks;
use std::ops::Range;

/// What makes the sum of the whole blocks definite.
pub(super) struct Mended {
    /// Upper-triangular entries over the original variables, added to the model.
    pub correction: Vec<(usize, usize, f64)>,
    /// How many pivots of the sum's factorisation were negative.
    pub negative_pivots: usize,
}

/// Puts every computed block whole into the model and returns what makes their sum `S`
/// (with the QP's diagonal) semidefinite: with `S = L D Lᵀ`,
/// `L D₊ Lᵀ = S + Σ_{Dₖ<0} |Dₖ| lₖ lₖᵀ`, as upper-triangular entries over the
/// original variables, and the count of negative pivots. `None`, with every block back
/// on its semidefinite part, when the factorisation fails or is not finite (a zero
/// pivot: the diagonal keeps the sum from being singular, so this is round-off).
pub(super) fn floor_negative_pivots(
    blocks: &mut [(BlockBfgs, Range<usize>)],
    n: usize,
) -> Option<Mended> {
    for (b, _) in blocks.iter_mut() {
        if b.raw.is_some() {
            b.whole = true;
        }
    }
    let fallback = |blocks: &mut [(BlockBfgs, Range<usize>)]| {
        for (b, _) in blocks.iter_mut() {
            b.whole = false;
        }
        None
    };
    let mut upper = Vec::new();
    push_blocks(&mut upper, blocks, n, false);
    let (r, (c, v)): (Vec<usize>, (Vec<usize>, Vec<f64>)) =
        upper.into_iter().map(|(i, j, x)| (i, (j, x))).unzip();
    let Ok((e, ldl)) = equilibrated_ldl(&super::csc::from_triplets(n, n, &r, &c, &v)) else {
        return fallback(blocks);
    };
    if ldl.D.iter().any(|d| !d.is_finite()) || ldl.L.nzval.iter().any(|l| !l.is_finite()) {
        return fallback(blocks);
    }
    let mut out = Vec::new();
    let mut negative = 0;
    for k in 0..n {
        if ldl.D[k] >= 0.0 {
            continue;
        }
        negative += 1;
        let w = -ldl.D[k];
        // Column k of L over the original variables, unequilibrated: S = E⁻¹ S̃ E⁻¹.
        let mut col: Vec<(usize, f64)> = vec![(ldl.perm[k], 1.0)];
        for p in ldl.L.colptr[k]..ldl.L.colptr[k + 1] {
            col.push((ldl.perm[ldl.L.rowval[p]], ldl.L.nzval[p]));
        }
        for &(gi, li) in &col {
            for &(gj, lj) in &col {
                if gi <= gj {
                    out.push((gi, gj, w * li * lj / (e[gi] * e[gj])));
                }
            }
        }
    }
    Some(Mended {
        correction: out,
        negative_pivots: negative,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::subproblem::MODEL_DIAGONAL;
    use nalgebra::DMatrix;

    fn block(vars: Vec<usize>, h: &[f64]) -> (BlockBfgs, Range<usize>) {
        let mut b = BlockBfgs::new(vars, 1.0);
        b.set_semidefinite_part(h);
        (b, 0..0)
    }

    /// The model's dense matrix over `n` variables: the blocks, the correction and the
    /// QP's diagonal.
    fn dense(
        blocks: &[(BlockBfgs, Range<usize>)],
        c: &[(usize, usize, f64)],
        n: usize,
    ) -> DMatrix<f64> {
        let mut m = DMatrix::from_diagonal_element(n, n, MODEL_DIAGONAL);
        for (b, _) in blocks {
            let k = b.vars.len();
            for i in 0..k {
                for j in 0..k {
                    m[(b.vars[i], b.vars[j])] += b.model()[i * k + j];
                }
            }
        }
        for &(i, j, v) in c {
            m[(i, j)] += v;
            if i != j {
                m[(j, i)] += v;
            }
        }
        m
    }

    /// The mended model's dense matrix, the count of negative pivots and of correction
    /// entries.
    fn mend(blocks: &mut [(BlockBfgs, Range<usize>)], n: usize) -> (DMatrix<f64>, usize, usize) {
        let Mended {
            correction,
            negative_pivots,
        } = floor_negative_pivots(blocks, n).unwrap();
        (
            dense(blocks, &correction, n),
            negative_pivots,
            correction.len(),
        )
    }

    #[test]
    fn negative_curvature_another_block_carries_is_kept_whole() {
        // Over x₀: one block curves −1, the other +3; the sum (2) is definite.
        let mut blocks = vec![
            block(vec![0, 1], &[-1.0, 0.0, 0.0, 1.0]),
            block(vec![0], &[3.0]),
        ];
        let (m, k, entries) = mend(&mut blocks, 2);
        assert_eq!((entries, k), (0, 0));
        assert_eq!(blocks[0].0.model()[0], -1.0);
        assert!((m[(0, 0)] - 2.0).abs() < 1e-7);
    }

    #[test]
    fn an_indefinite_sum_is_mended_to_flat() {
        // Curvature −4 + 1 on x₀, coupled to x₁ (curvature 1): the sum has eigenvalues of
        // both signs. Mended, it is semidefinite and singular (but for the QP's
        // diagonal), flat along the direction whose pivot was negative.
        let mut blocks = vec![
            block(vec![0, 1], &[-4.0, 0.5, 0.5, 1.0]),
            block(vec![0], &[1.0]),
        ];
        let (m, k, entries) = mend(&mut blocks, 2);
        assert_eq!(k, 1);
        assert!(entries > 0);
        let eig = nalgebra::SymmetricEigen::new(m.clone()).eigenvalues;
        assert!(eig.min().abs() < 1e-7, "{eig}");
        assert!(eig.max() > 1.0, "{eig}");
        // The sum itself curves down (by more than 3): the correction made it flat.
        let unmended = nalgebra::SymmetricEigen::new(dense(&blocks, &[], 2)).eigenvalues;
        assert!(unmended.min() < -3.0, "{unmended}");
    }

    #[test]
    fn only_the_indefinite_variables_gain_curvature() {
        // x₀'s negative curvature has another block to carry it, x₁'s has none; x₂ is
        // coupled to neither.
        let mut blocks = vec![
            block(vec![0], &[-1.0]),
            block(vec![0], &[3.0]),
            block(vec![1], &[-1.0]),
            block(vec![2], &[5.0]),
        ];
        let (m, k, entries) = mend(&mut blocks, 3);
        assert_eq!(k, 1);
        assert!(entries > 0);
        assert!((m[(0, 0)] - 2.0).abs() < 1e-7);
        assert!(m[(1, 1)].abs() < 1e-12, "{}", m[(1, 1)]);
        assert!((m[(2, 2)] - 5.0).abs() < 1e-7);
    }

    #[test]
    fn a_learned_block_is_its_own_model() {
        let mut blocks = vec![block(vec![0], &[-1.0]), block(vec![0], &[3.0])];
        floor_negative_pivots(&mut blocks, 1).unwrap();
        assert!(blocks[0].0.whole);
        blocks[0].0.update(&[1.0], &[2.0]);
        assert!(!blocks[0].0.whole);
        assert_eq!(blocks[0].0.model(), &blocks[0].0.b[..]);
    }
}
