//! Seeding Rapier's contact solve with the plan's forces where a replay starts.
//!
//! A segment replay starts in a fresh world, so its first contact solve starts from zero
//! impulses. Where the contact problem has more than one solution (a closed chain with
//! friction, as climb's hand on the wall and foot on the slope), projected Gauss-Seidel
//! started from zero can settle on a branch the plan does not take (the hand unloaded,
//! the foot sliding), however many sweeps it runs; started from the plan's forces it
//! stays at the plan's. Rapier 0.36 gives no write access to a manifold's warm-start
//! impulses, but its narrow phase serialises (`serde-serialize`, kept for snapshots), so
//! the seed is written into that snapshot and read back. The snapshot is edited in its
//! text rather than through `serde_json::Value`, which cannot hold the `u128` colour
//! masks it also carries; every value replaced is first checked against what Rapier's
//! public iterator reports, in the same order, so a change of Rapier's layout is an
//! error, not a silent mis-seed.

/// A manifold point's warm-start impulses: along the manifold's normal row and its
/// tangent row, in Rapier's sign conventions.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WarmStart {
    pub normal: f64,
    pub tangent: f64,
}

/// Splits a contact body's planned forces (world-frame force on the robot at each
/// planned point) over the points Rapier found, all on the surface through `points[0]`
/// with unit normal `n` (the direction the surface pushes): the same total force and,
/// with two or more points, the same moment about `points[0]`. The normal shares are the
/// least-norm solution of those two equations, clamped at zero; each point's tangential
/// share is proportional to its normal one. Returns `(normal, tangential)` per point,
/// the tangential along `t = (n_y, −n_x)`.
pub fn split_over_points(
    points: &[[f64; 2]],
    n: [f64; 2],
    planned: &[([f64; 2], [f64; 2])],
) -> Vec<(f64, f64)> {
    if points.is_empty() {
        return Vec::new();
    }
    let t = [n[1], -n[0]];
    let c = points[0];
    let dot = |a: [f64; 2], b: [f64; 2]| a[0] * b[0] + a[1] * b[1];
    let cross = |a: [f64; 2], b: [f64; 2]| a[0] * b[1] - a[1] * b[0];
    let (mut fn_, mut ft, mut moment) = (0.0, 0.0, 0.0);
    for &(pos, f) in planned {
        fn_ += dot(f, n);
        ft += dot(f, t);
        moment += cross([pos[0] - c[0], pos[1] - c[1]], f);
    }
    let s: Vec<f64> = points
        .iter()
        .map(|p| dot([p[0] - c[0], p[1] - c[1]], t))
        .collect();
    let k = points.len() as f64;
    let (s1, s2) = (s.iter().sum::<f64>(), s.iter().map(|x| x * x).sum::<f64>());
    // A = [1 … 1; s₁ … s_k], shares = Aᵀ (A Aᵀ)⁻¹ (F_n, M); a singular A Aᵀ (one point,
    // or points that coincide) leaves only the sum to match.
    let det = k * s2 - s1 * s1;
    let normal: Vec<f64> = if det > 1e-12 * (k * s2).max(1e-300) {
        let a = (s2 * fn_ - s1 * moment) / det;
        let b = (k * moment - s1 * fn_) / det;
        s.iter().map(|si| (a + b * si).max(0.0)).collect()
    } else {
        vec![(fn_ / k).max(0.0); points.len()]
    };
    let total: f64 = normal.iter().sum();
    normal
        .iter()
        .map(|&ni| {
            let share = if total > 0.0 { ni / total } else { 1.0 / k };
            (ni, ft * share)
        })
        .collect()
}

