//! The motion problem (METHOD.md §3-§7): for a parameter vector P, the cost and every
//! constraint with exact sparse first derivatives, and a dense verifier.
//!
//! Rows come in blocks, each depending on a few entries of P (its `locals`): one block
//! per interval (the continuous families), one per phase boundary (the discrete
//! conditions), one per phase (the linear velocity bounds). Cost residuals come in one
//! block per interval. Exact derivatives are forward-mode duals over a block's locals
//! only, in chunks of [`DIRS`] directions; the blocks are also what a partitioned
//! quasi-Newton update of the Lagrangian needs.

pub mod families;
pub mod handover;
pub mod init;
pub mod motion;
pub mod nlp;
pub mod transcription;
pub mod verify;

use crate::error::{Error, Result};
use crate::model::scenario::{
    BaseMode, BoundaryUnits, ClosureAnchor, CostMode, Scenario, Transcription,
};
use crate::scalar::{Dual, Scalar, Taylor};
use crate::trajectory::params::ParamMap;
use families::{
    frame_derivatives, Balance, Clearance, Closure, ClosureBand, Continuous, Family, FrictionCone,
    TorqueLimits,
};
use motion::{locals, At, Motion};
use std::ops::Range;
use transcription::{
    bernstein_matrix, bernstein_rows, equality_rows, remainder_rows, GAUSS_LEGENDRE, REMAINDER_ROWS,
};

/// The least remainder estimate, as a fraction of its function's unit: the bound of
/// every epigraph variable. With the remainder at most `√2 (|ĉ_{K+1}| + 2|ĉ_{K+2}|)` a
/// walk torque maximum on a random motion was missed by 4e-5 N m; the smoothed norm
/// that was the remainder until session 8 had this floor (`3ε` at zero) and missed none.
/// It also keeps the four remainder rows of a function with no remainder (a closure
/// band the computed base holds exactly) off their degenerate corner `r = 0`.
const REMAINDER_FLOOR: f64 = 3e-4;

/// Dual directions per pass.
pub const DIRS: usize = 16;
type D = Dual<DIRS>;

#[derive(Debug, Clone)]
pub struct RowInfo {
    pub family: Family,
    pub equality: bool,
    pub phase: usize,
    pub interval: Option<usize>,
    pub label: String,
    /// A typical magnitude in the row's unit, for scaling.
    pub scale: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BlockKind {
    /// The continuous families on one interval.
    Interval { phase: usize, interval: usize },
    /// Discrete conditions at boundary `k`: 0 the start, `n` the end, else between
    /// phases `k − 1` and `k`.
    Boundary { k: usize },
    /// Linear joint velocity bounds of one phase.
    Velocity { phase: usize },
    /// Cost residuals of one interval.
    Cost { phase: usize, interval: usize },
}

#[derive(Debug, Clone)]
pub struct Block {
    pub kind: BlockKind,
    /// The entries of P the rows depend on (the epigraph variables, which enter the
    /// rows linearly, are not among them; see `Problem::aux_terms`).
    pub locals: Vec<usize>,
    /// Rows (or cost residuals) of this block.
    pub rows: Range<usize>,
}

/// Values and derivatives at one P.
#[derive(Debug, Clone, Default)]
pub struct Evaluation {
    /// Constraint values: `≤ 0` for inequalities, `= 0` for equalities.
    pub values: Vec<f64>,
    /// Constraint Jacobian as (row, column, value) triplets (empty without derivatives).
    pub jacobian: Vec<(usize, usize, f64)>,
    /// Cost residuals `r`: the cost is `Σ r²`.
    pub residuals: Vec<f64>,
    pub residual_jacobian: Vec<(usize, usize, f64)>,
    pub cost: f64,
}

impl Evaluation {
    /// The cost gradient `2 Jᵣᵀ r`.
    pub fn cost_gradient(&self, n: usize) -> Vec<f64> {
        let mut g = vec![0.0; n];
        for &(r, c, v) in &self.residual_jacobian {
            g[c] += 2.0 * v * self.residuals[r];
        }
        g
    }
}

pub struct Problem {
    pub sc: Scenario,
    pub map: ParamMap,
    pub rows: Vec<RowInfo>,
    pub blocks: Vec<Block>,
    pub cost_blocks: Vec<Block>,
    pub n_residuals: usize,
    pub clearance: Clearance,
    closure: Closure,
    bern: Vec<f64>,
    /// Bounds on the solver's variables: P's, then the epigraph variables' (at least
    /// `REMAINDER_FLOOR` of their function's unit).
    lower: Vec<f64>,
    upper: Vec<f64>,
    /// The first Bernstein row of each epigraph variable's function (Taylor
    /// transcription; variable `n_params() + k` belongs to `aux_rows[k]`).
    aux_rows: Vec<usize>,
    /// `(row, variable, coefficient)`: how the epigraph variables enter the rows (+1 in
    /// their function's Bernstein rows, −1 in its remainder rows).
    aux_terms: Vec<(usize, usize, f64)>,
    /// Per phase, per inequality function: whether it is the second of a mirrored pair
    /// (`Continuous::MIRRORED`), sharing the first's epigraph variable and remainder rows.
    shares_remainder: Vec<Vec<bool>>,
    /// Per phase and interval, the normalised phase times of the exact inequality rows
    /// ([`exact_points`]).
    exact_at: Vec<Vec<Vec<f64>>>,
    /// Per Bernstein row of a mirrored pair (`Continuous::MIRRORED`), the row of the
    /// same index on the pair's other side. The pair's functions sum to a constant and
    /// share the epigraph variable, so the two rows' gradients are opposite on every
    /// other variable: when both are active the QP fixes only the difference of their
    /// multipliers (`solver::net_opposed`).
    opposed: Vec<Option<usize>>,
}

/// Where an interval's inequalities are also rows at their exact values, as
/// (normalised phase time, row label): every interval's end and a phase's start
/// (interior starts are the previous interval's end), then the scenario's exact
/// instants inside the interval (`planner.exact_instants`, in increasing time). The
/// Taylor model, expanded at the interval's centre, is weakest at the ends, and phase
/// boundaries are where forces change fastest: on walk a leaving foot's friction cone
/// was missed by 2.4 N at the very end of its last stance interval, where the model's
/// end row read −0.4. The instants are where the dense verifier found a converged
/// plan's inequality violated between the rows (`planner::plan_problem`).
fn exact_points(
    sc: &Scenario,
    map: &ParamMap,
    phase: usize,
    interval: usize,
) -> Vec<(f64, String)> {
    let (s0, s1) = map.phases[phase].spline.interval_bounds(interval);
    let mut out = Vec::new();
    if interval == 0 {
        out.push((s0, "at start".to_string()));
    }
    out.push((s1, "at end".to_string()));
    let mut us: Vec<f64> = sc
        .planner
        .exact_instants
        .iter()
        .filter(|e| e.phase == phase && e.interval == interval)
        .map(|e| e.u)
        .collect();
    us.sort_by(f64::total_cmp);
    us.dedup();
    for u in us {
        out.push((s0 + 0.5 * (u + 1.0) * (s1 - s0), format!("at u={u:+.4}")));
    }
    out
}

/// Where an interval's equalities are expanded. At the centre by default (the paper's
/// rows). On a phase's first interval when a body arrives at its start, at that start,
/// and on its last interval when a body leaves at its end, at that end: there the
/// coefficients `c₀, c₁, c₂` of the stances' residuals put every stance of the phase on
/// its target at rest. A body staying in stance across the boundary makes the two
/// phases' computed bases agree there (exactly when it is the other phase's only
/// stance, as on walk and cartwheel; to the closure band otherwise, as on climb), and
/// the joints are continuous to second order, so the arriving (leaving) body is on its
/// target at rest in the other phase too: the boundary's own rows for it go. Beside
/// centre rows they were nearly dependent: on `step` the six smallest singular values
/// of the equality Jacobian (3.4e-3 to 2.6e-2, against 4.1e4 at the top) were each a
/// boundary pose row against the adjacent interval's closure rows, the last violation
/// the solver left (8e-6 m) was on one of them, and the interval carried seven rows
/// per direction for five new coefficients.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Anchor {
    Centre,
    Start,
    End,
}

