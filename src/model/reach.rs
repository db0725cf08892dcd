//! Which base angles a phase's postures can take, and whether a swing on one stance
//! can join its neighbours' postures at all.
//!
//! On a single stance body the base angle is set by the joints of the chain to that
//! body, and it is continuous in time. A motion from a posture of the phase before to
//! one of the phase after therefore passes every base angle between the two, one way
//! round or the other. An angle at which no posture keeps the robot off the surfaces,
//! even with the neighbours' touching bodies allowed onto them, bars that way round
//! whatever the dynamics. `check` and `plan` warn of a swing barred both ways round.

use super::posture::{shape_posture, Goals, POSTURE_TOLERANCE};
use super::scenario::{Phase, Scenario};
use std::f64::consts::TAU;

/// Spacing (rad) of the base angles scanned between two postures.
pub const ANGLE_STEP: f64 = 0.05;
/// Random starts tried at an angle before it counts as having no posture.
pub const STARTS: usize = 200;
/// How close (rad) a posture's base must come to the angle asked for.
const ANGLE_TOLERANCE: f64 = 1e-3;

/// A deterministic generator, so `check` reports the same angles every run.
pub struct Starts(u64);

impl Starts {
    pub fn new(seed: u64) -> Self {
        Starts(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }

    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Joint angles uniform within the robot's bounds.
    fn joints(&mut self, sc: &Scenario) -> Vec<f64> {
        sc.model
            .joints
            .iter()
            .map(|j| j.position[0] + (j.position[1] - j.position[0]) * self.uniform())
            .collect()
    }
}

/// A posture (`q̄`) of `phase` with its base at `angle`, its stances met, its joints in
/// bounds and every other link clear of the surfaces but for `slack` (m): tried from
/// each of `seeds` (joint angles), then from `starts` random joint vectors.
pub fn posture_at_angle(
    sc: &Scenario,
    phase: &Phase,
    angle: f64,
    slack: f64,
    seeds: &[&[f64]],
    starts: usize,
    rng: &mut Starts,
) -> Option<Vec<f64>> {
    let attempt = |seed: &[f64]| {
        let goals = Goals {
            base_angle: Some(angle),
            ..Goals::default()
        };
        let p = shape_posture(sc, phase, seed, goals);
        let clear = p.clearance_violation <= slack.max(POSTURE_TOLERANCE);
        let held = p.residual <= POSTURE_TOLERANCE && (p.q[2] - angle).abs() < ANGLE_TOLERANCE;
        (clear && held).then_some(p.q)
    };
    seeds
        .iter()
        .find_map(|s| attempt(s))
        .or_else(|| (0..starts).find_map(|_| attempt(&rng.joints(sc))))
}

/// The first run of base angles strictly between `from`'s and `to`, in the order a
/// motion passes them, at which `phase` has no posture even with every link allowed
/// `slack` (m) onto the surfaces: its first and last angle. The scan stops there, as one
/// barred angle bars the way.
pub fn first_barred_band(
    sc: &Scenario,
    phase: &Phase,
    from: &[f64],
    to: f64,
    slack: f64,
) -> Option<(f64, f64)> {
    let n = ((to - from[2]).abs() / ANGLE_STEP).ceil().max(1.0) as usize;
    let mut rng = Starts::new(n as u64);
    let mut last = from[3..].to_vec();
    let mut band: Option<(f64, f64)> = None;
    for i in 1..n {
        let angle = from[2] + (to - from[2]) * i as f64 / n as f64;
        match posture_at_angle(sc, phase, angle, slack, &[&last], STARTS, &mut rng) {
            Some(_) if band.is_some() => break,
            Some(p) => last = p[3..].to_vec(),
            None => band = Some((band.map_or(angle, |b| b.0), angle)),
        }
    }
    band
}

/// One way round a swing: the base angles of the two postures, and the first and last
/// angle between them (in the direction of travel) that no posture takes.
#[derive(Debug, Clone, PartialEq)]
pub struct BarredWay {
    pub from: f64,
    pub to: f64,
    pub band: (f64, f64),
}

/// For phase `k` on a single stance body that both neighbouring phases hold, with
/// `before` a posture of phase `k − 1` and `after` one of phase `k + 1`: the barred
/// angles each way round, when both ways are barred. The test allows every link the
/// planner's clearance onto the surfaces, so a body the neighbours put on them does not
/// bar an angle, and no neighbouring posture can take a barred angle either.
pub fn barred_swing(
    sc: &Scenario,
    k: usize,
    before: &[f64],
    after: &[f64],
) -> Option<[BarredWay; 2]> {
    let phase = &sc.phases[k];
    let (prev, next) = (sc.phases.get(k.checked_sub(1)?)?, sc.phases.get(k + 1)?);
    let [stance] = phase.stances.as_slice() else {
        return None;
    };
    let holds = |p: &Phase| p.stance_of(stance.body) == Some(stance);
    if !holds(prev) || !holds(next) {
        return None;
    }
    let turn = after[2] - before[2];
    // The same final orientation reached turning the other way.
    let other = after[2] - turn.signum() * TAU;
    let slack = sc.planner.clearance;
    // The direct way first: it is open on most swings, and then the other, long way
    // round (mostly barred angles, each costing every random start) is not scanned.
    let way = |to: f64| {
        first_barred_band(sc, phase, before, to, slack).map(|band| BarredWay {
            from: before[2],
            to,
            band,
        })
    };
    let direct = way(after[2])?;
    Some([direct, way(other)?])
}

/// Per phase of `sc`, with `postures` one per phase (as `check` solves them): the
/// swing's barred angles both ways round, where there are such.
pub fn barred_swings(
    sc: &Scenario,
    postures: &[super::posture::Posture],
) -> Vec<Option<[BarredWay; 2]>> {
    let n = sc.phases.len();
    (0..n)
        .map(|k| {
            if k == 0 || k + 1 == n || !postures[k - 1].ok() || !postures[k + 1].ok() {
                return None;
            }
            barred_swing(sc, k, &postures[k - 1].q, &postures[k + 1].q)
        })
        .collect()
}

/// The one-line warning for phase `k`'s barred swing.
pub fn barred_message(sc: &Scenario, k: usize, [direct, other]: &[BarredWay; 2]) -> String {
    let span = |(a, b): (f64, f64)| {
        if (a - b).abs() < 1e-9 {
            format!("{a:.2} rad")
        } else {
            format!("{a:.2} to {b:.2} rad")
        }
    };
    let body = &sc.model.contacts[sc.phases[k].stances[0].body].name;
    format!(
        "{}: phases[{k}].stances: on {body} alone no posture clears the surfaces at base \
         angles {}, which a motion from phase {}'s posture ({:.2} rad) to phase {}'s ({:.2} \
         rad) must pass, nor the other way round at {} (none of {STARTS} starts at each): no \
         motion joins these postures, so no plan through them exists",
        sc.file.display(),
        span(direct.band),
        k - 1,
        direct.from,
        k + 1,
        direct.to,
        span(other.band),
    )
}

/// Prints `check`'s warning for every barred swing of `sc` on stderr, with the postures
/// `check` solves. A cold solve of such a scenario would run for hours to no plan, so
/// `plan` and `validate` say so before they start.
pub fn warn_of_barred_swings(sc: &Scenario) {
    let mut postures: Vec<super::posture::Posture> = Vec::new();
    for phase in &sc.phases {
        let seed = postures.last().map(|p| p.q[3..].to_vec());
        postures.push(super::posture::solve_posture(sc, phase, seed.as_deref()));
    }
    for (k, b) in barred_swings(sc, &postures).iter().enumerate() {
        if let Some(ways) = b {
            eprintln!("warning: {}", barred_message(sc, k, ways));
        }
    }
}
