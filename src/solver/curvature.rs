//! The constraints' curvature in the model: partitioned BFGS updates, the computed
//! blocks (convexified along the held rows' normals) and when a computed model is kept.

use super::*;

/// Where each block's computed curvature was evaluated: the values of its variables,
/// its rows' weights and the iteration. Late in a solve each evaluation of every block
/// cost ten QPs (1.0-1.3 s against 0.09 s on `step`) while the steps were 1e-4-1e-6,
/// so a block's model is kept while its own variables and weights have barely moved
/// since. A block's rows depend on its variables alone, so that test is per block:
/// late on walk a step moves a few phases' durations, force weights and control
/// points, and the other phases' blocks stand still.
pub(super) struct CurvatureAt {
    blocks: Vec<Option<BlockAt>>,
}

/// Why a block's kept curvature is evaluated again (see [`CurvatureAt::stale`]): the
/// first of these that holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Stale {
    /// Never evaluated.
    New,
    /// Kept for more than [`CURVATURE_KEPT_FOR`] iterations.
    Aged,
    /// One of its variables moved more than [`CURVATURE_MOVE`].
    Moved,
    /// Its variables held, but a row's weight changed more than
    /// [`CURVATURE_WEIGHT_CHANGE`].
    Reweighted,
}

struct BlockAt {
    x: Vec<f64>,
    w: Vec<f64>,
    iteration: usize,
}

/// A kept curvature model is evaluated again after this many iterations at the latest.
pub(super) const CURVATURE_KEPT_FOR: usize = 4;

/// ... or once one of its variables has moved this far (in trust-region units) since,
pub(super) const CURVATURE_MOVE: f64 = 1e-3;

/// ... or a row's weight by more than this share of it (plus the same share of a
/// thousandth of the largest weight, so that rows without a weight may take a small one).
pub(super) const CURVATURE_WEIGHT_CHANGE: f64 = 0.1;

impl CurvatureAt {
    /// No block evaluated yet.
    pub(super) fn new(blocks: usize) -> Self {
        Self {
            blocks: (0..blocks).map(|_| None).collect(),
        }
    }

    /// The blocks (over `locals`, holding `rows`) whose curvature at `x` with the row
    /// weights `w` must be evaluated again at iteration `it`, each with why.
    pub(super) fn stale<N: Nlp>(
        &self,
        nlp: &N,
        (locals, rows): (&[Vec<usize>], &[Range<usize>]),
        x: &[f64],
        w: &[f64],
        it: usize,
    ) -> Vec<(usize, Stale)> {
        let largest = w.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let why =
            |k: usize, at: &BlockAt| {
                if it - at.iteration > CURVATURE_KEPT_FOR {
                    Some(Stale::Aged)
                } else if !locals[k]
                    .iter()
                    .zip(&at.x)
                    .all(|(&i, b)| (x[i] - b).abs() <= CURVATURE_MOVE * nlp.variable_scale(i))
                {
                    Some(Stale::Moved)
                } else if !w[rows[k].clone()].iter().zip(&at.w).all(|(a, b)| {
                    (a - b).abs() <= CURVATURE_WEIGHT_CHANGE * (b.abs() + 1e-3 * largest)
                }) {
                    Some(Stale::Reweighted)
                } else {
                    None
                }
            };
        (0..self.blocks.len())
            .filter_map(|k| match &self.blocks[k] {
                None => Some((k, Stale::New)),
                Some(at) => why(k, at).map(|s| (k, s)),
            })
            .collect()
    }

    /// Records that the blocks `which` were evaluated at `x` with the weights `w`.
    pub(super) fn record(
        &mut self,
        which: &[usize],
        (locals, rows): (&[Vec<usize>], &[Range<usize>]),
        x: &[f64],
        w: &[f64],
        it: usize,
    ) {
        for &k in which {
            self.blocks[k] = Some(BlockAt {
                x: locals[k].iter().map(|&i| x[i]).collect(),
                w: w[rows[k].clone()].to_vec(),
                iteration: it,
            });
        }
    }

    /// The iteration of the oldest block model in use.
    pub(super) fn oldest(&self) -> usize {
        self.blocks
            .iter()
            .flatten()
            .map(|b| b.iteration)
            .min()
            .unwrap_or(0)
    }
}

