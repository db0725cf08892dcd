//! Initial guesses for P.

use super::Problem;
use crate::model::dynamics::center_of_mass;
use crate::model::kinematics::{contact_frame, forward_kinematics};
use crate::model::posture::{shape_posture, solve_posture, Goals};
use crate::model::scenario::{BaseMode, Stance};
use crate::model::{Model, Scenario, Workspace};

/// How to start the solver.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize, clap::ValueEnum,
)]
#[serde(rename_all = "lowercase")]
pub enum Init {
    /// The paper's: every control point zero, durations at `initial`.
    Zero,
    /// Stop-and-go through static postures: at every phase boundary the robot rests in
    /// the posture `check` solves for the larger of the two stance sets there (so the
    /// arriving or leaving body is on its target), and within a phase the joints blend
    /// smoothly from one boundary posture to the next. Every boundary condition then
    /// holds exactly, and closure holds wherever a phase's stances are the boundaries'.
    Posture,
}

impl Problem {
    pub fn initial_guess(&self, init: Init) -> Vec<f64> {
        let mut p = self.map.zero_guess(&self.sc);
        if init == Init::Zero {
            return p;
        }
        let sc = &self.sc;
        let mut seed: Option<Vec<f64>> = None;
        let mut postures = Vec::new();
        for ph in &sc.phases {
            let post = solve_posture(sc, ph, seed.as_deref());
            seed = Some(post.q[3..].to_vec());
            postures.push(post.q);
        }
        let boundary = self.boundary_postures(&postures);
        let n = sc.phases.len();
        let nj = sc.model.n_joints();
        let mut ws = Workspace::<f64>::new(&sc.model);
        let frames = |ws: &mut Workspace<f64>, q: &[f64]| -> Vec<[f64; 3]> {
            forward_kinematics(&sc.model, ws, q);
            (0..sc.model.contacts.len())
                .map(|b| contact_frame(&sc.model, ws, b))
                .collect()
        };
        for k in 0..n {
            let sp = &self.map.phases[k].spline;
            let ph = &sc.phases[k];
            let (qa, qb) = (&boundary[k], &boundary[k + 1]);
            let (fa, fb) = (frames(&mut ws, qa), frames(&mut ws, qb));
            let (ca, cb) = (com_x(&sc.model, &mut ws, qa), com_x(&sc.model, &mut ws, qb));
            for c in 0..sp.n_control() {
                // Greville abscissa of the control point, then a quintic smoothstep whose
                // first two derivatives vanish at both ends; the first and last three
                // control points sit exactly on the boundary postures (rest there).
                let xi: f64 =
                    sp.knots[c + 1..=c + sp.degree].iter().sum::<f64>() / sp.degree as f64;
                let w = if c < 3 {
                    0.0
                } else if c + 3 >= sp.n_control() {
                    1.0
                } else {
                    xi * xi * xi * (10.0 - 15.0 * xi + 6.0 * xi * xi)
                };
                let blend: Vec<f64> = (0..nj)
                    .map(|j| qa[3 + j] + w * (qb[3 + j] - qa[3 + j]))
                    .collect();
                let still = qa.iter().zip(qb.iter()).all(|(a, b)| (a - b).abs() < 1e-12);
                let q = if w == 0.0 || still {
                    // A phase that starts and ends in one posture stays in it: exact
                    // statics, not a re-solve per control point.
                    qa.clone()
                } else if w == 1.0 {
                    qb.clone()
                } else {
                    // Between the boundary postures: stances held, the centre of mass
                    // moving across, and the other bodies lifted off the surfaces they
                    // leave or reach.
                    let mut goals = Goals {
                        bodies: Vec::new(),
                        com_x: Some(ca + w * (cb - ca)),
                        base_angle: None,
                    };
                    for b in 0..sc.model.contacts.len() {
                        if ph.stance_of(b).is_some() {
                            continue;
                        }
                        let (a, e) = (fa[b], fb[b]);
                        let mut g = [0.0; 3];
                        for i in 0..3 {
                            g[i] = a[i] + w * (e[i] - a[i]);
                        }
                        let touching = [k.checked_sub(1), Some(k + 1)]
                            .into_iter()
                            .flatten()
                            .filter_map(|o| sc.phases.get(o)?.stance_of(b))
                            .next();
                        if let Some(s) = touching {
                            let dist = ((e[0] - a[0]).powi(2) + (e[1] - a[1]).powi(2)).sqrt();
                            let lift = (0.25 * dist + sc.planner.clearance) * 4.0 * w * (1.0 - w);
                            let nrm = sc.surfaces[s.surface].normal();
                            g[0] += lift * nrm[0];
                            g[1] += lift * nrm[1];
                        }
                        goals.bodies.push((b, g));
                    }
                    shape_posture(sc, ph, &blend, goals).q
                };
                let mut set =
                    |i: usize, v: f64| p[i] = v.clamp(self.map.lower[i], self.map.upper[i]);
                for j in 0..nj {
                    set(self.map.joint(k, j, c), q[3 + j]);
                }
                if sc.planner.base == BaseMode::Variables {
                    for (coord, &v) in q[..3].iter().enumerate() {
                        set(self.map.base(k, coord, c), v);
                    }
                }
            }
        }
        p
    }