fn anchor(sc: &Scenario, phase: usize, interval: usize) -> Anchor {
    if sc.planner.transcription != Transcription::Taylor
        || sc.planner.closure_anchor != ClosureAnchor::Boundary
    {
        return Anchor::Centre;
    }
    let here = &sc.phases[phase];
    // A body arrives from (leaves to) the neighbouring phase while another stays: the
    // staying body ties the two phases' computed bases together at the boundary, which
    // the implication needs. (With no body staying, or a single stance and no closure
    // rows at all, the boundary keeps its rows.)
    let changes = |other: usize| {
        let o = &sc.phases[other];
        let new = here.stances.iter().any(|s| o.stance_of(s.body).is_none());
        let kept = here.stances.iter().any(|s| o.stance_of(s.body).is_some());
        new && kept
    };
    let arrives = phase > 0 && interval == 0 && changes(phase - 1);
    let leaves =
        phase + 1 < sc.phases.len() && interval + 1 == here.intervals && changes(phase + 1);
    match (arrives, leaves) {
        (true, false) => Anchor::Start,
        (false, true) => Anchor::End,
        // A one-interval phase with both: its centre rows and the boundary rows.
        _ => Anchor::Centre,
    }
}

/// Whether boundary `k`'s rows for a body arriving in phase `k` (leaving after phase
/// `k − 1`) are implied by the adjacent interval's anchored equalities.
fn arrival_implied(sc: &Scenario, k: usize) -> bool {
    anchor(sc, k, 0) == Anchor::Start
}

fn leave_implied(sc: &Scenario, k: usize) -> bool {
    anchor(sc, k - 1, sc.phases[k - 1].intervals - 1) == Anchor::End
}

/// Runs `$body` with `const $n: usize = taylor_order + 5`: series long enough that the
/// accelerations, two derivatives down, are still exact to order K + 2 (the remainder
/// estimate reads orders K + 1 and K + 2).
macro_rules! with_series_len {
    ($order:expr, $n:ident, $body:block) => {
        match $order {
            2 => {
                const $n: usize = 7;
                $body
            }
            3 => {
                const $n: usize = 8;
                $body
            }
            4 => {
                const $n: usize = 9;
                $body
            }
            5 => {
                const $n: usize = 10;
                $body
            }
            6 => {
                const $n: usize = 11;
                $body
            }
            7 => {
                const $n: usize = 12;
                $body
            }
            8 => {
                const $n: usize = 13;
                $body
            }
            9 => {
                const $n: usize = 14;
                $body
            }
            10 => {
                const $n: usize = 15;
                $body
            }
            o => unreachable!("taylor_order {o} is validated to 2..=10"),
        }
    };
}

// After the macro, which it uses.
mod hessian;
pub use hessian::{Difference, DIFFERENCE};

/// What one continuous family contributes on one phase.
struct FamilyRows {
    family: Family,
    equality: bool,
    /// Its functions pair up and each pair shares a remainder (`Continuous::MIRRORED`).
    mirrored: bool,
    labels: Vec<String>,
    scale: f64,
}

/// The continuous families in row order.
struct Families<'a> {
    torque: TorqueLimits,
    friction: FrictionCone,
    clearance: &'a Clearance,
    closure: &'a Closure,
    band: ClosureBand<'a>,
    balance: Balance,
}

