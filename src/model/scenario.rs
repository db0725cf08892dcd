//! The scenario: robot, environment, planner settings and the sequence of contact
//! phases (DESIGN.md, "Scenario file"), validated against the robot.

use super::robot::Model;
use super::surface::Surface;
use super::toml_file;
use crate::error::{finite, names, Error, Result};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

// ---------------------------------------------------------------- the file, as written

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    pub name: String,
    pub robot: String,
    #[serde(default)]
    pub description: String,
    pub environment: EnvironmentFile,
    #[serde(default)]
    pub planner: PlannerFile,
    pub phases: Vec<PhaseFile>,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct EnvironmentFile {
    #[serde(default = "default_gravity")]
    pub gravity: f64,
    pub friction: f64,
    pub surfaces: Vec<SurfaceFile>,
}

fn default_gravity() -> f64 {
    9.81
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SurfaceFile {
    pub name: String,
    pub from: [f64; 2],
    pub to: [f64; 2],
}

/// Every field optional; `None` takes the default of [`PlannerSettings`].
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PlannerFile {
    pub case: Option<u8>,
    pub tangential_weight: Option<f64>,
    pub transcription: Option<Transcription>,
    pub taylor_order: Option<usize>,
    pub grid_points: Option<usize>,
    pub equality_order: Option<usize>,
    pub base: Option<BaseMode>,
    pub forces: Option<ForceMode>,
    pub cost: Option<CostMode>,
    pub clearance: Option<f64>,
    pub closure_tolerance: Option<f64>,
    pub max_iterations: Option<usize>,
    pub degree: Option<usize>,
    pub continuity: Option<usize>,
    pub force_degree: Option<usize>,
    pub curvature: Option<Curvature>,
    pub closure_anchor: Option<ClosureAnchor>,
    pub friction_margin: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub boundary_units: Option<BoundaryUnits>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub convexify: Option<Convexify>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub remainder_trust: Option<f64>,
    /// Instants where every inequality of an interval is also a row at its exact value
    /// (besides the interval's ends). Written by the planner's dense refinement.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub exact_instants: Option<Vec<ExactInstant>>,
}

/// An instant of interval `interval` of phase `phase`, at `u ∈ [−1, 1)` (−1 the
/// interval's start, 1 its end, whose row exists already, as the first interval's
/// start's does), where the inequalities are imposed exactly: the
/// planner adds one where the dense verifier finds a converged plan's inequality
/// violated between what the interval's Taylor rows bound (semi-infinite programming's
/// exchange step; docs/planner.md, session 32).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ExactInstant {
    pub phase: usize,
    pub interval: usize,
    pub u: f64,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PhaseFile {
    pub intervals: usize,
    pub duration: DurationFile,
    pub stances: BTreeMap<String, [f64; 3]>,
}

#[derive(Debug, Clone, Copy, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct DurationFile {
    pub min: f64,
    pub max: f64,
    pub initial: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Transcription {
    Taylor,
    Grid,
}
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum BaseMode {
    Computed,
    Variables,
}
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum ForceMode {
    Computed,
    Variables,
}
/// Where the closure equalities of an interval beside a touchdown or lift-off are
/// expanded (docs/planner.md, session 11).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum ClosureAnchor {
    /// At the interval's centre, with the boundary's rows for the arriving or leaving
    /// body beside them (the paper's rows).
    Centre,
    /// At the boundary, where they imply the boundary's rows, which go.
    Boundary,
}

/// The units the phase boundaries' velocity and acceleration rows are scaled by
/// (docs/planner.md, session 34).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum BoundaryUnits {
    /// rad/s and rad/s² (m/s, m/s² for frames): one unit of each.
    Si,
    /// What one control point's unit change makes of them in the shortest phase the
    /// bounds allow, `p n / T_min` and `p (p − 1) n² / T_min²` (degree p, n intervals),
    /// so that their Jacobian entries are of the position rows' order.
    Spline,
}