    /// The posture at every phase boundary: it holds the stances of the phase with more
    /// bodies there (consecutive phases differ by one contact, so it holds both phases'
    /// stances), and keeps the centre of mass over the supports of the phase with fewer
    /// when that is a single body, so the robot can rest on it.
    fn boundary_postures(&self, postures: &[Vec<f64>]) -> Vec<Vec<f64>> {
        let sc = &self.sc;
        let n = sc.phases.len();
        (0..=n)
            .map(|k| {
                let (larger, smaller) = if k == 0 {
                    (0, 0)
                } else if k == n {
                    (n - 1, n - 1)
                } else if sc.phases[k].stances.len() > sc.phases[k - 1].stances.len() {
                    (k, k - 1)
                } else {
                    (k - 1, k)
                };
                let over = &sc.phases[smaller].stances;
                if k == 0 || k == n {
                    // The motion starts and ends in the posture `check` solves.
                    return postures[larger].clone();
                }
                let com = if over.len() == 1 {
                    // Over the single support, but a quarter of the way in from its edge
                    // facing the other bodies: the weighted pseudo-inverse still loads
                    // them there, and it cannot put the whole weight over the middle of
                    // one body while another is in stance.
                    let others: Vec<f64> = sc.phases[larger]
                        .stances
                        .iter()
                        .filter(|s| s.body != over[0].body)
                        .map(|s| {
                            let (a, b) = support_x(sc, s);
                            0.5 * (a + b)
                        })
                        .collect();
                    let toward = others.iter().sum::<f64>() / others.len().max(1) as f64;
                    let (a, b) = support_x(sc, &over[0]);
                    Some(if (toward - a).abs() < (toward - b).abs() {
                        a + 0.25 * (b - a)
                    } else {
                        b + 0.25 * (a - b)
                    })
                } else {
                    None
                };
                let ph = &sc.phases[larger];
                let post = shape_posture(
                    sc,
                    ph,
                    &postures[larger][3..],
                    Goals {
                        bodies: Vec::new(),
                        com_x: com,
                        base_angle: None,
                    },
                );
                if post.ok() {
                    post.q
                } else {
                    postures[larger].clone()
                }
            })
            .collect()
    }
}

/// World x of the extreme contact points of a stance body (smallest, largest).
fn support_x(sc: &Scenario, s: &Stance) -> (f64, f64) {
    let c = &sc.model.contacts[s.body];
    let xs = c.points.iter().map(|p| s.target[0] + s.target[2].cos() * p);
    (
        xs.clone().fold(f64::MAX, f64::min),
        xs.fold(f64::MIN, f64::max),
    )
}

fn com_x(m: &Model, ws: &mut Workspace<f64>, q: &[f64]) -> f64 {
    forward_kinematics(m, ws, q);
    center_of_mass(m, ws)[0]
}
