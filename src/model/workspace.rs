//! The reusable, mutable half of the model (Pinocchio's `Data`): per-link state that
//! the recursive algorithms fill, allocated once per model and scalar type.

use super::robot::Model;
use crate::scalar::Scalar;

/// World-frame state of one link's frame (its origin is its parent joint).
#[derive(Debug, Clone, Copy)]
pub struct LinkState<S> {
    pub angle: S,
    pub cos: S,
    pub sin: S,
    pub pos: [S; 2],
    pub omega: S,
    pub vel: [S; 2],
    pub alpha: S,
    pub acc: [S; 2],
    /// Backward pass of the inverse dynamics: the force the parent exerts through
    /// the joint, and its moment about the joint.
    pub force: [S; 2],
    pub moment: S,
}

impl<S: Scalar> LinkState<S> {
    fn zero() -> Self {
        let z = S::zero();
        LinkState {
            angle: z,
            cos: S::one(),
            sin: z,
            pos: [z; 2],
            omega: z,
            vel: [z; 2],
            alpha: z,
            acc: [z; 2],
            force: [z; 2],
            moment: z,
        }
    }
    /// A vector given in this link's frame, rotated into the world frame.
    #[inline]
    pub fn rotate(&self, v: [f64; 2]) -> [S; 2] {
        [
            self.cos * v[0] - self.sin * v[1],
            self.sin * v[0] + self.cos * v[1],
        ]
    }
    /// A point given in this link's frame, in world coordinates.
    #[inline]
    pub fn transform(&self, v: [f64; 2]) -> [S; 2] {
        let r = self.rotate(v);
        [self.pos[0] + r[0], self.pos[1] + r[1]]
    }
}

#[derive(Debug, Clone)]
pub struct Workspace<S> {
    pub links: Vec<LinkState<S>>,
    /// Scratch: one Jacobian (a column of [x, y] per coordinate).
    pub jac: Vec<[S; 2]>,
    /// Scratch: generalised coordinates.
    pub qbar: Vec<S>,
    /// Scratch: generalised accelerations.
    pub accel: Vec<S>,
}

impl<S: Scalar> Workspace<S> {
    pub fn new(model: &Model) -> Self {
        Workspace {
            links: vec![LinkState::zero(); model.links.len()],
            jac: vec![[S::zero(); 2]; model.dof()],
            qbar: vec![S::zero(); model.dof()],
            accel: vec![S::zero(); model.dof()],
        }
    }
}
