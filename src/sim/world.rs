//! The Rapier 2D world built from the same model the planner uses: every link a
//! dynamic body with exactly the model's mass, centre of mass and inertia, the joints a
//! reduced-coordinate multibody rooted at the base, the surfaces static, and the state
//! read and written in the model's own coordinates (base frame pose, joint angles).

use crate::model::kinematics::{forward_kinematics, link_pose};
use crate::model::robot::Shape;
use crate::model::surface::{Surface, SURFACE_DEPTH};
use crate::model::{Model, Workspace};
use crate::problem::motion::PointForce;
use crate::sim::sticking::{LinkMotion, StickingHook};
use crate::sim::warm_start::{rewrite_warm_starts, split_over_points, WarmStart};
use rapier2d_f64::prelude::*;
use std::collections::HashMap;

/// Engine settings of one replay.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorldSettings {
    /// Fixed step (s).
    pub dt: f64,
    /// Rapier's `num_solver_iterations` (its substeps). One by default: at a fixed step,
    /// every further substep made walk's and step's segment drift worse (1 ms: walk
    /// 0.84, 1.37 and 1.81 mm with 1, 2 and 3; docs/replay.md, session 15),
    /// though they allow stiffer contacts.
    pub substeps: usize,
    /// Projected Gauss-Seidel sweeps per substep (Rapier's
    /// `num_internal_pgs_iterations`, default 1). One sweep leaves the coupled
    /// contact-and-multibody solve far from converged: a loaded foot slid 3 mm in 0.1 s
    /// with its force well inside the cone (docs/replay.md, session 14). Rapier integrates
    /// the positions with the velocities of this pass, so what it leaves unconverged
    /// moves the robot: on exact statics with rigid contacts 16 sweeps leave 1.9e-6 rad
    /// after one step, 64 2.4e-11 (from zero impulses; from the plan's, 32 reach
    /// round-off).
    pub pgs_iterations: usize,
    /// Solve friction in the penetration-correction pass too (Rapier's
    /// `friction_in_bias_pass`, default off): without it that pass moves a stance foot
    /// tangentially unopposed.
    pub bias_friction: bool,
    /// Natural frequency (Hz) of the contacts against static surfaces, or 0 (the
    /// default) for rigid ones. Rapier's soft contacts solve the pass whose velocities
    /// move the positions with a softened impulse (its `cfm_factor`, 0.994 at 1 kHz and
    /// ζ = 10) and leave the rest to a stabilisation pass that moves only velocities, so
    /// a loaded contact lets the robot sag in every step until its penetration bias
    /// catches up: 5.9e-6 rad in one step of exact statics at 1 kHz (docs/replay.md,
    /// session 28). At 0 the bias and the softening are both zero (Rapier's `erp` and
    /// `cfm` vanish with the frequency): the contacts are velocity-level constraints with
    /// no position correction, which a replay of at most a few seconds does not need.
    /// A positive frequency is at most `substeps / dt`, beyond which the solve rings.
    pub contact_frequency: f64,
    /// Rapier's linearly implicit velocity-product forces in the multibody's velocity
    /// update (`(M + h ∂c/∂v) a = τ − c`, its stock behaviour), or, by default, explicit
    /// ones (`M a = τ − c(q, v)`: plain symplectic Euler in Rapier's coordinates, through
    /// `vendor/rapier2d-f64`'s one patch). Rapier's implicit term is its own
    /// approximation of `∂c/∂v`, with an energy guard that may switch it off when
    /// `h·max|v| ≥ 1e-3`, so no feed-forward can follow it: a walker joint at 3 rad/s
    /// gets up to 0.3 rad/s² of spurious acceleration in a step (1.5e-2 fed `c` at
    /// `v + h a`), and walk's replay drifted 44 mrad in a window where the explicit
    /// update drifts 0.1 (docs/replay.md, session 29).
    pub implicit_coriolis: bool,
    /// Ask each robot-surface friction row for the velocity that keeps its point's
    /// displacement over the step zero to second order (`sim::sticking`), or (false)
    /// hold its velocity at zero as stock Rapier does, which lets a sticking point creep
    /// by its velocity-product acceleration times `h²/2` per step: 0.66 mm in 0.2 s
    /// under the cartwheel's hand at 1 ms (docs/replay.md, session 31).
    pub hold_sticking: bool,
    /// Pin the base in place (a fixed-base chain, for tests of the joint dynamics).
    pub fixed_base: bool,
}