impl<'a> Families<'a> {
    fn new(clearance: &'a Clearance, closure: &'a Closure) -> Self {
        Families {
            torque: TorqueLimits,
            friction: FrictionCone,
            clearance,
            closure,
            band: ClosureBand { closure },
            balance: Balance,
        }
    }

    /// Each family's rows on `phase`, in row order.
    fn describe(&self, sc: &Scenario, map: &ParamMap, phase: usize) -> Vec<FamilyRows> {
        fn one<F: Continuous>(f: &F, sc: &Scenario, map: &ParamMap, phase: usize) -> FamilyRows {
            FamilyRows {
                family: F::FAMILY,
                equality: F::EQUALITY,
                mirrored: F::MIRRORED,
                labels: f.labels(sc, map, phase),
                scale: f.scale(sc),
            }
        }
        vec![
            one(&self.torque, sc, map, phase),
            one(&self.friction, sc, map, phase),
            one(self.clearance, sc, map, phase),
            one(&self.band, sc, map, phase),
            one(self.closure, sc, map, phase),
            one(&self.balance, sc, map, phase),
        ]
    }

    /// Every function, tagged equality or not, in row order.
    fn functions<S: Scalar, const N: usize>(
        &self,
        sc: &Scenario,
        at: At,
        m: &Motion<S, N>,
        ineq: &mut Vec<Taylor<S, N>>,
        eq: &mut Vec<Taylor<S, N>>,
    ) {
        ineq.clear();
        eq.clear();
        self.torque.functions(sc, at, m, ineq);
        self.friction.functions(sc, at, m, ineq);
        self.clearance.functions(sc, at, m, ineq);
        self.band.functions(sc, at, m, ineq);
        self.closure.functions(sc, at, m, eq);
        self.balance.functions(sc, at, m, eq);
    }
}

