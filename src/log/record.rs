//! What goes into a log: the robot and scenario, the plan sampled at a fixed rate, the
//! replay at every step, solver iterations, the Foxglove scene and the summary.

use super::topics;
use super::writer::{nanos, Log};
use crate::error::Error;
use crate::metrics::step::margin;
use crate::model::kinematics::forward_kinematics;
use crate::model::robot::Shape;
use crate::model::{Scenario, Workspace};
use crate::planner::PlanFile;
use crate::sim::reference::{Reference, Sample};
use crate::sim::replay::Run;
use crate::solver::Iteration;
use serde_json::{json, Value};
use std::collections::BTreeMap;

/// The metadata record that holds the plan (DESIGN.md, "The plan in the log").
pub const PLAN_METADATA: &str = "multicontact.plan";
pub const SETTINGS_METADATA: &str = "multicontact.settings";

pub fn versions() -> Value {
    json!({"multicontact": env!("CARGO_PKG_VERSION"), "mcap_format": "json+jsonschema"})
}

/// The plan (texts, settings, P), settings and versions, the scenario and robot files
/// as attachments, and `/robot`.
pub fn write_setup(
    log: &mut Log,
    pf: &PlanFile,
    reference: &Reference,
    settings: Value,
) -> Result<(), Error> {
    let sc = reference.scenario();
    let plan_json = serde_json::to_string(pf).map_err(|e| Error::Internal(e.to_string()))?;
    log.metadata(
        PLAN_METADATA,
        BTreeMap::from([("plan".to_string(), plan_json)]),
    )?;
    let mut s = BTreeMap::new();
    s.insert("settings".to_string(), settings.to_string());
    s.insert("versions".to_string(), versions().to_string());
    s.insert(
        "planner".to_string(),
        serde_json::to_string(&sc.planner).unwrap_or_default(),
    );
    log.metadata(SETTINGS_METADATA, s)?;
    let scenario_name = sc
        .file
        .file_name()
        .map_or("scenario.toml".into(), |n| n.to_string_lossy().into_owned());
    log.attach(&scenario_name, "application/toml", sc.text.as_bytes())?;
    log.attach(&sc.robot_ref, "application/toml", sc.robot_text.as_bytes())?;
    log.write(&topics::ROBOT, 0, &robot_message(sc, reference))
}

fn shape_json(s: &Shape) -> Value {
    serde_json::to_value(s).unwrap_or(Value::Object(Default::default()))
}

pub fn robot_message(sc: &Scenario, reference: &Reference) -> Value {
    let m = &sc.model;
    let links: Vec<Value> = m
        .links
        .iter()
        .map(|l| {
            let mut v = json!({
                "name": l.name,
                "parent": l.parent.map_or(String::new(), |p| m.links[p].name.clone()),
                "mass": l.mass, "com": l.com, "inertia": l.inertia,
            });
            if let Some(s) = &l.shape {
                v["shape"] = shape_json(s);
            }
            v
        })
        .collect();
    let joints: Vec<Value> = m
        .joints
        .iter()
        .map(|j| {
            json!({"name": j.name, "parent": m.links[j.parent].name, "child": m.links[j.child].name,
                   "origin": j.origin, "offset": j.offset, "position": j.position,
                   "velocity": j.velocity, "torque": j.torque})
        })
        .collect();
    let contacts: Vec<Value> = m
        .contacts
        .iter()
        .map(|c| json!({"name": c.name, "link": m.links[c.link].name, "frame": c.frame, "points": c.points}))
        .collect();
    let surfaces: Vec<Value> = sc
        .surfaces
        .iter()
        .map(|s| json!({"name": s.name, "from": s.from, "to": s.to}))
        .collect();
    let phases: Vec<Value> = sc
        .phases
        .iter()
        .zip(
            reference
                .phase_starts()
                .iter()
                .zip(reference.phase_durations()),
        )
        .map(|(ph, (&a, &d))| {
            let st: serde_json::Map<String, Value> = ph
                .stances
                .iter()
                .map(|s| (m.contacts[s.body].name.clone(), json!(s.target)))
                .collect();
            json!({"start": a, "end": a + d, "stances": st})
        })
        .collect();
    json!({"name": m.name, "scenario": sc.name, "base": m.links[m.base].name, "gravity": m.gravity,
           "friction": sc.friction, "links": links, "joints": joints, "contacts": contacts,
           "surfaces": surfaces, "phases": phases})
}