/// How the computed curvature blocks become the QP's convex model (README, "The
/// planner today", session 36).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Convexify {
    /// Each block's own semidefinite part (after its held rows' augmentation).
    Blocks,
    /// The blocks whole, their sum made semidefinite by flooring at 0 the negative pivots of
    /// its LDLᵀ factorisation: negative curvature that other blocks carry is kept.
    Sum,
}

/// How the planner models the Lagrangian's curvature (docs/planner.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Curvature {
    /// Partitioned BFGS throughout.
    Learned,
    /// Computed per block from the first accepted step (best from a warm start).
    Computed,
    /// BFGS until the cost falls by less than 1 % over 20 iterations, then computed.
    Auto,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum CostMode {
    Torque,
    None,
}

// ---------------------------------------------------------------- resolved settings

/// Taylor orders the interval transcription is compiled for.
pub const TAYLOR_ORDERS: std::ops::RangeInclusive<usize> = 2..=10;

/// The planner settings with every default resolved.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlannerSettings {
    /// Force weights: 1 uniform, 2 one β per body and phase, 3 one β per point and phase.
    pub case: u8,
    /// α: weight of tangential against normal force components.
    pub tangential_weight: f64,
    pub transcription: Transcription,
    pub taylor_order: usize,
    pub grid_points: usize,
    pub equality_order: usize,
    pub base: BaseMode,
    pub forces: ForceMode,
    pub cost: CostMode,
    /// m, swing bodies above surfaces.
    pub clearance: f64,
    /// m and rad: the closure residual's band over every interval of a multi-contact
    /// phase (inequality rows beside the Taylor equalities; 0 turns the band off).
    pub closure_tolerance: f64,
    pub max_iterations: usize,
    /// Degree of the joint (and base) B-splines: 3 or more so q̈ is continuous.
    pub degree: usize,
    /// Continuity of the joint B-splines across intervals (C^k, at least 2 so q̈ is
    /// continuous); each interval adds `degree − continuity` control points per joint.
    pub continuity: usize,
    /// Degree of the force B-splines when forces = "variables" (3: the paper's 4th order).
    pub force_degree: usize,
    pub curvature: Curvature,
    pub closure_anchor: ClosureAnchor,
    pub boundary_units: BoundaryUnits,
    pub convexify: Convexify,
    /// How far the trust region lets a remainder's epigraph variable move per unit of
    /// radius, in its function's units (docs/planner.md, session 40).
    pub remainder_trust: f64,
    /// The least planned friction margin (DESIGN.md's `(μ f_n − |f_t|) / (μ f_n)`):
    /// the plan keeps `|f_t| ≤ (1 − m) μ f_n`, so a replayed force may err by that
    /// share before it slips. 0 is the paper's cone.
    pub friction_margin: f64,
    /// Interior instants with exact inequality rows ([`ExactInstant`]), checked against
    /// the phases when the scenario is built.
    pub exact_instants: Vec<ExactInstant>,
}

impl Default for PlannerSettings {
    fn default() -> Self {
        PlannerSettings {
            case: 3,
            tangential_weight: 10.0,
            transcription: Transcription::Taylor,
            taylor_order: 8,
            grid_points: 10,
            equality_order: 3,
            base: BaseMode::Computed,
            forces: ForceMode::Computed,
            cost: CostMode::Torque,
            clearance: 0.01,
            closure_tolerance: 5e-5,
            max_iterations: 1000,
            degree: 5,
            continuity: 2,
            force_degree: 3,
            curvature: Curvature::Auto,
            closure_anchor: ClosureAnchor::Centre,
            boundary_units: BoundaryUnits::Si,
            convexify: Convexify::Blocks,
            remainder_trust: 1.0,
            friction_margin: 0.0,
            exact_instants: Vec::new(),
        }
    }
}