impl Default for WorldSettings {
    fn default() -> Self {
        WorldSettings {
            dt: 1e-3,
            substeps: 1,
            pgs_iterations: 64,
            bias_friction: true,
            contact_frequency: 0.0,
            implicit_coriolis: false,
            hold_sticking: true,
            fixed_base: false,
        }
    }
}

/// Height (m) of the box through which a contact body collides: its bottom edge runs
/// through the contact points; thin, so that only that edge can touch.
const CONTACT_BOX_HEIGHT: f64 = 0.02;

/// Separation (m) up to which a contact point Rapier found counts as touching when the
/// warm start is seeded: a stance point sits at 0 with rigid contacts, about 1e-7 m
/// deep under load with soft 1 kHz ones.
const TOUCHING: f64 = 1e-5;

/// What a collider belongs to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Owner {
    /// A robot link; `body` is the contact body whose box this is.
    Link {
        link: usize,
        body: Option<usize>,
    },
    Surface(usize),
}

/// One active contact point between the robot and a surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimContact {
    pub link: usize,
    /// The contact body whose box touches (`None`: another part of the link).
    pub body: Option<usize>,
    pub surface: usize,
    /// World position (on the robot's collider).
    pub position: [f64; 2],
    /// World-frame force on the robot (impulse / dt).
    pub force: [f64; 2],
}

pub struct World {
    pw: PhysicsWorld,
    settings: WorldSettings,
    bodies: Vec<RigidBodyHandle>,
    /// The base's Rapier frame sits at its centre of mass (Rapier's free root moves
    /// its frame origin with the centre-of-mass velocity); other links' Rapier frames
    /// are the model's link frames.
    base_com: [f64; 2],
    owners: HashMap<ColliderHandle, Owner>,
    root: RigidBodyHandle,
    /// Multibody link id of every joint's child (which carries the joint coordinate).
    joint_links: Vec<usize>,
    n_joints: usize,
    base: usize,
    model: Model,
    ws: Workspace<f64>,
    /// The link poses the hook reads, refilled every step.
    motion: LinkMotion,
}

fn v(p: [f64; 2]) -> Vector {
    Vector::new(p[0], p[1])
}

pub(crate) fn rot(a: f64, p: [f64; 2]) -> [f64; 2] {
    let (s, c) = a.sin_cos();
    [c * p[0] - s * p[1], s * p[0] + c * p[1]]
}

/// The base frame origin's velocity given the velocity `v = (ẋ, ẏ, ω)` of the base's
/// centre of mass `com` (base frame) at angle `theta`: `v_origin = v_com − ω × R com`.
pub(crate) fn origin_velocity(theta: f64, com: [f64; 2], v: [f64; 3]) -> [f64; 2] {
    let c = rot(theta, com);
    [v[0] + v[2] * c[1], v[1] - v[2] * c[0]]
}