impl Problem {
    pub fn new(sc: Scenario) -> Result<Problem> {
        let map = ParamMap::new(&sc);
        let clearance = Clearance::new(&sc);
        let st = sc.planner.clone();
        let mut rows: Vec<RowInfo> = Vec::new();
        let mut blocks: Vec<Block> = Vec::new();
        let closure = Closure::new(&sc);
        let fams = Families::new(&clearance, &closure);
        let taylor = st.transcription == Transcription::Taylor;
        let mut aux_rows: Vec<usize> = Vec::new();
        let mut aux_terms: Vec<(usize, usize, f64)> = Vec::new();
        let mut opposed_pairs: Vec<(usize, usize)> = Vec::new();
        let row_labels = |equality: bool, phase: usize, interval: usize| -> Vec<String> {
            match (st.transcription, equality) {
                (Transcription::Taylor, false) => {
                    let mut v: Vec<String> =
                        (0..=st.taylor_order).map(|r| format!("#{r}")).collect();
                    v.extend(
                        exact_points(&sc, &map, phase, interval)
                            .into_iter()
                            .map(|e| e.1),
                    );
                    v.extend(
                        ["++", "+-", "-+", "--"]
                            .iter()
                            .map(|sg| format!("remainder {sg} under its bound")),
                    );
                    v
                }
                (Transcription::Taylor, true) => {
                    (0..=st.equality_order).map(|r| format!("#{r}")).collect()
                }
                (Transcription::Grid, _) => (0..st.grid_points).map(|r| format!("#{r}")).collect(),
            }
        };
        let exact_at: Vec<Vec<Vec<f64>>> = (0..sc.phases.len())
            .map(|k| {
                (0..sc.phases[k].intervals)
                    .map(|i| {
                        exact_points(&sc, &map, k, i)
                            .into_iter()
                            .map(|e| e.0)
                            .collect()
                    })
                    .collect()
            })
            .collect();
        let mut shares_remainder = Vec::new();
        for (k, ph) in sc.phases.iter().enumerate() {
            let desc = fams.describe(&sc, &map, k);
            shares_remainder.push(
                desc.iter()
                    .filter(|fr| !fr.equality)
                    .flat_map(|fr| (0..fr.labels.len()).map(|f| fr.mirrored && f % 2 == 1))
                    .collect::<Vec<bool>>(),
            );
            for i in 0..ph.intervals {
                let start = rows.len();
                // Inequalities first, then equalities: the order `functions` fills them.
                for pass_eq in [false, true] {
                    for fr in &desc {
                        if fr.equality != pass_eq {
                            continue;
                        }
                        let mut suffixes = row_labels(fr.equality, k, i);
                        if fr.equality {
                            match anchor(&sc, k, i) {
                                Anchor::Centre => {}
                                Anchor::Start => {
                                    suffixes.iter_mut().for_each(|r| *r += " at the start")
                                }
                                Anchor::End => {
                                    suffixes.iter_mut().for_each(|r| *r += " at the end")
                                }
                            }
                        }
                        for (f, l) in fr.labels.iter().enumerate() {
                            let epigraph = taylor && !fr.equality;
                            // The second of a mirrored pair: the first's variable, and
                            // no remainder rows of its own.
                            let shares = epigraph && fr.mirrored && f % 2 == 1;
                            if epigraph {
                                let first = rows.len();
                                if !shares {
                                    aux_rows.push(first);
                                }
                                let var = map.len() + aux_rows.len() - 1;
                                let bern = st.taylor_order + 1;
                                let ends = exact_at[k][i].len();
                                for j in 0..bern {
                                    aux_terms.push((first + j, var, 1.0));
                                }
                                if shares {
                                    let partner = aux_rows[aux_rows.len() - 1];
                                    opposed_pairs
                                        .extend((0..bern).map(|j| (partner + j, first + j)));
                                }
                                if !shares {
                                    for j in 0..REMAINDER_ROWS {
                                        aux_terms.push((first + bern + ends + j, var, -1.0));
                                    }
                                }
                            }
                            let own = suffixes.len() - if shares { REMAINDER_ROWS } else { 0 };
                            for r in &suffixes[..own] {
                                rows.push(RowInfo {
                                    family: fr.family,
                                    equality: fr.equality,
                                    phase: k,
                                    interval: Some(i),
                                    label: format!("{l} {r}"),
                                    scale: fr.scale,
                                });
                            }
                        }
                    }
                }
                let (s0, s1) = map.phases[k].spline.interval_bounds(i);
                let loc = locals(
                    &sc,
                    &map,
                    At {
                        phase: k,
                        interval: i,
                        s0: 0.5 * (s0 + s1),
                        half: 0.0,
                    },
                );
                blocks.push(Block {
                    kind: BlockKind::Interval {
                        phase: k,
                        interval: i,
                    },
                    locals: loc,
                    rows: start..rows.len(),
                });
            }
        }
        // Linear velocity bounds per phase.
        for (k, _) in sc.phases.iter().enumerate() {
            let start = rows.len();
            let spline = &map.phases[k].spline;
            for joint in &sc.model.joints {
                for (i, _) in spline.derivative_weights() {
                    for side in ["upper", "lower"] {
                        rows.push(RowInfo {
                            family: Family::JointVelocity,
                            equality: false,
                            phase: k,
                            interval: Some(
                                spline.interval_of((i as f64 / spline.n_control() as f64).min(1.0)),
                            ),
                            label: format!("{} {side} derivative control {i}", joint.name),
                            scale: joint.velocity,
                        });
                    }
                }
            }
            let mut loc: Vec<usize> = (map.phases[k].joints
                ..map.phases[k].joints + sc.model.n_joints() * spline.n_control())
                .collect();
            loc.push(map.phases[k].duration);
            blocks.push(Block {
                kind: BlockKind::Velocity { phase: k },
                locals: loc,
                rows: start..rows.len(),
            });
        }
        // Discrete conditions at every boundary.
        let n_phases = sc.phases.len();
        for k in 0..=n_phases {
            let start = rows.len();
            for (label, scale) in boundary_labels(&sc, k) {
                rows.push(RowInfo {
                    family: Family::Boundary,
                    equality: true,
                    phase: k.min(n_phases - 1),
                    interval: None,
                    label,
                    scale,
                });
            }
            let mut loc = Vec::new();
            for at in boundary_points(&sc, &map, k) {
                loc.extend(locals(&sc, &map, at));
            }
            blocks.push(Block {
                kind: BlockKind::Boundary { k },
                locals: loc,
                rows: start..rows.len(),
            });
        }
        // Cost residuals.
        let mut cost_blocks = Vec::new();
        let mut n_res = 0;
        if st.cost == CostMode::Torque {
            for (k, ph) in sc.phases.iter().enumerate() {
                for i in 0..ph.intervals {
                    let n = GAUSS_LEGENDRE.len() * sc.model.n_joints();
                    let (s0, s1) = map.phases[k].spline.interval_bounds(i);
                    let loc = locals(
                        &sc,
                        &map,
                        At {
                            phase: k,
                            interval: i,
                            s0: 0.5 * (s0 + s1),
                            half: 0.0,
                        },
                    );
                    cost_blocks.push(Block {
                        kind: BlockKind::Cost {
                            phase: k,
                            interval: i,
                        },
                        locals: loc,
                        rows: n_res..n_res + n,
                    });
                    n_res += n;
                }
            }
        }
        if map.is_empty() {
            return Err(Error::Internal("the problem has no parameters".into()));
        }
        let mut lower = map.lower.clone();
        let mut upper = map.upper.clone();
        for i in rest_implied_controls(&sc, &map) {
            lower[i] = f64::NEG_INFINITY;
            upper[i] = f64::INFINITY;
        }
        lower.extend(aux_rows.iter().map(|&r| REMAINDER_FLOOR * rows[r].scale));
        upper.resize(map.len() + aux_rows.len(), f64::INFINITY);
        let mut opposed = vec![None; rows.len()];
        for &(a, b) in &opposed_pairs {
            opposed[a] = Some(b);
            opposed[b] = Some(a);
        }
        Ok(Problem {
            opposed,
            bern: bernstein_matrix(st.taylor_order),
            lower,
            upper,
            aux_rows,
            aux_terms,
            shares_remainder,
            exact_at,
            sc,
            map,
            rows,
            blocks,
            cost_blocks,
            n_residuals: n_res,
            clearance,
            closure,
        })
    }

    /// The rows of each inequality function of an interval block, in order: the
    /// Bernstein rows of its Taylor model, its exact values at the interval's ends, then
    /// its remainder rows unless it shares its pair's (Taylor transcription); or the
    /// grid's points. Empty for other blocks.
    pub fn inequality_function_rows(&self, block: &Block) -> Vec<Range<usize>> {
        let BlockKind::Interval { phase, interval } = block.kind else {
            return Vec::new();
        };
        let st = &self.sc.planner;
        let mut out = Vec::new();
        let mut at = block.rows.start;
        for &shares in &self.shares_remainder[phase] {
            let n = match st.transcription {
                Transcription::Taylor => {
                    st.taylor_order
                        + 1
                        + self.exact_at[phase][interval].len()
                        + if shares { 0 } else { REMAINDER_ROWS }
                }
                Transcription::Grid => st.grid_points,
            };
            out.push(at..at + n);
            at += n;
        }
        debug_assert!(
            at <= block.rows.end && (at == block.rows.end || self.rows[at].equality),
            "{:?}",
            block.kind
        );
        out
    }