impl PlannerSettings {
    /// Every field set: the settings as a `[planner]` table.
    pub fn to_file(&self) -> PlannerFile {
        PlannerFile {
            case: Some(self.case),
            tangential_weight: Some(self.tangential_weight),
            transcription: Some(self.transcription),
            taylor_order: Some(self.taylor_order),
            grid_points: Some(self.grid_points),
            equality_order: Some(self.equality_order),
            base: Some(self.base),
            forces: Some(self.forces),
            cost: Some(self.cost),
            clearance: Some(self.clearance),
            closure_tolerance: Some(self.closure_tolerance),
            max_iterations: Some(self.max_iterations),
            degree: Some(self.degree),
            continuity: Some(self.continuity),
            force_degree: Some(self.force_degree),
            curvature: Some(self.curvature),
            closure_anchor: Some(self.closure_anchor),
            friction_margin: Some(self.friction_margin),
            boundary_units: Some(self.boundary_units),
            convexify: Some(self.convexify),
            remainder_trust: Some(self.remainder_trust),
            exact_instants: (!self.exact_instants.is_empty()).then(|| self.exact_instants.clone()),
        }
    }

    /// Applies the fields a file (or the command line) sets, then validates.
    pub fn resolve(file: &str, prefix: &str, p: &PlannerFile) -> Result<PlannerSettings> {
        let d = PlannerSettings::default();
        let s = PlannerSettings {
            case: p.case.unwrap_or(d.case),
            tangential_weight: p.tangential_weight.unwrap_or(d.tangential_weight),
            transcription: p.transcription.unwrap_or(d.transcription),
            taylor_order: p.taylor_order.unwrap_or(d.taylor_order),
            grid_points: p.grid_points.unwrap_or(d.grid_points),
            equality_order: p.equality_order.unwrap_or(d.equality_order),
            base: p.base.unwrap_or(d.base),
            forces: p.forces.unwrap_or(d.forces),
            cost: p.cost.unwrap_or(d.cost),
            clearance: p.clearance.unwrap_or(d.clearance),
            closure_tolerance: p.closure_tolerance.unwrap_or(d.closure_tolerance),
            max_iterations: p.max_iterations.unwrap_or(d.max_iterations),
            degree: p.degree.unwrap_or(d.degree),
            continuity: p.continuity.unwrap_or(d.continuity),
            force_degree: p.force_degree.unwrap_or(d.force_degree),
            curvature: p.curvature.unwrap_or(d.curvature),
            closure_anchor: p.closure_anchor.unwrap_or(d.closure_anchor),
            boundary_units: p.boundary_units.unwrap_or(d.boundary_units),
            convexify: p.convexify.unwrap_or(d.convexify),
            remainder_trust: p.remainder_trust.unwrap_or(d.remainder_trust),
            friction_margin: p.friction_margin.unwrap_or(d.friction_margin),
            exact_instants: p.exact_instants.clone().unwrap_or_default(),
        };
        let err = |f: &str, m: String| Error::input(file, format!("{prefix}{f}"), m);
        if !(1..=3).contains(&s.case) {
            return Err(err("case", format!("must be 1, 2 or 3, got {}", s.case)));
        }
        positive(file, prefix, "tangential_weight", s.tangential_weight)?;
        if !TAYLOR_ORDERS.contains(&s.taylor_order) {
            return Err(err(
                "taylor_order",
                format!(
                    "must be in {}..={}, got {}",
                    TAYLOR_ORDERS.start(),
                    TAYLOR_ORDERS.end(),
                    s.taylor_order
                ),
            ));
        }
        if s.grid_points == 0 {
            return Err(err("grid_points", "must be at least 1".into()));
        }
        if s.equality_order > s.taylor_order {
            return Err(err(
                "equality_order",
                format!(
                    "must not exceed taylor_order ({}), got {}",
                    s.taylor_order, s.equality_order
                ),
            ));
        }
        finite(file, &format!("{prefix}clearance"), &[s.clearance])?;
        if s.clearance < 0.0 {
            return Err(err(
                "clearance",
                format!("must be >= 0 (m), got {}", s.clearance),
            ));
        }
        finite(
            file,
            &format!("{prefix}closure_tolerance"),
            &[s.closure_tolerance],
        )?;
        if s.closure_tolerance < 0.0 {
            return Err(err(
                "closure_tolerance",
                format!("must be >= 0 (m, rad), got {}", s.closure_tolerance),
            ));
        }
        finite(
            file,
            &format!("{prefix}friction_margin"),
            &[s.friction_margin],
        )?;
        // Below 1 so the planned cone keeps an opening: its two rows then imply f_n ≥ 0.
        if !(0.0..1.0).contains(&s.friction_margin) {
            return Err(err(
                "friction_margin",
                format!("must be in [0, 1), got {}", s.friction_margin),
            ));
        }
        positive(file, prefix, "remainder_trust", s.remainder_trust)?;
        if !(3..=7).contains(&s.degree) {
            return Err(err(
                "degree",
                format!("must be in 3..=7 (q̈ continuous), got {}", s.degree),
            ));
        }
        if s.continuity < 2 || s.continuity >= s.degree {
            return Err(err(
                "continuity",
                format!(
                    "must be at least 2 (q̈ continuous) and below degree ({}), got {}",
                    s.degree, s.continuity
                ),
            ));
        }
        if !(1..=7).contains(&s.force_degree) {
            return Err(err(
                "force_degree",
                format!("must be in 1..=7, got {}", s.force_degree),
            ));
        }
        if s.max_iterations == 0 {
            return Err(err("max_iterations", "must be at least 1".into()));
        }
        Ok(s)
    }
}

