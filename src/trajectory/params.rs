//! The parameter vector P: which entry means what, its bounds and the paper's
//! initial guess.

use super::bspline::BSpline;
use crate::model::scenario::{BaseMode, ForceMode, Scenario};

/// What one entry of P is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParamKind {
    /// A control point of joint `joint`'s B-spline on `phase`.
    Joint {
        phase: usize,
        joint: usize,
        control: usize,
    },
    /// The duration `T` of `phase` (s).
    Duration { phase: usize },
    /// `ln β` of a force weight (cases 2-3): of stance slot `slot` (a body in case 2, a
    /// point in case 3) of `phase`; slot 0 is fixed at β = 1 and has no parameter.
    LogWeight { phase: usize, slot: usize },
    /// A control point of base coordinate `coord` (x, y, θ) on `phase` (base = "variables").
    Base {
        phase: usize,
        coord: usize,
        control: usize,
    },
    /// A control point of component `comp` (0 tangential, 1 normal) of the force at
    /// stance point `point` of `phase` (forces = "variables").
    Force {
        phase: usize,
        point: usize,
        comp: usize,
        control: usize,
    },
}

/// Where each phase's parameters start in P.
#[derive(Debug, Clone)]
pub struct PhaseLayout {
    pub spline: BSpline,
    pub joints: usize,
    pub duration: usize,
    pub log_weights: usize,
    pub n_log_weights: usize,
    pub base: Option<usize>,
    pub force_spline: Option<BSpline>,
    pub forces: Option<usize>,
    /// The phase's stance points as (body, point index), bodies in file order.
    pub points: Vec<(usize, usize)>,
}

#[derive(Debug, Clone)]
pub struct ParamMap {
    pub kinds: Vec<ParamKind>,
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
    pub phases: Vec<PhaseLayout>,
    n_joints: usize,
    /// The force-weight case the log weights belong to (1, 2 or 3).
    case: u8,
}

/// Bound on `ln β`: weights within a factor e^6 ≈ 400 of each other.
pub const LOG_WEIGHT_BOUND: f64 = 6.0;

/// The one `ln β` that stands for the points' `ln β`s `w` in a coarser case: a point's
/// force scales with `1/β`, so for points close together (a foot's heel and toe) the
/// slot's force is the points' when `1/β` is their mean; a plain mean of `ln β` would
/// give the lightly weighted point, which carries the force, too little say.
fn slot_log_weight(w: &[f64]) -> f64 {
    let mean_inverse = w.iter().map(|l| (-l).exp()).sum::<f64>() / w.len() as f64;
    -mean_inverse.ln()
}