    /// The entries of P (what a plan file stores).
    pub fn n_params(&self) -> usize {
        self.map.len()
    }

    /// The solver's variables: P, then one epigraph variable per inequality function
    /// and interval (Taylor transcription), bounding its remainder estimate.
    pub fn n_vars(&self) -> usize {
        self.lower.len()
    }

    pub fn lower(&self) -> &[f64] {
        &self.lower
    }

    pub fn upper(&self) -> &[f64] {
        &self.upper
    }

    /// The solver's variables for the motion `p`: each epigraph variable at its
    /// remainder estimate, the smallest value its rows and its floor allow.
    pub fn variables(&self, p: &[f64]) -> Vec<f64> {
        assert_eq!(p.len(), self.n_params());
        let mut x = p.to_vec();
        x.extend_from_slice(&self.lower[self.n_params()..]);
        if self.aux_rows.is_empty() {
            return x;
        }
        let ev = self.evaluate(&x, false);
        // The remainder rows read √2 (±ĉ_{K+1} ± 2ĉ_{K+2}) − r.
        for &(row, var, coef) in &self.aux_terms {
            if coef < 0.0 {
                x[var] = x[var].max(ev.values[row] + self.lower[var]);
            }
        }
        x
    }

    /// The epigraph variable `i` (an index into the solver's variables) belongs to this
    /// row's function (its first Bernstein row), if `i` is one.
    pub fn aux_row(&self, i: usize) -> Option<usize> {
        i.checked_sub(self.n_params()).map(|k| self.aux_rows[k])
    }

    /// The trust region's unit for epigraph variable `i`: `remainder_trust` of its
    /// function's units. It only follows its function's coefficients, which the region
    /// on P already limits; but far from feasible a remainder falls by thousands of
    /// units in a step, and at 1 the variables then lag behind it, each step's longest
    /// component (docs/planner.md, session 40).
    pub fn aux_trust_scale(&self, i: usize) -> Option<f64> {
        self.aux_row(i)
            .map(|r| self.sc.planner.remainder_trust * self.rows[r].scale)
    }

    /// The continuous families' function values at one instant, inequalities then
    /// equalities, in row order (the values the grid transcription samples).
    pub fn functions_at(&self, p: &[f64], at: At) -> (Vec<f64>, Vec<f64>) {
        let fams = Families::new(&self.clearance, &self.closure);
        let mut mo = Motion::<f64, 3>::new(&self.sc);
        mo.eval(&self.sc, &self.map, at, &|i| p[i]);
        let (mut ineq, mut eq) = (Vec::new(), Vec::new());
        fams.functions(&self.sc, at, &mo, &mut ineq, &mut eq);
        (
            ineq.iter().map(|x| x.c[0]).collect(),
            eq.iter().map(|x| x.c[0]).collect(),
        )
    }

    /// The equality rows and their Jacobian over P from `ev` (evaluated with
    /// derivatives), each row divided by its unit as the solver scales it: what the
    /// conditioning diagnostics read.
    pub fn scaled_equality_jacobian(
        &self,
        ev: &Evaluation,
    ) -> (Vec<usize>, nalgebra::DMatrix<f64>) {
        let eq: Vec<usize> = (0..self.rows.len())
            .filter(|&i| self.rows[i].equality)
            .collect();
        let params: Vec<usize> = (0..self.n_params()).collect();
        let j = self.scaled_jacobian(ev, &eq, &params);
        (eq, j)
    }

    /// The dense Jacobian of `rows` over the variables `columns` from `ev` (evaluated
    /// with derivatives), each row divided by its unit as the solver scales it.
    pub fn scaled_jacobian(
        &self,
        ev: &Evaluation,
        rows: &[usize],
        columns: &[usize],
    ) -> nalgebra::DMatrix<f64> {
        let position = |n: usize, of: &[usize]| {
            let mut pos = vec![usize::MAX; n];
            for (k, &i) in of.iter().enumerate() {
                pos[i] = k;
            }
            pos
        };
        let (row, col) = (
            position(self.rows.len(), rows),
            position(self.n_vars(), columns),
        );
        let mut j = nalgebra::DMatrix::<f64>::zeros(rows.len(), columns.len());
        for &(r, c, v) in &ev.jacobian {
            if row[r] != usize::MAX && col[c] != usize::MAX {
                j[(row[r], col[c])] += v / self.rows[r].scale;
            }
        }
        j
    }

    /// Evaluates every row and the cost at the solver's variables `p` (P and the
    /// epigraph variables, see [`Problem::variables`]), with exact sparse derivatives
    /// when `derivatives` is set. Blocks are shared between the two cores.
    pub fn evaluate(&self, p: &[f64], derivatives: bool) -> Evaluation {
        assert_eq!(p.len(), self.n_vars());
        let all: Vec<(bool, usize)> = (0..self.blocks.len())
            .map(|b| (false, b))
            .chain((0..self.cost_blocks.len()).map(|b| (true, b)))
            .collect();
        let threads = std::thread::available_parallelism()
            .map_or(1, |n| n.get())
            .clamp(1, 2);
        let parts: Vec<Vec<(bool, usize)>> = (0..threads)
            .map(|t| all.iter().copied().skip(t).step_by(threads).collect())
            .collect();
        let results: Vec<Partial> = std::thread::scope(|scope| {
            let handles: Vec<_> = parts
                .iter()
                .map(|part| scope.spawn(move || self.evaluate_blocks(p, part, derivatives)))
                .collect();
            handles
                .into_iter()
                .map(|h| h.join().expect("evaluation thread"))
                .collect()
        });
        let mut ev = Evaluation {
            values: vec![0.0; self.rows.len()],
            residuals: vec![0.0; self.n_residuals],
            ..Default::default()
        };
        for r in results {
            for (i, v) in r.values {
                ev.values[i] = v;
            }
            for (i, v) in r.residuals {
                ev.residuals[i] = v;
            }
            ev.jacobian.extend(r.jacobian);
            ev.residual_jacobian.extend(r.residual_jacobian);
        }
        for &(row, var, coef) in &self.aux_terms {
            ev.values[row] += coef * p[var];
            if derivatives {
                ev.jacobian.push((row, var, coef));
            }
        }
        ev.cost = ev.residuals.iter().map(|r| r * r).sum();
        ev
    }