// ---------------------------------------------------------------- the validated scenario

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Duration {
    pub min: f64,
    pub max: f64,
    pub initial: f64,
}

/// A contact body pinned to a target world pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stance {
    /// Index into the robot's contact bodies.
    pub body: usize,
    /// Target world pose `(x, y, θ)` of the body's contact frame.
    pub target: [f64; 3],
    /// The surface the body rests on.
    pub surface: usize,
}

#[derive(Debug, Clone)]
pub struct Phase {
    pub intervals: usize,
    pub duration: Duration,
    /// Sorted by contact body index (the robot file's order).
    pub stances: Vec<Stance>,
}

impl Phase {
    pub fn stance_of(&self, body: usize) -> Option<&Stance> {
        self.stances.iter().find(|s| s.body == body)
    }
}

#[derive(Debug, Clone)]
pub struct Scenario {
    pub name: String,
    pub description: String,
    pub model: Model,
    pub friction: f64,
    pub surfaces: Vec<Surface>,
    pub planner: PlannerSettings,
    pub phases: Vec<Phase>,
    /// The scenario file as given and the robot file it names (resolved path).
    pub file: PathBuf,
    pub robot_file: PathBuf,
    /// The raw texts, kept so a plan can be rebuilt exactly from a log.
    pub text: String,
    pub robot_text: String,
    /// The robot path as written in the scenario (relative to it).
    pub robot_ref: String,
}

/// How far (m, rad) a stance target may sit off its surface.
const ON_SURFACE_TOLERANCE: f64 = 1e-6;

impl Scenario {
    /// The planned friction coefficient `μ' = (1 − friction_margin) μ`: the cones the
    /// planner and its dense verifier hold (README, "friction_margin").
    pub fn planned_friction(&self) -> f64 {
        self.friction * (1.0 - self.planner.friction_margin)
    }

    pub fn load(path: &Path) -> Result<Scenario> {
        let text = toml_file::read_text(path)?;
        let file = path.display().to_string();
        let raw: ScenarioFile = toml_file::parse(&file, &text)?;
        let robot_path = path
            .parent()
            .unwrap_or_else(|| Path::new("."))
            .join(&raw.robot);
        if !robot_path.is_file() {
            return Err(Error::input(
                &file,
                "robot",
                format!("robot file '{}' not found", robot_path.display()),
            ));
        }
        let robot_text = toml_file::read_text(&robot_path)?;
        let model = Model::from_str(&robot_path.display().to_string(), &robot_text)?;
        Scenario::from_parts(path, text, raw, robot_path, robot_text, model, None)
    }

