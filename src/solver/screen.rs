//! Screening of the step QP: rows and bounds far from binding are left out, and put
//! back when a solve's step violates them.

use super::*;

/// The step QP's screen: rows (scaled) more than this from holding are left out, and
/// bound or region rows with more room than this in their variable's scale, unless a
/// solve's step violated them. On walk's QPs, 18 272 inequality rows of which about
/// 650 were active, the first solve then had 4 333 rows and took 26 interior-point
/// iterations against 53 (1.0 s against 5.6 s in Clarabel 0.11.1), and two re-solves
/// with the violated rows put back gave the full QP's solution.
pub(super) const SCREEN: f64 = 1e-2;

/// Screened solves of one step QP at most before the screen is dropped for it (see
/// [`drops_screen`]), and the iterations it then stays off.
pub(super) const MAX_SCREENED_SOLVES: usize = 6;

pub(super) const SCREEN_PAUSE: usize = 10;

/// From the third screened solve on, a miss of more rows and bounds than this drops the
/// screen (see [`drops_screen`]).
pub(super) const MANY_MISSED: usize = 100;

/// Whether a step QP's screen is dropped after its `solves`-th screened solve missed
/// `missed` rows and bounds. A screen that keeps missing hundreds (cartwheel's first
/// QPs, 1e4 from feasible, missed 3 443, 1 164, 199, 38 and 1 rows in turn: 22 s for
/// one step; walk's first, 3 009, 679 and 940) reaches far beyond what it holds, and
/// the unscreened QP is solved at once. One that misses a few rows per solve converges
/// screened: until session 26 three misses of any size dropped it, and on walk
/// (session 25's `validate`) a third solve missing 1 row (17, 1, 1 at iteration 95)
/// left 10 unscreened QPs of 17 000 rows at 5-35 s each against 1-3 s screened; the 140
/// of its 361 step QPs with more than 9 000 rows took 1 172 of its 1 463 s of QP solves.
pub(super) fn drops_screen(solves: usize, missed: usize) -> bool {
    solves >= MAX_SCREENED_SOLVES || (solves >= 3 && missed > MANY_MISSED)
}

/// Iterations for which a row or bound that a step violated from outside the screen
/// starts in the next step QPs.
pub(super) const STICKY: usize = 5;

/// The bound and region rows a step QP must keep (upper, lower per variable) because an
/// earlier solve's step violated them (see [`SCREEN`]).
pub(super) struct Screen {
    pub(super) bounds: Vec<bool>,
}

/// Marks in `screen` the bound and region rows left out of the QP that the step `d`
/// violates, and counts them.
pub(super) fn missed_bounds(
    cur: &Point,
    map: &RowMap,
    d: &[f64],
    (lo, hi): (&[f64], &[f64]),
    region: impl Fn(usize) -> f64,
    screen: &mut Screen,
) -> usize {
    let mut count = 0;
    for (i, pos) in map.bound_pos.iter().enumerate() {
        let room = bound_room(cur, lo, hi, region(i), i);
        for (side, moved) in [d[i], -d[i]].into_iter().enumerate() {
            if pos[side] == usize::MAX && moved > room[side] + 1e-9 * (1.0 + room[side]) {
                screen.bounds[2 * i + side] = true;
                count += 1;
            }
        }
    }
    count
}

/// Marks in `forced` the rows left out of the QP whose linearisation the step `d`
/// violates, and counts them.
pub(super) fn missed_rows(
    cur: &Point,
    map: &RowMap,
    d: &[f64],
    scale: &[f64],
    eq: &[bool],
    forced: &mut [bool],
) -> usize {
    let mut lin = cur.gs.clone();
    for &(r, c, v) in &cur.ev.jac {
        lin[r] += v * scale[r] * d[c];
    }
    let mut inside = vec![false; lin.len()];
    for &r in &map.rows {
        inside[r] = true;
    }
    let mut count = 0;
    for r in 0..lin.len() {
        if !inside[r] && !eq[r] && lin[r] > 1e-9 {
            forced[r] = true;
            count += 1;
        }
    }
    count
}
