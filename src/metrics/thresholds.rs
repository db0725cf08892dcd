//! The metrics `validate` judges, their units and directions, and the thresholds file
//! (`validation/thresholds.toml`: a `[default]` table with every metric, and per-scenario
//! tables overriding some of them).

use crate::error::{names, Error, Result};
use crate::sim::replays::Replays;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
pub enum Metric {
    SegmentBasePositionDrift,
    SegmentBaseAngleDrift,
    SegmentJointDrift,
    Slip,
    Separation,
    MinSimulatedMargin,
    TimeToDivergence,
}

/// Whether a value passes by staying below its threshold or above it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    AtMost,
    AtLeast,
}

impl Metric {
    pub const ALL: [Metric; 7] = [
        Metric::SegmentBasePositionDrift,
        Metric::SegmentBaseAngleDrift,
        Metric::SegmentJointDrift,
        Metric::Slip,
        Metric::Separation,
        Metric::MinSimulatedMargin,
        Metric::TimeToDivergence,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Metric::SegmentBasePositionDrift => "segment_base_position_drift",
            Metric::SegmentBaseAngleDrift => "segment_base_angle_drift",
            Metric::SegmentJointDrift => "segment_joint_drift",
            Metric::Slip => "slip",
            Metric::Separation => "separation",
            Metric::MinSimulatedMargin => "min_simulated_margin",
            Metric::TimeToDivergence => "time_to_divergence",
        }
    }

    pub fn unit(self) -> &'static str {
        match self {
            Metric::SegmentBasePositionDrift | Metric::Slip | Metric::Separation => "m",
            Metric::SegmentBaseAngleDrift | Metric::SegmentJointDrift => "rad",
            Metric::MinSimulatedMargin => "1",
            Metric::TimeToDivergence => "s",
        }
    }

    pub fn direction(self) -> Direction {
        match self {
            Metric::MinSimulatedMargin | Metric::TimeToDivergence => Direction::AtLeast,
            _ => Direction::AtMost,
        }
    }

    fn from_name(s: &str) -> Option<Metric> {
        Metric::ALL.into_iter().find(|m| m.name() == s)
    }

    /// The metric's value for a set of replays.
    pub fn value(self, r: &Replays) -> f64 {
        let (p, a, j) = r.segment_drift();
        let windows = r.windows.iter().map(|s| s.contacts);
        match self {
            Metric::SegmentBasePositionDrift => p,
            Metric::SegmentBaseAngleDrift => a,
            Metric::SegmentJointDrift => j,
            Metric::Slip => windows.fold(0.0, |x, c| x.max(c.slip)),
            Metric::Separation => windows.fold(0.0, |x, c| x.max(c.separation)),
            Metric::MinSimulatedMargin => windows.fold(1.0, |x, c| x.min(c.min_simulated_margin)),
            // Never diverging counts as surviving the whole motion.
            Metric::TimeToDivergence => r.whole.time_to_divergence.unwrap_or(r.duration),
        }
    }
}

/// One judged metric.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Judgement {
    pub metric: Metric,
    pub value: f64,
    pub threshold: f64,
    pub pass: bool,
}

pub fn judge(metric: Metric, value: f64, threshold: f64) -> Judgement {
    let pass = value.is_finite()
        && match metric.direction() {
            Direction::AtMost => value <= threshold,
            Direction::AtLeast => value >= threshold,
        };
    Judgement {
        metric,
        value,
        threshold,
        pass,
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Thresholds {
    pub file: String,
    default: BTreeMap<Metric, f64>,
    scenarios: BTreeMap<String, BTreeMap<Metric, f64>>,
}

fn table(file: &str, name: &str, v: &toml::Value) -> Result<BTreeMap<Metric, f64>> {
    let t = v
        .as_table()
        .ok_or_else(|| Error::input(file, name, "expected a table of metric = threshold"))?;
    let mut out = BTreeMap::new();
    for (k, v) in t {
        let path = format!("{name}.{k}");
        let metric = Metric::from_name(k).ok_or_else(|| {
            Error::input(
                file,
                &path,
                format!(
                    "unknown metric (known: {})",
                    names(Metric::ALL.iter().map(|m| m.name()))
                ),
            )
        })?;
        let x = match v {
            toml::Value::Float(x) => *x,
            toml::Value::Integer(i) => *i as f64,
            other => {
                return Err(Error::input(
                    file,
                    &path,
                    format!(
                        "expected a number ({}), got {}",
                        metric.unit(),
                        other.type_str()
                    ),
                ))
            }
        };
        if !x.is_finite() {
            return Err(Error::input(file, &path, "must be a finite number"));
        }
        out.insert(metric, x);
    }
    Ok(out)
}

impl Thresholds {
    pub fn load(path: &Path) -> Result<Thresholds> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| Error::input(&file, "", format!("cannot read file: {e}")))?;
        Thresholds::parse(&file, &text)
    }

    pub fn parse(file: &str, text: &str) -> Result<Thresholds> {
        let doc: toml::Table = text.parse().map_err(|e: toml::de::Error| {
            Error::input(file, "", format!("not valid TOML: {}", e.message()))
        })?;
        let default = table(
            file,
            "default",
            doc.get("default").ok_or_else(|| {
                Error::input(
                    file,
                    "default",
                    "missing: the [default] table gives every metric",
                )
            })?,
        )?;
        if let Some(m) = Metric::ALL.iter().find(|m| !default.contains_key(m)) {
            return Err(Error::input(
                file,
                format!("default.{}", m.name()),
                format!(
                    "missing value ({}); [default] must give every metric",
                    m.unit()
                ),
            ));
        }
        let mut scenarios = BTreeMap::new();
        for (k, v) in &doc {
            if k != "default" {
                scenarios.insert(k.clone(), table(file, k, v)?);
            }
        }
        Ok(Thresholds {
            file: file.to_string(),
            default,
            scenarios,
        })
    }

    /// The thresholds in force for a scenario.
    pub fn for_scenario(&self, name: &str) -> BTreeMap<Metric, f64> {
        let mut t = self.default.clone();
        if let Some(o) = self.scenarios.get(name) {
            t.extend(o.iter().map(|(k, v)| (*k, *v)));
        }
        t
    }
}