impl ParamMap {
    pub fn new(sc: &Scenario) -> ParamMap {
        let m = &sc.model;
        let n = m.n_joints();
        let st = &sc.planner;
        let mut kinds = Vec::new();
        let mut lower = Vec::new();
        let mut upper = Vec::new();
        let mut phases = Vec::new();
        let mut push = |k: ParamKind, lo: f64, hi: f64, kinds: &mut Vec<ParamKind>| {
            kinds.push(k);
            lower.push(lo);
            upper.push(hi);
            kinds.len() - 1
        };
        for (p, ph) in sc.phases.iter().enumerate() {
            let spline = BSpline::new(st.degree, ph.intervals, st.continuity.min(st.degree - 1));
            let nc = spline.n_control();
            let joints = kinds.len();
            for (j, joint) in m.joints.iter().enumerate() {
                for c in 0..nc {
                    push(
                        ParamKind::Joint {
                            phase: p,
                            joint: j,
                            control: c,
                        },
                        joint.position[0],
                        joint.position[1],
                        &mut kinds,
                    );
                }
            }
            let duration = push(
                ParamKind::Duration { phase: p },
                ph.duration.min,
                ph.duration.max,
                &mut kinds,
            );
            let points: Vec<(usize, usize)> = ph
                .stances
                .iter()
                .flat_map(|s| (0..m.contacts[s.body].points.len()).map(move |k| (s.body, k)))
                .collect();
            let slots = match st.case {
                1 => 0,
                2 => ph.stances.len(),
                _ => points.len(),
            };
            let n_log_weights = slots.saturating_sub(1);
            let log_weights = kinds.len();
            if st.forces == ForceMode::Computed {
                for slot in 1..slots {
                    push(
                        ParamKind::LogWeight { phase: p, slot },
                        -LOG_WEIGHT_BOUND,
                        LOG_WEIGHT_BOUND,
                        &mut kinds,
                    );
                }
            }
            let base = (st.base == BaseMode::Variables).then(|| {
                let start = kinds.len();
                for coord in 0..3 {
                    for c in 0..nc {
                        push(
                            ParamKind::Base {
                                phase: p,
                                coord,
                                control: c,
                            },
                            -1e3,
                            1e3,
                            &mut kinds,
                        );
                    }
                }
                start
            });
            let force_spline = (st.forces == ForceMode::Variables)
                .then(|| BSpline::new(st.force_degree, ph.intervals, st.force_degree - 1));
            let forces = force_spline.as_ref().map(|fs| {
                let start = kinds.len();
                for point in 0..points.len() {
                    for comp in 0..2 {
                        for c in 0..fs.n_control() {
                            push(
                                ParamKind::Force {
                                    phase: p,
                                    point,
                                    comp,
                                    control: c,
                                },
                                -1e5,
                                1e5,
                                &mut kinds,
                            );
                        }
                    }
                }
                start
            });
            phases.push(PhaseLayout {
                spline,
                joints,
                duration,
                log_weights,
                n_log_weights: if st.forces == ForceMode::Computed {
                    n_log_weights
                } else {
                    0
                },
                base,
                force_spline,
                forces,
                points,
            });
        }
        ParamMap {
            kinds,
            lower,
            upper,
            phases,
            n_joints: n,
            case: st.case,
        }
    }

    pub fn len(&self) -> usize {
        self.kinds.len()
    }

    pub fn is_empty(&self) -> bool {
        self.kinds.is_empty()
    }

    /// Index of joint `j`'s control point `c` on `phase`.
    pub fn joint(&self, phase: usize, j: usize, c: usize) -> usize {
        let l = &self.phases[phase];
        l.joints + j * l.spline.n_control() + c
    }

    pub fn base(&self, phase: usize, coord: usize, c: usize) -> usize {
        let l = &self.phases[phase];
        l.base.expect("base variables") + coord * l.spline.n_control() + c
    }

    pub fn force(&self, phase: usize, point: usize, comp: usize, c: usize) -> usize {
        let l = &self.phases[phase];
        let fs = l.force_spline.as_ref().expect("force variables");
        l.forces.expect("force variables") + (point * 2 + comp) * fs.n_control() + c
    }

    pub fn n_joints(&self) -> usize {
        self.n_joints
    }

    /// The paper's initial guess: all control points zero (clamped into their bounds),
    /// durations at `initial`, equal weights.
    pub fn zero_guess(&self, sc: &Scenario) -> Vec<f64> {
        self.kinds
            .iter()
            .enumerate()
            .map(|(i, k)| match *k {
                ParamKind::Duration { phase } => sc.phases[phase].duration.initial,
                _ => 0.0f64.clamp(self.lower[i], self.upper[i]),
            })
            .collect()
    }