impl World {
    pub fn new(
        model: &Model,
        surfaces: &[Surface],
        friction: f64,
        settings: WorldSettings,
    ) -> World {
        let mut pw = PhysicsWorld::new();
        pw.gravity = Vector::new(0.0, -model.gravity);
        let ip = &mut pw.integration_parameters;
        ip.dt = settings.dt;
        ip.num_solver_iterations = settings.substeps.max(1);
        ip.num_internal_pgs_iterations = settings.pgs_iterations.max(1);
        ip.friction_in_bias_pass = settings.bias_friction;
        ip.static_contact_softness.natural_frequency = settings.contact_frequency;
        // Clustering merges manifolds and recycling freezes contact anchors between full
        // updates: both trade accuracy for speed that a 2D robot does not need.
        ip.contact_clustering = false;
        ip.contact_recycling = false;
        // Rapier 0.36's contact bias has no deadzone: this slop is read only by the CCD
        // that clamps fast bodies against the surfaces (the standoff it keeps, default
        // 5 mm), which a falling robot in a whole-motion replay can trigger.
        ip.normalized_allowed_linear_error = 1e-4;

        let robot_groups =
            InteractionGroups::new(Group::GROUP_1, Group::GROUP_2, InteractionTestMode::And);
        let surface_groups =
            InteractionGroups::new(Group::GROUP_2, Group::GROUP_1, InteractionTestMode::And);
        let mut owners = HashMap::new();
        let base_com = model.links[model.base].com;
        // Surfaces first: a pair's collider 1 is the one of lower index, and a tracked
        // contact manifold keeps its normal in collider 1's frame. With the surface there,
        // a stance foot's normal stays the surface's; with the foot there, it turns with
        // the foot (walk: 6e-5 rad), and so does the friction cone the solver clamps to.
        for (k, s) in surfaces.iter().enumerate() {
            let n = s.normal();
            let mid = [(s.from[0] + s.to[0]) / 2.0, (s.from[1] + s.to[1]) / 2.0];
            let centre = [
                mid[0] - n[0] * SURFACE_DEPTH / 2.0,
                mid[1] - n[1] * SURFACE_DEPTH / 2.0,
            ];
            let rb = pw.bodies.insert(RigidBodyBuilder::fixed().build());
            let col = ColliderBuilder::cuboid(s.length() / 2.0, SURFACE_DEPTH / 2.0)
                .position(Pose::new(v(centre), s.angle()))
                .friction(friction)
                .restitution(0.0)
                .collision_groups(surface_groups)
                .build();
            let h = pw.colliders.insert_with_parent(col, rb, &mut pw.bodies);
            owners.insert(h, Owner::Surface(k));
        }

        let mut bodies = vec![RigidBodyHandle::invalid(); model.links.len()];
        for (i, l) in model.links.iter().enumerate() {
            let com = if i == model.base { [0.0, 0.0] } else { l.com };
            let builder = if i == model.base && settings.fixed_base {
                RigidBodyBuilder::fixed()
            } else {
                RigidBodyBuilder::dynamic()
            };
            let rb = builder
                .additional_mass_properties(MassProperties::new(v(com), l.mass, l.inertia))
                .can_sleep(false)
                .allow_fast_rotation(true)
                .build();
            bodies[i] = pw.bodies.insert(rb);
        }
        for (i, l) in model.links.iter().enumerate() {
            let shift = if i == model.base {
                base_com
            } else {
                [0.0, 0.0]
            };
            let local = |p: [f64; 2]| v([p[0] - shift[0], p[1] - shift[1]]);
            let bodies_here: Vec<usize> = (0..model.contacts.len())
                .filter(|&c| model.contacts[c].link == i)
                .collect();
            let mut colliders: Vec<(Collider, Option<usize>)> = Vec::new();
            if bodies_here.is_empty() {
                match l.shape {
                    Some(Shape::Capsule { from, to, radius }) => colliders.push((
                        ColliderBuilder::capsule_from_endpoints(local(from), local(to), radius)
                            .build(),
                        None,
                    )),
                    Some(Shape::Box {
                        center,
                        size,
                        angle,
                    }) => {
                        let c = local(center);
                        colliders.push((
                            ColliderBuilder::cuboid(size[0] / 2.0, size[1] / 2.0)
                                .position(Pose::new(c, angle))
                                .build(),
                            None,
                        ))
                    }
                    None => {}
                }
            }
            for &c in &bodies_here {
                let cb = &model.contacts[c];
                let lo = cb.points.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = cb.points.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                let centre = rot(cb.frame[2], [(lo + hi) / 2.0, CONTACT_BOX_HEIGHT / 2.0]);
                let centre = [cb.frame[0] + centre[0], cb.frame[1] + centre[1]];
                colliders.push((
                    ColliderBuilder::cuboid(((hi - lo) / 2.0).max(1e-3), CONTACT_BOX_HEIGHT / 2.0)
                        .position(Pose::new(local(centre), cb.frame[2]))
                        .build(),
                    Some(c),
                ));
            }
            for (mut col, body) in colliders {
                if settings.hold_sticking {
                    col.set_active_hooks(ActiveHooks::MODIFY_SOLVER_CONTACTS);
                }
                col.set_density(0.0);
                col.set_friction(friction);
                col.set_restitution(0.0);
                col.set_collision_groups(robot_groups);
                let h = pw
                    .colliders
                    .insert_with_parent(col, bodies[i], &mut pw.bodies);
                owners.insert(h, Owner::Link { link: i, body });
            }
        }

        for j in &model.joints {
            let shift = if j.parent == model.base {
                base_com
            } else {
                [0.0, 0.0]
            };
            let anchor = [j.origin[0] - shift[0], j.origin[1] - shift[1]];
            let data = GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
                .local_frame1(Pose::new(v(anchor), j.offset))
                .local_frame2(Pose::IDENTITY)
                .contacts_enabled(false)
                .build();
            pw.multibody_joints
                .insert(bodies[j.parent], bodies[j.child], data, true)
                .expect("a tree of revolute joints is a valid multibody");
        }
        let root = bodies[model.base];
        let link_ids: Vec<usize> = bodies
            .iter()
            .map(|&h| pw.multibody_joints.rigid_body_link(h).map_or(0, |l| l.id))
            .collect();
        let joint_links = model.joints.iter().map(|j| link_ids[j.child]).collect();
        let mut w = World {
            pw,
            settings,
            bodies,
            base_com,
            owners,
            root,
            joint_links,
            n_joints: model.n_joints(),
            base: model.base,
            model: model.clone(),
            ws: Workspace::new(model),
            motion: LinkMotion::default(),
        };
        if let Some(mb) = w.multibody_mut() {
            // Rapier gives every multibody DoF a default damping of 0.1 (the free base
            // rotation included): an open-loop replay must have none.
            mb.damping_mut().fill(0.0);
            mb.set_implicit_coriolis(settings.implicit_coriolis);
        }
        w
    }

