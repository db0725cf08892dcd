//! Every topic of a log (DESIGN.md, "MCAP topics") with its JSON Schema.

use serde_json::{json, Value};

pub struct Topic {
    pub name: &'static str,
    pub schema_name: &'static str,
    pub schema: fn() -> Value,
}

fn num() -> Value {
    json!({"type": "number"})
}
fn int() -> Value {
    json!({"type": "integer", "minimum": 0})
}
fn nums() -> Value {
    json!({"type": "array", "items": {"type": "number"}})
}
fn pose() -> Value {
    json!({"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3})
}
fn vec2() -> Value {
    json!({"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 2})
}
fn object(props: Value, required: &[&str]) -> Value {
    json!({"type": "object", "properties": props, "required": required})
}
fn schema(title: &str, props: Value, required: &[&str]) -> Value {
    let mut s = object(props, required);
    s["$schema"] = json!("https://json-schema.org/draft/2020-12/schema");
    s["title"] = json!(title);
    s
}

fn robot() -> Value {
    schema(
        "multicontact.Robot",
        json!({
            "name": {"type": "string"}, "base": {"type": "string"},
            "gravity": num(), "friction": num(),
            "links": {"type": "array", "items": object(json!({
                "name": {"type": "string"}, "parent": {"type": "string"},
                "mass": num(), "com": vec2(), "inertia": num(), "shape": {}
            }), &["name", "parent", "mass", "com", "inertia"])},
            "joints": {"type": "array", "items": object(json!({
                "name": {"type": "string"}, "parent": {"type": "string"}, "child": {"type": "string"},
                "origin": vec2(), "offset": num(), "position": vec2(), "velocity": num(), "torque": num()
            }), &["name", "parent", "child", "origin", "offset", "position", "velocity", "torque"])},
            "contacts": {"type": "array", "items": object(json!({
                "name": {"type": "string"}, "link": {"type": "string"}, "frame": pose(), "points": nums()
            }), &["name", "link", "frame", "points"])},
            "surfaces": {"type": "array", "items": object(json!({
                "name": {"type": "string"}, "from": vec2(), "to": vec2()
            }), &["name", "from", "to"])},
            "phases": {"type": "array", "items": object(json!({
                "start": num(), "end": num(), "stances": {"type": "object", "additionalProperties": pose()}
            }), &["start", "end", "stances"])}
        }),
        &[
            "name", "base", "gravity", "friction", "links", "joints", "contacts", "surfaces",
            "phases",
        ],
    )
}

fn state() -> Value {
    schema(
        "multicontact.State",
        json!({"t": num(), "phase": int(), "base": pose(), "base_velocity": pose(),
               "base_acceleration": pose(), "q": nums(), "qd": nums(), "qdd": nums()}),
        &[
            "t",
            "phase",
            "base",
            "base_velocity",
            "base_acceleration",
            "q",
            "qd",
            "qdd",
        ],
    )
}

fn torques() -> Value {
    schema(
        "multicontact.Torques",
        json!({"t": num(), "tau": nums(), "feedback": nums()}),
        &["t", "tau"],
    )
}

fn contacts() -> Value {
    schema(
        "multicontact.Contacts",
        json!({"t": num(), "points": {"type": "array", "items": object(json!({
            "body": {"type": "string"}, "point": int(), "position": vec2(), "force": vec2(),
            "normal": num(), "tangential": num(), "margin": num(),
            "link": {"type": "string"}, "surface": {"type": "string"}
        }), &["body", "point", "position", "force", "normal", "tangential", "margin"])}}),
        &["t", "points"],
    )
}

fn links() -> Value {
    schema(
        "multicontact.Links",
        json!({"t": num(), "poses": {"type": "array", "items": pose()}}),
        &["t", "poses"],
    )
}

fn drift() -> Value {
    schema(
        "multicontact.Drift",
        json!({"t": num(), "base_position": num(), "base_angle": num(), "joint": num(), "joints": nums()}),
        &["t", "base_position", "base_angle", "joint", "joints"],
    )
}

fn validation_contacts() -> Value {
    schema(
        "multicontact.ContactValidation",
        json!({"t": num(), "bodies": {"type": "array", "items": object(json!({
            "body": {"type": "string"}, "slip": num(), "separation": num(),
            "simulated_margin": num(), "planned_margin": num(),
            "simulated_force": vec2(), "planned_force": vec2(),
            "arriving": {"type": "boolean"}
        }), &["body", "slip", "separation", "simulated_margin", "planned_margin"])},
        "unplanned": {"type": "array", "items": {"type": "string"}}}),
        &["t", "bodies", "unplanned"],
    )
}

fn segments() -> Value {
    schema(
        "multicontact.Segment",
        json!({"start": num(), "end": num(), "kind": {"enum": ["window", "phase"]},
               "base_position": num(), "base_angle": num(), "joint": num(),
               "slip": num(), "separation": num(), "min_simulated_margin": num(),
               "longest_unloaded": num(),
               "ideal_engine": {"type": "object", "properties": {
                   "base_position": num(), "base_angle": num(), "joint": num()}}}),
        &[
            "start",
            "end",
            "kind",
            "base_position",
            "base_angle",
            "joint",
        ],
    )
}

fn iterations() -> Value {
    schema(
        "multicontact.SolverIteration",
        json!({"iteration": int(), "cost": num(), "violation": num(), "step": num(),
               "radius": num(), "penalty": num(), "seconds": num(), "accepted": {"type": "boolean"}}),
        &[
            "iteration",
            "cost",
            "violation",
            "step",
            "radius",
            "seconds",
        ],
    )
}

fn summary() -> Value {
    schema(
        "multicontact.Summary",
        json!({"command": {"type": "string"}, "ended": {"type": "string"},
               "status": {"type": "string"}, "metrics": {"type": "object"},
               "thresholds": {"type": "object"}, "verdict": {"type": "object"},
               "versions": {"type": "object"}}),
        &["command", "ended", "status", "versions"],
    )
}

/// The well-known Foxglove schema (JSON encoding), trimmed to the primitives used.
fn scene_update() -> Value {
    let color = object(
        json!({"r": num(), "g": num(), "b": num(), "a": num()}),
        &["r", "g", "b", "a"],
    );
    let v3 = object(
        json!({"x": num(), "y": num(), "z": num()}),
        &["x", "y", "z"],
    );
    let quat = object(
        json!({"x": num(), "y": num(), "z": num(), "w": num()}),
        &["x", "y", "z", "w"],
    );
    let pose = object(
        json!({"position": v3, "orientation": quat}),
        &["position", "orientation"],
    );
    let time = object(json!({"sec": int(), "nsec": int()}), &["sec", "nsec"]);
    schema(
        "foxglove.SceneUpdate",
        json!({
            "deletions": {"type": "array", "items": object(json!({
                "timestamp": time, "type": int(), "id": {"type": "string"}}), &["timestamp", "type", "id"])},
            "entities": {"type": "array", "items": object(json!({
                "timestamp": time, "frame_id": {"type": "string"}, "id": {"type": "string"},
                "lifetime": time, "frame_locked": {"type": "boolean"},
                "metadata": {"type": "array"}, "arrows": {"type": "array", "items": object(json!({
                    "pose": pose, "shaft_length": num(), "shaft_diameter": num(),
                    "head_length": num(), "head_diameter": num(), "color": color}),
                    &["pose", "shaft_length", "shaft_diameter", "head_length", "head_diameter", "color"])},
                "cubes": {"type": "array"}, "spheres": {"type": "array"}, "cylinders": {"type": "array"},
                "lines": {"type": "array", "items": object(json!({
                    "type": int(), "pose": pose, "thickness": num(), "scale_invariant": {"type": "boolean"},
                    "points": {"type": "array", "items": v3}, "color": color,
                    "colors": {"type": "array"}, "indices": {"type": "array"}}),
                    &["type", "pose", "thickness", "scale_invariant", "points", "color", "colors", "indices"])},
                "triangles": {"type": "array"}, "texts": {"type": "array"}, "models": {"type": "array"}
            }), &["timestamp", "frame_id", "id", "lifetime", "frame_locked", "metadata", "arrows",
                  "cubes", "spheres", "cylinders", "lines", "triangles", "texts", "models"])}
        }),
        &["deletions", "entities"],
    )
}

pub const ROBOT: Topic = Topic {
    name: "/robot",
    schema_name: "multicontact.Robot",
    schema: robot,
};
pub const PLAN_STATE: Topic = Topic {
    name: "/plan/state",
    schema_name: "multicontact.State",
    schema: state,
};
pub const PLAN_TORQUES: Topic = Topic {
    name: "/plan/torques",
    schema_name: "multicontact.Torques",
    schema: torques,
};
pub const PLAN_CONTACTS: Topic = Topic {
    name: "/plan/contacts",
    schema_name: "multicontact.Contacts",
    schema: contacts,
};
pub const PLAN_LINKS: Topic = Topic {
    name: "/plan/links",
    schema_name: "multicontact.Links",
    schema: links,
};
pub const SIM_STATE: Topic = Topic {
    name: "/sim/state",
    schema_name: "multicontact.State",
    schema: state,
};
pub const SIM_TORQUES: Topic = Topic {
    name: "/sim/torques",
    schema_name: "multicontact.Torques",
    schema: torques,
};
pub const SIM_CONTACTS: Topic = Topic {
    name: "/sim/contacts",
    schema_name: "multicontact.Contacts",
    schema: contacts,
};
pub const SIM_LINKS: Topic = Topic {
    name: "/sim/links",
    schema_name: "multicontact.Links",
    schema: links,
};
pub const DRIFT: Topic = Topic {
    name: "/validation/drift",
    schema_name: "multicontact.Drift",
    schema: drift,
};
pub const VALIDATION_CONTACTS: Topic = Topic {
    name: "/validation/contacts",
    schema_name: "multicontact.ContactValidation",
    schema: validation_contacts,
};
pub const SEGMENTS: Topic = Topic {
    name: "/validation/segments",
    schema_name: "multicontact.Segment",
    schema: segments,
};
pub const ITERATIONS: Topic = Topic {
    name: "/solver/iterations",
    schema_name: "multicontact.SolverIteration",
    schema: iterations,
};
pub const SUMMARY: Topic = Topic {
    name: "/summary",
    schema_name: "multicontact.Summary",
    schema: summary,
};
pub const SCENE: Topic = Topic {
    name: "/scene",
    schema_name: "foxglove.SceneUpdate",
    schema: scene_update,
};

pub const ALL: [&Topic; 15] = [
    &ROBOT,
    &PLAN_STATE,
    &PLAN_TORQUES,
    &PLAN_CONTACTS,
    &PLAN_LINKS,
    &SIM_STATE,
    &SIM_TORQUES,
    &SIM_CONTACTS,
    &SIM_LINKS,
    &DRIFT,
    &VALIDATION_CONTACTS,
    &SEGMENTS,
    &ITERATIONS,
    &SUMMARY,
    &SCENE,
];
