//! The Newton step on a step QP's active set (the EQP phase of SLIQP methods: Byrd,
//! Gould, Nocedal & Waltz 2004): the step QP chooses which rows and bounds bind, and
//! the equality-constrained problem on them is solved with the unclipped curvature.
//!
//! Why: the step QP needs a convex model, so each block's negative curvature is clipped,
//! and near a solution that model is 4-35× stiffer along the step than the Lagrangian
//! (median 13 over `step`'s last 100 iterations in session 17). The steps then fall
//! short by that factor and the iterates crawl linearly to the solution. On the active
//! set only the reduced curvature matters, which is positive at a strict local minimum
//! however indefinite the whole Hessian: the KKT matrix's inertia says whether it is,
//! and only then is the step taken.
//!
//! Measured on cold `step` (session 18): at a late iterate the reduced curvature is
//! definite (a dense eigendecomposition of the KKT matrix: 611 positive, 259 negative),
//! but the Newton steps, 20-50× the QP's and mostly along the phase durations and force
//! weights, broke rows by 1e-2-0.5. Held to a reach of their own and to no increase of
//! the violation, 23 of 170 were accepted: 278 iterations against 297.
//!
//! Session 19 added the second-order correction ([`correction`]) and a residual test
//! per row in the QP's scaling (a residual relative to the whole right-hand side had let
//! the step break linear rows by 2e-5). Then `step` converges in 184 iterations against
//! 297 (223 s against 341 s, the same day); on walk the solve is refused at nearly every
//! iteration (rows left 3e-4 off at any shift), so it changes nothing there.
//!
//! Session 20 found why (`describe_row`): the repair held two opposite rows of a
//! friction remainder's epigraph with the epigraph variable fixed by its floor, which
//! the Newton step had broken too. The repair now falls back to the first row the step
//! breaks (see [`active_set_step`]).

use super::qp::{Qp, QpSolution};
use clarabel::algebra::CscMatrix;
use clarabel::qdldl::{QDLDLFactorisation, QDLDLSettingsBuilder};

type Entry = (usize, usize, f64);

/// The negative diagonal on the active rows' block of the KKT matrix: it keeps the
/// factorisation defined when active rows are dependent (two friction rows at one
/// point, a closure row and its neighbour's continuity). Its δ·y on each row's residual
/// (unit rows, multipliers up to 1e6) is refined away in `solve_kkt`. See also the
/// augmentation in [`newton_step`].
const ROW_REGULARISATION: f64 = 1e-12;

/// The shifts of the curvature that may be taken, in the trust region's metric (a shift
/// δ adds δ/sᵢ² to variable i's curvature, sᵢ its scale: what a binding region's
/// multiplier δ would add; the scaled cost is of order 1): 0, then half-decades from
/// 1e-8 to 1. The step takes the least that works (see [`least_shift`]). Half-decades:
/// decades overshoot by up to tenfold, and every direction whose curvature is below the
/// shift is damped by it (climb's active null space curved down by 1.03e-4 along a
/// phase duration, session 37's probe, and 1e-3 was taken where 3.2e-4 lifts it).
fn shift_rung(k: usize) -> f64 {
    const DECADES: [f64; 9] = [1e-8, 1e-7, 1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 1e-1, 1.0];
    if k % 2 == 0 {
        DECADES[k / 2]
    } else {
        (DECADES[k / 2] * DECADES[k / 2 + 1]).sqrt()
    }
}

/// The number of nonzero shifts, [`shift_rung`]`(0..SHIFT_RUNGS)`.
const SHIFT_RUNGS: usize = 17;

/// The augmentation's weight ρ (rows scaled to their units, the cost to about 1; see
/// [`newton_step`]).
const AUGMENTATION: f64 = 1.0;

/// A solve whose residual exceeds this fraction of its right-hand side is refused: the
/// LDLᵀ factorisation pivots in a fixed order, which an indefinite matrix can make
/// unstable.
const RESIDUAL: f64 = 1e-8;

/// The QP's inequality rows that bind at its solution: those whose multiplier exceeds
/// their slack (of an interior-point solution's complementarity pair one is small), and
/// those at their bound whatever their multiplier (degenerate: left out, the Newton
/// step broke them at once and the ratio test cut it to nothing).
pub fn active_rows(qp: &Qp, sol: &QpSolution) -> Vec<bool> {
    let ax = product(&qp.ineq, &sol.x, qp.b_in.len());
    (0..qp.b_in.len())
        .map(|k| {
            let slack = qp.b_in[k] - ax[k];
            sol.z_in[k] > slack || slack <= AT_BOUND * (1.0 + qp.b_in[k].abs())
        })
        .collect()
}

/// A row this close to its bound at the QP's solution binds there (the step QPs are
/// solved to 1e-10 near a solution).
const AT_BOUND: f64 = 1e-9;