    fn evaluate_blocks(&self, p: &[f64], blocks: &[(bool, usize)], derivatives: bool) -> Partial {
        with_series_len!(self.sc.planner.taylor_order, NS, {
            let mut cx = Context::<NS>::new(self);
            let mut out = Partial::default();
            let mut slot = vec![u16::MAX; p.len()];
            let mut vals_f: Vec<f64> = Vec::new();
            let mut vals_d: Vec<D> = Vec::new();
            for &(is_cost, b) in blocks {
                let block = if is_cost {
                    &self.cost_blocks[b]
                } else {
                    &self.blocks[b]
                };
                let target_vals = if is_cost {
                    &mut out.residuals
                } else {
                    &mut out.values
                };
                if !derivatives {
                    vals_f.clear();
                    self.block_rows::<f64, NS>(block, &|i| p[i], &mut cx.f, &mut vals_f);
                    debug_assert_eq!(vals_f.len(), block.rows.len(), "{:?}", block.kind);
                    target_vals.extend(block.rows.clone().zip(vals_f.iter().copied()));
                    continue;
                }
                let target_jac = if is_cost {
                    &mut out.residual_jacobian
                } else {
                    &mut out.jacobian
                };
                if block.locals.is_empty() {
                    vals_f.clear();
                    self.block_rows::<f64, NS>(block, &|i| p[i], &mut cx.f, &mut vals_f);
                    target_vals.extend(block.rows.clone().zip(vals_f.iter().copied()));
                    continue;
                }
                for (ci, chunk) in block.locals.chunks(DIRS).enumerate() {
                    for (d, &g) in chunk.iter().enumerate() {
                        slot[g] = d as u16;
                    }
                    vals_d.clear();
                    let get = |i: usize| -> D {
                        let s = slot[i];
                        if s == u16::MAX {
                            D::cst(p[i])
                        } else {
                            D::var(p[i], s as usize)
                        }
                    };
                    self.block_rows::<D, NS>(block, &get, &mut cx.d, &mut vals_d);
                    debug_assert_eq!(vals_d.len(), block.rows.len(), "{:?}", block.kind);
                    if ci == 0 {
                        target_vals.extend(block.rows.clone().zip(vals_d.iter().map(|v| v.re)));
                    }
                    for (r, v) in block.rows.clone().zip(vals_d.iter()) {
                        for (d, &g) in chunk.iter().enumerate() {
                            if v.eps[d] != 0.0 {
                                target_jac.push((r, g, v.eps[d]));
                            }
                        }
                    }
                    for &g in chunk {
                        slot[g] = u16::MAX;
                    }
                }
            }
            out
        })
    }

