//! Static reachability of a phase: a posture (joint angles, base computed as in
//! METHOD.md §4) that meets every stance of the phase within the joint bounds and
//! keeps the other bodies above the surfaces. `check` solves one per phase.

use super::dynamics::center_of_mass;
use super::kinematics::contact_frame;
use super::robot::Model;
use super::scenario::{Phase, Scenario};
use super::stance_base::stance_configuration;
use super::workspace::Workspace;
use crate::scalar::{Dual, Scalar};
use nalgebra::{DMatrix, DVector};

/// Closure residual (m, rad) below which a posture counts as solved.
pub const POSTURE_TOLERANCE: f64 = 1e-9;

#[derive(Debug, Clone)]
pub struct Posture {
    /// Generalised coordinates `q̄` (base computed from the stances).
    pub q: Vec<f64>,
    /// Largest closure residual (m or rad).
    pub residual: f64,
    /// Largest clearance violation (m): how far a body dips below its required height.
    pub clearance_violation: f64,
}

impl Posture {
    pub fn ok(&self) -> bool {
        self.residual <= POSTURE_TOLERANCE && self.clearance_violation <= POSTURE_TOLERANCE
    }
}

/// The points that must stay above the surfaces in `phase`: `(link, point in link
/// frame, required height)`.
fn clearance_points(sc: &Scenario, phase: &Phase) -> Vec<(usize, [f64; 2], f64)> {
    let m = &sc.model;
    let stance_links: Vec<usize> = phase
        .stances
        .iter()
        .map(|s| m.contacts[s.body].link)
        .collect();
    let mut pts = Vec::new();
    for (b, c) in m.contacts.iter().enumerate() {
        if phase.stance_of(b).is_some() {
            continue;
        }
        let (s, co) = c.frame[2].sin_cos();
        for &x in &c.points {
            pts.push((
                c.link,
                [c.frame[0] + co * x, c.frame[1] + s * x],
                sc.planner.clearance,
            ));
        }
    }
    for (i, l) in m.links.iter().enumerate() {
        if stance_links.contains(&i) {
            continue;
        }
        if let Some(shape) = &l.shape {
            let (support, radius) = shape.support_points();
            for p in support {
                pts.push((i, p, radius));
            }
        }
    }
    pts
}

/// Soft wishes a posture should meet after its stances and clearances: bodies not in
/// stance at given poses, and the centre of mass over a given horizontal position. They
/// shape the postures an initial guess is built from.
#[derive(Debug, Clone, Default)]
pub struct Goals {
    /// `(contact body, world pose of its frame)`.
    pub bodies: Vec<(usize, [f64; 3])>,
    /// World x of the centre of mass.
    pub com_x: Option<f64>,
    /// Base angle (rad, unwrapped as the computed base gives it).
    pub base_angle: Option<f64>,
}

struct Residuals<'a> {
    sc: &'a Scenario,
    phase: &'a Phase,
    points: Vec<(usize, [f64; 2], f64)>,
    goals: Goals,
}

impl Residuals<'_> {
    /// Hard rows: closure, then clearance.
    fn n_hard(&self) -> usize {
        3 * self.phase.stances.len() + self.points.len() * self.sc.surfaces.len()
    }

    /// Hard rows, then the soft rows: goals, and last the base angle (a posture
    /// preference, weighted only while pulling toward a natural posture).
    fn len(&self) -> usize {
        self.n_hard()
            + 3 * self.goals.bodies.len()
            + usize::from(self.goals.com_x.is_some())
            + usize::from(self.goals.base_angle.is_some())
            + 1
    }

    /// Closure residuals, then one clearance row per (point, surface): the depth below
    /// the required height (negative) or zero; then the goals.
    fn eval<S: Scalar>(&self, ws: &mut Workspace<S>, qj: &[S], q: &mut [S], out: &mut [S]) {
        let m = &self.sc.model;
        let nc = 3 * self.phase.stances.len();
        stance_configuration(m, ws, qj, &self.phase.stances, q, &mut out[..nc]);
        let mut k = nc;
        for &(link, p, need) in &self.points {
            let w = ws.links[link].transform(p);
            for surf in &self.sc.surfaces {
                let wf = [w[0].re(), w[1].re()];
                out[k] = match surf.concerns(wf, 0.0).then(|| surf.height(wf)) {
                    Some(h) if h < need => {
                        let n = surf.normal();
                        w[0] * n[0] + w[1] * n[1]
                            - (surf.from[0] * n[0] + surf.from[1] * n[1])
                            - need
                    }
                    _ => S::zero(),
                };
                k += 1;
            }
        }
        for &(body, target) in &self.goals.bodies {
            let f = contact_frame(m, ws, body);
            for a in 0..3 {
                out[k] = f[a] - target[a];
                k += 1;
            }
        }
        if let Some(x) = self.goals.com_x {
            out[k] = center_of_mass(m, ws)[0] - x;
            k += 1;
        }
        if let Some(a) = self.goals.base_angle {
            out[k] = q[2] - S::cst(a);
            k += 1;
        }
        out[k] = q[2];
    }
}