/// Replaces, in a serialised Rapier narrow phase, every manifold point's
/// `warmstart_impulse` and `warmstart_tangent_impulse` by `new`, in the order Rapier's
/// `contact_pairs()`/`manifolds()`/`points` iteration visits them. `old` is what that
/// iteration reports now: each replaced value must be exactly it (as serde_json writes
/// it), and there must be as many as `old` holds.
pub fn rewrite_warm_starts(
    json: &str,
    old: &[WarmStart],
    new: &[WarmStart],
) -> Result<String, String> {
    const NORMAL: &str = "\"warmstart_impulse\":";
    const TANGENT: &str = "\"warmstart_tangent_impulse\":[";
    assert_eq!(old.len(), new.len(), "one new warm start per old one");
    let mut out = String::with_capacity(json.len() + 32 * new.len());
    let mut rest = json;
    for (k, (o, n)) in old.iter().zip(new).enumerate() {
        for (key, was, now, end) in [
            (NORMAL, o.normal, n.normal, [',', '}']),
            (TANGENT, o.tangent, n.tangent, [',', ']']),
        ] {
            let at = rest
                .find(key)
                .ok_or_else(|| format!("point {k}: no `{key}` left in Rapier's snapshot"))?;
            let value_start = at + key.len();
            let len = rest[value_start..]
                .find(end)
                .ok_or_else(|| format!("point {k}: `{key}` has no end"))?;
            let token = &rest[value_start..value_start + len];
            let expected = number(was)?;
            if token != expected {
                return Err(format!(
                    "point {k}: Rapier's snapshot holds {token} where its iterator reports {expected}"
                ));
            }
            out.push_str(&rest[..value_start]);
            out.push_str(&number(now)?);
            rest = &rest[value_start + len..];
        }
    }
    if rest.contains(NORMAL) {
        return Err(format!(
            "Rapier's snapshot holds more contact points than the {} its iterator reports",
            old.len()
        ));
    }
    out.push_str(rest);
    Ok(out)
}

fn number(x: f64) -> Result<String, String> {
    if !x.is_finite() {
        return Err(format!("a warm-start impulse is not finite ({x})"));
    }
    serde_json::to_string(&x).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_points_carry_the_planned_force_and_moment() {
        // Two planned points at x = 0.1 and 0.3 on a floor; Rapier's at 0 and 0.4.
        let planned = [([0.1, 0.0], [2.0, 30.0]), ([0.3, 0.0], [1.0, 10.0])];
        let shares = split_over_points(&[[0.0, 0.0], [0.4, 0.0]], [0.0, 1.0], &planned);
        let fn_: f64 = shares.iter().map(|s| s.0).sum();
        let ft: f64 = shares.iter().map(|s| s.1).sum();
        let moment = 0.4 * shares[1].0;
        assert!((fn_ - 40.0).abs() < 1e-12);
        // t = (n_y, −n_x) = (1, 0) on a floor.
        assert!((ft - 3.0).abs() < 1e-12);
        assert!((moment - (0.1 * 30.0 + 0.3 * 10.0)).abs() < 1e-12);
        assert!((shares[0].1 / shares[0].0 - shares[1].1 / shares[1].0).abs() < 1e-12);
    }

    #[test]
    fn a_centre_of_pressure_beyond_the_points_loads_only_the_nearer_one() {
        let shares = split_over_points(
            &[[0.0, 0.0], [0.2, 0.0]],
            [0.0, 1.0],
            &[([0.5, 0.0], [0.0, 10.0])],
        );
        assert_eq!(shares[0].0, 0.0);
        assert!(shares[1].0 > 10.0);
    }

    #[test]
    fn the_snapshot_is_rewritten_only_where_it_matches_the_iterator() {
        let json = r#"{"a":[{"data":{"impulse":1.0,"warmstart_impulse":0.5,"warmstart_tangent_impulse":[-0.25]}},{"data":{"warmstart_impulse":0.0,"warmstart_tangent_impulse":[0.0]}}]}"#;
        let old = [
            WarmStart {
                normal: 0.5,
                tangent: -0.25,
            },
            WarmStart {
                normal: 0.0,
                tangent: 0.0,
            },
        ];
        let new = [
            WarmStart {
                normal: 2.0,
                tangent: 1e-7,
            },
            WarmStart {
                normal: 3.0,
                tangent: -4.0,
            },
        ];
        let out = rewrite_warm_starts(json, &old, &new).unwrap();
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        assert_eq!(v["a"][0]["data"]["warmstart_impulse"], 2.0);
        assert_eq!(v["a"][0]["data"]["warmstart_tangent_impulse"][0], 1e-7);
        assert_eq!(v["a"][0]["data"]["impulse"], 1.0);
        assert_eq!(v["a"][1]["data"]["warmstart_tangent_impulse"][0], -4.0);
        // A stale view of the points, or a different count, is refused.
        assert!(rewrite_warm_starts(json, &new, &old).is_err());
        assert!(rewrite_warm_starts(json, &old[..1], &new[..1]).is_err());
    }
}