fn link_poses(sc: &Scenario, ws: &mut Workspace<f64>, q: &[f64]) -> Vec<[f64; 3]> {
    crate::sim::world::link_poses(&sc.model, ws, q)
}

fn state_message(t: f64, phase: usize, q: &[f64], qd: &[f64], qdd: &[f64]) -> Value {
    json!({"t": t, "phase": phase, "base": &q[..3], "base_velocity": &qd[..3],
           "base_acceleration": &qdd[..3], "q": &q[3..], "qd": &qd[3..], "qdd": &qdd[3..]})
}

fn plan_contacts_message(sc: &Scenario, s: &Sample) -> Value {
    let m = &sc.model;
    let points: Vec<Value> = s
        .points
        .iter()
        .map(|p| {
            json!({"body": m.contacts[p.body].name, "point": p.point, "position": p.pos,
                   "force": p.force, "normal": p.normal, "tangential": p.tangential,
                   "margin": margin(sc.friction, p.normal, p.tangential)})
        })
        .collect();
    json!({"t": s.t, "points": points})
}

/// The plan at `rate` Hz from 0 to its end: `/plan/*` and the plan's half of `/scene`.
pub fn write_plan(
    log: &mut Log,
    reference: &mut Reference,
    rate: f64,
    scene_rate: f64,
) -> Result<(), Error> {
    let sc = reference.scenario().clone();
    let mut ws = Workspace::new(&sc.model);
    let d = reference.duration();
    let n = (d * rate).floor() as usize;
    let scene_every = (rate / scene_rate).round().max(1.0) as usize;
    for k in 0..=n {
        let t = (k as f64 / rate).min(d);
        let s = reference.sample(t);
        let ns = nanos(t);
        log.write(
            &topics::PLAN_STATE,
            ns,
            &state_message(t, s.phase, &s.q, &s.qd, &s.qdd),
        )?;
        log.write(&topics::PLAN_TORQUES, ns, &json!({"t": t, "tau": s.tau}))?;
        log.write(&topics::PLAN_CONTACTS, ns, &plan_contacts_message(&sc, &s))?;
        let poses = link_poses(&sc, &mut ws, &s.q);
        log.write(&topics::PLAN_LINKS, ns, &json!({"t": t, "poses": poses}))?;
        if k % scene_every == 0 {
            let forces: Vec<([f64; 2], [f64; 2])> =
                s.points.iter().map(|p| (p.pos, p.force)).collect();
            log.write(
                &topics::SCENE,
                ns,
                &scene(&sc, t, "plan", &poses, &forces, [0.2, 0.4, 1.0]),
            )?;
        }
    }
    Ok(())
}