    /// The values of one block's rows, in any scalar.
    fn block_rows<S: Scalar, const NS: usize>(
        &self,
        block: &Block,
        get: &impl Fn(usize) -> S,
        m: &mut Motions<S, NS>,
        out: &mut Vec<S>,
    ) {
        let sc = &self.sc;
        let st = &sc.planner;
        let fams = Families::new(&self.clearance, &self.closure);
        match block.kind {
            BlockKind::Interval { phase, interval } => {
                let (s0, s1) = self.map.phases[phase].spline.interval_bounds(interval);
                let half = 0.5 * (s1 - s0);
                match st.transcription {
                    Transcription::Taylor => {
                        let at = At {
                            phase,
                            interval,
                            s0: 0.5 * (s0 + s1),
                            half,
                        };
                        // The exact values at the interval's ends and instants first
                        // (`m.short` is reused for each).
                        let ends = &self.exact_at[phase][interval];
                        if m.ends.len() < ends.len() {
                            m.ends.resize_with(ends.len(), Vec::new);
                        }
                        for (slot, &s_at) in ends.iter().enumerate() {
                            let at_end = At {
                                phase,
                                interval,
                                s0: s_at,
                                half: 0.0,
                            };
                            m.short.eval(sc, &self.map, at_end, get);
                            fams.functions(
                                sc,
                                at_end,
                                &m.short,
                                &mut m.ineq_short,
                                &mut m.eq_short,
                            );
                            m.ends[slot].clear();
                            m.ends[slot].extend(m.ineq_short.iter().map(|x| x.c[0]));
                        }
                        m.long.eval(sc, &self.map, at, get);
                        fams.functions(sc, at, &m.long, &mut m.ineq_long, &mut m.eq_long);
                        let shares = &self.shares_remainder[phase];
                        debug_assert_eq!(shares.len(), m.ineq_long.len());
                        for (f, g) in m.ineq_long.iter().enumerate() {
                            bernstein_rows(g, half, st.taylor_order, &self.bern, out);
                            for e in &m.ends[..ends.len()] {
                                out.push(e[f]);
                            }
                            if !shares[f] {
                                remainder_rows(g, half, st.taylor_order, out);
                            }
                        }
                        let (anchored, width) = match anchor(sc, phase, interval) {
                            Anchor::Centre => (None, half),
                            Anchor::Start => (Some(s0), s1 - s0),
                            Anchor::End => (Some(s1), s1 - s0),
                        };
                        if let Some(s_at) = anchored {
                            // The series at the interval's end, over the whole interval.
                            let at_end = At {
                                phase,
                                interval,
                                s0: s_at,
                                half: width,
                            };
                            m.long.eval(sc, &self.map, at_end, get);
                            fams.functions(sc, at_end, &m.long, &mut m.ineq_long, &mut m.eq_long);
                        }
                        for h in &m.eq_long {
                            equality_rows(h, width, st.equality_order, out);
                        }
                    }
                    Transcription::Grid => {
                        let g = st.grid_points;
                        m.grid_ineq.clear();
                        m.grid_eq.clear();
                        for j in 0..g {
                            // Points spread over the interval, its ends included.
                            let frac = if g == 1 {
                                0.5
                            } else {
                                j as f64 / (g - 1) as f64
                            };
                            let at = At {
                                phase,
                                interval,
                                s0: s0 + frac * (s1 - s0),
                                half: 0.0,
                            };
                            m.short.eval(sc, &self.map, at, get);
                            fams.functions(sc, at, &m.short, &mut m.ineq_short, &mut m.eq_short);
                            m.grid_ineq
                                .push(m.ineq_short.iter().map(|x| x.c[0]).collect());
                            m.grid_eq.push(m.eq_short.iter().map(|x| x.c[0]).collect());
                        }
                        for grid in [&m.grid_ineq, &m.grid_eq] {
                            let nf = grid.first().map_or(0, |v| v.len());
                            for f in 0..nf {
                                for row in grid.iter() {
                                    out.push(row[f]);
                                }
                            }
                        }
                    }
                }
            }
            BlockKind::Velocity { phase } => {
                let layout = &self.map.phases[phase];
                let t = get(layout.duration);
                for (j, joint) in sc.model.joints.iter().enumerate() {
                    for (i, w) in layout.spline.derivative_weights() {
                        let dq = (get(self.map.joint(phase, j, i + 1))
                            - get(self.map.joint(phase, j, i)))
                            * w;
                        out.push(dq - t * joint.velocity);
                        out.push(-dq - t * joint.velocity);
                    }
                }
            }
            BlockKind::Boundary { k } => self.boundary_rows(k, get, m, out),
            BlockKind::Cost { phase, interval } => {
                let (s0, s1) = self.map.phases[phase].spline.interval_bounds(interval);
                for (x, w) in GAUSS_LEGENDRE {
                    let at = At {
                        phase,
                        interval,
                        s0: s0 + 0.5 * (x + 1.0) * (s1 - s0),
                        half: 0.0,
                    };
                    m.short.eval(sc, &self.map, at, get);
                    // ∫ Γ² dt = T ∫ Γ² ds; the residual carries the square root of its weight.
                    let weight = (m.short.duration * (0.5 * w * (s1 - s0))).sqrt();
                    for tau in &m.short.tau {
                        out.push(tau.c[0] * weight);
                    }
                }
            }
        }
    }

    fn boundary_rows<S: Scalar, const NS: usize>(
        &self,
        k: usize,
        get: &impl Fn(usize) -> S,
        m: &mut Motions<S, NS>,
        out: &mut Vec<S>,
    ) {
        let sc = &self.sc;
        let n_phases = sc.phases.len();
        let pts = boundary_points(sc, &self.map, k);
        let variables = sc.planner.base == BaseMode::Variables;
        let coords: Vec<usize> = if variables {
            (0..sc.model.dof()).collect()
        } else {
            (3..sc.model.dof()).collect()
        };
        if k == 0 || k == n_phases {
            m.short.eval(sc, &self.map, pts[0], get);
            for &c in &coords {
                out.push(m.short.qd[c].c[0]);
                out.push(m.short.qdd[c].c[0]);
            }
            return;
        }
        // pts[0]: the end of phase k − 1; pts[1]: the start of phase k.
        m.short.eval(sc, &self.map, pts[0], get);
        m.other.eval(sc, &self.map, pts[1], get);
        for &c in &coords {
            out.push(m.short.q[c].c[0] - m.other.q[c].c[0]);
            out.push(m.short.qd[c].c[0] - m.other.qd[c].c[0]);
            out.push(m.short.qdd[c].c[0] - m.other.qdd[c].c[0]);
        }
        let (before, after) = (&sc.phases[k - 1], &sc.phases[k]);
        for s in &after.stances {
            if before.stance_of(s.body).is_none() && !arrival_implied(sc, k) {
                let f = frame_derivatives(sc, &m.short, s.body);
                push_frame_rows(&f, &s.target, out);
            }
        }
        for s in &before.stances {
            if after.stance_of(s.body).is_none() && !leave_implied(sc, k) {
                let f = frame_derivatives(sc, &m.other, s.body);
                push_frame_rows(&f, &s.target, out);
            }
        }
    }
}

fn push_frame_rows<S: Scalar>(f: &[[S; 3]; 3], target: &[f64; 3], out: &mut Vec<S>) {
    for a in 0..3 {
        out.push(f[0][a] - target[a]);
    }
    for a in 0..3 {
        out.push(f[1][a]);
    }
    for a in 0..3 {
        out.push(f[2][a]);
    }
}

/// The points a boundary's conditions are evaluated at.
fn boundary_points(sc: &Scenario, map: &ParamMap, k: usize) -> Vec<At> {
    let n = sc.phases.len();
    let end = |p: usize| At {
        phase: p,
        interval: map.phases[p].spline.intervals - 1,
        s0: 1.0,
        half: 0.0,
    };
    let start = |p: usize| At {
        phase: p,
        interval: 0,
        s0: 0.0,
        half: 0.0,
    };
    if k == 0 {
        vec![start(0)]
    } else if k == n {
        vec![end(n - 1)]
    } else {
        vec![end(k - 1), start(k)]
    }
}

