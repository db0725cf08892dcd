//! The filter that accepts steps (Fletcher, Leyffer & Toint): pairs of (violation,
//! cost) that a trial point must beat, and the margins and switching rule that go with it.

/// Filter margins: a point must beat every entry by this fraction of the violation.
pub(super) const GAMMA: f64 = 1e-5;

/// Fraction of the predicted cost decrease an f-type step must achieve.
pub(super) const SIGMA: f64 = 0.1;

/// Switching rule: f-type when the predicted decrease is at least κ θ².
pub(super) const SWITCH_KAPPA: f64 = 1.0;

/// ℓ1 violations (scaled) at or below this are round-off.
pub(super) const THETA_ROUNDOFF: f64 = 1e-12;

/// The lowest ceiling on the violation (ℓ1 of the scaled rows) of an accepted step.
pub(super) const THETA_FLOOR: f64 = 1e-3;

/// The violation the filter compares: round-off counts as none. On the balance fixture
/// a feasibility step had entered (1.4e-20, f) in the filter; every later step raised
/// the violation to 1e-19-1e-18 while lowering the cost by less than that entry's, so
/// each was rejected and the region shrank to 1e-7 short of convergence.
pub(super) fn filter_violation(theta: f64) -> f64 {
    if theta <= THETA_ROUNDOFF {
        0.0
    } else {
        theta
    }
}

/// Whether `(θ, f)` is acceptable to every entry of `filter`: it must have a clearly
/// smaller violation or a clearly smaller cost than each.
pub(super) fn acceptable(filter: &[(f64, f64)], (th, f): (f64, f64)) -> bool {
    filter
        .iter()
        .all(|&(tj, fj)| th <= (1.0 - GAMMA) * tj || f <= fj - GAMMA * th)
}

pub(super) fn add_to_filter(filter: &mut Vec<(f64, f64)>, entry: (f64, f64)) {
    filter.retain(|&(tj, fj)| tj < entry.0 || fj < entry.1);
    filter.push(entry);
}
