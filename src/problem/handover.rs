//! Case 1's load handover where a body arrives in contact or leaves it.
//!
//! `q̄`, `q̄̇` and `q̄̈` are continuous across a phase boundary (METHOD.md §2), so the
//! contact wrench the robot needs there, `D_b`, is the same on both sides; only its
//! distribution over the bodies in stance changes. In case 1 (`β = 1`) that distribution
//! (F2) is a fixed linear map of `D_b` that depends on where the points are, and at a
//! boundary every point is at its stance target. So the scenario alone says whether any
//! wrench holds both sides' friction cones at once: a small linear program in the three
//! components of `D_b`.
//!
//! Where none but the zero wrench does, every case-1 motion must be in free fall at that
//! instant (no contact force at all). That feasible set has no interior, the constraint
//! qualification fails there, and an SQP crawls towards it with the cone rows of both
//! sides violated in proportion to the remaining load. It is what stalled cartwheel's
//! case 1 (session 40): on the right hand alone the centre of pressure must stay within
//! the palm, x ≤ 0.66 m, while the landing foot's toe at 1.79 m takes a share
//! `≥ 0` of the four-point distribution only for a centre of pressure at x ≥ 0.6627 m.

use super::motion::{compliance, solve3};
use crate::model::scenario::ForceMode;
use crate::model::Scenario;
use crate::solver::qp::Qp;
use clarabel::solver::SolverStatus;

/// A stance point at a phase boundary: its world position and contact-frame angle.
#[derive(Debug, Clone, Copy)]
pub struct BoundaryPoint {
    pub body: usize,
    pub point: usize,
    pub pos: [f64; 2],
    pub angle: f64,
}

/// Every stance point of `phase`, at its target.
pub fn boundary_points(sc: &Scenario, phase: usize) -> Vec<BoundaryPoint> {
    let mut out = Vec::new();
    for s in &sc.phases[phase].stances {
        let (sn, cs) = s.target[2].sin_cos();
        for (point, &x) in sc.model.contacts[s.body].points.iter().enumerate() {
            out.push(BoundaryPoint {
                body: s.body,
                point,
                pos: [s.target[0] + cs * x, s.target[1] + sn * x],
                angle: s.target[2],
            });
        }
    }
    out
}

/// F2 with `β = 1`: per point, the 2 × 3 matrix taking the contact wrench
/// `(F_x, F_y, M)` (moment about the world origin) to the point's world force.
pub fn distribution(points: &[BoundaryPoint], alpha: f64) -> Vec<[[f64; 3]; 2]> {
    let per_point: Vec<[[f64; 3]; 2]> = points
        .iter()
        .map(|p| {
            let a = compliance(p.angle, alpha);
            let r = p.pos;
            // A_c G_cᵀ: the compliance applied to the point's velocity under a unit twist.
            [0, 1].map(|row| [a[row][0], a[row][1], -r[1] * a[row][0] + r[0] * a[row][1]])
        })
        .collect();
    let mut q = [[0.0; 3]; 3];
    for (p, m) in points.iter().zip(&per_point) {
        for col in 0..3 {
            q[0][col] += m[0][col];
            q[1][col] += m[1][col];
            q[2][col] += p.pos[0] * m[1][col] - p.pos[1] * m[0][col];
        }
    }
    // Column k of Q⁻¹, so each point's map is M_c Q⁻¹.
    let inv: Vec<[f64; 3]> = (0..3)
        .map(|k| {
            let mut e = [0.0; 3];
            e[k] = 1.0;
            solve3(q, e)
        })
        .collect();
    per_point
        .iter()
        .map(|m| [0, 1].map(|row| [0, 1, 2].map(|k| (0..3).map(|j| m[row][j] * inv[k][j]).sum())))
        .collect()
}

/// The best a contact wrench can do at one boundary, in case 1.
#[derive(Debug, Clone)]
pub struct Handover {
    /// The phase the boundary starts.
    pub phase: usize,
    /// Bodies that arrive and that leave there.
    pub arriving: Vec<usize>,
    pub leaving: Vec<usize>,
    /// The largest least cone margin `μ' f_n − |f_t|` over both sides' points, per unit of
    /// normal load (the normal forces of both sides sum to 2). Negative: only the zero
    /// wrench holds both sides' cones.
    pub margin: f64,
    /// The binding point at that wrench: (phase, body, point).
    pub worst: (usize, usize, usize),
}