    /// Builds from texts already read (a log's stored copies, say), with an optional
    /// override of the planner fields.
    pub fn from_texts(
        path: &Path,
        text: &str,
        robot_path: &Path,
        robot_text: &str,
        planner: Option<&PlannerFile>,
    ) -> Result<Scenario> {
        let file = path.display().to_string();
        let raw: ScenarioFile = toml_file::parse(&file, text)?;
        let model = Model::from_str(&robot_path.display().to_string(), robot_text)?;
        Scenario::from_parts(
            path,
            text.to_string(),
            raw,
            robot_path.to_path_buf(),
            robot_text.to_string(),
            model,
            planner,
        )
    }

    fn from_parts(
        path: &Path,
        text: String,
        raw: ScenarioFile,
        robot_path: PathBuf,
        robot_text: String,
        model: Model,
        planner_override: Option<&PlannerFile>,
    ) -> Result<Scenario> {
        let file = path.display().to_string();
        let err = |p: String, m: String| Error::input(&file, p, m);
        let env = &raw.environment;
        finite(&file, "environment.gravity", &[env.gravity])?;
        finite(&file, "environment.friction", &[env.friction])?;
        if env.gravity < 0.0 {
            return Err(err(
                "environment.gravity".into(),
                format!("must be >= 0 (m/s², acting along -y), got {}", env.gravity),
            ));
        }
        if env.friction <= 0.0 {
            return Err(err(
                "environment.friction".into(),
                format!("must be positive, got {}", env.friction),
            ));
        }
        if env.surfaces.is_empty() {
            return Err(err(
                "environment.surfaces".into(),
                "at least one surface is needed to stand on".into(),
            ));
        }
        let mut surfaces: Vec<Surface> = Vec::new();
        for (i, s) in env.surfaces.iter().enumerate() {
            let p = format!("environment.surfaces[{i}]");
            finite(&file, &format!("{p}.from"), &s.from)?;
            finite(&file, &format!("{p}.to"), &s.to)?;
            if surfaces.iter().any(|o| o.name == s.name) {
                return Err(err(
                    format!("{p}.name"),
                    format!("duplicate surface name '{}'", s.name),
                ));
            }
            let len = ((s.to[0] - s.from[0]).powi(2) + (s.to[1] - s.from[1]).powi(2)).sqrt();
            if len < 1e-6 {
                return Err(err(
                    format!("{p}.to"),
                    "a surface must have positive length (from and to coincide)".into(),
                ));
            }
            surfaces.push(Surface::new(&s.name, s.from, s.to));
        }

        let mut planner = PlannerSettings::resolve(&file, "planner.", &raw.planner)?;
        if let Some(o) = planner_override {
            let merged = merge_planner(&raw.planner, o);
            planner = PlannerSettings::resolve(&file, "planner.", &merged)?;
        }

        let model = model.with_gravity(env.gravity);
        let body_names = || names(model.contacts.iter().map(|c| c.name.as_str()));
        if raw.phases.is_empty() {
            return Err(err(
                "phases".into(),
                "a motion needs at least one phase".into(),
            ));
        }
        let mut phases: Vec<Phase> = Vec::with_capacity(raw.phases.len());
        for (k, ph) in raw.phases.iter().enumerate() {
            let p = format!("phases[{k}]");
            if ph.intervals == 0 {
                return Err(err(format!("{p}.intervals"), "must be at least 1".into()));
            }
            let d = ph.duration;
            finite(&file, &format!("{p}.duration.min"), &[d.min])?;
            finite(&file, &format!("{p}.duration.max"), &[d.max])?;
            finite(&file, &format!("{p}.duration.initial"), &[d.initial])?;
            if d.min <= 0.0 {
                return Err(err(
                    format!("{p}.duration.min"),
                    format!("must be positive (s), got {}", d.min),
                ));
            }
            if d.min > d.max {
                return Err(err(
                    format!("{p}.duration"),
                    format!("bounds must be ordered: min {} > max {}", d.min, d.max),
                ));
            }
            if d.initial < d.min || d.initial > d.max {
                return Err(err(
                    format!("{p}.duration.initial"),
                    format!(
                        "must lie within [min, max] = [{}, {}], got {}",
                        d.min, d.max, d.initial
                    ),
                ));
            }
            if ph.stances.is_empty() {
                return Err(err(
                    format!("{p}.stances"),
                    format!(
                        "a phase needs at least one body in stance (bodies: {})",
                        body_names()
                    ),
                ));
            }
            let mut stances = Vec::new();
            for (body_name, target) in &ph.stances {
                let sp = format!("{p}.stances.{body_name}");
                let body = model.contact_index(body_name).ok_or_else(|| {
                    err(
                        sp.clone(),
                        format!(
                            "no contact body '{body_name}' in robot '{}' (it has: {})",
                            model.name,
                            body_names()
                        ),
                    )
                })?;
                finite(&file, &sp, target)?;
                let surface = surface_under(&model, body, target, &surfaces)
                    .map_err(|m| err(sp.clone(), m))?;
                stances.push(Stance {
                    body,
                    target: *target,
                    surface,
                });
            }
            stances.sort_by_key(|s| s.body);
            if let Some(prev) = phases.last() {
                for s in &stances {
                    if let Some(ps) = prev.stance_of(s.body) {
                        if ps.target != s.target {
                            let name = &model.contacts[s.body].name;
                            return Err(err(
                                format!("{p}.stances.{name}"),
                                format!(
                                    "'{name}' stays in stance from phases[{}] but its target \
                                     moves from {:?} to {:?}: a body in contact cannot slide",
                                    k - 1,
                                    ps.target,
                                    s.target
                                ),
                            ));
                        }
                    }
                }
                let same = prev.stances.len() == stances.len()
                    && prev
                        .stances
                        .iter()
                        .zip(&stances)
                        .all(|(a, b)| a.body == b.body);
                if same {
                    return Err(err(
                        format!("{p}.stances"),
                        format!(
                            "same bodies in stance as phases[{}]: consecutive phases must \
                             differ by a contact made or broken (merge them)",
                            k - 1
                        ),
                    ));
                }
            }
            phases.push(Phase {
                intervals: ph.intervals,
                duration: Duration {
                    min: d.min,
                    max: d.max,
                    initial: d.initial,
                },
                stances,
            });
        }
        for (i, e) in planner.exact_instants.iter().enumerate() {
            let f = format!("planner.exact_instants[{i}]");
            let Some(ph) = phases.get(e.phase) else {
                return Err(err(
                    format!("{f}.phase"),
                    format!("no phase {} (the motion has {})", e.phase, phases.len()),
                ));
            };
            if e.interval >= ph.intervals {
                return Err(err(
                    format!("{f}.interval"),
                    format!(
                        "phase {} has {} intervals, got {}",
                        e.phase, ph.intervals, e.interval
                    ),
                ));
            }
            // The interval's end always has its row, and the first interval's start.
            let lowest = if e.interval == 0 {
                -1.0
            } else {
                -1.0 - f64::EPSILON
            };
            if !(e.u.is_finite() && e.u > lowest && e.u < 1.0) {
                return Err(err(
                    format!("{f}.u"),
                    format!(
                        "must lie in {}-1, 1) (the interval's end has a row already), got {}",
                        if e.interval == 0 { "(" } else { "[" },
                        e.u
                    ),
                ));
            }
        }

        Ok(Scenario {
            name: raw.name.clone(),
            description: raw.description.clone(),
            model,
            friction: env.friction,
            surfaces,
            planner,
            phases,
            file: path.to_path_buf(),
            robot_file: robot_path,
            text,
            robot_text,
            robot_ref: raw.robot.clone(),
        })
    }