    /// The parameters `x` of `source` (a plan's map) carried to this map: joints,
    /// durations, base and force control points entry for entry, and the force weights
    /// across weight cases. Case 1 → 2 → 3 is exact (equal weights are a body's weights,
    /// a body's weight is each of its points'); the other way the finer weights are
    /// averaged over each coarser slot (`slot_log_weight`; dropped for case 1), a start near
    /// the plan rather than the plan. This is what lets a converged case-3 plan start
    /// case 2 on the same motion. `Err` names the first entry that has no counterpart
    /// (the robot's joints, a phase's stances, spline or variables differ).
    pub fn carry(&self, source: &ParamMap, x: &[f64]) -> Result<Vec<f64>, String> {
        if source.phases.len() != self.phases.len() {
            return Err(format!(
                "has {} phases, this scenario {}",
                source.phases.len(),
                self.phases.len()
            ));
        }
        if source.n_joints != self.n_joints {
            return Err(format!(
                "is of a robot with {} joints, this scenario's has {}",
                source.n_joints, self.n_joints
            ));
        }
        for (p, (a, b)) in self.phases.iter().zip(&source.phases).enumerate() {
            if a.points != b.points {
                return Err(format!("phase {p}'s stances differ from this scenario's"));
            }
            if a.spline.n_control() != b.spline.n_control() {
                return Err(format!(
                    "phase {p} has {} control points per joint, this scenario {} \
                     (same intervals, degree and continuity needed)",
                    b.spline.n_control(),
                    a.spline.n_control()
                ));
            }
        }
        let mut out = Vec::with_capacity(self.len());
        for (i, k) in self.kinds.iter().enumerate() {
            let v = match *k {
                ParamKind::Joint {
                    phase,
                    joint,
                    control,
                } => x[source.joint(phase, joint, control)],
                ParamKind::Duration { phase } => x[source.phases[phase].duration],
                ParamKind::LogWeight { phase, slot } => {
                    let w = source.point_log_weights(phase, x);
                    let of = |s: usize| -> Vec<f64> {
                        self.slot_points(phase, s).map(|q| w[q]).collect()
                    };
                    slot_log_weight(&of(slot)) - slot_log_weight(&of(0))
                }
                ParamKind::Base {
                    phase,
                    coord,
                    control,
                } => match source.phases[phase].base {
                    Some(_) => x[source.base(phase, coord, control)],
                    None => return Err("has no base variables (its `base` setting differs)".into()),
                },
                ParamKind::Force {
                    phase,
                    point,
                    comp,
                    control,
                } => {
                    let n = |l: &PhaseLayout| l.force_spline.as_ref().map(BSpline::n_control);
                    if n(&source.phases[phase]) != n(&self.phases[phase]) {
                        return Err(
                            "has no matching force variables (its `forces` or `force_degree` differ)"
                                .into(),
                        );
                    }
                    x[source.force(phase, point, comp, control)]
                }
            };
            out.push(v.clamp(self.lower[i], self.upper[i]));
        }
        Ok(out)
    }

    /// `ln β` of each stance point of `phase` under `x` (0 where the case has no weight).
    fn point_log_weights(&self, phase: usize, x: &[f64]) -> Vec<f64> {
        let l = &self.phases[phase];
        let mut w = vec![0.0; l.points.len()];
        if l.n_log_weights == 0 {
            return w;
        }
        for slot in 1..=l.n_log_weights {
            for q in self.slot_points(phase, slot) {
                w[q] = x[l.log_weights + slot - 1];
            }
        }
        w
    }

    /// The stance points (indices into the phase's `points`) that weight slot `slot`
    /// of `phase` covers: one point in case 3, a body's points in case 2, all in case 1.
    fn slot_points(&self, phase: usize, slot: usize) -> impl Iterator<Item = usize> + '_ {
        let points = &self.phases[phase].points;
        let bodies: Vec<usize> = {
            let mut b: Vec<usize> = points.iter().map(|&(body, _)| body).collect();
            b.dedup();
            b
        };
        let case = self.case;
        points
            .iter()
            .enumerate()
            .filter_map(move |(q, &(body, _))| {
                let covered = match case {
                    1 => true,
                    2 => bodies.get(slot) == Some(&body),
                    _ => q == slot,
                };
                covered.then_some(q)
            })
    }

    /// What entry `i` means, for messages and logs.
    pub fn describe(&self, sc: &Scenario, i: usize) -> String {
        let m = &sc.model;
        match self.kinds[i] {
            ParamKind::Joint {
                phase,
                joint,
                control,
            } => {
                format!(
                    "phase {phase} joint {} control point {control}",
                    m.joints[joint].name
                )
            }
            ParamKind::Duration { phase } => format!("phase {phase} duration"),
            ParamKind::LogWeight { phase, slot } => format!("phase {phase} ln β of slot {slot}"),
            ParamKind::Base {
                phase,
                coord,
                control,
            } => {
                format!(
                    "phase {phase} base {} control point {control}",
                    ["x", "y", "θ"][coord]
                )
            }
            ParamKind::Force {
                phase,
                point,
                comp,
                control,
            } => {
                let (b, k) = self.phases[phase].points[point];
                format!(
                    "phase {phase} force {} of {} point {k} control point {control}",
                    ["tangential", "normal"][comp],
                    m.contacts[b].name
                )
            }
        }
    }
}