/// Every phase boundary's case-1 handover, in order; `None` for a boundary whose linear
/// program Clarabel could not solve.
pub fn handovers(sc: &Scenario) -> Vec<Option<Handover>> {
    (1..sc.phases.len()).map(|k| handover(sc, k)).collect()
}

/// The boundary between phases `k − 1` and `k`.
pub fn handover(sc: &Scenario, k: usize) -> Option<Handover> {
    let alpha = sc.planner.tangential_weight;
    let mu = sc.planned_friction();
    let bodies = |p: usize| -> Vec<usize> { sc.phases[p].stances.iter().map(|s| s.body).collect() };
    let (before, after) = (bodies(k - 1), bodies(k));
    // Variables (F_x, F_y, M, t); maximise t.
    let mut lp = Qp {
        n: 4,
        q: vec![0.0, 0.0, 0.0, -1.0],
        ..Qp::default()
    };
    let mut owners = Vec::new();
    let mut load = [0.0; 3];
    for phase in [k - 1, k] {
        let points = boundary_points(sc, phase);
        for (p, m) in points.iter().zip(distribution(&points, alpha)) {
            let (sn, cs) = p.angle.sin_cos();
            let t = [0, 1, 2].map(|j| cs * m[0][j] + sn * m[1][j]);
            let n = [0, 1, 2].map(|j| -sn * m[0][j] + cs * m[1][j]);
            for j in 0..3 {
                load[j] += n[j];
            }
            // t ± f_t − μ' f_n ≤ 0.
            for sign in [1.0, -1.0] {
                let row = lp.b_in.len();
                for j in 0..3 {
                    lp.ineq.push((row, j, sign * t[j] - mu * n[j]));
                }
                lp.ineq.push((row, 3, 1.0));
                lp.b_in.push(0.0);
                owners.push((phase, p.body, p.point));
            }
        }
    }
    lp.eq = (0..3).map(|j| (0, j, load[j])).collect();
    lp.b_eq.push(2.0);
    let sol = lp.solve();
    if !matches!(
        sol.status,
        SolverStatus::Solved | SolverStatus::AlmostSolved
    ) {
        return None;
    }
    // The binding row carries the largest multiplier.
    let worst = (0..owners.len())
        .max_by(|&a, &b| sol.z_in[a].total_cmp(&sol.z_in[b]))
        .map(|r| owners[r])?;
    Some(Handover {
        phase: k,
        arriving: after
            .iter()
            .filter(|b| !before.contains(b))
            .copied()
            .collect(),
        leaving: before
            .iter()
            .filter(|b| !after.contains(b))
            .copied()
            .collect(),
        margin: sol.x[3],
        worst,
    })
}

