//! Every quantity of the motion at one point of one phase, as Taylor series in the
//! phase's normalised time `σ = s − s₀`: joints from their B-splines, the base computed
//! from the stances (B1-B2) or from its own B-splines, inverse dynamics, contact forces
//! by the weighted pseudo-inverse (F1-F2) or from their own B-splines, and torques (E3).
//!
//! Generic over the series' coefficient type `S` (f64 for values, duals for exact
//! derivatives with respect to the few parameters active at the point) and length `N`.

use crate::model::dynamics::rnea;
use crate::model::kinematics::{contact_frame, contact_point, cross, sub};
use crate::model::scenario::{BaseMode, ForceMode, Scenario, Stance};
use crate::model::stance_base::stance_base;
use crate::model::{Model, Workspace};
use crate::scalar::{Scalar, Taylor};
use crate::trajectory::params::ParamMap;

/// Where to expand: phase, the interval whose polynomial piece applies, and `s₀`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct At {
    pub phase: usize,
    pub interval: usize,
    pub s0: f64,
    /// Half-width (in `s`) of the span the series must describe: the interval's for a
    /// Taylor model, 0 for a single instant.
    pub half: f64,
}

/// The global indices of P that the motion at `at` depends on.
pub fn locals(sc: &Scenario, map: &ParamMap, at: At) -> Vec<usize> {
    let l = &map.phases[at.phase];
    let d = l.spline.degree;
    let first = l.spline.first_control(at.interval);
    let mut v = Vec::new();
    for j in 0..map.n_joints() {
        for c in 0..=d {
            v.push(map.joint(at.phase, j, first + c));
        }
    }
    v.push(l.duration);
    v.extend(l.log_weights..l.log_weights + l.n_log_weights);
    if sc.planner.base == BaseMode::Variables {
        for coord in 0..3 {
            for c in 0..=d {
                v.push(map.base(at.phase, coord, first + c));
            }
        }
    }
    if let Some(fs) = &l.force_spline {
        for point in 0..l.points.len() {
            for comp in 0..2 {
                for c in 0..=fs.degree {
                    v.push(map.force(at.phase, point, comp, fs.first_control(at.interval) + c));
                }
            }
        }
    }
    v
}

/// E3: the joint torques `τ_j = D_{3+j} − Σ_c (p_c − p_j) × f_c` that inverse dynamics
/// `D` and the contact forces `(body, position, force)` leave, each joint counting the
/// points it supports; needs the kinematics of `D` in `ws`.
pub fn joint_torques<S: Scalar>(
    m: &Model,
    ws: &Workspace<S>,
    d: &[S],
    points: impl Iterator<Item = (usize, [S; 2], [S; 2])> + Clone,
    tau: &mut [S],
) {
    for (j, out) in tau.iter_mut().enumerate() {
        let pj = ws.links[m.joints[j].child].pos;
        let mut t = d[3 + j];
        for (body, pos, force) in points.clone() {
            if m.support[m.contacts[body].link].contains(&j) {
                t -= cross(sub(pos, pj), force);
            }
        }
        *out = t;
    }
}

/// One contact point in stance.
#[derive(Debug, Clone, Copy)]
pub struct PointForce<T> {
    pub body: usize,
    pub point: usize,
    pub pos: [T; 2],
    /// World-frame force on the robot.
    pub force: [T; 2],
    /// Components along the stance target's normal and tangent.
    pub normal: T,
    pub tangential: T,
}

/// The evaluated motion and its reusable buffers.
pub struct Motion<S: Scalar, const N: usize> {
    pub ws: Workspace<Taylor<S, N>>,
    pub q: Vec<Taylor<S, N>>,
    pub qd: Vec<Taylor<S, N>>,
    pub qdd: Vec<Taylor<S, N>>,
    pub d: Vec<Taylor<S, N>>,
    pub tau: Vec<Taylor<S, N>>,
    pub points: Vec<PointForce<Taylor<S, N>>>,
    /// `X^W_i − X^e_i` of every stance body (3 each, stance order).
    pub closure: Vec<Taylor<S, N>>,
    /// `D_b − Σ G_c f_c` (forces = "variables" only).
    pub balance: Vec<Taylor<S, N>>,
    /// Phase duration.
    pub duration: S,
    qj: Vec<Taylor<S, N>>,
    weights: Vec<S>,
}

type T<S, const N: usize> = Taylor<S, N>;

