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
    /// Each phase holds the static posture `check` solves for it (seeded by the previous
    /// phase's, so neighbours are alike): every stance met, the joints within bounds.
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
        for (i, k) in self.map.kinds.iter().enumerate() {
            match *k {
                ParamKind::Joint { phase, joint, .. } => {
                    p[i] = postures[phase][3 + joint].clamp(self.map.lower[i], self.map.upper[i]);
                }
                ParamKind::Base { phase, coord, .. } => p[i] = postures[phase][coord],
                _ => {}
            }
        }
        p
    }
}