/// With `curvature_window = Some(CURVATURE_WINDOW)` (the planner's `curvature = "auto"`)
/// the blocks learn the Lagrangian's curvature by BFGS until the cost has fallen by less
/// than CURVATURE_STALL (relative) over this many iterations, and from then on hold the
/// curvature the NLP computes (`Nlp::lagrangian_hessians`). Far from a solution the
/// computed curvature, made semidefinite and weighted by poor multipliers, is the
/// stiffer model: from walk's guess it had the cost at 0.61 (scaled) after 30
/// iterations where BFGS had it at 0.29. Near one BFGS stalls: after 300 iterations
/// walk's stationarity was 0.57 with the region at 5e-3, and from that plan the
/// computed curvature took it to 1e-4 in 30 iterations. Switched by this rule on a cold
/// start (at iteration 138), walk's plan cost 2 685 after 250 iterations, against 2 707
/// with BFGS throughout (the same code otherwise), so `auto` is the planner's default.
pub const CURVATURE_WINDOW: usize = 20;

pub(super) const CURVATURE_STALL: f64 = 1e-2;

/// Sets the blocks `which` from their computed curvature `hs` (one per entry, over the
/// block's `locals`), augmented along the `held` rows' normals when given.
pub(super) fn set_computed(
    blocks: &mut [(BlockBfgs, Range<usize>)],
    which: &[usize],
    hs: &[Vec<f64>],
    locals: &[Vec<usize>],
    held: Option<&Vec<Vec<(usize, f64)>>>,
) {
    for (&k, h) in which.iter().zip(hs) {
        let ((bf, rows), loc) = (&mut blocks[k], &locals[k]);
        match held {
            Some(held) => {
                let normals: Vec<(usize, Vec<(usize, f64)>)> = rows
                    .clone()
                    .filter(|&r| !held[r].is_empty())
                    .map(|r| (r, held[r].clone()))
                    .collect();
                bf.set_augmented(augment::augment(loc, h, &normals));
            }
            None => bf.set_semidefinite_part(h),
        }
    }
}

/// Per row, the σᵣ of the blocks' augmentation (0 for rows outside it).
pub(super) fn augmentation_weights(blocks: &[(BlockBfgs, Range<usize>)], m: usize) -> Vec<f64> {
    let mut sigma = vec![0.0; m];
    for (b, _) in blocks {
        for &(r, s) in &b.augmented {
            sigma[r] += s;
        }
    }
    sigma
}

/// The scaled sparse gradients of the rows every step holds: the equalities. Other rows
/// are empty. (With the inequalities the last QP held active as well, `½ σᵣ (aᵣ·d + cᵣ)²`
/// pinned them to their bounds, the QP broke other rows to keep them there, and on `step`
/// the region collapsed within 20 iterations of the switch.)
pub(super) fn held_rows(p: &Point, eq: &[bool], scale: &[f64]) -> Vec<Vec<(usize, f64)>> {
    let mut rows = vec![Vec::new(); eq.len()];
    for &(r, c, v) in &p.ev.jac {
        if eq[r] {
            rows[r].push((c, v * scale[r]));
        }
    }
    rows
}

pub(super) fn update_bfgs<N: Nlp>(
    nlp: &N,
    blocks: &mut [(BlockBfgs, Range<usize>)],
    a: &Point,
    b: &Point,
    lam: &[f64],
    scale: &[f64],
    learn_cost: bool,
) {
    let n = nlp.n();
    let m = lam.len();
    // λᵀ∇g per block, from one pass over each Jacobian's triplets.
    let mut row_block = vec![usize::MAX; m];
    for (k, (_, rows)) in blocks.iter().enumerate() {
        for r in rows.clone() {
            row_block[r] = k;
        }
    }
    let block_grads = |p: &Point| -> Vec<Vec<f64>> {
        let mut g = vec![vec![0.0; n]; blocks.len()];
        for &(r, c, v) in &p.ev.jac {
            let k = row_block[r];
            if k != usize::MAX {
                g[k][c] += lam[r] * v * scale[r];
            }
        }
        g
    };
    let (ga, gb) = (block_grads(a), block_grads(b));
    for (k, (bf, _)) in blocks.iter_mut().enumerate() {
        let s: Vec<f64> = bf.vars.iter().map(|&v| b.x[v] - a.x[v]).collect();
        let y: Vec<f64> = bf
            .vars
            .iter()
            .map(|&v| {
                let cost = if learn_cost {
                    b.ev.grad[v] - a.ev.grad[v]
                } else {
                    0.0
                };
                gb[k][v] - ga[k][v] + cost
            })
            .collect();
        bf.update(&s, &y);
    }
}