/// The minimiser of `½ xᵀHx + qᵀx` (H's upper-triangular entries `h`, q the QP's) on
/// the QP's equality rows and `active` inequality rows held as equalities, with the
/// smallest shift of H that makes it definite on their null space; refused when none
/// does or the solve is inaccurate (see [`Refused`]), searched from the shift `hint`
/// (see [`least_shift`]). A variable in an active row of its own (a bound, the region, a
/// slack's sign) stays at the QP's value; so does every slack.
pub fn newton_step(
    qp: &Qp,
    h: &[Entry],
    sol: &QpSolution,
    active: &[bool],
    metric: &[f64],
    hint: f64,
) -> Result<Newton, Refused> {
    let started = std::time::Instant::now();
    let nv = qp.n;
    let mut rows: Vec<(Vec<(usize, f64)>, f64)> = Vec::new();
    let mut origins: Vec<Origin> = Vec::new();
    let mut fixed = vec![false; nv];
    let mut gather = |entries: &[Entry],
                      b: &[f64],
                      keep: &dyn Fn(usize) -> bool,
                      origin: fn(usize) -> Origin| {
        let mut by_row: Vec<Vec<(usize, f64)>> = vec![Vec::new(); b.len()];
        for &(r, c, v) in entries {
            if v != 0.0 {
                by_row[r].push((c, v));
            }
        }
        for (r, a) in by_row.into_iter().enumerate() {
            if !keep(r) || a.is_empty() {
                continue;
            }
            if let [(c, _)] = a[..] {
                fixed[c] = true;
            } else {
                rows.push((a, b[r]));
                origins.push(origin(r));
            }
        }
    };
    gather(&qp.eq, &qp.b_eq, &|_| true, Origin::Equality);
    gather(&qp.ineq, &qp.b_in, &|k| active[k], Origin::Inequality);
    // Slack columns carry no curvature: they stay where the QP put them (the caller asks
    // for this step only when they are ~0).
    let mut curved = vec![false; nv];
    for &(i, j, v) in h {
        if i == j && v > 0.0 {
            curved[i] = true;
        }
    }
    for (c, f) in fixed.iter_mut().enumerate() {
        *f |= !curved[c];
    }
    let free: Vec<usize> = (0..nv).filter(|&c| !fixed[c]).collect();
    let mut slot = vec![usize::MAX; nv];
    for (k, &c) in free.iter().enumerate() {
        slot[c] = k;
    }
    let nf = free.len();
    // Every variable held by an active bound (the region's box, at a radius of 6e-8 on
    // the cartwheel): the QP's solution is the only point of the active set, and QDLDL
    // indexes the first pivot of an empty matrix (a panic, in session 45's run).
    if nf == 0 {
        return Err(Refused::NoFreeVariable);
    }
    // The rows over the free variables, their constants moved over, each scaled to unit
    // norm (which leaves the step alone): rows in their units run from 1e-3 (a foot's
    // `y` closure) to 4.6e4 (acceleration continuity) on `step`. A row left without a
    // free variable cannot be moved and is left out.
    let (reduced, origins): (Vec<UnitRow>, Vec<Origin>) = rows
        .iter()
        .zip(origins)
        .filter_map(|((a, b), origin)| {
            let mut bt = *b;
            let mut af = Vec::new();
            for &(c, v) in a {
                match slot[c] {
                    usize::MAX => bt -= v * sol.x[c],
                    k => af.push((k, v)),
                }
            }
            let norm = af.iter().map(|(_, v)| v * v).sum::<f64>().sqrt();
            (norm > 0.0).then(|| {
                let unit = af.into_iter().map(|(k, v)| (k, v / norm)).collect();
                ((unit, bt / norm, norm), origin)
            })
        })
        .unzip();
    let size = nf + reduced.len();
    // The right-hand side, with the fixed variables' terms moved over.
    let mut rhs = vec![0.0; size];
    for (k, &c) in free.iter().enumerate() {
        rhs[k] = -qp.q[c];
    }
    let (mut ki, mut kj, mut kv) = (Vec::new(), Vec::new(), Vec::new());
    for &(i, j, v) in h {
        match (slot[i], slot[j]) {
            (usize::MAX, usize::MAX) => {}
            (a, usize::MAX) => rhs[a] -= v * sol.x[j],
            (usize::MAX, b) => rhs[b] -= v * sol.x[i],
            (a, b) => {
                ki.push(a.min(b));
                kj.push(a.max(b));
                kv.push(v);
            }
        }
    }
    // ½ρ‖A x − b‖² added to the cost changes nothing on the rows, and makes the
    // variables' block definite wherever the null space's is (Debreu): a variable
    // without curvature (the 1e-8 diagonal of an epigraph variable) then no longer
    // makes its rows' pivots 1e8, against which a dependent row's −δ cancelled to an
    // exact zero on `step`. (That was before the equilibration in `solve_kkt`; the
    // measured runs had both.)
    add_rows_rhs(reduced.iter().map(|(a, b, _)| (&a[..], *b)), nf, &mut rhs);
    for (r, (a, _, _)) in reduced.iter().enumerate() {
        let row = nf + r;
        for (x, &(c, v)) in a.iter().enumerate() {
            ki.push(c);
            kj.push(row);
            kv.push(v);
            for &(c2, v2) in &a[x..] {
                ki.push(c.min(c2));
                kj.push(c.max(c2));
                kv.push(AUGMENTATION * v * v2);
            }
        }
        ki.push(row);
        kj.push(row);
        kv.push(-ROW_REGULARISATION);
    }
    // The least shift of the variables' diagonal that makes the inertia right
    // (IPOPT's inertia correction): negative curvature left on the null space is
    // lifted, and every other direction keeps its curvature but for the shift.
    // Assembled once (up to 1e6 triplets with the augmentation), with every free
    // variable's diagonal stored, so that each shift only adds to those entries.
    for k in 0..nf {
        ki.push(k);
        kj.push(k);
        kv.push(0.0);
    }
    let norms: Vec<f64> = reduced.iter().map(|r| r.2).collect();
    let unshifted = super::csc::from_triplets(size, size, &ki, &kj, &kv);
    if std::env::var_os("MULTICONTACT_PROBE").is_some() {
        let scale: Vec<f64> = free.iter().map(|&c| metric[c].powf(-0.5)).collect();
        let q: Vec<f64> = (0..nf).map(|k| rhs[k]).collect();
        probe_null_space(&unshifted, nf, &q, &scale, &free);
    }
    let weights: Vec<f64> = free.iter().map(|&c| metric[c]).collect();
    let assembled = started.elapsed();
    let mut kkt = ShiftedKkt::new(unshifted, nf, weights, norms)?;
    let symbolic = started.elapsed();
    let mut described = false;
    let mut probes = Vec::new();
    let found = least_shift(rung_of(hint), |shift| {
        let solved = kkt.factor(shift).and_then(|()| kkt.solve(&rhs));
        let outcome = match &solved {
            Ok(_) => "ok",
            Err(Refused::Inertia { .. }) => "inertia",
            Err(Refused::Residual { .. }) => "inaccurate",
            Err(Refused::Factorisation(_)) => "singular",
            Err(Refused::NoFreeVariable) => "empty",
        };
        probes.push((shift, outcome));
        solved
            .inspect_err(|why| match why {
                Refused::Inertia {
                    positive,
                    free,
                    rows,
                } if super::trace() => {
                    // How many directions of the active rows' null space (or dependent
                    // rows) the curvature leaves non-positive at this shift.
                    eprintln!(
                        "  kkt inertia at shift {shift:.0e}: {positive} positive pivots for {free} variables and {rows} rows"
                    );
                }
                Refused::Residual { row, .. } if !described && super::trace() => {
                    described = true;
                    describe_row(qp, sol, &reduced, &origins, *row);
                }
                _ => {}
            })
    });
    if super::trace() {
        let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
        eprintln!(
            "  kkt: {} variables and {} rows, assembled in {:.0} ms, ordered in {:.0} ms, {} factorisations in {:.0} ms: {}",
            nf,
            kkt.unshifted.n - nf,
            ms(assembled),
            ms(symbolic - assembled),
            probes.len(),
            ms(started.elapsed() - symbolic),
            probes
                .iter()
                .map(|(shift, outcome)| format!("{shift:.1e} {outcome}"))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    let (shift, y) = found?;
    let mut x = sol.x.clone();
    for (k, &c) in free.iter().enumerate() {
        x[c] = y[k];
    }
    Ok(Newton {
        x,
        shift,
        system: System {
            kkt,
            n: nv,
            free,
            reduced,
            origins,
        },
    })
}

/// Each reduced row's constant `b` (given with its entries, in the rows' order) on its
/// row of the right-hand side, and the augmentation's `ρ Aᵀ b` on the variables' (see
/// [`newton_step`]).
fn add_rows_rhs<'a>(
    rows: impl Iterator<Item = (&'a [(usize, f64)], f64)>,
    nf: usize,
    rhs: &mut [f64],
) {
    for (r, (a, b)) in rows.enumerate() {
        rhs[nf + r] = b;
        for &(c, v) in a {
            rhs[c] += AUGMENTATION * v * b;
        }
    }
}

/// How [`least_shift`]'s probe at one shift ended.
enum Probe<T> {
    Works(T),
    Fails,
    /// Inaccurate twice running: not the curvature's doing (on walk every shift then
    /// failed alike, rows left 3e-4 off, ten factorisations per iteration).
    Abort(Refused),
}

/// The least shift at which `solve` succeeds, 0 or a [`shift_rung`], with its result,
/// searched from `hint` (the rung that worked last; `None`: from the bottom).
///
/// A larger shift lifts the curvature further, and lifts a zero pivot (a singular
/// matrix: the curvature on the null space is zero somewhere) too. So the search gallops
/// from the hint (down while it works, up while it fails: 1, 2, 4… rungs), bisects the
/// bracket, and finds what trying every rung from the bottom would where the inertia is
/// monotone in the shift (near-dependent active rows make it noisy: there the two can
/// stop at different rungs, as on cartwheel_near case 3 at iteration 249). Why: the
/// ladder from 0 up, a decade at a time and bisected once, cost 7-9 factorisations at
/// the 3.2e-4 that cartwheel_near case 3 needed for its first 90 Newton steps (3 856
/// refused factorisations in its 165 steps); from the hint it costs three (0, the
/// hint, the rung below). 0 is tried first: late in a solve it is what works.
fn least_shift<T>(
    hint: Option<usize>,
    mut solve: impl FnMut(f64) -> Result<T, Refused>,
) -> Result<(f64, T), Refused> {
    let mut refused = None;
    let mut inaccurate = 0;
    let mut probe = |shift: f64| match solve(shift) {
        Ok(t) => {
            inaccurate = 0;
            Probe::Works(t)
        }
        Err(why) => {
            if matches!(why, Refused::Residual { .. }) {
                inaccurate += 1;
                if inaccurate == 2 {
                    return Probe::Abort(why);
                }
            } else {
                inaccurate = 0;
            }
            refused = Some(why);
            Probe::Fails
        }
    };
    if let Probe::Works(t) = probe(0.0) {
        return Ok((0.0, t));
    }
    // Every rung below `lo` fails; `hi` works (SHIFT_RUNGS: none known to).
    let (mut lo, mut hi, mut best) = (0, SHIFT_RUNGS, None);
    let start = hint.unwrap_or(0).min(SHIFT_RUNGS - 1);
    let (mut k, mut reach, mut first, mut bisecting) = (start, 1, None, false);
    loop {
        let worked = match probe(shift_rung(k)) {
            Probe::Works(t) => {
                (hi, best) = (k, Some(t));
                true
            }
            Probe::Fails => {
                lo = k + 1;
                false
            }
            Probe::Abort(why) => return best.map(|t| (shift_rung(hi), t)).ok_or(why),
        };
        // Galloping away from the hint while the outcome stays the first one.
        bisecting |= worked != *first.get_or_insert(worked);
        if lo >= hi {
            break;
        }
        k = if bisecting {
            (lo + hi) / 2
        } else if worked {
            hi.saturating_sub(reach).max(lo)
        } else {
            (start + reach).min(SHIFT_RUNGS - 1)
        };
        reach *= 2;
    }
    match best {
        Some(t) => Ok((shift_rung(hi), t)),
        None => Err(refused.expect("a rung was tried")),
    }
}

/// The rung of a shift [`least_shift`] returned (`None` for 0).
fn rung_of(shift: f64) -> Option<usize> {
    (shift > 0.0).then(|| {
        (0..SHIFT_RUNGS)
            .find(|&k| shift_rung(k) >= shift * (1.0 - 1e-9))
            .unwrap_or(SHIFT_RUNGS - 1)
    })
}

/// Diagnostic (`MULTICONTACT_PROBE`): the smallest eigenvalues of the curvature on the
/// active rows' null space, in the region's metric (variables over their scales), with
/// the gradient's component along each eigenvector. The null space is spanned by the
/// eigenvectors of `AᵀA` below 1e-12 of its largest eigenvalue, and the curvature is
/// `Zᵀ H Z` on it (a Debreu sum `H + σAᵀA` instead puts σ‖A‖² into the eigenvalues'
/// round-off, 3e-4 on climb). Dense: minutes on climb.
fn probe_null_space(
    k: &CscMatrix<f64>,
    nf: usize,
    minus_grad: &[f64],
    scale: &[f64],
    free: &[usize],
) {
    use nalgebra::{DMatrix, SymmetricEigen};
    let t = std::time::Instant::now();
    let mut h = DMatrix::<f64>::zeros(nf, nf);
    let nr = k.n - nf;
    let mut a = DMatrix::<f64>::zeros(nr, nf);
    for j in 0..k.n {
        for p in k.colptr[j]..k.colptr[j + 1] {
            let (i, v) = (k.rowval[p], k.nzval[p]);
            if j < nf {
                let v = v * scale[i] * scale[j];
                h[(i, j)] += v;
                if i != j {
                    h[(j, i)] += v;
                }
            } else if i < nf {
                a[(j - nf, i)] = v * scale[i];
            }
        }
    }
    let hmax = h.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let range = SymmetricEigen::new(a.transpose() * &a);
    let top = range.eigenvalues.iter().fold(0.0f64, |m, v| m.max(*v));
    let null: Vec<usize> = (0..nf)
        .filter(|&i| range.eigenvalues[i] < 1e-12 * top)
        .collect();
    let z = range.eigenvectors.select_columns(&null);
    let reduced = SymmetricEigen::new(z.transpose() * &h * &z);
    let mut order: Vec<usize> = (0..null.len()).collect();
    order.sort_by(|&x, &y| reduced.eigenvalues[x].total_cmp(&reduced.eigenvalues[y]));
    let g = DMatrix::from_iterator(nf, 1, (0..nf).map(|i| -minus_grad[i] * scale[i]));
    let zg = z.transpose() * &g;
    eprintln!(
        "  probe: {nf} variables, {nr} rows, null space {}, max curvature {hmax:.2e}, |g| {:.2e}, |Zᵀg| {:.2e} ({:.0} s)",
        null.len(),
        g.norm(),
        zg.norm(),
        t.elapsed().as_secs_f64()
    );
    for &e in order.iter().take(12) {
        let v = &z * reduced.eigenvectors.column(e);
        let av = (&a * &v).norm();
        let gv = (g.transpose() * &v)[(0, 0)];
        let at = (0..nf)
            .max_by(|&x, &y| v[x].abs().total_cmp(&v[y].abs()))
            .unwrap_or(0);
        eprintln!(
            "  probe: eigenvalue {:+.3e}, |A v| {av:.1e}, g·v {gv:+.2e}, largest at variable {} ({:+.2})",
            reduced.eigenvalues[e], free[at], v[at]
        );
    }
}

/// A Newton step's KKT matrix over `nf` free variables, factorised at one shift of
/// their diagonal at a time ([`least_shift`]): the symbolic factorisation (AMD ordering,
/// elimination tree), which depends only on where the entries are, is made once, and
/// each shift refactorises the values.
struct ShiftedKkt {
    unshifted: CscMatrix<f64>,
    /// Where each free variable's diagonal is stored in `unshifted`, and its weight in
    /// the region's metric.
    diagonal: Vec<(usize, f64)>,
    nf: usize,
    /// The unit rows' norms (see [`UnitRow`]).
    norms: Vec<f64>,
    ldl: QDLDLFactorisation<f64>,
    /// Every stored entry's index (what `update_values` takes).
    entries: Vec<usize>,
    /// The matrix last factorised, its equilibration, and its shift when that
    /// factorisation succeeded.
    k: CscMatrix<f64>,
    d: Vec<f64>,
    at: Option<f64>,
}

impl ShiftedKkt {
    fn new(
        unshifted: CscMatrix<f64>,
        nf: usize,
        weights: Vec<f64>,
        norms: Vec<f64>,
    ) -> Result<Self, Refused> {
        let diagonal = (0..nf)
            .zip(weights)
            .map(|(k, w)| {
                let p = (unshifted.colptr[k]..unshifted.colptr[k + 1])
                    .find(|&p| unshifted.rowval[p] == k)
                    .expect("every free variable's diagonal is stored");
                (p, w)
            })
            .collect();
        let settings = QDLDLSettingsBuilder::default()
            .logical(true)
            .regularize_enable(false)
            .build()
            .map_err(|e| Refused::Factorisation(e.to_string()))?;
        let ldl = QDLDLFactorisation::new(&unshifted, Some(settings))
            .map_err(|e| Refused::Factorisation(e.to_string()))?;
        Ok(Self {
            entries: (0..unshifted.nzval.len()).collect(),
            k: unshifted.clone(),
            d: vec![1.0; unshifted.n],
            unshifted,
            diagonal,
            nf,
            norms,
            ldl,
            at: None,
        })
    }

    /// Factorises the matrix at `shift`, when its inertia is right: positive definite on
    /// the rows' null space, with the rows independent (as many positive pivots as free
    /// variables, and every pivot nonzero).
    fn factor(&mut self, shift: f64) -> Result<(), Refused> {
        if self.at == Some(shift) {
            return Ok(());
        }
        self.at = None;
        self.k.nzval.copy_from_slice(&self.unshifted.nzval);
        for &(p, w) in &self.diagonal {
            self.k.nzval[p] += shift * w;
        }
        // Factorised equilibrated (D K D has the inertia of K): QDLDL pivots in a fixed
        // order, and on `step`'s raw matrix (curvature from 1e-8 to 7e8 on the
        // diagonal) it counted 601 positive pivots where a dense eigendecomposition
        // found the 611 of a definite null space.
        self.d = equilibration(&self.k);
        self.ldl
            .update_values(&self.entries, &equilibrated_values(&self.k, &self.d));
        self.ldl
            .refactor()
            .map_err(|e| Refused::Factorisation(e.to_string()))?;
        let ldl = &self.ldl;
        if ldl.D.iter().any(|d| *d == 0.0 || !d.is_finite()) {
            return Err(Refused::Factorisation("a non-finite pivot".into()));
        }
        if ldl.positive_inertia() != self.nf {
            return Err(Refused::Inertia {
                positive: ldl.positive_inertia(),
                free: self.nf,
                rows: self.k.n - self.nf,
            });
        }
        self.at = Some(shift);
        Ok(())
    }

    /// The solution of `K y = rhs` at the shift last factorised, when the solve is
    /// accurate: the variables' residual within [`RESIDUAL`] of their right-hand side,
    /// and every row's within [`ROW_RESIDUAL`] in the QP's own scaling (the unit rows'
    /// residuals times their `norms`).
    fn solve(&mut self, rhs: &[f64]) -> Result<Vec<f64>, Refused> {
        debug_assert!(
            self.at.is_some(),
            "solved only on a factorisation that held"
        );
        let (k, d, nf, norms) = (&self.k, &self.d, self.nf, &self.norms);
        let ldl = &mut self.ldl;
        let mut solve = |r: &[f64]| -> Vec<f64> {
            let mut z: Vec<f64> = r.iter().zip(d).map(|(a, b)| a * b).collect();
            ldl.solve(&mut z);
            z.iter().zip(d).map(|(a, b)| a * b).collect()
        };
        // The residual of the system without the rows' regularisation: refined against it,
        // the rows hold to round-off rather than to δ·y, which on a unit-scaled stiff row
        // (multipliers 1e4-1e6 there) broke `step`'s acceleration continuity by 4e-3.
        let residual = |y: &[f64]| -> Vec<f64> {
            let ky = symmetric_product(k, y);
            (0..y.len())
                .map(|i| {
                    let unregularised = if i >= nf {
                        ROW_REGULARISATION * y[i]
                    } else {
                        0.0
                    };
                    rhs[i] - ky[i] - unregularised
                })
                .collect()
        };
        // Measured apart: the variables' right-hand side carries the curvature of the fixed
        // variables (up to 7e8 × their step on `step`), and a residual relative to that
        // broke linear equality rows by 2e-5, 200× the feasibility tolerance.
        let big = rhs[..nf].iter().fold(1.0f64, |m, v| m.max(v.abs()));
        let largest = |r: &[f64]| r[..nf].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        // The worst row's residual in the QP's scaling, and which row it is.
        let worst_row = |r: &[f64]| {
            r[nf..]
                .iter()
                .zip(norms)
                .map(|(v, n)| (v * n).abs())
                .enumerate()
                .fold((0, 0.0f64), |a, (i, v)| if v > a.1 { (i, v) } else { a })
        };
        let misfit = |r: &[f64]| (largest(r) / (RESIDUAL * big)).max(worst_row(r).1 / ROW_RESIDUAL);
        let mut y = solve(rhs);
        let mut r = residual(&y);
        for _ in 0..REFINEMENTS {
            if misfit(&r) <= 1.0 {
                break;
            }
            let correction = solve(&r);
            for (a, b) in y.iter_mut().zip(&correction) {
                *a += b;
            }
            r = residual(&y);
        }
        // Refinement aims at a misfit of 1; a solve within ROW_SLACK of it is still taken,
        // as the caller corrects what is left on the rows with a solve whose right-hand
        // side is that small (on walk's larger matrices refinement stalled at 15-300).
        let m = misfit(&r);
        if !m.is_finite() || m > ROW_SLACK {
            if super::trace() {
                let (vars, (row, worst)) = (largest(&r), worst_row(&r));
                eprintln!(
                    "  kkt residual: variables {vars:.2e} (rhs {big:.2e}), worst row {row} of {} {worst:.2e} (norm {:.2e}, rhs {:.2e})",
                    k.n - nf,
                    norms.get(row).copied().unwrap_or(0.0),
                    rhs.get(nf + row).copied().unwrap_or(0.0)
                );
            }
            return Err(Refused::Residual {
                misfit: m,
                row: worst_row(&r).0,
            });
        }
        Ok(y)
    }
}

/// Where a reduced row comes from: the QP's equality or inequality row of that index.
#[derive(Debug, Clone, Copy)]
enum Origin {
    Equality(usize),
    Inequality(usize),
}

/// Traces reduced row `row` of a solve that missed it: its QP row (named when the QP is
/// labelled, `MULTICONTACT_QP_DUMP`), slack and multiplier at the QP's solution, and the
/// other active row most nearly parallel to it over the free variables, with its
/// constant. Two parallel rows whose constants differ cannot both hold: the regularised
/// solve then splits the difference, and each misses by half of it.
fn describe_row(qp: &Qp, sol: &QpSolution, reduced: &[UnitRow], origins: &[Origin], row: usize) {
    let (Some(unit), Some(&origin)) = (reduced.get(row), origins.get(row)) else {
        return;
    };
    let nv = qp.n;
    let slack_of = |o: Origin| match o {
        Origin::Equality(r) => {
            let ax = product(&qp.eq, &sol.x, qp.b_eq.len());
            (
                qp.eq_labels.get(r).cloned(),
                qp.b_eq[r] - ax[r],
                sol.z_eq[r],
            )
        }
        Origin::Inequality(r) => {
            let ax = product(&qp.ineq, &sol.x, qp.b_in.len());
            (
                qp.in_labels.get(r).cloned(),
                qp.b_in[r] - ax[r],
                sol.z_in[r],
            )
        }
    };
    // Free slots number fewer than the QP's variables.
    let mut dense = vec![0.0; nv];
    for &(k, v) in &unit.0 {
        dense[k] = v;
    }
    let parallel = reduced
        .iter()
        .enumerate()
        .filter(|&(i, _)| i != row)
        .map(|(i, other)| {
            let dot: f64 = other.0.iter().map(|&(k, v)| v * dense[k]).sum();
            (i, dot)
        })
        .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()));
    let line = |o: Origin, u: &UnitRow| {
        let (label, slack, z) = slack_of(o);
        format!(
            "{o:?} {} (unit constant {:.3e}, norm {:.2e}; slack at the QP's solution {slack:.2e}, multiplier {z:.2e})",
            label.unwrap_or_default(),
            u.1,
            u.2
        )
    };
    eprintln!("  kkt worst row: {}", line(origin, unit));
    if let Some((i, dot)) = parallel {
        eprintln!(
            "  kkt most parallel row (cosine {dot:+.9}): {}",
            line(origins[i], &reduced[i])
        );
    }
}