impl<S: Scalar, const N: usize> Motion<S, N> {
    pub fn new(sc: &Scenario) -> Self {
        let m = &sc.model;
        let z = T::<S, N>::cst(0.0);
        Motion {
            ws: Workspace::new(m),
            q: vec![z; m.dof()],
            qd: vec![z; m.dof()],
            qdd: vec![z; m.dof()],
            d: vec![z; m.dof()],
            tau: vec![z; m.n_joints()],
            points: Vec::new(),
            closure: Vec::new(),
            balance: Vec::new(),
            duration: S::one(),
            qj: vec![z; m.n_joints()],
            weights: Vec::new(),
        }
    }

    /// Evaluates everything at `at`; `p(i)` gives entry `i` of P (only [`locals`] are read).
    pub fn eval(&mut self, sc: &Scenario, map: &ParamMap, at: At, p: &impl Fn(usize) -> S) {
        let m = &sc.model;
        let st = &sc.planner;
        let phase = &sc.phases[at.phase];
        let layout = &map.phases[at.phase];
        let spline = &layout.spline;
        let deg = spline.degree;
        let tm = spline.taylor_matrix(at.interval, at.s0);
        let series = |start: &dyn Fn(usize) -> usize| -> T<S, N> {
            let mut c = [S::zero(); N];
            for local in 0..=deg {
                let v = p(start(spline.first_control(at.interval) + local));
                for k in 0..=deg.min(N - 1) {
                    c[k] += v * tm[local * (deg + 1) + k];
                }
            }
            Taylor::from_coeffs(c)
        };
        let dur = p(layout.duration);
        let inv_t = dur.recip();
        self.duration = dur;
        for j in 0..m.n_joints() {
            self.qj[j] = series(&|c| map.joint(at.phase, j, c));
        }
        let base = match st.base {
            BaseMode::Computed => stance_base(m, &mut self.ws, &self.qj, &phase.stances),
            BaseMode::Variables => [0, 1, 2].map(|coord| series(&|c| map.base(at.phase, coord, c))),
        };
        self.q[..3].copy_from_slice(&base);
        self.q[3..].copy_from_slice(&self.qj);
        for i in 0..m.dof() {
            self.qd[i] = self.q[i].d_dt().scale(inv_t);
            self.qdd[i] = self.qd[i].d_dt().scale(inv_t);
        }
        rnea(m, &mut self.ws, &self.q, &self.qd, &self.qdd, &mut self.d);

        self.closure.clear();
        for s in &phase.stances {
            let f = contact_frame(m, &self.ws, s.body);
            for a in 0..3 {
                self.closure.push(f[a] - s.target[a]);
            }
        }

        self.points.clear();
        for &(body, point) in &layout.points {
            let pos = contact_point(m, &self.ws, body, point);
            let z = T::<S, N>::cst(0.0);
            self.points.push(PointForce {
                body,
                point,
                pos,
                force: [z, z],
                normal: z,
                tangential: z,
            });
        }
        match st.forces {
            ForceMode::Computed => self.computed_forces(sc, map, at, p),
            ForceMode::Variables => self.variable_forces(sc, map, at, p),
        }
        // Contact point velocities never enter the forces; only their positions do.
        let points = self.points.iter().map(|pf| (pf.body, pf.pos, pf.force));
        joint_torques(m, &self.ws, &self.d, points, &mut self.tau);
    }

    fn stance_of(phase_stances: &[Stance], body: usize) -> &Stance {
        phase_stances
            .iter()
            .find(|s| s.body == body)
            .expect("stance point's body is in stance")
    }