/// The whole-motion replay, every step: `/sim/*`, `/validation/*` and the replay's
/// half of `/scene`.
pub fn write_run(
    log: &mut Log,
    sc: &Scenario,
    run: &Run,
    scene_rate: f64,
    dt: f64,
) -> Result<(), Error> {
    let m = &sc.model;
    let mut ws = Workspace::new(m);
    let scene_every = (1.0 / (scene_rate * dt)).round().max(1.0) as usize;
    let mut prev_qd: Option<Vec<f64>> = None;
    for (k, s) in run.steps.iter().enumerate() {
        let ns = nanos(s.t);
        let qdd: Vec<f64> = match &prev_qd {
            Some(p) => s.qd.iter().zip(p).map(|(a, b)| (a - b) / dt).collect(),
            None => vec![0.0; s.qd.len()],
        };
        log.write(
            &topics::SIM_STATE,
            ns,
            &state_message(s.t, s.phase, &s.q, &s.qd, &qdd),
        )?;
        prev_qd = Some(s.qd.clone());
        log.write(
            &topics::SIM_TORQUES,
            ns,
            &json!({"t": s.t, "tau": s.tau, "feedback": s.feedback}),
        )?;
        let phase = &sc.phases[s.phase];
        let points: Vec<Value> = s
            .contacts
            .iter()
            .map(|c| {
                // Components along the stance target when the body is in stance, else
                // along the surface touched.
                let angle = c
                    .body
                    .and_then(|b| phase.stance_of(b))
                    .map_or(sc.surfaces[c.surface].angle(), |st| st.target[2]);
                let (sn, cs) = angle.sin_cos();
                let normal = -sn * c.force[0] + cs * c.force[1];
                let tangential = cs * c.force[0] + sn * c.force[1];
                json!({"body": c.body.map_or(String::new(), |b| m.contacts[b].name.clone()),
                       "point": 0, "link": m.links[c.link].name, "surface": sc.surfaces[c.surface].name,
                       "position": c.position, "force": c.force, "normal": normal,
                       "tangential": tangential, "margin": margin(sc.friction, normal, tangential)})
            })
            .collect();
        log.write(
            &topics::SIM_CONTACTS,
            ns,
            &json!({"t": s.t, "points": points}),
        )?;
        forward_kinematics(m, &mut ws, &s.q);
        let poses = link_poses(sc, &mut ws, &s.q);
        log.write(&topics::SIM_LINKS, ns, &json!({"t": s.t, "poses": poses}))?;
        let mm = &s.metrics;
        log.write(
            &topics::DRIFT,
            ns,
            &json!({"t": s.t, "base_position": mm.base_position, "base_angle": mm.base_angle,
                    "joint": mm.joint, "joints": mm.joints}),
        )?;
        let bodies: Vec<Value> = mm
            .bodies
            .iter()
            .map(|b| {
                json!({"body": m.contacts[b.body].name, "slip": b.slip, "separation": b.separation,
                       "simulated_margin": b.simulated_margin, "planned_margin": b.planned_margin,
                       "simulated_force": b.simulated, "planned_force": b.planned,
                       "arriving": b.arriving})
            })
            .collect();
        let unplanned: Vec<&str> = mm
            .unplanned
            .iter()
            .map(|&l| m.links[l].name.as_str())
            .collect();
        log.write(
            &topics::VALIDATION_CONTACTS,
            ns,
            &json!({"t": s.t, "bodies": bodies, "unplanned": unplanned}),
        )?;
        if k % scene_every == 0 {
            let forces: Vec<([f64; 2], [f64; 2])> =
                s.contacts.iter().map(|c| (c.position, c.force)).collect();
            log.write(
                &topics::SCENE,
                ns,
                &scene(sc, s.t, "sim", &poses, &forces, [1.0, 0.5, 0.1]),
            )?;
        }
    }
    Ok(())
}

pub fn write_iteration(log: &mut Log, it: &Iteration) -> Result<(), Error> {
    log.write(
        &topics::ITERATIONS,
        nanos(it.seconds),
        &json!({"iteration": it.iteration, "cost": it.cost, "violation": it.violation,
                "step": it.step, "radius": it.radius, "penalty": it.penalty,
                "seconds": it.seconds, "accepted": it.accepted}),
    )
}

pub fn write_segments(
    log: &mut Log,
    segs: &[crate::metrics::summary::SegmentSummary],
) -> Result<(), Error> {
    for s in segs {
        let mut m = json!({"start": s.start, "end": s.end, "kind": if s.phase.is_some() { "phase" } else { "window" },
                    "base_position": s.base_position, "base_angle": s.base_angle, "joint": s.joint,
                    "slip": s.contacts.slip, "separation": s.contacts.separation,
                    "min_simulated_margin": s.contacts.min_simulated_margin,
                    "longest_unloaded": s.contacts.longest_unloaded});
        if let Some(d) = s.ideal_engine {
            m["ideal_engine"] = json!(d);
        }
        log.write(&topics::SEGMENTS, nanos(s.end), &m)?;
    }
    Ok(())
}

