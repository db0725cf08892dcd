//! Constraint families, each its own type that names its functions and fills their
//! values (as ifopt's ConstraintSet). Continuous families give functions of time on a
//! phase (as Taylor series at an expansion point); the transcription turns them into
//! rows. Linear and boundary families fill rows directly.

use super::motion::{At, Motion};
use crate::model::kinematics::contact_frame;
use crate::model::scenario::{BaseMode, ForceMode, Scenario, Transcription};
use crate::model::twin::{twin_joints, TwinJoints};
use crate::scalar::{Scalar, Taylor};
use crate::trajectory::params::ParamMap;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Family {
    JointPosition,
    JointVelocity,
    Torque,
    Friction,
    Closure,
    Balance,
    Clearance,
    Boundary,
}

impl Family {
    pub fn name(self) -> &'static str {
        match self {
            Family::JointPosition => "joint_position",
            Family::JointVelocity => "joint_velocity",
            Family::Torque => "torque",
            Family::Friction => "friction",
            Family::Closure => "closure",
            Family::Balance => "balance",
            Family::Clearance => "clearance",
            Family::Boundary => "boundary",
        }
    }
}

/// A continuous family: a fixed list of functions per phase.
pub trait Continuous {
    const FAMILY: Family;
    const EQUALITY: bool;
    /// The functions come in pairs `(g, ĝ)` (a two-sided bound: `f − a` and `−f − b`)
    /// whose sum is constant in time, so their Taylor remainders are one and the
    /// transcription gives the pair one epigraph variable and one set of remainder rows.
    /// Two copies made the rows `√2 (ĉ_{K+1} + 2ĉ_{K+2}) − rᵢ ≤ 0` of the two identical,
    /// and with both variables at their floor the QP's active set was dependent: on walk
    /// that was one of the exact dependencies of the QPs Clarabel failed on.
    const MIRRORED: bool = false;
    /// One label per function on `phase`, in the order `functions` fills them.
    fn labels(&self, sc: &Scenario, map: &ParamMap, phase: usize) -> Vec<String>;
    /// A typical magnitude of the functions (their unit), for scaling.
    fn scale(&self, sc: &Scenario) -> f64;
    fn functions<S: Scalar, const N: usize>(
        &self,
        sc: &Scenario,
        at: At,
        m: &Motion<S, N>,
        out: &mut Vec<Taylor<S, N>>,
    );
}

/// `±τ_j − τ_max ≤ 0` (N m).
pub struct TorqueLimits;

impl Continuous for TorqueLimits {
    const FAMILY: Family = Family::Torque;
    const EQUALITY: bool = false;
    const MIRRORED: bool = true;
    fn labels(&self, sc: &Scenario, _: &ParamMap, _: usize) -> Vec<String> {
        sc.model
            .joints
            .iter()
            .flat_map(|j| [format!("{} upper", j.name), format!("{} lower", j.name)])
            .collect()
    }
    fn scale(&self, sc: &Scenario) -> f64 {
        sc.model.joints.iter().map(|j| j.torque).fold(0.0, f64::max)
    }
    fn functions<S: Scalar, const N: usize>(
        &self,
        sc: &Scenario,
        _: At,
        m: &Motion<S, N>,
        out: &mut Vec<Taylor<S, N>>,
    ) {
        for (j, joint) in sc.model.joints.iter().enumerate() {
            out.push(m.tau[j] - joint.torque);
            out.push(-m.tau[j] - joint.torque);
        }
    }
}

/// Coulomb friction at every stance point, `±f_t − μ' f_n ≤ 0` (N), with the planned
/// `μ' = (1 − friction_margin) μ` (README, "friction_margin"). Unilateral contact
/// `−f_n ≤ 0` is their sum over `2μ'` (μ' is positive: μ is validated positive and the
/// margin below 1), exactly for values and
/// Bernstein coefficients, which are linear, and for the remainder estimate, a norm; so
/// it is not a row of its own. It was until session 12, and at a point with no force (a
/// foot unloaded at lift-off) its three rows active on two unknowns made the QP's
/// active set dependent (walk, `examples/qp_active_rank.rs`).
pub struct FrictionCone;