    pub fn total_intervals(&self) -> usize {
        self.phases.iter().map(|p| p.intervals).sum()
    }
}

/// A setting that must be a positive finite number.
fn positive(file: &str, prefix: &str, name: &str, v: f64) -> Result<()> {
    finite(file, &format!("{prefix}{name}"), &[v])?;
    if v <= 0.0 {
        return Err(Error::input(
            file,
            format!("{prefix}{name}"),
            format!("must be positive, got {v}"),
        ));
    }
    Ok(())
}

fn merge_planner(base: &PlannerFile, o: &PlannerFile) -> PlannerFile {
    PlannerFile {
        case: o.case.or(base.case),
        tangential_weight: o.tangential_weight.or(base.tangential_weight),
        transcription: o.transcription.or(base.transcription),
        taylor_order: o.taylor_order.or(base.taylor_order),
        grid_points: o.grid_points.or(base.grid_points),
        equality_order: o.equality_order.or(base.equality_order),
        base: o.base.or(base.base),
        forces: o.forces.or(base.forces),
        cost: o.cost.or(base.cost),
        clearance: o.clearance.or(base.clearance),
        closure_tolerance: o.closure_tolerance.or(base.closure_tolerance),
        max_iterations: o.max_iterations.or(base.max_iterations),
        degree: o.degree.or(base.degree),
        continuity: o.continuity.or(base.continuity),
        force_degree: o.force_degree.or(base.force_degree),
        curvature: o.curvature.or(base.curvature),
        closure_anchor: o.closure_anchor.or(base.closure_anchor),
        friction_margin: o.friction_margin.or(base.friction_margin),
        boundary_units: o.boundary_units.or(base.boundary_units),
        convexify: o.convexify.or(base.convexify),
        remainder_trust: o.remainder_trust.or(base.remainder_trust),
        exact_instants: o
            .exact_instants
            .clone()
            .or_else(|| base.exact_instants.clone()),
    }
}

