//! Initial guesses for P.

use super::Problem;
use crate::model::posture::solve_posture;
use crate::trajectory::params::ParamKind;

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
        let mut seed: Option<Vec<f64>> = None;
        let mut postures = Vec::new();
        for ph in &self.sc.phases {
            let post = solve_posture(&self.sc, ph, seed.as_deref());
            seed = Some(post.q[3..].to_vec());
            postures.push(post.q);
        }
        // The posture at each boundary: of the phase with more bodies in stance there
        // (consecutive phases differ by one contact, so it holds both phases' stances).
        let n = self.sc.phases.len();
        let boundary: Vec<&Vec<f64>> = (0..=n)
            .map(|k| {
                if k == 0 {
                    &postures[0]
                } else if k == n {
                    &postures[n - 1]
                } else if self.sc.phases[k].stances.len() > self.sc.phases[k - 1].stances.len() {
                    &postures[k]
                } else {
                    &postures[k - 1]
                }
            })
            .collect();
        for (i, kind) in self.map.kinds.iter().enumerate() {
            let (phase, coord, control) = match *kind {
                ParamKind::Joint {
                    phase,
                    joint,
                    control,
                } => (phase, 3 + joint, control),
                ParamKind::Base {
                    phase,
                    coord,
                    control,
                } => (phase, coord, control),
                _ => continue,
            };
            let sp = &self.map.phases[phase].spline;
            // Greville abscissa of the control point, then a quintic smoothstep whose
            // first two derivatives vanish at both ends; the first and last three control
            // points sit exactly on the boundary postures (rest there).
            let xi: f64 = sp.knots[control + 1..=control + sp.degree]
                .iter()
                .sum::<f64>()
                / sp.degree as f64;
            let w = if control < 3 {
                0.0
            } else if control + 3 >= sp.n_control() {
                1.0
            } else {
                xi * xi * xi * (10.0 - 15.0 * xi + 6.0 * xi * xi)
            };
            let (a, b) = (boundary[phase][coord], boundary[phase + 1][coord]);
            p[i] = (a + w * (b - a)).clamp(self.map.lower[i], self.map.upper[i]);
        }
        p
    }
}