impl Continuous for FrictionCone {
    const FAMILY: Family = Family::Friction;
    const EQUALITY: bool = false;
    fn labels(&self, sc: &Scenario, map: &ParamMap, phase: usize) -> Vec<String> {
        map.phases[phase]
            .points
            .iter()
            .flat_map(|&(b, k)| {
                let n = &sc.model.contacts[b].name;
                [format!("{n}[{k}] cone +"), format!("{n}[{k}] cone -")]
            })
            .collect()
    }
    fn scale(&self, sc: &Scenario) -> f64 {
        sc.model.total_mass() * sc.model.gravity.max(1.0)
    }
    fn functions<S: Scalar, const N: usize>(
        &self,
        sc: &Scenario,
        _: At,
        m: &Motion<S, N>,
        out: &mut Vec<Taylor<S, N>>,
    ) {
        let mu = sc.planned_friction();
        for p in &m.points {
            out.push(p.tangential - p.normal * mu);
            out.push(-p.tangential - p.normal * mu);
        }
    }
}

/// Closed-chain residuals `X^W_i − X^e_i = 0` (m, rad). With the computed base their
/// sum over the stance bodies vanishes identically, so the last body is left out (its
/// rows would be dependent); with the base as variables every body is constrained.
/// A body on the same target as a twin whose pose rows stay (`model::twin`) is held
/// by equal joints instead, `q_a − q_b = 0` (rad): the same set within the joint
/// limits, without the rank the poses lose where the limbs are straight.
pub struct Closure {
    /// Per phase, per constrained stance: the joint pairs that replace its pose rows.
    twins: Vec<Vec<Option<TwinJoints>>>,
}

impl Closure {
    pub fn new(sc: &Scenario) -> Closure {
        let twins = (0..sc.phases.len())
            .map(|k| {
                let stances = &sc.phases[k].stances;
                let bodies = Self::bodies(sc, k);
                let mut out: Vec<Option<TwinJoints>> = Vec::new();
                for (i, s) in stances[..bodies].iter().enumerate() {
                    // The partner's own pose must be held: the computed base's stance
                    // (its residual is minus the others' sum), or an earlier body that
                    // keeps its pose rows.
                    let holds = |p: usize| p >= bodies || (p < i && out[p].is_none());
                    let twin = (0..stances.len())
                        .filter(|&p| p != i && holds(p))
                        .filter(|&p| same_target(s.target, stances[p].target))
                        .find_map(|p| twin_joints(&sc.model, s.body, stances[p].body));
                    out.push(twin);
                }
                out
            })
            .collect();
        Closure { twins }
    }

    fn bodies(sc: &Scenario, phase: usize) -> usize {
        let n = sc.phases[phase].stances.len();
        match sc.planner.base {
            BaseMode::Computed => n - 1,
            BaseMode::Variables => n,
        }
    }

    /// Three residuals per constrained stance of `phase`, in stance order.
    fn residuals<S: Scalar, const N: usize>(
        &self,
        sc: &Scenario,
        phase: usize,
        m: &Motion<S, N>,
        mut push: impl FnMut(Taylor<S, N>),
    ) {
        for (i, twin) in self.twins[phase].iter().enumerate() {
            match twin {
                Some(pairs) => pairs
                    .iter()
                    .for_each(|&(a, b)| push(m.q[3 + a] - m.q[3 + b])),
                None => m.closure[3 * i..3 * i + 3].iter().for_each(|&e| push(e)),
            }
        }
        debug_assert_eq!(self.twins[phase].len(), Self::bodies(sc, phase));
    }
}

fn same_target(a: [f64; 3], b: [f64; 3]) -> bool {
    a.iter().zip(&b).all(|(x, y)| (x - y).abs() <= 1e-9)
}

