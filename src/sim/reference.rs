//! The plan as a function of time: the exact state, torques and contact forces at any
//! instant, evaluated from P (never interpolated from samples).

use crate::model::Scenario;
use crate::problem::motion::{At, Motion, PointForce};
use crate::problem::Problem;

/// Everything the plan says about one instant.
#[derive(Debug, Clone)]
pub struct Sample {
    pub t: f64,
    pub phase: usize,
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    pub qdd: Vec<f64>,
    pub tau: Vec<f64>,
    /// Every stance point with its planned force.
    pub points: Vec<PointForce<f64>>,
}

/// Evaluates a plan (problem + parameters) at any time.
pub struct Reference<'a> {
    problem: &'a Problem,
    p: &'a [f64],
    starts: Vec<f64>,
    durations: Vec<f64>,
    motion: Motion<f64, 3>,
}

impl<'a> Reference<'a> {
    pub fn new(problem: &'a Problem, p: &'a [f64]) -> Reference<'a> {
        let durations: Vec<f64> = problem.map.phases.iter().map(|l| p[l.duration]).collect();
        let mut starts = Vec::with_capacity(durations.len());
        let mut t = 0.0;
        for d in &durations {
            starts.push(t);
            t += d;
        }
        Reference {
            problem,
            p,
            starts,
            durations,
            motion: Motion::new(&problem.sc),
        }
    }

    pub fn scenario(&self) -> &Scenario {
        &self.problem.sc
    }

    pub fn duration(&self) -> f64 {
        self.starts.last().copied().unwrap_or(0.0) + self.durations.last().copied().unwrap_or(0.0)
    }

    /// Start time of every phase.
    pub fn phase_starts(&self) -> &[f64] {
        &self.starts
    }

    pub fn phase_durations(&self) -> &[f64] {
        &self.durations
    }

    /// The phase in force at `t` (a boundary instant belongs to the phase it starts).
    pub fn phase_at(&self, t: f64) -> usize {
        self.starts.iter().rposition(|&s| s <= t).unwrap_or(0)
    }

    pub fn sample(&mut self, t: f64) -> Sample {
        let t = t.clamp(0.0, self.duration());
        let phase = self.phase_at(t);
        let layout = &self.problem.map.phases[phase];
        let s = ((t - self.starts[phase]) / self.durations[phase]).clamp(0.0, 1.0);
        let interval = layout.spline.interval_of(s);
        let at = At {
            phase,
            interval,
            s0: s,
            half: 0.0,
        };
        let p = self.p;
        self.motion
            .eval(&self.problem.sc, &self.problem.map, at, &|i| p[i]);
        let mo = &self.motion;
        Sample {
            t,
            phase,
            q: mo.q.iter().map(|x| x.c[0]).collect(),
            qd: mo.qd.iter().map(|x| x.c[0]).collect(),
            qdd: mo.qdd.iter().map(|x| x.c[0]).collect(),
            tau: mo.tau.iter().map(|x| x.c[0]).collect(),
            points: mo
                .points
                .iter()
                .map(|pf| PointForce {
                    body: pf.body,
                    point: pf.point,
                    pos: [pf.pos[0].c[0], pf.pos[1].c[0]],
                    force: [pf.force[0].c[0], pf.force[1].c[0]],
                    normal: pf.normal.c[0],
                    tangential: pf.tangential.c[0],
                })
                .collect(),
        }
    }
}
