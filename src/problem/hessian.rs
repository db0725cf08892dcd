//! The Lagrangian's curvature per block: `Σ_r w_r ∇²g_r` over a block's locals, by
//! forward differences of the rows' exact (dual-number) gradients, plus on an interval's
//! block the same interval's cost curvature (by differences of its exact gradient too).
//!
//! A partitioned BFGS learns a block's curvature from one step per iteration, so a
//! block of k locals needs on the order of k steps to know its curvature; on walk
//! (blocks of tens of locals) the iterates took steps of 1-4 region units for cost
//! decreases of 1e-3 for hundreds of iterations. Differences of exact gradients give
//! the whole block at every iteration for k gradient evaluations of the block.

use super::{Block, BlockKind, Context, Problem, D, DIRS};
use crate::scalar::Scalar;

/// How the blocks difference the exact gradients, with the step relative to `1 + |x|`.
///
/// Forward differences err by `h/2 · |∇³g|` plus round-off `~ε |∇g| / h`. At climb's
/// committed plan (`examples/hessian_noise.rs`: rows weighted in their scaled units, the
/// cost by the solver's weight, ‖H‖_F 3.7e4) the blocks moved by 2.5e-2 (Frobenius;
/// 8.6e-3 in one entry) from a step of 1e-7 to 1e-8 and tenfold less per decade down to
/// 1e-9, where round-off takes over (1.4e-2 from 1e-9 to 1e-10): the two balance near
/// 2e-9, at an error of about 1.3e-3, twentyfold below the old step's (1e-7). Near a
/// solution the solver lives on curvatures of that size: the active null space's lowest
/// was −1.03e-4 in the region's metric, along a phase duration, whose entries the
/// metric scales by 1e-2. Central differences err by `h²/6 · |∇⁴g|` (6.5e-5 at 1e-5,
/// under 1e-6 at 1e-6) for twice the gradient passes; warm from that plan, 40
/// iterations reached 3 344.3330 with them (central, 1e-6), 3 344.3322 with forward at
/// 3e-9 and 3 344.3366 at 1e-7 (N² m² s; stationarity 3.4e-5, 3.4e-5, 9.5e-5), so the
/// forward step at the balance is the planner's: the curvature is a third of a climb
/// iteration's time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Difference {
    Forward(f64),
    Central(f64),
}

/// The planner's differences (see [`Difference`]).
pub const DIFFERENCE: Difference = Difference::Forward(3e-9);

impl Problem {
    /// For each block index in `which` (into `self.blocks`), the row-major symmetric
    /// matrix `Σ_{r ∈ rows} w[r] ∇²g_r` over the block's locals, at the variables `x`
    /// (P and the epigraph variables, which enter linearly and have no curvature). With
    /// `cost_weight`, an interval's block also gets the Hessian of `cost_weight · Σ r²`
    /// over the same interval's cost residuals (which share its locals).
    pub fn weighted_row_hessians(
        &self,
        x: &[f64],
        w: &[f64],
        which: &[usize],
        cost_weight: Option<f64>,
    ) -> Vec<Vec<f64>> {
        self.weighted_row_hessians_by(x, w, which, cost_weight, DIFFERENCE)
    }

    /// [`Problem::weighted_row_hessians`] by the differences `difference`.
    pub fn weighted_row_hessians_by(
        &self,
        x: &[f64],
        w: &[f64],
        which: &[usize],
        cost_weight: Option<f64>,
        difference: Difference,
    ) -> Vec<Vec<f64>> {
        assert_eq!(x.len(), self.n_vars());
        assert_eq!(w.len(), self.rows.len());
        let threads = std::thread::available_parallelism()
            .map_or(1, |n| n.get())
            .clamp(1, 2);
        let parts: Vec<Vec<(usize, usize)>> = (0..threads)
            .map(|t| {
                which
                    .iter()
                    .copied()
                    .enumerate()
                    .skip(t)
                    .step_by(threads)
                    .collect()
            })
            .collect();
        let done: Vec<Vec<(usize, Vec<f64>)>> = std::thread::scope(|scope| {
            let handles: Vec<_> = parts
                .iter()
                .map(|part| {
                    scope.spawn(move || self.hessians_of(x, w, part, cost_weight, difference))
                })
                .collect();
            handles
                .into_iter()
                .map(|h| h.join().expect("hessian thread"))
                .collect()
        });
        let mut out = vec![Vec::new(); which.len()];
        for (k, h) in done.into_iter().flatten() {
            out[k] = h;
        }
        out
    }

    /// The blocks whose rows have curvature (every block but the linear velocity
    /// bounds), in order: the solver's quasi-Newton and computed blocks.
    pub fn curved_blocks(&self) -> Vec<usize> {
        (0..self.blocks.len())
            .filter(|&b| !matches!(self.blocks[b].kind, BlockKind::Velocity { .. }))
            .collect()
    }

    /// The cost block with the same phase and interval as block `b`, if any.
    fn cost_block_of(&self, b: usize) -> Option<usize> {
        let BlockKind::Interval { phase, interval } = self.blocks[b].kind else {
            return None;
        };
        self.cost_blocks.iter().position(|c| {
            matches!(c.kind, BlockKind::Cost { phase: p, interval: i } if p == phase && i == interval)
        })
    }

    /// Whether every cost block shares an interval's block (so that the cost's curvature
    /// is wholly carried by `weighted_row_hessians` over all interval blocks).
    pub fn cost_blocks_match_intervals(&self) -> bool {
        let mut seen = vec![false; self.cost_blocks.len()];
        for b in 0..self.blocks.len() {
            if let Some(c) = self.cost_block_of(b) {
                if self.cost_blocks[c].locals != self.blocks[b].locals {
                    return false;
                }
                seen[c] = true;
            }
        }
        seen.iter().all(|&s| s)
    }