    fn multibody_mut(&mut self) -> Option<&mut Multibody> {
        let id = *self.pw.multibody_joints.rigid_body_link(self.root)?;
        self.pw.multibody_joints.get_multibody_mut(id.multibody)
    }

    fn multibody(&self) -> Option<&Multibody> {
        let id = *self.pw.multibody_joints.rigid_body_link(self.root)?;
        self.pw.multibody_joints.get_multibody(id.multibody)
    }

    /// Generalised coordinates in the model's convention: base frame `[x, y, θ]`, then
    /// joint angles in the file's order.
    pub fn positions(&self) -> Vec<f64> {
        let mut q = vec![0.0; 3 + self.n_joints];
        let rb = &self.pw.bodies[self.root];
        let p = rb.position();
        let th = p.rotation.angle();
        let c = rot(th, self.base_com);
        q[0] = p.translation.x - c[0];
        q[1] = p.translation.y - c[1];
        q[2] = th;
        if let Some(mb) = self.multibody() {
            if !self.settings.fixed_base {
                // The free root's angular coordinate is Rapier's unwrapped angle.
                q[2] = mb.link(0).map_or(th, |l| l.joint().coords()[2]);
            }
            for (j, qj) in q[3..].iter_mut().enumerate() {
                *qj = self.joint_link(mb, j).joint().coords()[2];
            }
        }
        q
    }

    /// Generalised velocities in the model's convention (world-frame derivatives of the
    /// base frame pose, then joint rates).
    pub fn velocities(&self) -> Vec<f64> {
        let mut qd = vec![0.0; 3 + self.n_joints];
        let Some(mb) = self.multibody() else {
            return qd;
        };
        let gv = mb.generalized_velocity();
        if !self.settings.fixed_base {
            let th = self.pw.bodies[self.root].position().rotation.angle();
            let o = origin_velocity(th, self.base_com, [gv[0], gv[1], gv[2]]);
            qd[..2].copy_from_slice(&o);
            qd[2] = gv[2];
        }
        for j in 0..self.n_joints {
            qd[3 + j] = gv[self.joint_link(mb, j).assembly_id()];
        }
        qd
    }

