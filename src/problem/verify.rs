//! The dense verifier: plain f64, independent of the transcription. Every interval is
//! sampled at many instants plus its ends; per family it reports the largest
//! violation and where it happens, the largest closure residual and the cost.

use super::motion::{At, Motion};
use super::Problem;
use crate::model::scenario::{ExactInstant, ForceMode};
use serde::Serialize;

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Worst {
    /// `max(0, g)` in the family's own unit.
    pub violation: f64,
    pub phase: usize,
    pub interval: usize,
    /// Motion time (s).
    pub t: f64,
    /// Which joint, contact point or pair.
    pub what: String,
}

#[derive(Debug, Clone, Serialize)]
pub struct Verification {
    pub samples_per_interval: usize,
    pub joint_position: Worst,
    pub joint_velocity: Worst,
    pub torque: Worst,
    pub friction: Worst,
    pub clearance: Worst,
    /// Largest closure residual: position (m) and angle (rad).
    pub closure_position: Worst,
    pub closure_angle: Worst,
    /// `D_b − Σ G f` (forces = "variables"; zero otherwise by construction).
    pub balance: Worst,
    /// Smallest friction margin `(μ f_n − |f_t|) / (μ f_n)` (−1 where `f_n ≤ 0`).
    pub min_margin: f64,
    /// ∫ Σ τ² dt by the trapezoidal rule on the dense samples.
    pub cost: f64,
    pub duration: f64,
}

impl Verification {
    /// The largest inequality violation over every family.
    pub fn max_inequality(&self) -> f64 {
        [
            &self.joint_position,
            &self.joint_velocity,
            &self.torque,
            &self.friction,
            &self.clearance,
        ]
        .iter()
        .map(|w| w.violation)
        .fold(0.0, f64::max)
    }
}

fn worst() -> Worst {
    Worst {
        violation: 0.0,
        phase: 0,
        interval: 0,
        t: 0.0,
        what: String::new(),
    }
}

fn update(w: &mut Worst, v: f64, at: At, t: f64, what: impl FnOnce() -> String) {
    if v > w.violation {
        *w = Worst {
            violation: v,
            phase: at.phase,
            interval: at.interval,
            t,
            what: what(),
        };
    }
}

impl Problem {
    /// Samples every interval at `samples` instants (its ends included).
    pub fn verify(&self, p: &[f64], samples: usize) -> Verification {
        let sc = &self.sc;
        let m = &sc.model;
        let mut mo = Motion::<f64, 3>::new(sc);
        let get = |i: usize| p[i];
        let mut v = Verification {
            samples_per_interval: samples,
            joint_position: worst(),
            joint_velocity: worst(),
            torque: worst(),
            friction: worst(),
            clearance: worst(),
            closure_position: worst(),
            closure_angle: worst(),
            balance: worst(),
            min_margin: 1.0,
            cost: 0.0,
            duration: 0.0,
        };
        let mut t0 = 0.0;
        for (k, ph) in sc.phases.iter().enumerate() {
            let layout = &self.map.phases[k];
            let dur = p[layout.duration];
            for i in 0..ph.intervals {
                let (s0, s1) = layout.spline.interval_bounds(i);
                let mut prev: Option<(f64, f64)> = None;
                for j in 0..samples {
                    let s = s0 + (s1 - s0) * j as f64 / (samples - 1).max(1) as f64;
                    let at = At {
                        phase: k,
                        interval: i,
                        s0: s,
                        half: 0.0,
                    };
                    let t = t0 + s * dur;
                    mo.eval(sc, &self.map, at, &get);
                    for (jj, joint) in m.joints.iter().enumerate() {
                        let q = mo.q[3 + jj].c[0];
                        let lim = (q - joint.position[1]).max(joint.position[0] - q);
                        update(&mut v.joint_position, lim, at, t, || joint.name.clone());
                        let qd = mo.qd[3 + jj].c[0].abs() - joint.velocity;
                        update(&mut v.joint_velocity, qd, at, t, || joint.name.clone());
                        let tau = mo.tau[jj].c[0].abs() - joint.torque;
                        update(&mut v.torque, tau, at, t, || joint.name.clone());
                    }
                    for pf in &mo.points {
                        let (n, tg) = (pf.normal.c[0], pf.tangential.c[0]);
                        let g = (-n).max(tg.abs() - sc.friction * n);
                        let name = || format!("{}[{}]", m.contacts[pf.body].name, pf.point);
                        update(&mut v.friction, g, at, t, name);
                        let margin = if n > 0.0 {
                            (sc.friction * n - tg.abs()) / (sc.friction * n)
                        } else {
                            -1.0
                        };
                        v.min_margin = v.min_margin.min(margin);
                    }
                    for c in &self.clearance.per_phase[k] {
                        let Some(need) = c.need_on(i) else {
                            continue;
                        };
                        let surf = &sc.surfaces[c.surface];
                        let w = mo.ws.links[c.link].transform(c.point);
                        let wv = [w[0].c[0], w[1].c[0]];
                        if surf.concerns(wv, 0.0) {
                            update(&mut v.clearance, need - surf.height(wv), at, t, || {
                                c.label.clone()
                            });
                        }
                    }
                    for (b, s) in ph.stances.iter().enumerate() {
                        let r = &mo.closure[3 * b..3 * b + 3];
                        let pos = (r[0].c[0].powi(2) + r[1].c[0].powi(2)).sqrt();
                        let name = || m.contacts[s.body].name.clone();
                        update(&mut v.closure_position, pos, at, t, name);
                        update(&mut v.closure_angle, r[2].c[0].abs(), at, t, || {
                            m.contacts[s.body].name.clone()
                        });
                    }
                    if sc.planner.forces == ForceMode::Variables {
                        for (a, r) in mo.balance.iter().enumerate() {
                            update(&mut v.balance, r.c[0].abs(), at, t, || {
                                ["force x", "force y", "moment"][a].to_string()
                            });
                        }
                    }
                    let sq: f64 = mo.tau.iter().map(|x| x.c[0] * x.c[0]).sum();
                    if let Some((tp, sp)) = prev {
                        v.cost += 0.5 * (sq + sp) * (t - tp);
                    }
                    prev = Some((t, sq));
                }
            }
            t0 += dur;
        }
        v.duration = t0;
        v
    }
}