    /// F1-F2: `f_c = A_c G_cᵀ Q⁻¹ D_b`, `Q = Σ G_c A_c G_cᵀ`, `A_c = R_c W_c⁻¹ R_cᵀ`.
    fn computed_forces(&mut self, sc: &Scenario, map: &ParamMap, at: At, p: &impl Fn(usize) -> S) {
        let st = &sc.planner;
        let phase = &sc.phases[at.phase];
        let layout = &map.phases[at.phase];
        self.weights.clear();
        self.weights.push(S::one());
        for i in 0..layout.n_log_weights {
            self.weights.push(p(layout.log_weights + i).exp());
        }
        let alpha = st.tangential_weight;
        let pb = [self.q[0], self.q[1]];
        let z = T::<S, N>::cst(0.0);
        let mut q = [[z; 3]; 3];
        // M_c = A_c G_cᵀ (2 × 3), kept per point for the forces afterwards.
        let mut ms: Vec<[[T<S, N>; 3]; 2]> = Vec::with_capacity(self.points.len());
        for (k, pf) in self.points.iter().enumerate() {
            let stance = Self::stance_of(&phase.stances, pf.body);
            let slot = match st.case {
                1 => None,
                2 => phase.stances.iter().position(|s| s.body == pf.body),
                _ => Some(k),
            };
            let inv_beta = slot.map_or(S::one(), |s| self.weights[s].recip());
            let a = compliance(stance.target[2], alpha);
            let r = sub(pf.pos, pb);
            let mut mc = [[z; 3]; 2];
            for row in 0..2 {
                let (a0, a1) = (a[row][0], a[row][1]);
                mc[row][0] = T::<S, N>::cst(a0).scale(inv_beta);
                mc[row][1] = T::<S, N>::cst(a1).scale(inv_beta);
                mc[row][2] = (r[1] * (-a0) + r[0] * a1).scale(inv_beta);
            }
            for col in 0..3 {
                q[0][col] += mc[0][col];
                q[1][col] += mc[1][col];
                q[2][col] += r[0] * mc[1][col] - r[1] * mc[0][col];
            }
            ms.push(mc);
        }
        let lambda = solve3(q, [self.d[0], self.d[1], self.d[2]]);
        for (pf, mc) in self.points.iter_mut().zip(&ms) {
            let stance = Self::stance_of(&phase.stances, pf.body);
            for row in 0..2 {
                pf.force[row] =
                    mc[row][0] * lambda[0] + mc[row][1] * lambda[1] + mc[row][2] * lambda[2];
            }
            let (sn, cs) = stance.target[2].sin_cos();
            pf.tangential = pf.force[0] * cs + pf.force[1] * sn;
            pf.normal = pf.force[0] * (-sn) + pf.force[1] * cs;
        }
        self.balance.clear();
    }

    /// Sec. III-C: force components are B-splines of their own (in units of the
    /// robot's weight); (E2) becomes a continuous equality.
    fn variable_forces(&mut self, sc: &Scenario, map: &ParamMap, at: At, p: &impl Fn(usize) -> S) {
        let phase = &sc.phases[at.phase];
        let layout = &map.phases[at.phase];
        let fs = layout.force_spline.as_ref().expect("force spline");
        let tm = fs.taylor_matrix(at.interval, at.s0);
        let deg = fs.degree;
        let weight = sc.model.total_mass() * sc.model.gravity.max(1.0);
        let pb = [self.q[0], self.q[1]];
        let mut bal = [self.d[0], self.d[1], self.d[2]];
        for (k, pf) in self.points.iter_mut().enumerate() {
            let mut comp = [T::<S, N>::cst(0.0); 2];
            for (ci, cv) in comp.iter_mut().enumerate() {
                let mut c = [S::zero(); N];
                for local in 0..=deg {
                    let v = p(map.force(at.phase, k, ci, fs.first_control(at.interval) + local))
                        * weight;
                    for kk in 0..=deg.min(N - 1) {
                        c[kk] += v * tm[local * (deg + 1) + kk];
                    }
                }
                *cv = Taylor::from_coeffs(c);
            }
            let stance = Self::stance_of(&phase.stances, pf.body);
            let (sn, cs) = stance.target[2].sin_cos();
            pf.tangential = comp[0];
            pf.normal = comp[1];
            pf.force = [comp[0] * cs - comp[1] * sn, comp[0] * sn + comp[1] * cs];
            let r = sub(pf.pos, pb);
            bal[0] -= pf.force[0];
            bal[1] -= pf.force[1];
            bal[2] -= cross(r, pf.force);
        }
        self.balance.clear();
        self.balance.extend_from_slice(&bal);
    }
}

/// `R_c W_c⁻¹ R_cᵀ` for `β = 1`: a contact frame at `angle` (tangent `t`, normal `n`)
/// whose tangential force weighs `alpha` times a normal one, `t tᵀ / α + n nᵀ`.
pub fn compliance(angle: f64, alpha: f64) -> [[f64; 2]; 2] {
    let (sn, cs) = angle.sin_cos();
    let (t, n) = ([cs, sn], [-sn, cs]);
    [0, 1].map(|r| [0, 1].map(|c| t[r] * t[c] / alpha + n[r] * n[c]))
}

/// `Q x = b` for a symmetric positive definite 3 × 3 `Q`, by elimination without
/// pivoting (safe for SPD), in any scalar.
pub fn solve3<X: Scalar>(mut q: [[X; 3]; 3], mut b: [X; 3]) -> [X; 3] {
    for k in 0..3 {
        let inv = q[k][k].recip();
        for r in k + 1..3 {
            let f = q[r][k] * inv;
            for c in k..3 {
                let v = q[k][c];
                q[r][c] -= f * v;
            }
            let v = b[k];
            b[r] -= f * v;
        }
    }
    let mut x = [X::zero(); 3];
    for k in (0..3).rev() {
        let mut acc = b[k];
        for c in k + 1..3 {
            acc -= q[k][c] * x[c];
        }
        x[k] = acc / q[k][k];
    }
    x
}