    fn joint_link<'a>(&self, mb: &'a Multibody, joint: usize) -> &'a MultibodyLink {
        mb.link(self.joint_links[joint]).expect("joint link")
    }

    /// Puts the robot exactly in state `(q, qd)` (model convention), at rest otherwise.
    pub fn set_state(&mut self, q: &[f64], qd: &[f64]) {
        let c = rot(q[2], self.base_com);
        let target_root = [q[0] + c[0], q[1] + c[1], q[2]];
        let n = self.n_joints;
        let fixed = self.settings.fixed_base;
        if fixed {
            let pose = Pose::new(v([target_root[0], target_root[1]]), q[2]);
            self.pw.bodies[self.root].set_position(pose, false);
        }
        let (assembly, disp) = {
            let mb = self.multibody().expect("multibody");
            let mut disp = vec![0.0; mb.ndofs()];
            if !fixed {
                let root = mb.link(0).expect("root").joint().coords();
                for k in 0..3 {
                    disp[k] = target_root[k] - root[k];
                }
            }
            let mut assembly = Vec::with_capacity(n);
            for j in 0..n {
                let l = self.joint_link(mb, j);
                assembly.push(l.assembly_id());
                disp[l.assembly_id()] = q[3 + j] - l.joint().coords()[2];
            }
            (assembly, disp)
        };
        let mb = self.multibody_mut().expect("multibody");
        mb.apply_displacements(&disp);
        let mut gv = mb.generalized_velocity_mut();
        gv.fill(0.0);
        if !fixed {
            gv[0] = qd[0] - qd[2] * c[1];
            gv[1] = qd[1] + qd[2] * c[0];
            gv[2] = qd[2];
        }
        for j in 0..n {
            gv[assembly[j]] = qd[3 + j];
        }
        let (mbs, bodies) = (&mut self.pw.multibody_joints, &mut self.pw.bodies);
        let id = *mbs.rigid_body_link(self.root).expect("root link");
        let mb = mbs.get_multibody_mut(id.multibody).expect("multibody");
        mb.forward_kinematics(bodies, fixed);
        mb.update_rigid_bodies(bodies, true);
        // The bodies moved without a position change flag, which is what makes Rapier
        // move their colliders at the next step: in a world that has stepped, its
        // narrow phase would otherwise see the robot where the last step left it.
        for (&h, owner) in &self.owners {
            if matches!(owner, Owner::Link { .. }) {
                let col = &mut self.pw.colliders[h];
                if let Some(pose) = col.position_wrt_parent().copied() {
                    col.set_position_wrt_parent(pose);
                }
            }
        }
        for &h in &self.bodies {
            let rb = &mut bodies[h];
            rb.reset_forces(false);
            rb.reset_torques(false);
        }
    }

    /// World pose `[x, y, θ]` of every link frame as Rapier has it (model convention:
    /// a link frame's origin is its parent joint).
    pub fn link_frames(&self) -> Vec<[f64; 3]> {
        self.bodies
            .iter()
            .enumerate()
            .map(|(i, &h)| {
                let p = self.pw.bodies[h].position();
                let th = p.rotation.angle();
                let c = if i == self.base {
                    rot(th, self.base_com)
                } else {
                    [0.0, 0.0]
                };
                [p.translation.x - c[0], p.translation.y - c[1], th]
            })
            .collect()
    }

    /// Sets the joint torques for the next step: equal and opposite on parent and child.
    pub fn set_torques(&mut self, model: &Model, tau: &[f64]) {
        for &h in &self.bodies {
            self.pw.bodies[h].reset_torques(false);
        }
        for (j, joint) in model.joints.iter().enumerate() {
            self.pw.bodies[self.bodies[joint.child]].add_torque(tau[j], false);
            self.pw.bodies[self.bodies[joint.parent]].add_torque(-tau[j], false);
        }
    }

    /// One step of the engine; with `hold_sticking`, Rapier's friction rows are first
    /// given the velocities that cancel each contact point's second-order creep
    /// (`sim::sticking`), from this state alone.
    pub fn step(&mut self) {
        if !self.settings.hold_sticking {
            self.pw.step();
            return;
        }
        let h = self.settings.dt / self.settings.substeps.max(1) as f64;
        let q = self.positions();
        let (ahead, behind) = (self.linear_update(&q, h), self.linear_update(&q, -h));
        self.motion
            .update(&self.model, &mut self.ws, [&q, &ahead, &behind]);
        let hook = StickingHook {
            owners: &self.owners,
            motion: &self.motion,
            h,
        };
        self.pw.step_with_events(&hook, &());
    }

    /// The coordinates `q` (model convention) after Rapier's linear update of its own
    /// coordinates (the base's centre of mass and angle, the joint angles) by `s` times
    /// the current generalised velocity.
    fn linear_update(&self, q: &[f64], s: f64) -> Vec<f64> {
        let mut q = q.to_vec();
        let Some(mb) = self.multibody() else {
            return q;
        };
        let gv = mb.generalized_velocity();
        if !self.settings.fixed_base {
            let c = rot(q[2], self.base_com);
            let th = q[2] + s * gv[2];
            let c_after = rot(th, self.base_com);
            q[0] += c[0] + s * gv[0] - c_after[0];
            q[1] += c[1] + s * gv[1] - c_after[1];
            q[2] = th;
        }
        for j in 0..self.n_joints {
            q[3 + j] += s * gv[self.joint_link(mb, j).assembly_id()];
        }
        q
    }

    /// Starts the contact solve from the plan's forces instead of zero impulses
    /// (`sim::warm_start` says why and how): one priming step lets Rapier find the
    /// contacts at `(q, qd)`, the robot is put back there, and each robot-surface
    /// manifold's warm start is set from the planned forces on its contact body
    /// (`planned`, the plan's stance points), split over the points Rapier found; every
    /// other contact starts from zero. Returns how many points were seeded.
    pub fn seed_contacts(
        &mut self,
        q: &[f64],
        qd: &[f64],
        planned: &[PointForce<f64>],
    ) -> Result<usize, String> {
        self.step();
        self.set_state(q, qd);
        let old = self.warm_starts();
        let mut new = Vec::with_capacity(old.len());
        let mut seeded = 0;
        for pair in self.pw.narrow_phase.contact_pairs() {
            for m in pair.manifolds() {
                let start = new.len();
                new.resize(start + m.points.len(), WarmStart::default());
                for (i, ws) in self.manifold_seed(pair, m, planned) {
                    new[start + i] = ws;
                    seeded += 1;
                }
            }
        }
        let snapshot = serde_json::to_string(&self.pw.narrow_phase).map_err(|e| e.to_string())?;
        let edited = rewrite_warm_starts(&snapshot, &old, &new)?;
        self.pw.narrow_phase = serde_json::from_str(&edited).map_err(|e| e.to_string())?;
        Ok(seeded)
    }

    /// The warm starts of the touching points of manifold `m` of `pair` (by index into
    /// its points) when the pair is a contact body's box against a surface and the plan
    /// puts forces on that body; nothing otherwise.
    fn manifold_seed(
        &self,
        pair: &ContactPair,
        m: &ContactManifold,
        planned: &[PointForce<f64>],
    ) -> Vec<(usize, WarmStart)> {
        let owners = (
            self.owners.get(&pair.collider1).copied(),
            self.owners.get(&pair.collider2).copied(),
        );
        let (body, collider, robot_first) = match owners {
            (Some(Owner::Link { body: Some(b), .. }), Some(Owner::Surface(_))) => {
                (b, pair.collider1, true)
            }
            (Some(Owner::Surface(_)), Some(Owner::Link { body: Some(b), .. })) => {
                (b, pair.collider2, false)
            }
            _ => return Vec::new(),
        };
        let forces: Vec<([f64; 2], [f64; 2])> = planned
            .iter()
            .filter(|pf| pf.body == body)
            .map(|pf| (pf.pos, pf.force))
            .collect();
        // Only points in touch carry load; speculative ones start at zero.
        let touching: Vec<usize> = (0..m.points.len())
            .filter(|&i| m.points[i].dist <= TOUCHING)
            .collect();
        if forces.is_empty() || touching.is_empty() {
            return Vec::new();
        }
        let col = &self.pw.colliders[collider];
        let parent = col.parent().expect("robot colliders have a parent");
        let pose = *self.pw.bodies[parent].position()
            * *col
                .position_wrt_parent()
                .expect("robot colliders have a parent");
        let world: Vec<[f64; 2]> = touching
            .iter()
            .map(|&i| {
                let p = &m.points[i];
                let w = pose.transform_point(if robot_first { p.local_p1 } else { p.local_p2 });
                [w.x, w.y]
            })
            .collect();
        // The direction the surface pushes the robot: collider 1's outward normal,
        // turned round when collider 1 is the robot.
        let n = m.data.normal;
        let push = if robot_first {
            [-n.x, -n.y]
        } else {
            [n.x, n.y]
        };
        let h = self.settings.dt / self.settings.substeps.max(1) as f64;
        touching
            .into_iter()
            .zip(split_over_points(&world, push, &forces))
            .map(|(i, (fnormal, ftangent))| {
                // Rapier's tangent row runs along (n_y, −n_x) of its own normal, which is
                // −(push_y, −push_x) for either order of the pair.
                let ws = WarmStart {
                    normal: h * fnormal,
                    tangent: -h * ftangent,
                };
                (i, ws)
            })
            .collect()
    }

    /// Every contact point's warm-start impulses as Rapier holds them, in the order its
    /// `contact_pairs()`, `manifolds()` and `points` visit them.
    pub fn warm_starts(&self) -> Vec<WarmStart> {
        self.pw
            .narrow_phase
            .contact_pairs()
            .flat_map(|pair| pair.manifolds())
            .flat_map(|m| &m.points)
            .map(|p| WarmStart {
                normal: p.data.warmstart_impulse,
                tangent: p.data.warmstart_tangent_impulse[0],
            })
            .collect()
    }

    /// Every active contact point between the robot and a surface, with its force.
    pub fn contacts(&self) -> Vec<SimContact> {
        let mut out = Vec::new();
        let dt = self.settings.dt;
        for pair in self.pw.narrow_phase.contact_pairs() {
            let (o1, o2) = match (
                self.owners.get(&pair.collider1),
                self.owners.get(&pair.collider2),
            ) {
                (Some(a), Some(b)) => (*a, *b),
                _ => continue,
            };
            let (robot_first, link, body, surface) = match (o1, o2) {
                (Owner::Link { link, body }, Owner::Surface(s)) => (true, link, body, s),
                (Owner::Surface(s), Owner::Link { link, body }) => (false, link, body, s),
                _ => continue,
            };
            let robot_collider = if robot_first {
                pair.collider1
            } else {
                pair.collider2
            };
            let pose = *self.pw.colliders[robot_collider].position();
            for m in pair.manifolds() {
                // Rapier pushes collider 1 along −n and its tangent impulse acts along
                // perp(−n) = (n_y, −n_x).
                let n = m.data.normal;
                let (dir, tan) = ([-n.x, -n.y], [n.y, -n.x]);
                for p in &m.points {
                    let (jn, jt) = (p.data.impulse, p.data.tangent_impulse[0]);
                    if jn <= 0.0 && jt == 0.0 {
                        continue;
                    }
                    let f1 = [
                        (dir[0] * jn + tan[0] * jt) / dt,
                        (dir[1] * jn + tan[1] * jt) / dt,
                    ];
                    let (local, force) = if robot_first {
                        (p.local_p1, f1)
                    } else {
                        (p.local_p2, [-f1[0], -f1[1]])
                    };
                    let w = pose.transform_point(local);
                    out.push(SimContact {
                        link,
                        body,
                        surface,
                        position: [w.x, w.y],
                        force,
                    });
                }
            }
        }
        out
    }
}

/// World poses of every link frame for a configuration (model convention).
pub fn link_poses(model: &Model, ws: &mut Workspace<f64>, q: &[f64]) -> Vec<[f64; 3]> {
    forward_kinematics(model, ws, q);
    (0..model.links.len()).map(|l| link_pose(ws, l)).collect()
}