impl Continuous for Closure {
    const FAMILY: Family = Family::Closure;
    const EQUALITY: bool = true;
    fn labels(&self, sc: &Scenario, _: &ParamMap, phase: usize) -> Vec<String> {
        let name = |b: usize| &sc.model.contacts[b].name;
        let joint = |j: usize| &sc.model.joints[j].name;
        sc.phases[phase].stances[..Self::bodies(sc, phase)]
            .iter()
            .zip(&self.twins[phase])
            .flat_map(|(s, twin)| {
                let n = name(s.body);
                match twin {
                    Some(pairs) => {
                        pairs.map(|(a, b)| format!("{n} as its twin: {} = {}", joint(a), joint(b)))
                    }
                    None => [format!("{n} x"), format!("{n} y"), format!("{n} θ")],
                }
            })
            .collect()
    }
    fn scale(&self, _: &Scenario) -> f64 {
        1.0
    }
    fn functions<S: Scalar, const N: usize>(
        &self,
        sc: &Scenario,
        at: At,
        m: &Motion<S, N>,
        out: &mut Vec<Taylor<S, N>>,
    ) {
        self.residuals(sc, at.phase, m, |e| out.push(e));
    }
}

/// The closure residuals held within a band over the whole interval,
/// `±(X^W_i − X^e_i) − tol ≤ 0` (m, rad), beside the Taylor equalities that zero them at
/// the centre: those leave the spline coefficients beyond their order free, and the band
/// keeps the residual small between the centres without over-determining the interval.
pub struct ClosureBand<'a> {
    pub closure: &'a Closure,
}

impl ClosureBand<'_> {
    /// A band of zero is off, and the grid transcription samples the equalities instead.
    fn on(sc: &Scenario) -> bool {
        sc.planner.closure_tolerance > 0.0 && sc.planner.transcription == Transcription::Taylor
    }
}

impl Continuous for ClosureBand<'_> {
    const FAMILY: Family = Family::Closure;
    const EQUALITY: bool = false;
    const MIRRORED: bool = true;
    fn labels(&self, sc: &Scenario, map: &ParamMap, phase: usize) -> Vec<String> {
        if !Self::on(sc) {
            return Vec::new();
        }
        self.closure
            .labels(sc, map, phase)
            .into_iter()
            .flat_map(|l| [format!("{l} band upper"), format!("{l} band lower")])
            .collect()
    }
    fn scale(&self, _: &Scenario) -> f64 {
        // 1 cm: the remainder estimate's floor is 3e-4 of the scale, 3e-6 m, 6 % of the
        // default band. With the band itself as the unit it fell to
        // 5e-9 m, below what the estimate missed on random motions (8.6e-8 m).
        0.01
    }
    fn functions<S: Scalar, const N: usize>(
        &self,
        sc: &Scenario,
        at: At,
        m: &Motion<S, N>,
        out: &mut Vec<Taylor<S, N>>,
    ) {
        let tol = sc.planner.closure_tolerance;
        if !Self::on(sc) {
            return;
        }
        self.closure.residuals(sc, at.phase, m, |e| {
            out.push(e - tol);
            out.push(-e - tol);
        });
    }
}

/// (E2) as an equality when forces are variables: `D_b − Σ G_c f_c = 0` (N, N m).
pub struct Balance;

impl Continuous for Balance {
    const FAMILY: Family = Family::Balance;
    const EQUALITY: bool = true;
    fn labels(&self, sc: &Scenario, _: &ParamMap, _: usize) -> Vec<String> {
        if sc.planner.forces == ForceMode::Variables {
            vec!["force x".into(), "force y".into(), "moment".into()]
        } else {
            Vec::new()
        }
    }
    fn scale(&self, sc: &Scenario) -> f64 {
        sc.model.total_mass() * sc.model.gravity.max(1.0)
    }
    fn functions<S: Scalar, const N: usize>(
        &self,
        _: &Scenario,
        _: At,
        m: &Motion<S, N>,
        out: &mut Vec<Taylor<S, N>>,
    ) {
        out.extend_from_slice(&m.balance);
    }
}