    fn hessians_of(
        &self,
        x: &[f64],
        w: &[f64],
        part: &[(usize, usize)],
        cost_weight: Option<f64>,
        difference: Difference,
    ) -> Vec<(usize, Vec<f64>)> {
        with_series_len!(self.sc.planner.taylor_order, NS, {
            let mut buf = Buffers::<NS> {
                cx: Context::<NS>::new(self),
                slot: vec![u16::MAX; x.len()],
                vals: Vec::new(),
                xp: x.to_vec(),
            };
            let mut out = Vec::with_capacity(part.len());
            for &(k, b) in part {
                let block = &self.blocks[b];
                let n = block.locals.len();
                let mut h = vec![0.0; n * n];
                if block.rows.clone().any(|r| w[r] != 0.0) {
                    let first = block.rows.start;
                    self.add_difference_hessian(
                        block,
                        x,
                        &|r, _| w[first + r],
                        difference,
                        &mut buf,
                        &mut h,
                    );
                }
                if let (Some(cw), Some(c)) = (cost_weight, self.cost_block_of(b)) {
                    // The cost's whole curvature, 2 cw (JᵣᵀJᵣ + Σ r ∇²r): at an optimum
                    // the torques are not small, so Gauss-Newton alone is not it.
                    let cb = &self.cost_blocks[c];
                    debug_assert_eq!(cb.locals, block.locals);
                    self.add_difference_hessian(
                        cb,
                        x,
                        &|_, r| 2.0 * cw * r,
                        difference,
                        &mut buf,
                        &mut h,
                    );
                }
                // Within a chunk both triangles were differenced: their mean. Across
                // chunks only the lower one (see `add_difference_hessian`).
                for i in 0..n {
                    for j in 0..i {
                        let s = if i / DIRS == j / DIRS {
                            0.5 * (h[i * n + j] + h[j * n + i])
                        } else {
                            h[i * n + j]
                        };
                        h[i * n + j] = s;
                        h[j * n + i] = s;
                    }
                }
                out.push((k, h));
            }
            out
        })
    }

    /// Adds to `h` (row-major over `block.locals`) the difference Jacobian of
    /// `Σ_r coef(r, g_r) ∇g_r` over the block's rows (`r` counted within the block),
    /// the gradient of `Σ w_r g_r` for `coef = w_r` and of `cw Σ g_r²` for `2 cw g_r`:
    /// its lower triangle by chunks of [`DIRS`] locals (rows from the column's own chunk
    /// on, the rest left as it was). A gradient is one dual pass per chunk, and the
    /// Hessian is symmetric, so column j needs only the chunks from j's: on walk's
    /// blocks of 49 locals (chunks of 16, 16, 16 and 1) 145 passes per side instead of
    /// 196.
    fn add_difference_hessian<const NS: usize>(
        &self,
        block: &Block,
        x: &[f64],
        coef: &dyn Fn(usize, f64) -> f64,
        difference: Difference,
        buf: &mut Buffers<NS>,
        h: &mut [f64],
    ) {
        let n = block.locals.len();
        let g0 = match difference {
            Difference::Forward(_) => self.weighted_gradient(block, coef, buf, 0),
            Difference::Central(_) => Vec::new(),
        };
        let (Difference::Forward(relative) | Difference::Central(relative)) = difference;
        for (j, &v) in block.locals.iter().enumerate() {
            let first = j / DIRS * DIRS;
            let step = relative * (1.0 + x[v].abs());
            buf.xp[v] = x[v] + step;
            let ahead = self.weighted_gradient(block, coef, buf, j / DIRS);
            let gm;
            let (behind, span): (&[f64], f64) = match difference {
                Difference::Forward(_) => (&g0, step),
                Difference::Central(_) => {
                    buf.xp[v] = x[v] - step;
                    gm = self.weighted_gradient(block, coef, buf, j / DIRS);
                    (&gm, 2.0 * step)
                }
            };
            buf.xp[v] = x[v];
            for i in first..n {
                h[i * n + j] += (ahead[i] - behind[i]) / span;
            }
        }
    }

    /// `Σ_r coef(r, g_r) ∇g_r` over the block's locals, at `buf.xp`: its entries from
    /// chunk `from` of [`DIRS`] locals on (the others 0).
    fn weighted_gradient<const NS: usize>(
        &self,
        block: &Block,
        coef: &dyn Fn(usize, f64) -> f64,
        buf: &mut Buffers<NS>,
        from: usize,
    ) -> Vec<f64> {
        let mut g = vec![0.0; block.locals.len()];
        for (ci, chunk) in block.locals.chunks(DIRS).enumerate().skip(from) {
            for (d, &v) in chunk.iter().enumerate() {
                buf.slot[v] = d as u16;
            }
            let (slot, xp) = (&buf.slot, &buf.xp);
            let get = |i: usize| -> D {
                match slot[i] {
                    u16::MAX => D::cst(xp[i]),
                    s => D::var(xp[i], s as usize),
                }
            };
            buf.vals.clear();
            self.block_rows::<D, NS>(block, &get, &mut buf.cx.d, &mut buf.vals);
            for (r, v) in buf.vals.iter().enumerate() {
                let c = coef(r, v.re);
                if c != 0.0 {
                    for d in 0..chunk.len() {
                        g[ci * DIRS + d] += c * v.eps[d];
                    }
                }
            }
            for &v in chunk {
                buf.slot[v] = u16::MAX;
            }
        }
        g
    }
}

/// Scratch space of one thread.
struct Buffers<const NS: usize> {
    cx: Context<NS>,
    slot: Vec<u16>,
    vals: Vec<D>,
    /// The point being differentiated at (`x` with one local moved).
    xp: Vec<f64>,
}
