//! The robot: its file format (DESIGN.md, "Robot file") and the validated, immutable
//! model that kinematics and dynamics read.

use super::toml_file;
use crate::error::{finite, names, Error, Result};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::path::Path;

// ---------------------------------------------------------------- the file, as written

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RobotFile {
    pub name: String,
    pub base: String,
    pub links: Vec<LinkFile>,
    #[serde(default)]
    pub contacts: Vec<ContactFile>,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct LinkFile {
    pub name: String,
    pub parent: Option<String>,
    pub mass: f64,
    pub com: [f64; 2],
    pub inertia: f64,
    pub shape: Option<Shape>,
    pub joint: Option<JointFile>,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct JointFile {
    pub name: String,
    pub origin: [f64; 2],
    #[serde(default)]
    pub offset: f64,
    pub position: [f64; 2],
    pub velocity: f64,
    pub torque: f64,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ContactFile {
    pub name: String,
    pub link: String,
    pub frame: [f64; 3],
    pub points: Vec<f64>,
}

/// A link's geometry in its own frame: drawing, collision in the replay, clearance.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase", deny_unknown_fields)]
pub enum Shape {
    Capsule {
        from: [f64; 2],
        to: [f64; 2],
        radius: f64,
    },
    Box {
        center: [f64; 2],
        size: [f64; 2],
        #[serde(default)]
        angle: f64,
    },
}

impl Shape {
    /// Points of the shape's outline that bound its extent along any direction, with
    /// the radius to add (capsule ends and radius; box corners and 0).
    pub fn support_points(&self) -> (Vec<[f64; 2]>, f64) {
        match *self {
            Shape::Capsule { from, to, radius } => (vec![from, to], radius),
            Shape::Box {
                center,
                size,
                angle,
            } => {
                let (s, c) = angle.sin_cos();
                let (hw, hh) = (size[0] / 2.0, size[1] / 2.0);
                let corners = [(-hw, -hh), (hw, -hh), (hw, hh), (-hw, hh)]
                    .iter()
                    .map(|&(x, y)| [center[0] + c * x - s * y, center[1] + s * x + c * y])
                    .collect();
                (corners, 0.0)
            }
        }
    }
}

// ---------------------------------------------------------------- the validated model

#[derive(Debug, Clone)]
pub struct Link {
    pub name: String,
    pub parent: Option<usize>,
    /// The joint whose child this link is (`None` for the base).
    pub joint: Option<usize>,
    pub mass: f64,
    pub com: [f64; 2],
    pub inertia: f64,
    pub shape: Option<Shape>,
}

#[derive(Debug, Clone)]
pub struct Joint {
    pub name: String,
    pub parent: usize,
    pub child: usize,
    pub origin: [f64; 2],
    pub offset: f64,
    pub position: [f64; 2],
    pub velocity: f64,
    pub torque: f64,
}

#[derive(Debug, Clone)]
pub struct ContactBody {
    pub name: String,
    pub link: usize,
    /// Contact frame in the link frame: x, y, angle. Its y axis is the outward normal.
    pub frame: [f64; 3],
    /// Contact points on the frame's x axis (m).
    pub points: Vec<f64>,
}

/// The immutable robot model. Links, joints and contacts keep the file's order (every
/// array in logs and summaries follows it); `order` is a parent-before-child traversal
/// for the recursive algorithms.
#[derive(Debug, Clone)]
pub struct Model {
    pub name: String,
    pub base: usize,
    pub links: Vec<Link>,
    pub joints: Vec<Joint>,
    pub contacts: Vec<ContactBody>,
    /// m/s², along −y. Set from the scenario's environment (9.81 when loaded alone).
    pub gravity: f64,
    /// Links in parent-before-child order, base first.
    pub order: Vec<usize>,
    /// For each link, the joints on the path from the base to it (its supporting joints).
    pub support: Vec<Vec<usize>>,
    /// The file this model was read from, for messages.
    pub file: String,
}

impl Model {
    /// Number of joints `n`; the generalised coordinates are `n + 3`.
    pub fn n_joints(&self) -> usize {
        self.joints.len()
    }
    pub fn dof(&self) -> usize {
        self.joints.len() + 3
    }
    pub fn total_mass(&self) -> f64 {
        self.links.iter().map(|l| l.mass).sum()
    }
    pub fn contact_index(&self, name: &str) -> Option<usize> {
        self.contacts.iter().position(|c| c.name == name)
    }
    pub fn with_gravity(mut self, g: f64) -> Self {
        self.gravity = g;
        self
    }

    pub fn load(path: &Path) -> Result<Model> {
        let text = toml_file::read_text(path)?;
        Model::from_str(&path.display().to_string(), &text)
    }

    /// Parses and validates a robot file's text; `file` names it in errors.
    pub fn from_str(file: &str, text: &str) -> Result<Model> {
        let raw: RobotFile = toml_file::parse(file, text)?;
        Model::from_file(file, &raw)
    }

    pub fn from_file(file: &str, raw: &RobotFile) -> Result<Model> {
        let err = |path: String, msg: String| Error::input(file, path, msg);
        if raw.links.is_empty() {
            return Err(err("links".into(), "the robot has no links".into()));
        }
        let mut index: HashMap<&str, usize> = HashMap::new();
        for (i, l) in raw.links.iter().enumerate() {
            let p = format!("links[{i}]");
            if l.name.is_empty() {
                return Err(err(format!("{p}.name"), "must not be empty".into()));
            }
            if index.insert(&l.name, i).is_some() {
                return Err(err(
                    format!("{p}.name"),
                    format!("duplicate link name '{}'", l.name),
                ));
            }
            finite(file, &format!("{p}.mass"), &[l.mass])?;
            finite(file, &format!("{p}.com"), &l.com)?;
            finite(file, &format!("{p}.inertia"), &[l.inertia])?;
            if l.mass <= 0.0 {
                return Err(err(
                    format!("{p}.mass"),
                    format!("must be positive (kg), got {}", l.mass),
                ));
            }
            if l.inertia <= 0.0 {
                return Err(err(
                    format!("{p}.inertia"),
                    format!("must be positive (kg m²), got {}", l.inertia),
                ));
            }
            if let Some(shape) = &l.shape {
                check_shape(file, &format!("{p}.shape"), shape)?;
            }
        }
        let link_names = || names(raw.links.iter().map(|l| l.name.as_str()));
        let base = *index.get(raw.base.as_str()).ok_or_else(|| {
            err(
                "base".into(),
                format!("no link '{}' (links: {})", raw.base, link_names()),
            )
        })?;

        // Parents, joints, and exactly one root: the base.
        let mut links = Vec::with_capacity(raw.links.len());
        let mut joints = Vec::new();
        let mut joint_names: HashMap<&str, usize> = HashMap::new();
        for (i, l) in raw.links.iter().enumerate() {
            let p = format!("links[{i}]");
            if i == base {
                if let Some(parent) = &l.parent {
                    return Err(err(
                        format!("{p}.parent"),
                        format!(
                            "the base link '{}' must have no parent, got '{parent}'",
                            l.name
                        ),
                    ));
                }
                if l.joint.is_some() {
                    return Err(err(
                        format!("{p}.joint"),
                        format!(
                            "the base link '{}' is free-floating and has no joint",
                            l.name
                        ),
                    ));
                }
                links.push(Link {
                    name: l.name.clone(),
                    parent: None,
                    joint: None,
                    mass: l.mass,
                    com: l.com,
                    inertia: l.inertia,
                    shape: l.shape,
                });
                continue;
            }
            let parent_name = l.parent.as_ref().ok_or_else(|| {
                err(
                    format!("{p}.parent"),
                    format!(
                        "link '{}' has no parent, but only the base '{}' may be a root",
                        l.name, raw.base
                    ),
                )
            })?;
            let parent = *index.get(parent_name.as_str()).ok_or_else(|| {
                err(
                    format!("{p}.parent"),
                    format!("no link '{parent_name}' (links: {})", link_names()),
                )
            })?;
            if parent == i {
                return Err(err(
                    format!("{p}.parent"),
                    "a link cannot be its own parent".into(),
                ));
            }
            let j = l.joint.as_ref().ok_or_else(|| {
                err(
                    format!("{p}.joint"),
                    format!("link '{}' has a parent and needs a joint", l.name),
                )
            })?;
            let jp = format!("{p}.joint");
            if j.name.is_empty() {
                return Err(err(format!("{jp}.name"), "must not be empty".into()));
            }
            if joint_names.insert(&j.name, i).is_some() {
                return Err(err(
                    format!("{jp}.name"),
                    format!("duplicate joint name '{}'", j.name),
                ));
            }
            finite(file, &format!("{jp}.origin"), &j.origin)?;
            finite(file, &format!("{jp}.offset"), &[j.offset])?;
            finite(file, &format!("{jp}.position"), &j.position)?;
            finite(file, &format!("{jp}.velocity"), &[j.velocity])?;
            finite(file, &format!("{jp}.torque"), &[j.torque])?;
            if j.position[0] >= j.position[1] {
                return Err(err(
                    format!("{jp}.position"),
                    format!(
                        "bounds must be ordered [min, max] with min < max, got [{}, {}]",
                        j.position[0], j.position[1]
                    ),
                ));
            }
            if j.velocity <= 0.0 {
                return Err(err(
                    format!("{jp}.velocity"),
                    format!("must be a positive magnitude (rad/s), got {}", j.velocity),
                ));
            }
            if j.torque <= 0.0 {
                return Err(err(
                    format!("{jp}.torque"),
                    format!("must be a positive magnitude (N m), got {}", j.torque),
                ));
            }
            links.push(Link {
                name: l.name.clone(),
                parent: Some(parent),
                joint: Some(joints.len()),
                mass: l.mass,
                com: l.com,
                inertia: l.inertia,
                shape: l.shape,
            });
            joints.push(Joint {
                name: j.name.clone(),
                parent,
                child: i,
                origin: j.origin,
                offset: j.offset,
                position: j.position,
                velocity: j.velocity,
                torque: j.torque,
            });
        }

        // Connected tree: every link reaches the base without a cycle.
        let mut order = vec![base];
        let mut k = 0;
        while k < order.len() {
            let p = order[k];
            for (i, l) in links.iter().enumerate() {
                if l.parent == Some(p) {
                    order.push(i);
                }
            }
            k += 1;
        }
        if order.len() != links.len() {
            let lost = (0..links.len()).find(|i| !order.contains(i)).unwrap_or(0);
            return Err(err(
                format!("links[{lost}].parent"),
                format!(
                    "link '{}' is not connected to the base '{}' (its parents form a cycle)",
                    links[lost].name, raw.base
                ),
            ));
        }
        let mut support = vec![Vec::new(); links.len()];
        for &i in &order[1..] {
            let parent = links[i].parent.expect("non-base link has a parent");
            let mut s = support[parent].clone();
            s.push(links[i].joint.expect("non-base link has a joint"));
            support[i] = s;
        }

        let mut contacts = Vec::with_capacity(raw.contacts.len());
        let mut contact_names: HashMap<&str, usize> = HashMap::new();
        for (i, c) in raw.contacts.iter().enumerate() {
            let p = format!("contacts[{i}]");
            if c.name.is_empty() {
                return Err(err(format!("{p}.name"), "must not be empty".into()));
            }
            if contact_names.insert(&c.name, i).is_some() {
                return Err(err(
                    format!("{p}.name"),
                    format!("duplicate contact body name '{}'", c.name),
                ));
            }
            let link = *index.get(c.link.as_str()).ok_or_else(|| {
                err(
                    format!("{p}.link"),
                    format!("no link '{}' (links: {})", c.link, link_names()),
                )
            })?;
            finite(file, &format!("{p}.frame"), &c.frame)?;
            finite(file, &format!("{p}.points"), &c.points)?;
            if c.points.len() < 2 {
                return Err(err(
                    format!("{p}.points"),
                    format!(
                        "a contact body needs at least 2 contact points, got {}",
                        c.points.len()
                    ),
                ));
            }
            for a in 0..c.points.len() {
                for b in 0..a {
                    if (c.points[a] - c.points[b]).abs() < 1e-9 {
                        return Err(err(
                            format!("{p}.points[{a}]"),
                            format!(
                                "contact points must be distinct: {} repeats points[{b}]",
                                c.points[a]
                            ),
                        ));
                    }
                }
            }
            contacts.push(ContactBody {
                name: c.name.clone(),
                link,
                frame: c.frame,
                points: c.points.clone(),
            });
        }

        Ok(Model {
            name: raw.name.clone(),
            base,
            links,
            joints,
            contacts,
            gravity: 9.81,
            order,
            support,
            file: file.to_string(),
        })
    }
}

fn check_shape(file: &str, p: &str, shape: &Shape) -> Result<()> {
    match *shape {
        Shape::Capsule { from, to, radius } => {
            finite(file, &format!("{p}.capsule.from"), &from)?;
            finite(file, &format!("{p}.capsule.to"), &to)?;
            finite(file, &format!("{p}.capsule.radius"), &[radius])?;
            if radius <= 0.0 {
                return Err(Error::input(
                    file,
                    format!("{p}.capsule.radius"),
                    format!("must be positive (m), got {radius}"),
                ));
            }
        }
        Shape::Box {
            center,
            size,
            angle,
        } => {
            finite(file, &format!("{p}.box.center"), &center)?;
            finite(file, &format!("{p}.box.size"), &size)?;
            finite(file, &format!("{p}.box.angle"), &[angle])?;
            if size[0] <= 0.0 || size[1] <= 0.0 {
                return Err(Error::input(
                    file,
                    format!("{p}.box.size"),
                    format!("width and height must be positive (m), got {size:?}"),
                ));
            }
        }
    }
    Ok(())
}
