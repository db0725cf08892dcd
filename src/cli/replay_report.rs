//! How a set of replays is reported: the JSON keys of DESIGN.md and the table on stdout.

use crate::metrics::thresholds::{Judgement, Metric};
use crate::sim::replays::Replays;
use serde_json::{json, Value};

/// A non-finite number has no place in a summary: report it as an internal error at
/// its source rather than let serde_json write `null`.
fn num(x: f64) -> Value {
    // A non-finite metric becomes null here and is refused by the log writer, which
    // names it: the bug is then fixed where the value comes from.
    json!(x)
}

pub fn metrics_json(r: &Replays) -> Value {
    let w = &r.whole;
    let mut m = serde_json::Map::new();
    for metric in Metric::ALL {
        m.insert(metric.name().into(), num(metric.value(r)));
    }
    let min_planned = r
        .windows
        .iter()
        .fold(1.0f64, |a, s| a.min(s.contacts.min_planned_margin));
    m.insert("base_position_drift".into(), num(w.base_position));
    m.insert("base_angle_drift".into(), num(w.base_angle));
    m.insert("joint_drift".into(), num(w.joint));
    m.insert("diverged".into(), json!(w.time_to_divergence.is_some()));
    // Absent (never null) when the drift never grew enough to fit.
    if let Some(g) = w.growth {
        m.insert("growth_rate".into(), num(g.rate));
    }
    m.insert("min_planned_margin".into(), num(min_planned));
    let lin = r
        .linearised
        .iter()
        .map(|l| l.rate)
        .fold(f64::NEG_INFINITY, f64::max);
    if lin.is_finite() {
        m.insert("linearised_rate".into(), num(lin));
    }
    m.insert(
        "unplanned_contact_steps".into(),
        json!(r
            .windows
            .iter()
            .map(|s| s.contacts.unplanned_steps)
            .sum::<usize>()),
    );
    // Behind a simulated margin of −1: how long a stance body went without force.
    m.insert("longest_unloaded_stance".into(), num(r.longest_unloaded()));
    if let Some(f) = r.feedback_ratio {
        m.insert("feedback_ratio".into(), num(f));
    }
    Value::Object(m)
}

pub fn replay_json(r: &Replays, settings: &crate::sim::replay::ReplaySettings) -> Value {
    let w = &settings.world;
    let tracking = settings.tracking.is_some();
    let dt = w.dt;
    let mut v = json!({
        "duration": r.duration,
        "steps": r.whole_run.steps.len(),
        "steps_all_replays": r.steps,
        "seconds": r.seconds,
        "real_time_factor": r.real_time_factor(dt),
        "dt": dt,
        "substeps": w.substeps,
        "pgs_iterations": w.pgs_iterations,
        "bias_friction": w.bias_friction,
        "mode": if tracking { "pd_tracking" } else { "open_loop" },
        "feed_forward": settings.feed_forward.name(),
        "coriolis": if w.implicit_coriolis { "implicit" } else { "explicit" },
        "sticking": if w.hold_sticking { "displacement" } else { "velocity" },
        "contact_start": if settings.seed_contacts { "plan" } else { "cold" },
        "linearised": r.linearised,
        "segments": r.windows,
        "phases": r.phases,
    });
    if let Some(f) = r.whole.fell {
        v["fell"] = json!(f);
    }
    if let Some(g) = r.whole.growth {
        v["growth_fit"] = json!(g);
    }
    v
}

/// The human report: whole-motion survival, then the judged metrics.
pub fn print_report(
    name: &str,
    r: &Replays,
    judged: Option<&[Judgement]>,
    settings: &crate::sim::replay::ReplaySettings,
) {
    let w = &r.whole;
    let dt = settings.world.dt;
    let mode = match (settings.tracking.is_some(), settings.feed_forward) {
        (true, _) => "PD tracking (not open-loop)",
        (false, crate::sim::feedforward::FeedForward::Sampled) => "open-loop",
        (false, crate::sim::feedforward::FeedForward::Consistent) => {
            "open-loop (consistent feed-forward)"
        }
    };
    println!(
        "{name}: {mode} replay of {:.3} s, {} replays, {:.0}x real time",
        r.duration,
        1 + r.windows.len() + r.phases.len(),
        r.real_time_factor(dt)
    );
    match w.time_to_divergence {
        Some(t) => println!("  whole motion: diverged at t = {t:.3} s"),
        None => println!("  whole motion: never diverged"),
    }
    if let Some(f) = w.fell {
        println!("  whole motion: fallen at t = {f:.3} s (replay stopped)");
    }
    let lin: Vec<String> = r
        .linearised
        .iter()
        .map(|l| format!("{:.1}", l.rate))
        .collect();
    println!(
        "  growth rate {} 1/s (fit), linearised model rate per phase [{}] 1/s",
        w.growth.map_or("n/a".into(), |g| format!(
            "{:.2} over {:.2}-{:.2} s",
            g.rate, g.from, g.to
        )),
        lin.join(", ")
    );
    println!(
        "  max drift: base {:.3e} m, {:.3e} rad, joints {:.3e} rad",
        w.base_position, w.base_angle, w.joint
    );
    let unloaded = r.longest_unloaded();
    if unloaded > 0.0 {
        println!(
            "  segments: a stance body carried no simulated force for up to {:.1} ms at a stretch (margin −1)",
            unloaded * 1e3
        );
    }
    if let Some(f) = r.feedback_ratio {
        println!("  feedback effort ratio (RMS feedback / RMS planned torque) {f:.3}");
    }
    if let Some([rapier, ideal]) = r.worst_joint_windows() {
        println!(
            "  joint drift of a window, Rapier against an ideal engine (exact contacts, fed alike): \
             worst Rapier {:.3e} rad at {:.2}-{:.2} s (ideal {:.3e}); worst ideal {:.3e} rad at {:.2}-{:.2} s (Rapier {:.3e})",
            rapier.1, rapier.0.start, rapier.0.end, rapier.2, ideal.2, ideal.0.start, ideal.0.end, ideal.1
        );
    }
    println!(
        "  {:<30} {:>12} {:>12} {:>5}  verdict",
        "metric", "value", "threshold", "unit"
    );
    for metric in Metric::ALL {
        let v = metric.value(r);
        match judged.and_then(|j| j.iter().find(|j| j.metric == metric)) {
            Some(j) => println!(
                "  {:<30} {:>12.4e} {:>12.4e} {:>5}  {}",
                metric.name(),
                v,
                j.threshold,
                metric.unit(),
                if j.pass { "pass" } else { "FAIL" }
            ),
            None => println!(
                "  {:<30} {:>12.4e} {:>12} {:>5}",
                metric.name(),
                v,
                "-",
                metric.unit()
            ),
        }
    }
}