/// The LDLᵀ factorisation of `D K D` (upper triangle; `D` from [`equilibration`], which
/// keeps K's inertia), unregularised, with `D`.
pub(super) fn equilibrated_ldl(
    k: &CscMatrix<f64>,
) -> Result<(Vec<f64>, QDLDLFactorisation<f64>), String> {
    let d = equilibration(k);
    let mut scaled = k.clone();
    scaled.nzval = equilibrated_values(k, &d);
    let settings = QDLDLSettingsBuilder::default()
        .regularize_enable(false)
        .build()
        .map_err(|e| e.to_string())?;
    let ldl = QDLDLFactorisation::new(&scaled, Some(settings)).map_err(|e| e.to_string())?;
    Ok((d, ldl))
}

/// The stored values of `D K D`, in K's order.
fn equilibrated_values(k: &CscMatrix<f64>, d: &[f64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(k.nzval.len());
    for j in 0..k.n {
        for p in k.colptr[j]..k.colptr[j + 1] {
            out.push(k.nzval[p] * d[k.rowval[p]] * d[j]);
        }
    }
    out
}

/// Ruiz's symmetric equilibration: D with every row and column of D K D at most 1 in
/// magnitude and about 1 at its largest.
fn equilibration(k: &CscMatrix<f64>) -> Vec<f64> {
    let n = k.n;
    let mut d = vec![1.0; n];
    for _ in 0..EQUILIBRATION_PASSES {
        let mut largest = vec![0.0f64; n];
        for j in 0..n {
            for p in k.colptr[j]..k.colptr[j + 1] {
                let i = k.rowval[p];
                let v = (k.nzval[p] * d[i] * d[j]).abs();
                largest[i] = largest[i].max(v);
                largest[j] = largest[j].max(v);
            }
        }
        for (di, l) in d.iter_mut().zip(&largest) {
            if *l > 0.0 {
                *di /= l.sqrt();
            }
        }
    }
    d
}

/// The largest residual of an active row that a solve may leave, in the QP's scaling
/// of the rows: a hundredth of the solver's feasibility tolerance (1e-7).
const ROW_RESIDUAL: f64 = 1e-9;

/// How far above its target a solve's misfit may stay and the solve still be taken
/// (see `solve_kkt`).
const ROW_SLACK: f64 = 1e3;

/// Iterative refinement steps at most (see `solve_kkt`).
const REFINEMENTS: usize = 5;

/// Passes of [`equilibration`] (Ruiz's converges to within a few per cent in ten).
const EQUILIBRATION_PASSES: usize = 10;

/// An active row over the free variables, scaled to unit norm: its entries (by free
/// slot), its constant and the norm it was divided by.
type UnitRow = (Vec<(usize, f64)>, f64, f64);

/// A step from [`newton_step`]: the QP's variables, and the shift its curvature needed.
pub struct Newton {
    pub x: Vec<f64>,
    pub shift: f64,
    system: System,
}

/// What a further solve on a Newton step's rows needs (its [`Newton::correction`]): the
/// step's KKT matrix, factorised, and which QP variables and rows it is over.
struct System {
    kkt: ShiftedKkt,
    /// The QP's variables.
    n: usize,
    free: Vec<usize>,
    reduced: Vec<UnitRow>,
    origins: Vec<Origin>,
}

impl Newton {
    /// The second-order correction of this step (Nocedal & Wright §18.3, on its own
    /// KKT matrix): the change p of the QP's variables, smallest in the curvature's
    /// metric, that brings its rows back to what the QP asked of them, given what they
    /// `missed` at the trial (per equality row, then per inequality row: the row's value
    /// there less the value asked). It solves `A_W p = −missed_W` with the same
    /// variables fixed (at no change) as the step, on the step's factorisation.
    ///
    /// Why: along the phase durations and the force weights the rows are curved enough
    /// that Newton steps 20-50× the QP's broke them by 1e-2-0.5 on `step`, so the filter
    /// rejected most of them though they pointed at the solution.
    pub fn correction(&mut self, missed: (&[f64], &[f64])) -> Result<Vec<f64>, Refused> {
        let System {
            kkt,
            n,
            free,
            reduced,
            origins,
        } = &mut self.system;
        let wanted = reduced
            .iter()
            .zip(origins.iter())
            .map(|((a, _, norm), origin)| {
                let m = match *origin {
                    Origin::Equality(r) => missed.0[r],
                    Origin::Inequality(r) => missed.1[r],
                };
                (&a[..], -m / norm)
            });
        let mut rhs = vec![0.0; kkt.unshifted.n];
        add_rows_rhs(wanted, free.len(), &mut rhs);
        kkt.factor(self.shift)?;
        let y = kkt.solve(&rhs)?;
        let mut p = vec![0.0; *n];
        for (k, &c) in free.iter().enumerate() {
            p[c] = y[k];
        }
        Ok(p)
    }
}

/// Why [`newton_step`] gave no step.
#[derive(Debug, Clone, PartialEq)]
pub enum Refused {
    /// A zero or non-finite pivot, or a malformed matrix.
    Factorisation(String),
    /// The curvature is not positive on the active rows' null space (or they are
    /// dependent): `positive` positive pivots for `free` variables and `rows` rows.
    Inertia {
        positive: usize,
        free: usize,
        rows: usize,
    },
    /// The solve's residual against its tolerance (above 1: see [`solve_kkt`]), and the
    /// active row (in the order of the reduced rows) that misses most.
    Residual { misfit: f64, row: usize },
    /// Every variable is held by an active bound or has no curvature: there is no
    /// system to solve.
    NoFreeVariable,
}

/// The Newton step on the QP's active set ([`newton_step`]), with the rows it would
/// break added to the set and the step solved again (at most [`REPAIRS`] times), then
/// cut back towards the QP's solution where rows still bind ([`ratio`]). Returns the
/// QP's variables at the end of that, the shift, and how far along from the QP's
/// solution to Newton's it got. The shift is searched from `hint` (the last step's),
/// a repair's from the step it repairs.
pub fn active_set_step(
    qp: &Qp,
    h: &[Entry],
    sol: &QpSolution,
    metric: &[f64],
    hint: f64,
) -> Result<(Newton, f64, Vec<bool>), Refused> {
    let mut active = active_rows(qp, sol);
    let mut newton = newton_step(qp, h, sol, &active, metric, hint)?;
    for _ in 0..REPAIRS {
        let broken = broken_rows(qp, &sol.x, &newton.x, &active);
        if broken.is_empty() {
            break;
        }
        // All the rows the step breaks at once, else only the one it meets first (a
        // primal active-set method's choice): on walk a step that pushed a remainder's
        // epigraph variable under its floor broke that floor and the opposite
        // remainder row together, and both held with the row that binds made the rows
        // inconsistent. When neither solves, the ratio test cuts the step at its first
        // broken row.
        let first = broken[0].0;
        let shift = newton.shift;
        let attempt = |rows: &mut dyn Iterator<Item = usize>| {
            let mut with = active.clone();
            for k in rows {
                with[k] = true;
            }
            newton_step(qp, h, sol, &with, metric, shift).map(|n| (n, with))
        };
        match attempt(&mut broken.iter().map(|b| b.0))
            .or_else(|_| attempt(&mut std::iter::once(first)))
        {
            Ok((n, with)) => {
                newton = n;
                active = with;
            }
            Err(why) => {
                if super::trace() {
                    eprintln!(
                        "  newton on the active set: {} broken rows not repaired ({why:?}); cut at the first",
                        broken.len()
                    );
                }
                break;
            }
        }
    }
    let alpha = ratio(qp, &sol.x, &newton.x, &active);
    for (x, x0) in newton.x.iter_mut().zip(&sol.x) {
        *x = x0 + alpha * (*x - x0);
    }
    Ok((newton, alpha, active))
}

/// The inequality rows not `held` that the step from `from` to `to` leaves beyond
/// [`AT_BOUND`] at `to`, each with the fraction of the step at which it meets its
/// bound, first met first.
fn broken_rows(qp: &Qp, from: &[f64], to: &[f64], held: &[bool]) -> Vec<(usize, f64)> {
    let m = qp.b_in.len();
    let (af, at) = (product(&qp.ineq, from, m), product(&qp.ineq, to, m));
    let mut broken: Vec<(usize, f64)> = (0..m)
        .filter_map(|k| {
            let bound = qp.b_in[k] + AT_BOUND * (1.0 + qp.b_in[k].abs());
            (!held[k] && at[k] > bound).then(|| {
                let room = (bound - af[k]).max(0.0);
                (k, room / (at[k] - af[k]))
            })
        })
        .collect();
    broken.sort_by(|a, b| a.1.total_cmp(&b.1));
    broken
}

/// How many times [`active_set_step`] adds the rows its step breaks and solves again.
const REPAIRS: usize = 3;

/// The largest α in [0, 1] for which `from + α (to − from)` keeps every inequality row
/// of the QP but the `held` ones within [`AT_BOUND`] of its bound. The held rows hold
/// at both ends (up to the regularisation's δ·y, which a ratio test taken on them
/// turned into α = 0 on `step`).
pub fn ratio(qp: &Qp, from: &[f64], to: &[f64], held: &[bool]) -> f64 {
    broken_rows(qp, from, to, held)
        .first()
        .map_or(1.0, |&(_, alpha)| alpha)
}

/// `A x` for sparse entries of A with `m` rows.
fn product(a: &[Entry], x: &[f64], m: usize) -> Vec<f64> {
    let mut y = vec![0.0; m];
    for &(r, c, v) in a {
        y[r] += v * x[c];
    }
    y
}

/// `K y` for a symmetric K stored by its upper triangle.
fn symmetric_product(k: &CscMatrix<f64>, y: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; y.len()];
    for j in 0..k.n {
        for p in k.colptr[j]..k.colptr[j + 1] {
            let (i, v) = (k.rowval[p], k.nzval[p]);
            out[i] += v * y[j];
            if i != j {
                out[j] += v * y[i];
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::super::qp::Rung;
    use super::*;
    use clarabel::solver::SolverStatus;

    /// `min ½ xᵀHx + qᵀx` over x ∈ R³ on `x₀ + x₁ + x₂ = 1` (equality) and `x₀ ≤ 0`
    /// (active at the solution), with H given.
    fn qp(h: Vec<Entry>) -> Qp {
        Qp {
            n: 3,
            p: h,
            q: vec![1.0, -2.0, 0.5],
            eq: vec![(0, 0, 1.0), (0, 1, 1.0), (0, 2, 1.0)],
            b_eq: vec![1.0],
            ineq: vec![(0, 0, 1.0), (1, 1, 1.0), (1, 2, -1.0)],
            b_in: vec![0.0, 10.0],
            ..Default::default()
        }
    }

    fn solution(x: Vec<f64>) -> QpSolution {
        QpSolution {
            x,
            z_eq: vec![0.0],
            z_in: vec![1.0, 0.0],
            status: SolverStatus::Solved,
            iterations: 0,
            first_status: None,
            retries: 0,
            rung: Rung::Tight,
            attained: 0.0,
        }
    }

    #[test]
    fn the_step_solves_the_problem_on_the_active_set_with_an_indefinite_hessian() {
        // H = [[−1, 0, 0], [0, 2, 1], [0, 1, 2]]: indefinite, but x₀ is held by its
        // bound, and on x₁ + x₂ = 1 the curvature is 2 + 2 − 2 = 2 > 0.
        let h = vec![(0, 0, -1.0), (1, 1, 2.0), (1, 2, 1.0), (2, 2, 2.0)];
        let p = qp(h.clone());
        let sol = solution(vec![0.0, 0.5, 0.5]);
        let active = active_rows(&p, &sol);
        assert_eq!(active, vec![true, false]);
        let step =
            newton_step(&p, &h, &sol, &active, &[1.0; 3], 0.0).expect("definite on the null space");
        assert_eq!(step.shift, 0.0);
        let x = step.x;
        // With x₂ = 1 − x₁ the cost is x₁² − 3.5 x₁ + const: x₁ = 1.75.
        let want = [0.0, 1.75, -0.75];
        for (a, b) in x.iter().zip(want) {
            assert!((a - b).abs() < 1e-9, "{x:?}");
        }
    }

    #[test]
    fn a_step_with_every_variable_at_a_bound_is_refused_not_a_panic() {
        // Both variables held by active bounds (as by the region's box at a radius of
        // 6e-8): no system is left to factorise.
        let h = vec![(0, 0, 1.0), (1, 1, 1.0)];
        let p = Qp {
            n: 2,
            p: h.clone(),
            q: vec![1.0, 1.0],
            ineq: vec![(0, 0, 1.0), (1, 1, 1.0)],
            b_in: vec![0.0, 0.0],
            ..Default::default()
        };
        let mut sol = solution(vec![0.0, 0.0]);
        sol.z_eq.clear();
        sol.z_in = vec![1.0, 1.0];
        assert!(matches!(
            newton_step(&p, &h, &sol, &[true, true], &[1.0; 2], 0.0),
            Err(Refused::NoFreeVariable)
        ));
    }

    #[test]
    fn negative_curvature_on_the_null_space_is_refused() {
        // On x₁ + x₂ = 1 the curvature is 1 + 1 − 2·3 = −4 along (1, −1), −2 per unit:
        // beyond the largest shift.
        let h = vec![(0, 0, 1.0), (1, 1, 1.0), (1, 2, 3.0), (2, 2, 1.0)];
        let p = qp(h.clone());
        let sol = solution(vec![0.0, 0.5, 0.5]);
        assert!(matches!(
            newton_step(&p, &h, &sol, &active_rows(&p, &sol), &[1.0; 3], 0.0),
            Err(Refused::Inertia {
                positive: 1,
                free: 2,
                rows: 1
            })
        ));
    }

    #[test]
    fn slight_negative_curvature_on_the_null_space_is_lifted_by_the_smallest_shift() {
        // On x₁ + x₂ = 1 the curvature is 2 − 2·1.000001 = −2e-6 along (1, −1), −1e-6
        // per unit: the shift 1e-6 (ρ = 1) leaves it at 0, the next rung lifts it.
        let h = vec![(0, 0, 1.0), (1, 1, 1.0), (1, 2, 1.000_001), (2, 2, 1.0)];
        let p = qp(h.clone());
        let sol = solution(vec![0.0, 0.5, 0.5]);
        let step =
            newton_step(&p, &h, &sol, &active_rows(&p, &sol), &[1.0; 3], 0.0).expect("lifted");
        // 1e-5 lifts it, and so does the half-decade below, 10^-5.5 (1e-6 does not).
        assert!(
            (step.shift - 10f64.powf(-5.5)).abs() < 1e-12,
            "{}",
            step.shift
        );
    }

    #[test]
    fn a_half_decade_that_does_not_lift_the_curvature_leaves_the_full_rung() {
        // −5e-6 per unit along (1, −1): 1e-5 lifts it, 10^-5.5 ≈ 3.2e-6 does not.
        let h = vec![(0, 0, 1.0), (1, 1, 1.0), (1, 2, 1.000_005), (2, 2, 1.0)];
        let p = qp(h.clone());
        let sol = solution(vec![0.0, 0.5, 0.5]);
        let step =
            newton_step(&p, &h, &sol, &active_rows(&p, &sol), &[1.0; 3], 0.0).expect("lifted");
        assert_eq!(step.shift, 1e-5);
    }

    #[test]
    fn dependent_active_rows_and_a_variable_without_curvature_still_give_the_step() {
        // The equality row twice, x₀ free with only the 1e-8 diagonal the model adds,
        // and no cost on it: the step still holds the row and is stationary on it.
        // (With the augmentation off this passes too, through the equilibration: the
        // zero pivot it prevents was seen on `step` before the equilibration existed.)
        let h = vec![(0, 0, 1e-8), (1, 1, 2.0), (1, 2, 1.0), (2, 2, 2.0)];
        let mut p = qp(h.clone());
        p.q[0] = 0.0;
        p.eq.extend([(1, 0, 1.0), (1, 1, 1.0), (1, 2, 1.0)]);
        p.b_eq.push(1.0);
        let mut sol = solution(vec![-0.5, 0.75, 0.75]);
        sol.z_eq.push(0.0);
        sol.z_in[0] = 0.0;
        let active = active_rows(&p, &sol);
        assert_eq!(active, vec![false, false]);
        let x = newton_step(&p, &h, &sol, &active, &[1.0; 3], 0.0)
            .expect("dependent rows are fine")
            .x;
        assert!((x.iter().sum::<f64>() - 1.0).abs() < 1e-9, "{x:?}");
        // Stationary on the row: H x + q is a multiple of its normal (1, 1, 1).
        let g = [
            1e-8 * x[0],
            2.0 * x[1] + x[2] - 2.0,
            x[1] + 2.0 * x[2] + 0.5,
        ];
        assert!(
            (g[0] - g[1]).abs() < 1e-9 && (g[1] - g[2]).abs() < 1e-9,
            "{g:?}"
        );
    }

    #[test]
    fn the_correction_restores_the_active_rows_with_the_smallest_change_in_the_metric() {
        // The equality row missed by 0.3 at the trial, x₀ held by its active bound: the
        // correction moves x₁ and x₂ by −0.3 together, split by H on the row's null
        // space (H = diag(·, 1, 3): −0.225 and −0.075), and x₀ not at all.
        let h = vec![(0, 0, 1.0), (1, 1, 1.0), (2, 2, 3.0)];
        let p = qp(h.clone());
        let sol = solution(vec![0.0, 0.5, 0.5]);
        let active = active_rows(&p, &sol);
        let mut step = newton_step(&p, &h, &sol, &active, &[1.0; 3], 0.0).expect("definite");
        let c = step.correction((&[0.3], &[0.0, 0.0])).expect("definite");
        let want = [0.0, -0.225, -0.075];
        for (a, b) in c.iter().zip(want) {
            assert!((a - b).abs() < 1e-9, "{c:?}");
        }
        // Nothing missed, nothing to correct.
        let zero = step.correction((&[0.0], &[0.0, 0.0])).expect("definite");
        assert!(zero.iter().all(|v| v.abs() < 1e-12), "{zero:?}");
    }

    #[test]
    fn the_ratio_stops_where_the_first_inactive_row_binds() {
        let p = qp(vec![]);
        // Row 1 (x₁ − x₂ ≤ 10) is at 0 and reaches 20 at α = 1: it binds at ½.
        let none = [false; 2];
        let alpha = ratio(&p, &[0.0, 0.5, 0.5], &[0.0, 10.5, -9.5], &none);
        assert!((alpha - 0.5).abs() < 1e-9, "{alpha}");
        assert_eq!(ratio(&p, &[0.0, 0.5, 0.5], &[0.0, 1.0, 0.0], &none), 1.0);
        // A held row is not tested (row 0, x₀ ≤ 0, moved to 1e-6 by the regularisation).
        assert!(ratio(&p, &[0.0, 0.5, 0.5], &[1e-6, 1.0, 0.0], &none) < 1e-2);
        assert_eq!(
            ratio(&p, &[0.0, 0.5, 0.5], &[1e-6, 1.0, 0.0], &[true, false]),
            1.0
        );
    }

    #[test]
    fn a_repair_whose_rows_are_inconsistent_adds_only_the_first_broken_row() {
        // Walk's remainder pair: u − r ≤ 0 binds (row 0), −u − r ≤ 0 does not (row 1),
        // and r ≥ 0.3 (row 2). On row 0 the cost ½(u² + r²) + u + r is least at
        // u = r = −1, which breaks row 2 first (at 2/15 of the way) and row 1 at 1/3
        // of it. Held together, row 2 fixes r at 0.5, and rows 0 and 1 then ask
        // u = 0.5 and u = −0.5.
        let p = Qp {
            n: 2,
            p: vec![(0, 0, 1.0), (1, 1, 1.0)],
            q: vec![1.0, 1.0],
            ineq: vec![
                (0, 0, 1.0),
                (0, 1, -1.0),
                (1, 0, -1.0),
                (1, 1, -1.0),
                (2, 1, -1.0),
            ],
            b_in: vec![0.0, 0.0, -0.3],
            ..Default::default()
        };
        let h = p.p.clone();
        let sol = QpSolution {
            x: vec![0.5, 0.5],
            z_eq: vec![],
            z_in: vec![1.0, 0.0, 0.0],
            status: SolverStatus::Solved,
            iterations: 0,
            first_status: None,
            retries: 0,
            rung: Rung::Tight,
            attained: 0.0,
        };
        let mut all = active_rows(&p, &sol);
        assert_eq!(all, vec![true, false, false]);
        all[1] = true;
        all[2] = true;
        assert!(matches!(
            newton_step(&p, &h, &sol, &all, &[1.0; 2], 0.0),
            Err(Refused::Residual { .. })
        ));
        let (step, alpha, active) =
            active_set_step(&p, &h, &sol, &[1.0; 2], 0.0).expect("the first broken row alone");
        assert_eq!(active, vec![true, false, true]);
        assert_eq!(alpha, 1.0);
        for (x, want) in step.x.iter().zip([0.5, 0.5]) {
            assert!((x - want).abs() < 1e-9, "{:?}", step.x);
        }
    }

    /// A stand-in for the KKT solve whose inertia is right from `least` on, with the
    /// shifts it was asked for.
    fn lifted_from(
        least: f64,
        asked: &mut Vec<f64>,
    ) -> impl FnMut(f64) -> Result<f64, Refused> + '_ {
        move |shift| {
            asked.push(shift);
            if shift >= least {
                Ok(shift)
            } else {
                Err(Refused::Inertia {
                    positive: 0,
                    free: 1,
                    rows: 0,
                })
            }
        }
    }

    #[test]
    fn the_shift_search_finds_the_least_rung_that_works_from_any_hint() {
        let rungs: Vec<f64> = (0..SHIFT_RUNGS).map(shift_rung).collect();
        assert_eq!(rungs[0], 1e-8);
        assert_eq!(rungs[SHIFT_RUNGS - 1], 1.0);
        // What trying every shift from the bottom finds, for needs at, between, below
        // and beyond the rungs.
        let mut needs = vec![0.0, 5e-9, 2.0];
        needs.extend(rungs.iter().flat_map(|&r| [r, 1.2 * r]));
        for need in needs {
            let want = std::iter::once(0.0)
                .chain(rungs.iter().copied())
                .find(|&s| s >= need);
            for hint in std::iter::once(0.0).chain(rungs.iter().copied()) {
                let mut asked = Vec::new();
                let got = least_shift(rung_of(hint), lifted_from(need, &mut asked));
                match want {
                    Some(w) => assert_eq!(got.map(|g| g.0), Ok(w), "need {need:e}, hint {hint:e}"),
                    None => assert!(got.is_err(), "need {need:e}, hint {hint:e}"),
                }
                // Never more than 0, the gallop over 17 rungs and its bisection.
                assert!(asked.len() <= 10, "need {need:e}, hint {hint:e}: {asked:?}");
            }
        }
    }

    #[test]
    fn from_the_rung_that_works_the_shift_search_costs_three_solves() {
        // 0, the hint, the rung below it: the ladder from the bottom asked for 8 here.
        let need = shift_rung(9);
        let mut asked = Vec::new();
        let got = least_shift(rung_of(need), lifted_from(need, &mut asked));
        assert_eq!(got.map(|g| g.0), Ok(need));
        assert_eq!(asked, vec![0.0, shift_rung(9), shift_rung(8)]);
    }

    #[test]
    fn two_inaccurate_solves_running_end_the_shift_search() {
        let mut asked = 0;
        let got = least_shift(None, |_| -> Result<(), Refused> {
            asked += 1;
            Err(Refused::Residual {
                misfit: 1e4,
                row: 0,
            })
        });
        assert!(matches!(got, Err(Refused::Residual { .. })));
        assert_eq!(asked, 2);
    }
}