impl Problem {
    /// Where the inequality functions exceed `tol` between what the rows bound: per
    /// interval and function whose largest value over `samples` instants (the
    /// verifier's) is above `tol`, the local maximum near that sample, located by a
    /// golden-section search between its neighbours. These are the exact instants a
    /// semi-infinite program's exchange step adds (`planner::plan_problem`); an instant
    /// closer than `MIN_SPACING` to another found in the interval, to one already there
    /// or to an end with an exact row already is left out. An interior interval's start
    /// can be one: its functions need not equal the previous interval's at the shared
    /// instant (a clearance's need changes from interval to interval), so the previous
    /// end's row does not hold them there (climb's left foot, 8.6e-5 m into the slope
    /// at the start of phase 7's interval 1).
    pub fn exceedances(&self, p: &[f64], samples: usize, tol: f64) -> Vec<ExactInstant> {
        const MIN_SPACING: f64 = 1e-3;
        let n = samples.max(3);
        let mut out = Vec::new();
        for (phase, ph) in self.sc.phases.iter().enumerate() {
            for interval in 0..ph.intervals {
                let (s0, s1) = self.map.phases[phase].spline.interval_bounds(interval);
                let values = |u: f64| -> Vec<f64> {
                    let at = At {
                        phase,
                        interval,
                        s0: s0 + 0.5 * (u + 1.0) * (s1 - s0),
                        half: 0.0,
                    };
                    self.functions_at(p, at).0
                };
                let us: Vec<f64> = (0..n)
                    .map(|j| -1.0 + 2.0 * j as f64 / (n - 1) as f64)
                    .collect();
                let g: Vec<Vec<f64>> = us.iter().map(|&u| values(u)).collect();
                // The interval's exact points as the problem has them (`exact_points`).
                let mut taken: Vec<f64> = self.exact_at[phase][interval]
                    .iter()
                    .map(|s| 2.0 * (s - s0) / (s1 - s0) - 1.0)
                    .collect();
                for f in 0..g[0].len() {
                    let (j, gmax) = (0..n).map(|j| (j, g[j][f])).fold((0, f64::MIN), |a, b| {
                        if b.1 > a.1 {
                            b
                        } else {
                            a
                        }
                    });
                    if gmax <= tol {
                        continue;
                    }
                    let (lo, hi) = (us[j.saturating_sub(1)], us[(j + 1).min(n - 1)]);
                    // At an end the sample is the maximum (a search would stop 1e-7 short).
                    let u = if j == 0 || j == n - 1 {
                        us[j]
                    } else {
                        golden_max(|u| values(u)[f], lo, hi)
                    };
                    if taken.iter().all(|t| (t - u).abs() >= MIN_SPACING) {
                        taken.push(u);
                        out.push(ExactInstant { phase, interval, u });
                    }
                }
            }
        }
        out
    }
}

/// The maximiser of `f` on `[lo, hi]` by golden-section search (a unimodal bracket:
/// the neighbours of the largest sample), to about 1e-7 of the interval's width.
fn golden_max(f: impl Fn(f64) -> f64, lo: f64, hi: f64) -> f64 {
    let r = 0.5 * (5f64.sqrt() - 1.0);
    let (mut a, mut b) = (lo, hi);
    let mut c = b - r * (b - a);
    let mut d = a + r * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    while b - a > 1e-7 {
        if fc > fd {
            b = d;
            d = c;
            fd = fc;
            c = b - r * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + r * (b - a);
            fd = f(d);
        }
    }
    0.5 * (a + b)
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_golden_section_finds_an_interior_maximum() {
        let u = super::golden_max(|u| -(u - 0.3137).powi(2), 0.2, 0.4);
        assert!((u - 0.3137).abs() < 1e-6, "{u}");
    }
}