/// The joint control points whose bounds the rest rows imply. At the motion's start
/// (end) every joint is at rest, which makes its first (last) three control points equal
/// (a clamped spline's velocity and acceleration there read only those; degree ≥ 3 is
/// validated). The rows are linear in them where they hold, so every step keeps them,
/// and the outer point's bound bounds the other two. Three copies of one bound, active
/// together where a joint starts at its limit (step's right knee), made the QP's active
/// set dependent with the two rest rows (`examples/qp_active_rank.rs`, session 12).
fn rest_implied_controls(sc: &Scenario, map: &ParamMap) -> Vec<usize> {
    let last = sc.phases.len() - 1;
    let mut out = Vec::new();
    for j in 0..sc.model.n_joints() {
        let nc = map.phases[0].spline.n_control();
        out.extend((1..3.min(nc - 1)).map(|c| map.joint(0, j, c)));
        let nc = map.phases[last].spline.n_control();
        out.extend((nc.saturating_sub(3).max(1)..nc - 1).map(|c| map.joint(last, j, c)));
    }
    out
}

/// The units of the velocity and acceleration rows of a boundary between `phases`
/// (`planner.boundary_units`). In SI a control point's unit change moves a climb
/// acceleration row by up to 3.4e4 against 1 for a position row (`examples/row_norms`),
/// and those rows were the worst after climb's small steps (session 33).
fn boundary_units(sc: &Scenario, phases: &[usize]) -> (f64, f64) {
    match sc.planner.boundary_units {
        BoundaryUnits::Si => (1.0, 1.0),
        BoundaryUnits::Spline => {
            let p = sc.planner.degree as f64;
            phases.iter().fold((1.0f64, 1.0f64), |(v, a), &k| {
                let rate = sc.phases[k].intervals as f64 / sc.phases[k].duration.min;
                (v.max(p * rate), a.max(p * (p - 1.0) * rate * rate))
            })
        }
    }
}

fn boundary_labels(sc: &Scenario, k: usize) -> Vec<(String, f64)> {
    let m = &sc.model;
    let n = sc.phases.len();
    let variables = sc.planner.base == BaseMode::Variables;
    let mut names: Vec<String> = Vec::new();
    if variables {
        names.extend(["base x", "base y", "base θ"].map(String::from));
    }
    names.extend(m.joints.iter().map(|j| j.name.clone()));
    let mut out = Vec::new();
    let adjacent: Vec<usize> = [k.checked_sub(1), (k < n).then_some(k)]
        .into_iter()
        .flatten()
        .collect();
    let (vel, acc) = boundary_units(sc, &adjacent);
    if k == 0 || k == n {
        let when = if k == 0 { "start" } else { "end" };
        for c in &names {
            out.push((format!("{c} velocity at rest at {when}"), vel));
            out.push((format!("{c} acceleration at rest at {when}"), acc));
        }
        return out;
    }
    for c in &names {
        for (what, unit) in [("position", 1.0), ("velocity", vel), ("acceleration", acc)] {
            out.push((format!("{c} {what} continuous into phase {k}"), unit));
        }
    }
    let (before, after) = (&sc.phases[k - 1], &sc.phases[k]);
    let frame_rows = |name: &str, how: &str, out: &mut Vec<(String, f64)>| {
        for (what, unit) in [("pose", 1.0), ("velocity", vel), ("acceleration", acc)] {
            for a in ["x", "y", "θ"] {
                out.push((format!("{name} {how}: {what} {a}"), unit));
            }
        }
    };
    for s in &after.stances {
        if before.stance_of(s.body).is_none() && !arrival_implied(sc, k) {
            frame_rows(
                &m.contacts[s.body].name,
                &format!("arrives at the end of phase {}", k - 1),
                &mut out,
            );
        }
    }
    for s in &before.stances {
        if after.stance_of(s.body).is_none() && !leave_implied(sc, k) {
            frame_rows(
                &m.contacts[s.body].name,
                &format!("leaves at the start of phase {k}"),
                &mut out,
            );
        }
    }
    out
}

#[derive(Default)]
struct Partial {
    values: Vec<(usize, f64)>,
    residuals: Vec<(usize, f64)>,
    jacobian: Vec<(usize, usize, f64)>,
    residual_jacobian: Vec<(usize, usize, f64)>,
}

/// Reusable motion buffers of one scalar type.
struct Motions<S: Scalar, const NS: usize> {
    long: Motion<S, NS>,
    short: Motion<S, 3>,
    other: Motion<S, 3>,
    ineq_long: Vec<Taylor<S, NS>>,
    eq_long: Vec<Taylor<S, NS>>,
    ineq_short: Vec<Taylor<S, 3>>,
    eq_short: Vec<Taylor<S, 3>>,
    grid_ineq: Vec<Vec<S>>,
    grid_eq: Vec<Vec<S>>,
    /// The inequality functions' exact values at the interval's exact points (buffers
    /// reused from block to block; as many in use as the interval has points).
    ends: Vec<Vec<S>>,
}

impl<S: Scalar, const NS: usize> Motions<S, NS> {
    fn new(sc: &Scenario) -> Self {
        Motions {
            long: Motion::new(sc),
            short: Motion::new(sc),
            other: Motion::new(sc),
            ineq_long: Vec::new(),
            eq_long: Vec::new(),
            ineq_short: Vec::new(),
            eq_short: Vec::new(),
            grid_ineq: Vec::new(),
            grid_eq: Vec::new(),
            ends: Vec::new(),
        }
    }
}

struct Context<const NS: usize> {
    f: Motions<f64, NS>,
    d: Motions<D, NS>,
}

impl<const NS: usize> Context<NS> {
    fn new(p: &Problem) -> Self {
        Context {
            f: Motions::new(&p.sc),
            d: Motions::new(&p.sc),
        }
    }
}