/// A small deterministic generator for restarts (reproducible `check` output).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Solves a posture for `phase`, starting from `seed` (joint angles) when given.
pub fn solve_posture(sc: &Scenario, phase: &Phase, seed: Option<&[f64]>) -> Posture {
    let m = &sc.model;
    let n = m.n_joints();
    let res = Residuals {
        sc,
        phase,
        points: clearance_points(sc, phase),
        goals: Goals::default(),
    };
    let (lo, hi) = joint_bounds(m);
    let nominal: Vec<f64> = (0..n)
        .map(|j| {
            let margin = 0.1 * (hi[j] - lo[j]);
            0.0f64.clamp(lo[j] + margin, hi[j] - margin)
        })
        .collect();
    let mut starts: Vec<Vec<f64>> = Vec::new();
    if let Some(s) = seed {
        starts.push(s.to_vec());
    }
    starts.push(nominal.clone());
    let mut rng = Lcg(0x5eed_1234_abcd_0001);
    for _ in 0..60 {
        starts.push(
            (0..n)
                .map(|j| lo[j] + (hi[j] - lo[j]) * rng.next())
                .collect(),
        );
    }
    let mut solver = Lm::new(m, &res, lo, hi);
    let mut best: Option<Posture> = None;
    for start in starts {
        // First pull toward a natural posture, then let the stances alone decide.
        let q1 = solver.run(&start, Some(&nominal), 1e-2, 60);
        let q2 = solver.run(&q1, None, 0.0, 200);
        let p = solver.posture(&q2);
        let better = best.as_ref().is_none_or(|b| {
            (p.residual + p.clearance_violation) < (b.residual + b.clearance_violation)
        });
        if better {
            best = Some(p);
        }
        if best.as_ref().is_some_and(|b| b.ok()) {
            break;
        }
    }
    best.expect("at least one start")
}

/// A posture for `phase` near `seed` (joint angles) that meets `goals` as far as its
/// stances and clearances allow: first the goals and a pull toward the seed, then the
/// stances and clearances alone from there.
pub fn shape_posture(sc: &Scenario, phase: &Phase, seed: &[f64], goals: Goals) -> Posture {
    let m = &sc.model;
    let res = Residuals {
        sc,
        phase,
        points: clearance_points(sc, phase),
        goals,
    };
    let (lo, hi) = joint_bounds(m);
    let mut solver = Lm::new(m, &res, lo, hi);
    solver.goal_weight = 1.0;
    let q1 = solver.run(seed, Some(seed), 1e-2, 100);
    solver.goal_weight = 0.0;
    let q2 = solver.run(&q1, None, 0.0, 200);
    solver.posture(&q2)
}

/// Lower and upper joint position limits.
fn joint_bounds(m: &Model) -> (Vec<f64>, Vec<f64>) {
    m.joints
        .iter()
        .map(|j| (j.position[0], j.position[1]))
        .unzip()
}

struct Lm<'a, 'b> {
    res: &'a Residuals<'b>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    ws: Workspace<f64>,
    wsd: Workspace<Dual<1>>,
    q: Vec<f64>,
    qd: Vec<Dual<1>>,
    r: Vec<f64>,
    rd: Vec<Dual<1>>,
    /// Weight of the goal rows (0: stances and clearances alone).
    goal_weight: f64,
}

impl<'a, 'b> Lm<'a, 'b> {
    fn new(m: &'a Model, res: &'a Residuals<'b>, lo: Vec<f64>, hi: Vec<f64>) -> Self {
        Lm {
            res,
            lo,
            hi,
            ws: Workspace::new(m),
            wsd: Workspace::new(m),
            q: vec![0.0; m.dof()],
            qd: vec![Dual::cst(0.0); m.dof()],
            r: vec![0.0; res.len()],
            rd: vec![Dual::cst(0.0); res.len()],
            goal_weight: 0.0,
        }
    }