/// One line for a boundary where case 1 must fall freely, naming what binds.
pub fn free_fall_message(sc: &Scenario, h: &Handover) -> String {
    let names = |bs: &[usize]| -> String {
        bs.iter()
            .map(|&b| sc.model.contacts[b].name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let change = match (h.arriving.is_empty(), h.leaving.is_empty()) {
        (false, true) => format!("{} arrives", names(&h.arriving)),
        (true, false) => format!("{} leaves", names(&h.leaving)),
        _ => format!("{} arrive, {} leave", names(&h.arriving), names(&h.leaving)),
    };
    let (phase, body, point) = h.worst;
    format!(
        "{}: case 1: at the start of phase {} ({change}) no contact wrench but zero holds both \
         phases' friction cones (best margin {:.2e} of the normal load, at {}[{point}] in phase \
         {phase}); a case-1 motion must be in free fall there, which an SQP approaches only \
         slowly (cases 2-3 can shift the load)",
        sc.file.display(),
        h.phase,
        h.margin,
        sc.model.contacts[body].name
    )
}

/// The boundaries where a case-1 plan of `sc` (computed forces) must fall freely.
pub fn free_falls(sc: &Scenario) -> Vec<Handover> {
    if sc.planner.case != 1 || sc.planner.forces != ForceMode::Computed {
        return Vec::new();
    }
    handovers(sc)
        .into_iter()
        .flatten()
        .filter(|h| h.margin < 0.0)
        .collect()
}

/// A warning on stderr for each of [`free_falls`].
pub fn warn_of_free_falls(sc: &Scenario) {
    for h in free_falls(sc) {
        eprintln!("warning: {}", free_fall_message(sc, &h));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn scenario(name: &str) -> Scenario {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenarios")
            .join(name);
        Scenario::load(&path).unwrap()
    }

    /// On flat ground F2 with `β = 1` spreads normal load linearly along x and
    /// tangential load equally: the landing toe's share of a vertical load vanishes where
    /// the centre of pressure is `x̄ − S / (4 (x_toe − x̄))` (`S = Σ (x_i − x̄)²`).
    #[test]
    fn flat_ground_shares_are_linear_in_x_and_tangential_shares_equal() {
        let sc = scenario("cartwheel.toml");
        let points = boundary_points(&sc, 2);
        let xs: Vec<f64> = points.iter().map(|p| p.pos[0]).collect();
        assert_eq!(xs.len(), 4);
        assert!((xs[3] - 1.79).abs() < 1e-12, "{xs:?}");
        let mean = xs.iter().sum::<f64>() / 4.0;
        let s: f64 = xs.iter().map(|x| (x - mean).powi(2)).sum();
        let toe = xs.iter().cloned().fold(f64::MIN, f64::max);
        let zero_at = mean - s / (4.0 * (toe - mean));
        assert!((zero_at - 0.6627).abs() < 1e-4, "{zero_at}");
        let m = distribution(&points, sc.planner.tangential_weight);
        let force = |m: &[[f64; 3]; 2], b: [f64; 3]| {
            [0, 1].map(|r| (0..3).map(|j| m[r][j] * b[j]).sum::<f64>())
        };
        for (p, mp) in points.iter().zip(&m) {
            let f = force(mp, [0.0, 1.0, zero_at]);
            let expected = 0.25 + (zero_at - mean) * (p.pos[0] - mean) / s;
            assert!((f[1] - expected).abs() < 1e-12, "{f:?} {expected}");
            assert!(f[0].abs() < 1e-12);
            let g = force(mp, [1.0, 0.0, 0.0]);
            assert!((g[0] - 0.25).abs() < 1e-12 && g[1].abs() < 1e-12, "{g:?}");
        }
        assert!(force(&m[3], [0.0, 1.0, zero_at])[1].abs() < 1e-12);
    }

    /// Cartwheel's landing foot (1.6 m) cannot take a share while the palm alone still
    /// carries the load: case 1 must fall freely there, the toe binding. Leaving the
    /// first foot, and landing at 1.3 m, there is room.
    #[test]
    fn cartwheel_lands_its_foot_in_case_one_only_in_free_fall() {
        let sc = scenario("cartwheel.toml");
        let h = handovers(&sc);
        let (leave, land) = (h[0].as_ref().unwrap(), h[1].as_ref().unwrap());
        let foot = sc
            .model
            .contacts
            .iter()
            .position(|c| c.name == "right_foot");
        assert_eq!(land.arriving, vec![foot.unwrap()]);
        assert!(land.leaving.is_empty());
        assert!(land.margin < -2e-3, "{land:?}");
        assert_eq!(land.worst, (2, foot.unwrap(), 1));
        assert!(leave.margin > 5e-2, "{leave:?}");
        assert!(!leave.leaving.is_empty() && leave.arriving.is_empty());
        let msg = free_fall_message(&sc, land);
        assert!(msg.contains("phase 2 (right_foot arrives)"), "{msg}");
        assert!(msg.contains("right_foot[1]"), "{msg}");
        let near = scenario("cartwheel_near.toml");
        for h in handovers(&near) {
            assert!(h.unwrap().margin > 1e-2);
        }
    }

    /// Walk and climb converge in case 1, and every boundary of theirs has a wrench with
    /// room in both sides' cones.
    #[test]
    fn walk_and_climb_hand_over_with_room_in_case_one() {
        for name in ["walk.toml", "climb.toml"] {
            let sc = scenario(name);
            let h = handovers(&sc);
            assert_eq!(h.len(), sc.phases.len() - 1);
            for h in h {
                let h = h.unwrap();
                assert!(h.margin > 0.1, "{name}: {h:?}");
            }
        }
    }
}