/// A set of replays: the whole-motion run at every step, then every segment's summary.
pub fn write_replays(
    log: &mut Log,
    sc: &Scenario,
    r: &crate::sim::replays::Replays,
    scene_rate: f64,
    dt: f64,
) -> Result<(), Error> {
    write_run(log, sc, &r.whole_run, scene_rate, dt)?;
    write_segments(log, &r.windows)?;
    write_segments(log, &r.phases)
}

/// `/summary`: how the run ended, with whatever metrics and verdicts it has.
pub fn write_summary(log: &mut Log, t: f64, mut summary: Value) -> Result<(), Error> {
    summary["versions"] = versions();
    log.write(&topics::SUMMARY, nanos(t), &summary)
}

fn v3(x: f64, y: f64) -> Value {
    json!({"x": x, "y": y, "z": 0.0})
}

fn line(points: Vec<Value>, rgb: [f64; 3], thickness: f64) -> Value {
    json!({"type": 0, "pose": {"position": v3(0.0, 0.0), "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}},
           "thickness": thickness, "scale_invariant": false, "points": points,
           "color": {"r": rgb[0], "g": rgb[1], "b": rgb[2], "a": 1.0}, "colors": [], "indices": []})
}

/// A `foxglove.SceneUpdate` in the x-y plane: the robot's link shapes at `poses`, the
/// surfaces, and force arrows (1 mm per N... scaled to 1 m per robot weight).
pub fn scene(
    sc: &Scenario,
    t: f64,
    id: &str,
    poses: &[[f64; 3]],
    forces: &[([f64; 2], [f64; 2])],
    rgb: [f64; 3],
) -> Value {
    let m = &sc.model;
    let mut lines = Vec::new();
    for (l, pose) in m.links.iter().zip(poses) {
        let (s, c) = pose[2].sin_cos();
        let w = |p: [f64; 2]| v3(pose[0] + c * p[0] - s * p[1], pose[1] + s * p[0] + c * p[1]);
        match l.shape {
            Some(Shape::Capsule { from, to, radius }) => {
                lines.push(line(vec![w(from), w(to)], rgb, 2.0 * radius))
            }
            Some(shape @ Shape::Box { .. }) => {
                let (mut pts, _) = shape.support_points();
                pts.push(pts[0]);
                lines.push(line(pts.into_iter().map(w).collect(), rgb, 0.01));
            }
            None => {}
        }
    }
    for s in &sc.surfaces {
        lines.push(line(
            vec![v3(s.from[0], s.from[1]), v3(s.to[0], s.to[1])],
            [0.5, 0.5, 0.5],
            0.02,
        ));
    }
    let weight = (m.total_mass() * m.gravity).max(1.0);
    let arrows: Vec<Value> = forces
        .iter()
        .filter(|(_, f)| f[0].hypot(f[1]) > 1e-9)
        .map(|(p, f)| {
            let len = f[0].hypot(f[1]) / weight;
            let a = f[1].atan2(f[0]) / 2.0;
            json!({"pose": {"position": v3(p[0], p[1]), "orientation": {"x": 0.0, "y": 0.0, "z": a.sin(), "w": a.cos()}},
                   "shaft_length": len, "shaft_diameter": 0.01, "head_length": 0.03, "head_diameter": 0.03,
                   "color": {"r": rgb[0], "g": rgb[1], "b": rgb[2], "a": 1.0}})
        })
        .collect();
    let ns = nanos(t);
    let stamp = json!({"sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000});
    json!({"deletions": [], "entities": [{
        "timestamp": stamp, "frame_id": "world", "id": id, "lifetime": {"sec": 0, "nsec": 0},
        "frame_locked": false, "metadata": [], "arrows": arrows, "cubes": [], "spheres": [],
        "cylinders": [], "lines": lines, "triangles": [], "texts": [], "models": []}]})
}