    fn residual(&mut self, qj: &[f64]) -> Vec<f64> {
        self.res.eval(&mut self.ws, qj, &mut self.q, &mut self.r);
        self.r.clone()
    }

    /// Residuals and their Jacobian, one dual pass per joint.
    fn jacobian(&mut self, qj: &[f64]) -> (DVector<f64>, DMatrix<f64>) {
        let n = qj.len();
        let rows = self.res.len();
        let mut jac = DMatrix::zeros(rows, n);
        let mut x: Vec<Dual<1>> = qj.iter().map(|&v| Dual::cst(v)).collect();
        for j in 0..n {
            x[j] = Dual::var(qj[j], 0);
            self.res.eval(&mut self.wsd, &x, &mut self.qd, &mut self.rd);
            for i in 0..rows {
                jac[(i, j)] = self.rd[i].eps[0];
            }
            x[j] = Dual::cst(qj[j]);
        }
        let r = DVector::from_iterator(rows, self.rd.iter().map(|d| d.re));
        (r, jac)
    }

    fn clamp(&self, q: &mut [f64]) {
        for (j, v) in q.iter_mut().enumerate() {
            *v = v.clamp(self.lo[j], self.hi[j]);
        }
    }

    /// Projected Levenberg-Marquardt on `|r|² + w² |q − q_nom|²`.
    fn run(&mut self, start: &[f64], nominal: Option<&[f64]>, w: f64, iters: usize) -> Vec<f64> {
        let n = start.len();
        let mut q = start.to_vec();
        self.clamp(&mut q);
        let (hard, last) = (self.res.n_hard(), self.res.len() - 1);
        let goal = self.goal_weight;
        let cost = |r: &[f64], q: &[f64]| {
            let mut c: f64 = r[..hard].iter().map(|x| x * x).sum();
            c += goal * goal * r[hard..last].iter().map(|x| x * x).sum::<f64>();
            if let Some(nom) = nominal {
                c += w
                    * w
                    * q.iter()
                        .zip(nom)
                        .map(|(a, b)| (a - b) * (a - b))
                        .sum::<f64>();
                c += w * w * r[last] * r[last];
            }
            c
        };
        let mut mu = 1e-3;
        let mut cur = cost(&self.residual(&q), &q);
        for _ in 0..iters {
            let (mut r, mut jac) = self.jacobian(&q);
            // The preference row counts only while pulling toward the natural posture.
            let pref = if nominal.is_some() { w } else { 0.0 };
            r[last] *= pref;
            jac.row_mut(last).scale_mut(pref);
            for k in hard..last {
                r[k] *= goal;
                jac.row_mut(k).scale_mut(goal);
            }
            if nominal.is_none() && r.amax() < 1e-13 {
                break;
            }
            let mut h = jac.transpose() * &jac;
            let mut g = jac.transpose() * &r;
            if let Some(nom) = nominal {
                for j in 0..n {
                    h[(j, j)] += w * w;
                    g[j] += w * w * (q[j] - nom[j]);
                }
            }
            let mut accepted = false;
            while mu < 1e12 {
                let mut a = h.clone();
                for j in 0..n {
                    a[(j, j)] += mu * (1.0 + h[(j, j)]);
                }
                let Some(step) = a.cholesky().map(|c| c.solve(&(-&g))) else {
                    mu *= 10.0;
                    continue;
                };
                let mut qn: Vec<f64> = q.iter().zip(step.iter()).map(|(a, b)| a + b).collect();
                self.clamp(&mut qn);
                let c = cost(&self.residual(&qn), &qn);
                if c < cur {
                    let gain = (cur - c) / cur.max(1e-300);
                    q = qn;
                    cur = c;
                    mu = (mu / 3.0).max(1e-12);
                    accepted = gain > 1e-14;
                    break;
                }
                mu *= 4.0;
            }
            if !accepted {
                break;
            }
        }
        q
    }

    fn posture(&mut self, qj: &[f64]) -> Posture {
        let r = self.residual(qj);
        let nc = 3 * self.res.phase.stances.len();
        let residual = r[..nc].iter().fold(0.0f64, |a, x| a.max(x.abs()));
        let hard = self.res.n_hard();
        let clearance_violation = r[nc..hard].iter().fold(0.0f64, |a, x| a.max(-x));
        Posture {
            q: self.q.clone(),
            residual,
            clearance_violation,
        }
    }
}
