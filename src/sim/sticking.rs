//! Sticking contacts held in place to second order in the step.
//!
//! Rapier's friction rows hold a sticking point's tangential *velocity* at zero at the
//! step's start configuration, `J(q_k) v_{k+1} = 0`, and then moves the coordinates
//! linearly, `q_{k+1} = q_k + h v_{k+1}`. The point's position is not linear in the
//! coordinates, so it still moves by the second-order term, `½ h² vᵀ∇²p v` (the
//! velocity-product acceleration a point fixed to a turning chain has), in every step:
//! a creep proportional to the step that no friction force opposes. On the cartwheel's
//! hand, with the whole body swinging over it, that was 0.66 mm in 0.2 s at 1 ms, 0.33
//! mm at 0.5 ms and 0.17 mm at 0.25 ms (docs/replay.md, session 31).
//!
//! The engine's own update tells what that term is: with `Φ(q, s v)` the linear update
//! in Rapier's coordinates, `p(Φ(q, s v)) = p + s a + s² b + O(s³)` for any point fixed
//! to a link, so `b h² = ½ (p(Φ(q, h v)) + p(Φ(q, −h v))) − p(q) + O(h⁴)`, from three
//! forward kinematics and no derivative. Asking the friction row for the relative
//! velocity `−b h` instead of zero (Rapier's `tangent_velocity`, meant for conveyor
//! belts) makes the point's displacement over the step `h (−b h) + b h² = O(h³)`.
//! Only the engine's state enters (no plan), so the replay stays open-loop; the normal
//! rows are left as Rapier has them.

use crate::model::kinematics::{forward_kinematics, link_pose};
use crate::model::{Model, Workspace};
use crate::sim::world::{rot, Owner};
use rapier2d_f64::prelude::*;
use std::collections::HashMap;

/// The world pose `[x, y, θ]` of every link frame at the step's start and after the
/// linear update by `+h v` and by `−h v`.
#[derive(Debug, Clone, Default)]
pub struct LinkMotion {
    pub now: Vec<[f64; 3]>,
    pub ahead: Vec<[f64; 3]>,
    pub behind: Vec<[f64; 3]>,
}

impl LinkMotion {
    /// Refills the poses from the coordinates at the start (`q`) and after `±h v`
    /// (model convention), reusing the buffers (this runs every step).
    pub fn update(&mut self, model: &Model, ws: &mut Workspace<f64>, q: [&[f64]; 3]) {
        for (poses, q) in [&mut self.now, &mut self.ahead, &mut self.behind]
            .into_iter()
            .zip(q)
        {
            forward_kinematics(model, ws, q);
            poses.clear();
            poses.extend((0..model.links.len()).map(|l| link_pose(ws, l)));
        }
    }
}

fn place(pose: [f64; 3], local: [f64; 2]) -> [f64; 2] {
    let r = rot(pose[2], local);
    [pose[0] + r[0], pose[1] + r[1]]
}

/// The velocity a point `x` (world) fixed to a link must be given over a step of `h`
/// for its displacement to vanish to second order: `−b h`, with `b h²` the update's
/// second-order motion of that point (module doc).
pub fn hold_velocity(
    now: [f64; 3],
    ahead: [f64; 3],
    behind: [f64; 3],
    x: [f64; 2],
    h: f64,
) -> [f64; 2] {
    let local = rot(-now[2], [x[0] - now[0], x[1] - now[1]]);
    let (a, b) = (place(ahead, local), place(behind, local));
    let second = [0.5 * (a[0] + b[0]) - x[0], 0.5 * (a[1] + b[1]) - x[1]];
    [-second[0] / h, -second[1] / h]
}

/// Rapier's contact-modification hook that sets every robot-surface solver contact's
/// desired tangential velocity to its point's [`hold_velocity`].
pub(crate) struct StickingHook<'a> {
    /// What each collider belongs to (the world's own map).
    pub(crate) owners: &'a HashMap<ColliderHandle, Owner>,
    pub motion: &'a LinkMotion,
    /// The substep length.
    pub h: f64,
}

impl PhysicsHooks for StickingHook<'_> {
    fn modify_solver_contacts(&self, ctx: &mut ContactModificationContext) {
        let (robot_first, link) = match (
            self.owners.get(&ctx.collider1),
            self.owners.get(&ctx.collider2),
        ) {
            (Some(Owner::Link { link, .. }), Some(Owner::Surface(_))) => (true, *link),
            (Some(Owner::Surface(_)), Some(Owner::Link { link, .. })) => (false, *link),
            _ => return,
        };
        let m = self.motion;
        let Some(manifold) = ctx.rigid_mut() else {
            return;
        };
        for sc in manifold.solver_contacts.iter_mut() {
            let p = if robot_first { sc.anchor1 } else { sc.anchor2 };
            let v = hold_velocity(
                m.now[link],
                m.ahead[link],
                m.behind[link],
                [p.x, p.y],
                self.h,
            );
            // Rapier's row drives `t·(v₂ − v₁)` to `tangent_velocity·t`: collider 2's
            // velocity relative to collider 1's, the surfaces being fixed.
            let sign = if robot_first { -1.0 } else { 1.0 };
            sc.tangent_velocity = Vector::new(sign * v[0], sign * v[1]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_point_on_a_turning_link_is_held_against_its_centripetal_creep() {
        // A link turning at ω about its origin: a point at radius r moves on a circle,
        // and the linear update in the angle moves it inward by r (1 − cos ωh) ≈ r ω² h²/2.
        let (w, r, h) = (4.0, 0.5, 1e-3);
        let now = [0.0, 0.0, 0.0];
        let (ahead, behind) = ([0.0, 0.0, w * h], [0.0, 0.0, -w * h]);
        let v = hold_velocity(now, ahead, behind, [r, 0.0], h);
        // Second order: b h² = r (cos ωh − 1) along x, so the held velocity is +r ω² h / 2.
        let expect = r * (1.0 - (w * h).cos()) / h;
        assert!((v[0] - expect).abs() < 1e-15, "{} vs {}", v[0], expect);
        // To leading order, half a step's centripetal acceleration (next term (ωh)²/12).
        assert!((expect / (r * w * w * h / 2.0) - 1.0).abs() < 1e-5);
        assert!(v[1].abs() < 1e-15);
    }

    #[test]
    fn a_translating_link_needs_no_correction() {
        let now = [0.2, 0.1, 0.3];
        let (ahead, behind) = ([0.21, 0.09, 0.3], [0.19, 0.11, 0.3]);
        let v = hold_velocity(now, ahead, behind, [0.7, -0.4], 1e-3);
        assert!(v[0].abs() < 1e-12 && v[1].abs() < 1e-12, "{v:?}");
    }
}
