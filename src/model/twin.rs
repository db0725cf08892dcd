//! Twin limbs: two contact bodies on kinematically identical three-joint chains from
//! one link, such as a sagittal model's two legs. With both bodies on the same target
//! their closure is the same as equal joints, a linear condition, whereas the poses'
//! Jacobian loses rank wherever the limb is straight: climb's first phase stands on
//! both feet at one point with both knees at their straight limit, and there the
//! rows of the second foot's pose were nearly dependent (the ten smallest singular
//! values of the equality Jacobian, 2.6e-7 to 7.4e-5 against 1.1e5, were phase 0's).

use super::robot::Model;
use std::f64::consts::PI;

/// Paired joints `(joint of a, joint of b)`, from the shared link outwards.
pub type TwinJoints = [(usize, usize); 3];

/// The joint pairs `(joint of a, joint of b)` from the shared link outwards, when the
/// contact frames of bodies `a` and `b` hang from one link through identical chains of
/// three joints whose forward kinematics is one-to-one within the joint limits; so that,
/// within the limits, the two frames coincide exactly when the paired joints are equal.
pub fn twin_joints(m: &Model, a: usize, b: usize) -> Option<TwinJoints> {
    let (ca, cb) = (&m.contacts[a], &m.contacts[b]);
    if a == b || ca.frame != cb.frame {
        return None;
    }
    let (ja, jb) = (chain(m, ca.link)?, chain(m, cb.link)?);
    if m.joints[ja[0]].parent != m.joints[jb[0]].parent {
        return None;
    }
    for (&x, &y) in ja.iter().zip(&jb) {
        let (x, y) = (&m.joints[x], &m.joints[y]);
        if x.origin != y.origin || x.offset != y.offset || x.position != y.position {
            return None;
        }
    }
    if !one_to_one(m, ja) {
        return None;
    }
    Some([(ja[0], jb[0]), (ja[1], jb[1]), (ja[2], jb[2])])
}

/// The three joints from `link` up to the link above them, outermost last, when
/// `link` has exactly three joints between it and some ancestor (the base is allowed).
fn chain(m: &Model, link: usize) -> Option<[usize; 3]> {
    let j3 = m.links[link].joint?;
    let j2 = m.links[m.joints[j3].parent].joint?;
    let j1 = m.links[m.joints[j2].parent].joint?;
    Some([j1, j2, j3])
}

/// A planar three-joint chain reaches a frame pose in at most two ways, mirror images
/// about the middle joint's straight angle `q*` (where the first and last joints are
/// furthest apart): one-to-one when the middle joint's range holds neither `q*` nor
/// the folded `q* + π` inside it, and the other two turn by less than a full circle.
fn one_to_one(m: &Model, j: [usize; 3]) -> bool {
    let span = |k: usize| m.joints[k].position[1] - m.joints[k].position[0];
    if span(j[0]) >= 2.0 * PI || span(j[2]) >= 2.0 * PI {
        return false;
    }
    let middle = &m.joints[j[1]];
    let (o2, o3) = (middle.origin, m.joints[j[2]].origin);
    if o2[0].hypot(o2[1]) < 1e-9 || o3[0].hypot(o3[1]) < 1e-9 {
        return false;
    }
    let straight = o2[1].atan2(o2[0]) - o3[1].atan2(o3[0]) - middle.offset;
    let [lo, hi] = middle.position;
    // The first multiple of π above `lo` from `q*` must not lie below `hi` (a limit
    // at `q*` itself is allowed: the climber's knees stop straight).
    let k = ((lo - straight) / PI + 1e-9).floor() + 1.0;
    let next = straight + k * PI;
    next >= hi - 1e-12
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn climber() -> Model {
        Model::load(Path::new("scenarios/robots/climber.toml")).unwrap()
    }

    #[test]
    fn the_climbers_feet_are_twins_and_its_hands_too() {
        let m = climber();
        let c = |n: &str| m.contact_index(n).unwrap();
        let name = |j: usize| m.joints[j].name.as_str();
        let legs = twin_joints(&m, c("left_foot"), c("right_foot")).unwrap();
        let names: Vec<_> = legs.iter().map(|&(x, y)| (name(x), name(y))).collect();
        assert_eq!(
            names,
            [
                ("left_hip", "right_hip"),
                ("left_knee", "right_knee"),
                ("left_ankle", "right_ankle")
            ]
        );
        assert!(twin_joints(&m, c("left_hand"), c("right_hand")).is_some());
        assert!(twin_joints(&m, c("left_hand"), c("left_foot")).is_none());
        assert!(twin_joints(&m, c("left_foot"), c("left_foot")).is_none());
    }

    #[test]
    fn a_knee_that_bends_both_ways_is_not_a_twin() {
        // Either sign of the knee reaches the same foot poses: no longer one-to-one.
        let mut m = climber();
        for j in ["left_knee", "right_knee"] {
            let k = m.joints.iter().position(|x| x.name == j).unwrap();
            m.joints[k].position = [-2.3, 0.1];
        }
        let c = |n: &str| m.contact_index(n).unwrap();
        assert!(twin_joints(&m, c("left_foot"), c("right_foot")).is_none());
        assert!(twin_joints(&m, c("left_hand"), c("right_hand")).is_some());
    }

    #[test]
    fn a_different_limb_is_not_a_twin() {
        let mut m = climber();
        let k = m
            .joints
            .iter()
            .position(|x| x.name == "right_knee")
            .unwrap();
        m.joints[k].origin[1] -= 0.01;
        let c = |n: &str| m.contact_index(n).unwrap();
        assert!(twin_joints(&m, c("left_foot"), c("right_foot")).is_none());
    }
}