/// One point that must stay above one surface on one phase.
#[derive(Debug, Clone)]
pub struct ClearancePoint {
    pub link: usize,
    /// In the link frame.
    pub point: [f64; 2],
    /// Required height above the surface (m).
    pub need: f64,
    pub surface: usize,
    /// Intervals of the phase where the point's link touches down on or lifts off this
    /// very surface, so the clearance cannot hold there.
    pub touching: Vec<usize>,
    /// Whether the point is a contact point (it must then still not sink into the
    /// surface while touching) or a point of the link's drawing shape (then exempt:
    /// the replay collides such a link through its contact box only).
    pub contact: bool,
    pub label: String,
}

/// How far (m) a touching-down or lifting-off contact point may dip below the surface.
/// Not zero: at the interval's end the point is on the surface and the remainder
/// estimate, at least `3ε` (3e-5 m), would make zero infeasible. Before this row
/// existed, walk's plans landed toe-first 27 mm through the ground, and the replay's
/// swing foot struck it 0.2 s early, turning the leg by 1.4 rad within a window.
pub const TOUCH_ALLOWANCE: f64 = 1e-3;

impl ClearancePoint {
    /// The height the point needs on `interval` of its phase; `None` when no row binds.
    pub fn need_on(&self, interval: usize) -> Option<f64> {
        match (self.touching.contains(&interval), self.contact) {
            (false, _) => Some(self.need),
            (true, true) => Some(-TOUCH_ALLOWANCE),
            (true, false) => None,
        }
    }
}

/// Bodies not in stance, and every link shape not carrying a stance body, above every
/// The link nearest the base on which point `p` of link `link` (in its frame) is fixed,
/// and the point in that link's frame: a point at a link's joint is its parent's point
/// at the joint's origin.
fn fixed_point(m: &crate::model::Model, mut link: usize, mut p: [f64; 2]) -> (usize, [f64; 2]) {
    while p[0].abs() < 1e-12 && p[1].abs() < 1e-12 {
        let Some(j) = m.links[link].joint else {
            break;
        };
        link = m.joints[j].parent;
        p = m.joints[j].origin;
    }
    (link, p)
}

/// surface: `need − height ≤ 0` (m) while the point is over the surface.
pub struct Clearance {
    pub per_phase: Vec<Vec<ClearancePoint>>,
}

impl Clearance {
    pub fn new(sc: &Scenario) -> Clearance {
        let m = &sc.model;
        let n = sc.phases.len();
        let mut per_phase = Vec::with_capacity(n);
        for (k, ph) in sc.phases.iter().enumerate() {
            let stance_links: Vec<usize> =
                ph.stances.iter().map(|s| m.contacts[s.body].link).collect();
            // (link, surface, interval) triples touching on this phase: lift-off and touch-down.
            let mut exempt: Vec<(usize, usize, usize)> = Vec::new();
            for (b, c) in m.contacts.iter().enumerate() {
                if ph.stance_of(b).is_some() {
                    continue;
                }
                if k > 0 {
                    if let Some(s) = sc.phases[k - 1].stance_of(b) {
                        exempt.push((c.link, s.surface, 0));
                    }
                }
                if k + 1 < n {
                    if let Some(s) = sc.phases[k + 1].stance_of(b) {
                        exempt.push((c.link, s.surface, ph.intervals - 1));
                    }
                }
            }
            let exempt_for = |link: usize, surface: usize| -> Vec<usize> {
                exempt
                    .iter()
                    .filter(|e| e.0 == link && e.1 == surface)
                    .map(|e| e.2)
                    .collect()
            };
            let mut pts = Vec::new();
            for (b, c) in m.contacts.iter().enumerate() {
                if ph.stance_of(b).is_some() {
                    continue;
                }
                let (s, co) = c.frame[2].sin_cos();
                for (pi, &x) in c.points.iter().enumerate() {
                    for (si, surf) in sc.surfaces.iter().enumerate() {
                        pts.push(ClearancePoint {
                            link: c.link,
                            point: [c.frame[0] + co * x, c.frame[1] + s * x],
                            need: sc.planner.clearance,
                            surface: si,
                            touching: exempt_for(c.link, si),
                            contact: true,
                            label: format!("{}[{pi}] over {}", c.name, surf.name),
                        });
                    }
                }
            }
            for (i, l) in m.links.iter().enumerate() {
                if stance_links.contains(&i) {
                    continue;
                }
                if let Some(shape) = &l.shape {
                    let (support, radius) = shape.support_points();
                    for (pi, p) in support.into_iter().enumerate() {
                        for (si, surf) in sc.surfaces.iter().enumerate() {
                            // One world point can be several shapes' (both thighs'
                            // capsules start at the hip, a shank's where its thigh's
                            // ends) or a contact point (a foot box's corner): only the
                            // largest need is a row. The others would repeat its
                            // remainder rows, dependent where their variables sit at the
                            // floor. A contact point stays (it also holds on touching
                            // intervals, where shapes are exempt).
                            let here = fixed_point(m, i, p);
                            let same = |q: &ClearancePoint| {
                                let (l, x) = fixed_point(m, q.link, q.point);
                                q.surface == si
                                    && l == here.0
                                    && (x[0] - here.1[0]).hypot(x[1] - here.1[1]) < 1e-12
                            };
                            if pts.iter().any(|q| same(q) && q.need >= radius) {
                                continue;
                            }
                            pts.retain(|q| q.contact || !same(q));
                            pts.push(ClearancePoint {
                                link: i,
                                point: p,
                                need: radius,
                                surface: si,
                                touching: exempt_for(i, si),
                                contact: false,
                                label: format!("{} shape point {pi} over {}", l.name, surf.name),
                            });
                        }
                    }
                }
            }
            per_phase.push(pts);
        }
        Clearance { per_phase }
    }
}