/// The surface that carries every contact point of `body` at `target` with the
/// body's normal along the surface's, or why there is none.
fn surface_under(
    model: &Model,
    body: usize,
    target: &[f64; 3],
    surfaces: &[Surface],
) -> std::result::Result<usize, String> {
    let c = &model.contacts[body];
    let (s, co) = target[2].sin_cos();
    let points: Vec<[f64; 2]> = c
        .points
        .iter()
        .map(|&x| [target[0] + co * x, target[1] + s * x])
        .collect();
    let mut best: Option<(f64, usize)> = None;
    for (i, surf) in surfaces.iter().enumerate() {
        let angle_err = wrap_angle(target[2] - surf.angle());
        let off = points
            .iter()
            .map(|p| surf.distance_to_segment(*p))
            .fold(0.0, f64::max);
        if off <= ON_SURFACE_TOLERANCE && angle_err.abs() <= ON_SURFACE_TOLERANCE {
            return Ok(i);
        }
        let score = off + angle_err.abs();
        if best.is_none_or(|(b, _)| score < b) {
            best = Some((score, i));
        }
    }
    let (_, i) = best.expect("at least one surface");
    let surf = &surfaces[i];
    let off = points
        .iter()
        .map(|p| surf.distance_to_segment(*p))
        .fold(0.0, f64::max);
    Err(if off > ON_SURFACE_TOLERANCE {
        format!(
            "target {:?} puts contact points of '{}' {:.3e} m off the nearest surface '{}' \
             (every contact point must lie on a surface)",
            target, c.name, off, surf.name
        )
    } else {
        format!(
            "target angle {} does not match surface '{}' (its angle is {:.6} rad, modulo 2π): \
             the body's normal must be the surface's",
            target[2],
            surf.name,
            surf.angle()
        )
    })
}

/// Angle wrapped to (−π, π].
pub fn wrap_angle(a: f64) -> f64 {
    let mut r = a.rem_euclid(2.0 * std::f64::consts::PI);
    if r > std::f64::consts::PI {
        r -= 2.0 * std::f64::consts::PI;
    }
    r
}