impl Continuous for Clearance {
    const FAMILY: Family = Family::Clearance;
    const EQUALITY: bool = false;
    fn labels(&self, _: &Scenario, _: &ParamMap, phase: usize) -> Vec<String> {
        self.per_phase[phase]
            .iter()
            .map(|c| c.label.clone())
            .collect()
    }
    fn scale(&self, _: &Scenario) -> f64 {
        0.1
    }
    fn functions<S: Scalar, const N: usize>(
        &self,
        sc: &Scenario,
        at: At,
        m: &Motion<S, N>,
        out: &mut Vec<Taylor<S, N>>,
    ) {
        for c in &self.per_phase[at.phase] {
            let surf = &sc.surfaces[c.surface];
            let w = m.ws.links[c.link].transform(c.point);
            let value = [w[0].re(), w[1].re()];
            // How far the point may travel over the span the series must describe: the
            // activity decision has to hold on all of it, not just at its centre.
            let mut spread = 0.0;
            let mut hk = at.half;
            for k in 1..N {
                spread += (w[0].c[k].re().abs() + w[1].c[k].re().abs()) * hk;
                hk *= at.half;
            }
            let need = match c.need_on(at.interval) {
                Some(need) if surf.concerns(value, spread) => need,
                // Not concerned here: a constant, comfortably satisfied row.
                _ => {
                    out.push(Taylor::cst(-1.0));
                    continue;
                }
            };
            let n = surf.normal();
            let h = w[0] * n[0] + w[1] * n[1] - (surf.from[0] * n[0] + surf.from[1] * n[1]);
            out.push(-h + need);
        }
    }
}

/// The frame of `body` as series (pose, velocity, acceleration at the expansion point).
pub fn frame_derivatives<S: Scalar, const N: usize>(
    sc: &Scenario,
    m: &Motion<S, N>,
    body: usize,
) -> [[S; 3]; 3] {
    let f = contact_frame(&sc.model, &m.ws, body);
    let inv_t = m.duration.recip();
    let mut out = [[S::zero(); 3]; 3];
    for a in 0..3 {
        out[0][a] = f[a].c[0];
        out[1][a] = f[a].c[1] * inv_t;
        out[2][a] = f[a].c[2] * inv_t * inv_t * 2.0;
    }
    out
}
