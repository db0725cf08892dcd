//! The motion problem: computed base and forces, Taylor models, exact Jacobians.

use crate::util::{repo, Rng};
use multicontact::model::dynamics::{mass_matrix, rnea};
use multicontact::model::kinematics::point_jacobian;
use multicontact::model::scenario::{
    BaseMode, ClosureAnchor, CostMode, ForceMode, PlannerFile, Transcription,
};
use multicontact::model::{Scenario, Workspace};
use multicontact::problem::families::Family;
use multicontact::problem::motion::{At, Motion};
use multicontact::problem::Problem;
use multicontact::scalar::Taylor;
use multicontact::trajectory::params::ParamKind;

fn scenario(name: &str, planner: PlannerFile) -> Scenario {
    let path = repo().join("scenarios").join(format!("{name}.toml"));
    let text = std::fs::read_to_string(&path).unwrap();
    let sc = Scenario::load(&path).unwrap();
    Scenario::from_texts(&path, &text, &sc.robot_file, &sc.robot_text, Some(&planner)).unwrap()
}

/// A random P well inside its bounds, smooth as plans are: each joint follows a random
/// sinusoid of motion time (3 rad/s, a tenth of its range), read at its control points'
/// Greville abscissae.
fn random_p(pb: &Problem, seed: u64) -> Vec<f64> {
    let mut rng = Rng::new(seed);
    let map = &pb.map;
    let phases: Vec<f64> = (0..map.n_joints()).map(|_| 3.0 * rng.next()).collect();
    let mut p: Vec<f64> = (0..map.len())
        .map(|i| {
            let (lo, hi) = (map.lower[i], map.upper[i]);
            match map.kinds[i] {
                ParamKind::Duration { .. } => lo + (hi - lo) * (0.5 + 0.3 * rng.next()),
                ParamKind::LogWeight { .. } => 0.5 * rng.next(),
                ParamKind::Joint { .. } => 0.0,
                ParamKind::Base {
                    coord,
                    control,
                    phase,
                } => {
                    // A smooth base near a standing pose, drifting forward.
                    let x = 0.05 * (0.7 * control as f64 + phase as f64).sin();
                    [0.15 * phase as f64 + x, 0.84 + 0.3 * x, 0.2 * x][coord]
                }
                ParamKind::Force { comp, .. } => {
                    (if comp == 1 { 0.25 } else { 0.0 }) + 0.05 * rng.next()
                }
            }
        })
        .collect();
    let mut t0 = 0.0;
    for (k, layout) in map.phases.iter().enumerate() {
        let dur = p[layout.duration];
        let sp = &layout.spline;
        for (j, joint) in pb.sc.model.joints.iter().enumerate() {
            let (lo, hi) = (joint.position[0], joint.position[1]);
            for c in 0..sp.n_control() {
                let greville: f64 =
                    sp.knots[c + 1..=c + sp.degree].iter().sum::<f64>() / sp.degree as f64;
                let t = t0 + dur * greville;
                p[map.joint(k, j, c)] =
                    0.5 * (lo + hi) + 0.1 * (hi - lo) * (3.0 * t + phases[j]).sin();
            }
        }
        t0 += dur;
    }
    p
}

#[test]
fn standing_still_on_two_feet() {
    // One phase, both feet at the same target: a symmetric posture, at rest.
    let walk = repo().join("scenarios/walk.toml");
    let sc0 = Scenario::load(&walk).unwrap();
    let text = r#"
name = "stand"
robot = "robots/walker.toml"
[environment]
friction = 2.0
surfaces = [ { name = "ground", from = [-1.0, 0.0], to = [3.0, 0.0] } ]
[planner]
case = 1
[[phases]]
intervals = 2
duration = { min = 0.5, max = 2.0, initial = 1.0 }
stances = { left_foot = [0.0, 0.0, 0.0], right_foot = [0.0, 0.0, 0.0] }
"#;
    let sc = Scenario::from_texts(
        &repo().join("scenarios/stand.toml"),
        text,
        &sc0.robot_file,
        &sc0.robot_text,
        None,
    )
    .unwrap();
    let pb = Problem::new(sc).unwrap();
    let m = &pb.sc.model;
    // Posture: hips 0.1, knees −0.2, ankles 0.1 on both legs, constant in time.
    let posture = [0.1, -0.2, 0.1, 0.1, -0.2, 0.1];
    let mut p = pb.map.zero_guess(&pb.sc);
    for (i, k) in pb.map.kinds.iter().enumerate() {
        if let ParamKind::Joint { joint, .. } = *k {
            p[i] = posture[joint];
        }
    }
    let mut mo = Motion::<f64, 3>::new(&pb.sc);
    mo.eval(
        &pb.sc,
        &pb.map,
        At {
            phase: 0,
            interval: 1,
            s0: 0.7,
            half: 0.0,
        },
        &|i| p[i],
    );
    // The base a hand computation gives: the ankle above the foot frame, legs up to the hip.
    let sum = 0.1f64 - 0.2 + 0.1;
    assert!(sum.abs() < 1e-15);
    let theta = 0.0; // foot angle 0 = base angle + hip + knee + ankle
                     // World angles of thigh and shank; a limb at angle φ points along (sin φ, −cos φ).
    let (thigh, shank) = (0.1f64, 0.1f64 - 0.2);
    let ankle = [0.0, 0.07];
    let knee_pos = [ankle[0] - 0.40 * shank.sin(), ankle[1] + 0.40 * shank.cos()];
    let hip_pos = [
        knee_pos[0] - 0.39 * thigh.sin(),
        knee_pos[1] + 0.39 * thigh.cos(),
    ];
    assert!(
        (mo.q[0].c[0] - hip_pos[0]).abs() < 1e-12,
        "{} vs {}",
        mo.q[0].c[0],
        hip_pos[0]
    );
    assert!((mo.q[1].c[0] - hip_pos[1]).abs() < 1e-12);
    assert!((mo.q[2].c[0] - theta).abs() < 1e-12);
    assert!(mo.closure.iter().all(|r| r.c[0].abs() < 1e-14));
    assert!(
        mo.qd.iter().chain(&mo.qdd).all(|x| x.c[0].abs() < 1e-12),
        "at rest"
    );
    // Forces carry the weight; no tangential force; margins 1.
    let weight = m.total_mass() * m.gravity;
    let total_n: f64 = mo.points.iter().map(|p| p.normal.c[0]).sum();
    assert!((total_n - weight).abs() < 1e-9 * weight);
    for pf in &mo.points {
        assert!(
            pf.tangential.c[0].abs() < 1e-9,
            "tangential {}",
            pf.tangential.c[0]
        );
        assert!(pf.normal.c[0] > 0.0);
    }
    // By symmetry each foot carries half, and heel and toe share it by the lever rule
    // about the centre of mass (case 1: equal weights, minimum norm).
    let com = multicontact::model::dynamics::center_of_mass(m, &mo.ws);
    let (heel, toe) = (-0.05, 0.19);
    let com_x = com[0].c[0];
    let lf: Vec<f64> = mo.points.iter().map(|p| p.normal.c[0]).collect();
    assert!(
        (lf[0] - lf[2]).abs() < 1e-9 && (lf[1] - lf[3]).abs() < 1e-9,
        "{lf:?}"
    );
    // Moment balance about the heel: toe force × (toe − heel) = (W/2) (com − heel).
    let want_toe = 0.5 * weight * (com_x - heel) / (toe - heel);
    assert!(
        (lf[1] - want_toe).abs() < 1e-9 * weight,
        "{} vs {want_toe}",
        lf[1]
    );
    // Torques equal the static gravity torques of each subtree, by a hand moment balance.
    let g = m.gravity;
    for (j, joint) in m.joints.iter().enumerate() {
        let pj = mo.ws.links[joint.child].pos;
        let pj = [pj[0].c[0], pj[1].c[0]];
        let mut moment = 0.0;
        for (l, link) in m.links.iter().enumerate() {
            if m.support[l].contains(&j) {
                let c = mo.ws.links[l].transform(link.com);
                moment += (c[0].c[0] - pj[0]) * (-link.mass * g);
            }
        }
        for pf in &mo.points {
            if m.support[m.contacts[pf.body].link].contains(&j) {
                let r = [pf.pos[0].c[0] - pj[0], pf.pos[1].c[0] - pj[1]];
                moment += r[0] * pf.force[1].c[0] - r[1] * pf.force[0].c[0];
            }
        }
        let tau = mo.tau[j].c[0];
        assert!(
            (tau + moment).abs() < 1e-9 * weight,
            "{}: τ {tau} vs {}",
            joint.name,
            -moment
        );
    }
}

/// `M q̄̈ + h − Σ Jᵀ f = [0; τ]` along random trajectories: the split formulas (B1-B2,
/// F1-F2, E3) against the full equations of motion.
#[test]
fn computed_base_and_forces_satisfy_the_equations_of_motion() {
    for (name, case) in [("walk", 3), ("climb", 2), ("cartwheel", 1)] {
        let pb = Problem::new(scenario(
            name,
            PlannerFile {
                case: Some(case),
                ..Default::default()
            },
        ))
        .unwrap();
        let m = &pb.sc.model;
        let dof = m.dof();
        let p = random_p(&pb, 17);
        let mut mo = Motion::<f64, 3>::new(&pb.sc);
        let mut ws = Workspace::<f64>::new(m);
        let mut rng = Rng::new(2);
        for k in 0..pb.sc.phases.len() {
            let s = 0.5 + 0.45 * rng.next();
            let at = At {
                phase: k,
                interval: pb.map.phases[k].spline.interval_of(s),
                s0: s,
                half: 0.0,
            };
            mo.eval(&pb.sc, &pb.map, at, &|i| p[i]);
            let q: Vec<f64> = mo.q.iter().map(|x| x.c[0]).collect();
            let qd: Vec<f64> = mo.qd.iter().map(|x| x.c[0]).collect();
            let qdd: Vec<f64> = mo.qdd.iter().map(|x| x.c[0]).collect();
            let mut h = vec![0.0; dof];
            rnea(m, &mut ws, &q, &qd, &vec![0.0; dof], &mut h);
            let mut mm = vec![0.0; dof * dof];
            mass_matrix(m, &mut ws, &q, &mut mm);
            let mut lhs: Vec<f64> = (0..dof)
                .map(|r| h[r] + (0..dof).map(|c| mm[r * dof + c] * qdd[c]).sum::<f64>())
                .collect();
            let mut jac = vec![[0.0; 2]; dof];
            for pf in &mo.points {
                let pos = [pf.pos[0].c[0], pf.pos[1].c[0]];
                point_jacobian(m, &ws, m.contacts[pf.body].link, pos, &mut jac);
                for c in 0..dof {
                    lhs[c] -= jac[c][0] * pf.force[0].c[0] + jac[c][1] * pf.force[1].c[0];
                }
            }
            let scale = lhs
                .iter()
                .chain(h.iter())
                .fold(1.0f64, |a, x| a.max(x.abs()));
            for r in 0..3 {
                assert!(
                    lhs[r].abs() < 1e-9 * scale,
                    "{name} phase {k} base row {r}: {}",
                    lhs[r]
                );
            }
            for j in 0..m.n_joints() {
                assert!(
                    (lhs[3 + j] - mo.tau[j].c[0]).abs() < 1e-9 * scale,
                    "{name} phase {k} joint {j}"
                );
            }
        }
    }
}

/// Case 1 is the weighted minimum-norm solution of (E2), computed here by an SVD of
/// `G W^{-1/2}`; cases 2-3 with equal weights give the same forces.
#[test]
fn case_one_is_the_weighted_minimum_norm_and_equal_weights_reduce_to_it() {
    let pbs: Vec<Problem> = (1..=3)
        .map(|c| {
            Problem::new(scenario(
                "climb",
                PlannerFile {
                    case: Some(c),
                    ..Default::default()
                },
            ))
            .unwrap()
        })
        .collect();
    let alpha = pbs[0].sc.planner.tangential_weight;
    let base_p = random_p(&pbs[0], 5);
    let mut forces: Vec<Vec<[f64; 2]>> = Vec::new();
    for pb in &pbs {
        // Same joint trajectories and durations; every ln β = 0.
        let p: Vec<f64> = (0..pb.map.len())
            .map(|i| match pb.map.kinds[i] {
                ParamKind::LogWeight { .. } => 0.0,
                ParamKind::Joint {
                    phase,
                    joint,
                    control,
                } => base_p[pbs[0].map.joint(phase, joint, control)],
                ParamKind::Duration { phase } => base_p[pbs[0].map.phases[phase].duration],
                _ => unreachable!(),
            })
            .collect();
        let mut mo = Motion::<f64, 3>::new(&pb.sc);
        mo.eval(
            &pb.sc,
            &pb.map,
            At {
                phase: 4,
                interval: 2,
                s0: 0.6,
                half: 0.0,
            },
            &|i| p[i],
        );
        if forces.is_empty() {
            // Independent: y = pinv(G W^{-1/2}) D_b, f = W^{-1/2} y, in world axes.
            let n = mo.points.len();
            let pb_pos = [mo.q[0].c[0], mo.q[1].c[0]];
            let mut a = nalgebra::DMatrix::zeros(3, 2 * n);
            for (k, pf) in mo.points.iter().enumerate() {
                let st = pb.sc.phases[4].stance_of(pf.body).unwrap();
                let (s, c) = st.target[2].sin_cos();
                let (t, nn) = ([c, s], [-s, c]);
                let r = [pf.pos[0].c[0] - pb_pos[0], pf.pos[1].c[0] - pb_pos[1]];
                // Columns: y_t (scaled by α^{-1/2}) and y_n for this point.
                for (col, dir, w) in [(2 * k, t, 1.0 / alpha.sqrt()), (2 * k + 1, nn, 1.0)] {
                    a[(0, col)] = dir[0] * w;
                    a[(1, col)] = dir[1] * w;
                    a[(2, col)] = (r[0] * dir[1] - r[1] * dir[0]) * w;
                }
            }
            let db = nalgebra::DVector::from_vec(vec![mo.d[0].c[0], mo.d[1].c[0], mo.d[2].c[0]]);
            let y = a.clone().svd(true, true).solve(&db, 1e-12).unwrap();
            for (k, pf) in mo.points.iter().enumerate() {
                let st = pb.sc.phases[4].stance_of(pf.body).unwrap();
                let (s, c) = st.target[2].sin_cos();
                let ft = y[2 * k] / alpha.sqrt();
                let fnn = y[2 * k + 1];
                let want = [ft * c - fnn * s, ft * s + fnn * c];
                for a in 0..2 {
                    assert!(
                        (pf.force[a].c[0] - want[a]).abs() < 1e-8 * (1.0 + want[a].abs()),
                        "point {k}: {} vs {}",
                        pf.force[a].c[0],
                        want[a]
                    );
                }
            }
        }
        forces.push(
            mo.points
                .iter()
                .map(|p| [p.force[0].c[0], p.force[1].c[0]])
                .collect(),
        );
    }
    for c in 1..3 {
        for (a, b) in forces[0].iter().zip(&forces[c]) {
            assert!(
                (a[0] - b[0]).abs() < 1e-9 && (a[1] - b[1]).abs() < 1e-9,
                "case {} differs",
                c + 1
            );
        }
    }
}

/// The contact forces (world axes) of `p` at instant `s` of an interval.
fn forces_at(pb: &Problem, p: &[f64], phase: usize, interval: usize, s: f64) -> Vec<[f64; 2]> {
    let mut mo = Motion::<f64, 3>::new(&pb.sc);
    let at = At {
        phase,
        interval,
        s0: s,
        half: 0.0,
    };
    mo.eval(&pb.sc, &pb.map, at, &|i| p[i]);
    mo.points
        .iter()
        .map(|f| [f.force[0].c[0], f.force[1].c[0]])
        .collect()
}

/// A plan carried to another force-weight case (`ParamMap::carry`, what `--warm-start`
/// does): to a finer case its forces are the plan's exactly; to a coarser one each
/// body's `1/β` is the mean of its points', relative to the first body's; a plan of
/// another motion is refused.
#[test]
fn warm_starts_carry_force_weights_across_cases() {
    let pbs: Vec<Problem> = (1..=3)
        .map(|c| {
            let planner = PlannerFile {
                case: Some(c),
                ..Default::default()
            };
            Problem::new(scenario("climb", planner)).unwrap()
        })
        .collect();
    let (n1, n2, n3) = (pbs[0].n_params(), pbs[1].n_params(), pbs[2].n_params());
    assert!(n1 < n2 && n2 < n3, "{n1} {n2} {n3}");
    for (from, to) in [(0, 1), (0, 2), (1, 2)] {
        let p = random_p(&pbs[from], 7 + from as u64);
        let carried = pbs[to].map.carry(&pbs[from].map, &p).unwrap();
        for (phase, interval, s) in [(0, 1, 0.3), (4, 2, 0.6), (8, 0, -0.9)] {
            let (a, b) = (
                forces_at(&pbs[from], &p, phase, interval, s),
                forces_at(&pbs[to], &carried, phase, interval, s),
            );
            assert_eq!(a.len(), b.len());
            for (fa, fb) in a.iter().zip(&b) {
                for k in 0..2 {
                    assert!(
                        (fa[k] - fb[k]).abs() <= 1e-9 * (1.0 + fa[k].abs()),
                        "case {} to {}, phase {phase}: {fa:?} vs {fb:?}",
                        from + 1,
                        to + 1
                    );
                }
            }
        }
    }
    // Finer to coarser: the joints and durations as they were, the weights averaged.
    let p3 = random_p(&pbs[2], 11);
    let p2 = pbs[1].map.carry(&pbs[2].map, &p3).unwrap();
    let mut checked = 0;
    for (phase, l3) in pbs[2].map.phases.iter().enumerate() {
        let l2 = &pbs[1].map.phases[phase];
        let ln_beta = |q: usize| {
            if q == 0 {
                0.0
            } else {
                p3[l3.log_weights + q - 1]
            }
        };
        let mut bodies: Vec<usize> = l3.points.iter().map(|&(b, _)| b).collect();
        bodies.dedup();
        // 1/β averaged over the body's points: what keeps a foot's force.
        let mean = |body: usize| {
            let of: Vec<f64> = (0..l3.points.len())
                .filter(|&q| l3.points[q].0 == body)
                .map(|q| (-ln_beta(q)).exp())
                .collect();
            -(of.iter().sum::<f64>() / of.len() as f64).ln()
        };
        assert_eq!(l2.n_log_weights, bodies.len() - 1);
        for slot in 1..bodies.len() {
            let want = mean(bodies[slot]) - mean(bodies[0]);
            let got = p2[l2.log_weights + slot - 1];
            assert!(
                (got - want).abs() < 1e-12,
                "phase {phase} slot {slot}: {got} vs {want}"
            );
            checked += 1;
        }
        for j in 0..pbs[1].map.n_joints() {
            for c in 0..l2.spline.n_control() {
                assert_eq!(
                    p2[pbs[1].map.joint(phase, j, c)],
                    p3[pbs[2].map.joint(phase, j, c)]
                );
            }
        }
        assert_eq!(p2[l2.duration], p3[l3.duration]);
    }
    assert!(checked > 0);
    let walk = Problem::new(scenario("walk", PlannerFile::default())).unwrap();
    let refused = walk.map.carry(&pbs[2].map, &p3).unwrap_err();
    assert!(refused.contains("joints"), "{refused}");
    let p_walk = random_p(&walk, 3);
    let degree5 = PlannerFile {
        degree: Some(5),
        ..Default::default()
    };
    let walk5 = Problem::new(scenario("walk", degree5)).unwrap();
    let refused = walk5.map.carry(&walk.map, &p_walk).unwrap_err();
    assert!(refused.contains("control points"), "{refused}");
}

/// The continuous functions (inequalities, equalities) at one instant `s` of an interval.
fn at_instant(
    pb: &Problem,
    p: &[f64],
    phase: usize,
    interval: usize,
    s: f64,
) -> (Vec<f64>, Vec<f64>) {
    pb.functions_at(
        p,
        At {
            phase,
            interval,
            s0: s,
            half: 0.0,
        },
    )
}

/// Exact instants (`planner.exact_instants`) are rows at the functions' exact values
/// there, after the interval's end rows, and leave the remainder rows (read through the
/// epigraph variables' estimates) where they were.
#[test]
fn exact_instants_are_rows_at_their_instants() {
    use multicontact::model::scenario::ExactInstant;
    let plain = Problem::new(scenario("walk", PlannerFile::default())).unwrap();
    let instants = vec![
        ExactInstant {
            phase: 1,
            interval: 2,
            u: 0.37,
        },
        ExactInstant {
            phase: 1,
            interval: 2,
            u: -0.81,
        },
        ExactInstant {
            phase: 2,
            interval: 1,
            u: -1.0,
        },
    ];
    let pb = Problem::new(scenario(
        "walk",
        PlannerFile {
            exact_instants: Some(instants.clone()),
            ..Default::default()
        },
    ))
    .unwrap();
    let p = random_p(&pb, 5);
    let block = |pb: &Problem, phase, interval| {
        pb.blocks
            .iter()
            .find(|b| b.kind == multicontact::problem::BlockKind::Interval { phase, interval })
            .unwrap()
            .clone()
    };
    let n1 = pb.inequality_function_rows(&block(&pb, 1, 2)).len();
    let n2 = pb.inequality_function_rows(&block(&pb, 2, 1)).len();
    assert_eq!(pb.rows.len(), plain.rows.len() + 2 * n1 + n2);
    assert_eq!(pb.n_vars(), plain.n_vars());
    // The epigraph variables sit at the same remainder estimates: the remainder rows
    // moved with the new rows.
    assert_eq!(pb.variables(&p), plain.variables(&p));
    let ev = pb.evaluate(&pb.variables(&p), false);
    let mut checked = 0;
    for e in &instants {
        let (s0, s1) = pb.map.phases[e.phase].spline.interval_bounds(e.interval);
        let (g, _) = at_instant(
            &pb,
            &p,
            e.phase,
            e.interval,
            s0 + 0.5 * (e.u + 1.0) * (s1 - s0),
        );
        let label = format!("at u={:+.4}", e.u);
        let functions = pb.inequality_function_rows(&block(&pb, e.phase, e.interval));
        assert_eq!(functions.len(), g.len());
        for (f, rows) in functions.iter().enumerate() {
            let r = rows
                .clone()
                .find(|&r| pb.rows[r].label.ends_with(&label))
                .unwrap_or_else(|| panic!("no row '{label}' in {:?}", pb.rows[rows.start].label));
            let scale = 1e-12 * (1.0 + g[f].abs());
            assert!(
                (ev.values[r] - g[f]).abs() < scale,
                "{}: {} against {}",
                pb.rows[r].label,
                ev.values[r],
                g[f]
            );
            checked += 1;
        }
    }
    assert_eq!(checked, 2 * n1 + n2);
    // The derivatives of the new rows are exact too (the Jacobian's check covers every
    // row of the default layout; here one column of each new row against a difference).
    let x = pb.variables(&p);
    let ev = pb.evaluate(&x, true);
    let new: Vec<usize> = (0..pb.rows.len())
        .filter(|&r| pb.rows[r].label.contains("at u="))
        .collect();
    let col = pb.map.phases[1].duration;
    let h = 1e-6;
    let (mut xp, mut xm) = (x.clone(), x.clone());
    xp[col] += h;
    xm[col] -= h;
    let (vp, vm) = (
        pb.evaluate(&xp, false).values,
        pb.evaluate(&xm, false).values,
    );
    for &r in &new {
        let exact: f64 = ev
            .jacobian
            .iter()
            .filter(|j| j.0 == r && j.1 == col)
            .map(|j| j.2)
            .sum();
        let fd = (vp[r] - vm[r]) / (2.0 * h);
        assert!(
            (exact - fd).abs() < 1e-5 * (1.0 + fd.abs()),
            "{}: {exact} against {fd}",
            pb.rows[r].label
        );
    }
}

/// The exchange step's instants are local maxima of functions that exceed the
/// tolerance, and a problem built with them holds those maxima as rows.
#[test]
fn exceedances_are_local_maxima_above_the_tolerance() {
    let pb = Problem::new(scenario("walk", PlannerFile::default())).unwrap();
    // A random motion violates many inequalities (torques beyond their limits).
    let p = random_p(&pb, 11);
    let tol = 1e-6;
    let found = pb.exceedances(&p, 41, tol);
    assert!(found.len() > 5, "{} instants", found.len());
    for e in &found {
        let (s0, s1) = pb.map.phases[e.phase].spline.interval_bounds(e.interval);
        let g = |u: f64| {
            at_instant(
                &pb,
                &p,
                e.phase,
                e.interval,
                s0 + 0.5 * (u + 1.0) * (s1 - s0),
            )
            .0
        };
        let (here, left, right) = (g(e.u), g((e.u - 1e-4).max(-1.0)), g((e.u + 1e-4).min(1.0)));
        let is_max = (0..here.len())
            .any(|f| here[f] > tol && here[f] >= left[f] - 1e-9 && here[f] >= right[f] - 1e-9);
        assert!(
            is_max,
            "phase {} interval {} u {}: no function has a local maximum above {tol} there",
            e.phase, e.interval, e.u
        );
        assert!(e.u < 1.0 && (e.u > -1.0 || e.interval > 0), "{e:?}");
    }
    let refined = Problem::new(scenario(
        "walk",
        PlannerFile {
            exact_instants: Some(found.clone()),
            ..Default::default()
        },
    ))
    .unwrap();
    // With those rows in the problem, the same search finds nothing new: each maximum
    // is one of the instants or within their spacing.
    let again = refined.exceedances(&p, 41, tol);
    assert!(again.is_empty(), "{again:?}");
}

/// On smooth random P, every inequality's Bernstein rows (polynomial + remainder
/// estimate) lie above its dense samples on the interval: torques, friction cones and
/// clearances, on both robots.
#[test]
fn taylor_models_bound_the_dense_samples() {
    for name in ["walk", "climb"] {
        let pb = Problem::new(scenario(name, PlannerFile::default())).unwrap();
        let p = random_p(&pb, 3);
        // Each epigraph variable at its remainder estimate: the Bernstein rows are then
        // the Taylor model's bound on the function.
        let ev = pb.evaluate(&pb.variables(&p), false);
        let order = pb.sc.planner.taylor_order;
        let mut gaps: Vec<(f64, multicontact::problem::families::Family)> = Vec::new();
        for b in &pb.blocks {
            let multicontact::problem::BlockKind::Interval { phase, interval } = b.kind else {
                continue;
            };
            let functions = pb.inequality_function_rows(b);
            let nf = functions.len();
            let (s0, s1) = pb.map.phases[phase].spline.interval_bounds(interval);
            let mut dense = vec![f64::MIN; nf];
            for j in 0..=100 {
                let (g, _) =
                    at_instant(&pb, &p, phase, interval, s0 + (s1 - s0) * j as f64 / 100.0);
                assert_eq!(g.len(), nf);
                for f in 0..nf {
                    dense[f] = dense[f].max(g[f]);
                }
            }
            for f in 0..nf {
                let rows: Vec<usize> = functions[f].clone().take(order + 1).collect();
                let bound = rows.iter().map(|&r| ev.values[r]).fold(f64::MIN, f64::max);
                let info = &pb.rows[rows[0]];
                // Rows and samples come from different evaluations (the series at the
                // centre against each instant's), so a function with no remainder (a
                // closure band the computed base holds exactly) meets its bound only to
                // round-off.
                let roundoff = 1e-12 * (1.0 + dense[f].abs());
                assert!(bound >= dense[f] - roundoff, "{name} phase {phase} interval {interval} {:?} {}: bound {bound} below dense max {}", info.family, info.label, dense[f]);
                if info.family != Family::Clearance
                    || dense[f] > -1.0 + 1e-12
                    || bound > -1.0 + 1e-12
                {
                    gaps.push((bound - dense[f], info.family));
                }
            }
        }
        for fam in [Family::Torque, Family::Friction, Family::Clearance] {
            let mut g: Vec<f64> = gaps.iter().filter(|x| x.1 == fam).map(|x| x.0).collect();
            g.sort_by(f64::total_cmp);
            if let (Some(lo), Some(hi)) = (g.first(), g.last()) {
                eprintln!("{name} {fam:?}: {} functions, bound above dense max by min {lo:.3e}, median {:.3e}, max {hi:.3e}", g.len(), g[g.len() / 2]);
            }
        }
    }
}

#[test]
fn grid_and_taylor_give_the_same_cost() {
    let t = Problem::new(scenario("cartwheel", PlannerFile::default())).unwrap();
    let g = Problem::new(scenario(
        "cartwheel",
        PlannerFile {
            transcription: Some(Transcription::Grid),
            ..Default::default()
        },
    ))
    .unwrap();
    let p = random_p(&t, 8);
    let (et, eg) = (
        t.evaluate(&t.variables(&p), false),
        g.evaluate(&g.variables(&p), false),
    );
    assert!(et.cost > 0.0);
    assert_eq!(et.cost, eg.cost);
    // The quadrature against the verifier's dense trapezoid.
    let v = t.verify(&p, 400);
    assert!(
        (v.cost - et.cost).abs() < 1e-4 * et.cost,
        "{} vs {}",
        v.cost,
        et.cost
    );
}

/// Every Jacobian entry (zeros included) of a sample of columns against central
/// differences, on every scenario and both transcriptions.
#[test]
fn jacobians_match_central_differences() {
    let configs: Vec<(&str, PlannerFile)> = vec![
        ("walk", PlannerFile::default()),
        ("cartwheel", PlannerFile::default()),
        (
            "climb",
            PlannerFile {
                case: Some(2),
                ..Default::default()
            },
        ),
        (
            "cartwheel",
            PlannerFile {
                transcription: Some(Transcription::Grid),
                case: Some(1),
                ..Default::default()
            },
        ),
        (
            "walk",
            PlannerFile {
                base: Some(BaseMode::Variables),
                taylor_order: Some(5),
                ..Default::default()
            },
        ),
        (
            "cartwheel",
            PlannerFile {
                forces: Some(ForceMode::Variables),
                cost: Some(CostMode::None),
                ..Default::default()
            },
        ),
    ];
    for (name, planner) in configs {
        let pb = Problem::new(scenario(name, planner)).unwrap();
        // P and the epigraph variables (at their remainder estimates), every column of
        // which the rows are smooth in.
        let p = pb.variables(&random_p(&pb, 23));
        let n_vars = pb.n_vars();
        let describe = |c: usize| {
            if c < pb.n_params() {
                pb.map.describe(&pb.sc, c)
            } else {
                format!("epigraph variable {}", c - pb.n_params())
            }
        };
        let ev = pb.evaluate(&p, true);
        let n_rows = pb.rows.len();
        let mut rng = Rng::new(99);
        // Every column of the default cartwheel problem; a random sample of the others.
        let cols: Vec<usize> = if name == "cartwheel"
            && pb.sc.planner.transcription == Transcription::Taylor
            && pb.sc.planner.forces == multicontact::model::scenario::ForceMode::Computed
        {
            (0..n_vars).collect()
        } else {
            (0..40)
                .map(|_| ((rng.next() + 1.0) * 0.5 * n_vars as f64) as usize % n_vars)
                .collect()
        };
        let mut worst: f64 = 0.0;
        for &c in &cols {
            // Rows reach 1e3-1e4 in their units: a small step with fourth-order
            // differences keeps both truncation and round-off below 1e-8.
            let h = 5e-5 * p[c].abs().max(1.0);
            // Fourth-order central differences, (8 (f₁ − f₋₁) − (f₂ − f₋₂)) / 12h, at h and
            // h/2: their difference measures the differences' own error.
            let at = |k: f64| {
                let mut pp = p.clone();
                pp[c] += k * h;
                pb.evaluate(&pp, false)
            };
            let (e1, em1, e2, em2) = (at(1.0), at(-1.0), at(2.0), at(-2.0));
            let (h1, hm1) = (at(0.5), at(-0.5));
            let fd4 = |a: &[f64], b: &[f64], c2: &[f64], d: &[f64], r: usize, h: f64| {
                (8.0 * (a[r] - b[r]) - (c2[r] - d[r])) / (12.0 * h)
            };
            let mut col = vec![0.0; n_rows];
            for &(r, cc, v) in &ev.jacobian {
                if cc == c {
                    col[r] += v;
                }
            }
            let mut rcol = vec![0.0; pb.n_residuals];
            for &(r, cc, v) in &ev.residual_jacobian {
                if cc == c {
                    rcol[r] += v;
                }
            }
            // Where the step is too coarse for a row (violent random motions), refine it
            // tenfold until the differences at h and h/2 agree, down to h·1e-3.
            let row_fd = |r: usize, h: f64| -> (f64, f64) {
                let at = |k: f64| {
                    let mut pp = p.clone();
                    pp[c] += k * h;
                    pb.evaluate(&pp, false).values[r]
                };
                let (a1, am1, a2, am2, ah, amh) =
                    (at(1.0), at(-1.0), at(2.0), at(-2.0), at(0.5), at(-0.5));
                let fd_h = (8.0 * (a1 - am1) - (a2 - am2)) / (12.0 * h);
                let fd = (8.0 * (ah - amh) - (a1 - am1)) / (6.0 * h);
                (fd_h, fd)
            };
            for r in 0..n_rows {
                let fd_h = fd4(&e1.values, &em1.values, &e2.values, &em2.values, r, h);
                let fd = fd4(&h1.values, &hm1.values, &e1.values, &em1.values, r, h / 2.0);
                // Beyond the relative tolerance, allow what the differences themselves
                // get wrong: their change with the step and their round-off floor.
                let error = |fd: f64, fd_h: f64, h: f64| {
                    let floor = 2.0 * (fd - fd_h).abs() + 1e-14 * ev.values[r].abs() / h;
                    ((col[r] - fd).abs() - floor).max(0.0) / (1.0 + fd.abs().max(col[r].abs()))
                };
                let mut err = error(fd, fd_h, h);
                let (mut fd, mut hh) = (fd, h);
                while err >= 1e-6 && hh > h * 2e-3 {
                    hh *= 0.1;
                    let (a, b) = row_fd(r, hh);
                    fd = b;
                    err = error(b, a, hh);
                }
                worst = worst.max(err);
                assert!(
                    err < 1e-6,
                    "{name}: d row {r} ({:?} {}) / d {}: {} vs fd {fd}",
                    pb.rows[r].family,
                    pb.rows[r].label,
                    describe(c),
                    col[r]
                );
            }
            for r in 0..pb.n_residuals {
                let fd = fd4(
                    &e1.residuals,
                    &em1.residuals,
                    &e2.residuals,
                    &em2.residuals,
                    r,
                    h,
                );
                assert!(
                    (rcol[r] - fd).abs() < 1e-6 * (1.0 + fd.abs()),
                    "{name}: cost residual {r} / {}",
                    describe(c)
                );
            }
        }
        eprintln!(
            "{name}: worst relative Jacobian error {worst:.2e} over {} columns",
            cols.len()
        );
        let _ = Taylor::<f64, 2>::variable(0.0);
    }
}

/// With the base as variables, a base spline that follows the computed base makes the
/// closure residuals of the computed-base problem; with forces as variables, the
/// computed forces make the balance residual vanish.
#[test]
fn rejected_alternatives_reduce_to_the_method() {
    let comp = Problem::new(scenario("walk", PlannerFile::default())).unwrap();
    let p = random_p(&comp, 31);
    let at = At {
        phase: 3,
        interval: 1,
        s0: 0.4,
        half: 0.0,
    };
    let mut mc = Motion::<f64, 3>::new(&comp.sc);
    mc.eval(&comp.sc, &comp.map, at, &|i| p[i]);
    // Forces as variables, set (at this instant) to the computed ones in contact-frame
    // components: a spline whose every control point is that value is that constant.
    let fv = Problem::new(scenario(
        "walk",
        PlannerFile {
            forces: Some(ForceMode::Variables),
            ..Default::default()
        },
    ))
    .unwrap();
    let weight = fv.sc.model.total_mass() * fv.sc.model.gravity;
    let pv: Vec<f64> = (0..fv.map.len())
        .map(|i| match fv.map.kinds[i] {
            ParamKind::Joint {
                phase,
                joint,
                control,
            } => p[comp.map.joint(phase, joint, control)],
            ParamKind::Duration { phase } => p[comp.map.phases[phase].duration],
            ParamKind::Force {
                phase: 3,
                point,
                comp: c,
                ..
            } => {
                let pf = &mc.points[point];
                (if c == 0 {
                    pf.tangential.c[0]
                } else {
                    pf.normal.c[0]
                }) / weight
            }
            _ => 0.0,
        })
        .collect();
    let mut mv = Motion::<f64, 3>::new(&fv.sc);
    mv.eval(&fv.sc, &fv.map, at, &|i| pv[i]);
    for r in &mv.balance {
        assert!(r.c[0].abs() < 1e-9 * weight, "balance residual {}", r.c[0]);
    }
    for j in 0..comp.sc.model.n_joints() {
        assert!((mv.tau[j].c[0] - mc.tau[j].c[0]).abs() < 1e-9 * weight);
    }
}

/// The Taylor equality rows are the residual's scaled coefficients at the interval's
/// centre, `c_k w^k` for `k ≤ N_eq`, checked against the residual's derivatives by
/// central differences in time.
#[test]
fn equality_rows_are_the_scaled_taylor_coefficients_of_the_residual() {
    for (anchor, expect) in [(ClosureAnchor::Centre, 0), (ClosureAnchor::Boundary, 8)] {
        equality_rows_match(anchor, expect);
    }
}

fn equality_rows_match(anchor: ClosureAnchor, expect_anchored: usize) {
    let planner = PlannerFile {
        closure_anchor: Some(anchor),
        ..Default::default()
    };
    let pb = Problem::new(scenario("walk", planner)).unwrap();
    let p = random_p(&pb, 12);
    let ev = pb.evaluate(&pb.variables(&p), false);
    let neq = pb.sc.planner.equality_order;
    let (mut checked, mut anchored) = (0, 0);
    for b in &pb.blocks {
        let multicontact::problem::BlockKind::Interval { phase, interval } = b.kind else {
            continue;
        };
        let eq_rows: Vec<usize> = b.rows.clone().filter(|&r| pb.rows[r].equality).collect();
        if eq_rows.is_empty() {
            continue;
        }
        let per = neq + 1;
        assert_eq!(eq_rows.len() % per, 0);
        let (s0, s1) = pb.map.phases[phase].spline.interval_bounds(interval);
        // Centred, or at the end where a body arrives or leaves (over the whole width).
        let label = &pb.rows[eq_rows[0]].label;
        let (c, w) = if label.ends_with("at the start") {
            anchored += 1;
            (s0, s1 - s0)
        } else if label.ends_with("at the end") {
            anchored += 1;
            (s1, s1 - s0)
        } else {
            (0.5 * (s0 + s1), 0.5 * (s1 - s0))
        };
        let h = 1e-3 * w;
        let value = |s: f64| at_instant(&pb, &p, phase, interval, s).1;
        let (m, z, pl) = (value(c - h), value(c), value(c + h));
        for f in 0..eq_rows.len() / per {
            let row = |k: usize| ev.values[eq_rows[f * per + k]];
            assert!((row(0) - z[f]).abs() < 1e-9, "value {} vs {}", row(0), z[f]);
            let d1 = (pl[f] - m[f]) / (2.0 * h) * w;
            assert!(
                (row(1) - d1).abs() < 1e-6 * (1.0 + d1.abs()),
                "{} vs {d1}",
                row(1)
            );
            if neq >= 2 {
                let d2 = (pl[f] - 2.0 * z[f] + m[f]) / (h * h) * w * w / 2.0;
                assert!(
                    (row(2) - d2).abs() < 1e-4 * (1.0 + d2.abs()),
                    "{} vs {d2}",
                    row(2)
                );
            }
            checked += 1;
        }
    }
    assert!(checked > 50, "{checked}");
    // Walk: a foot arrives or leaves at each of its 8 inner boundaries.
    assert_eq!(anchored, expect_anchored);
}

#[test]
fn touching_down_contact_points_may_not_sink_into_the_surface() {
    use multicontact::model::kinematics::{contact_point, forward_kinematics};
    use multicontact::problem::families::TOUCH_ALLOWANCE;
    use multicontact::problem::BlockKind;
    use multicontact::sim::reference::Reference;
    // Walk's phase 1 is single support on the right foot; the left foot touches down
    // on the ground at its end, so its last interval is where it may reach the surface.
    let pb = Problem::new(scenario("walk", PlannerFile::default())).unwrap();
    let p = random_p(&pb, 5);
    let (phase, last) = (1, pb.sc.phases[1].intervals - 1);
    let mut reference = Reference::new(&pb, &p);
    let (start, duration) = (
        reference.phase_starts()[phase],
        reference.phase_durations()[phase],
    );
    let m = pb.sc.model.clone();
    let left = m
        .contacts
        .iter()
        .position(|c| c.name == "left_foot")
        .unwrap();
    let mut ws = Workspace::<f64>::new(&m);
    let mut checked = 0;
    for interval in [last - 1, last] {
        let b = pb
            .blocks
            .iter()
            .find(|b| b.kind == BlockKind::Interval { phase, interval })
            .unwrap();
        let functions = pb.inequality_function_rows(b);
        let (s0, s1) = pb.map.phases[phase].spline.interval_bounds(interval);
        let s = 0.5 * (s0 + s1);
        let (g, _) = at_instant(&pb, &p, phase, interval, s);
        let sample = reference.sample(start + duration * s);
        forward_kinematics(&m, &mut ws, &sample.q);
        for point in 0..m.contacts[left].points.len() {
            let label = format!("left_foot[{point}] over ground");
            let f = (0..g.len())
                .find(|&f| pb.rows[functions[f].start].label == format!("{label} #0"))
                .unwrap_or_else(|| panic!("no row {label}"));
            let height = contact_point(&m, &ws, left, point)[1];
            let need = if interval == last {
                -TOUCH_ALLOWANCE
            } else {
                pb.sc.planner.clearance
            };
            assert!(
                (g[f] - (need - height)).abs() < 1e-9,
                "interval {interval} {label}: row {} against need {need} − height {height}",
                g[f]
            );
            checked += 1;
        }
    }
    assert_eq!(checked, 4);
}

#[test]
fn inequalities_hold_exactly_at_interval_ends() {
    // Every interval's end, and each phase's start, carry the inequality functions' exact
    // values as rows, beside the Bernstein rows of the Taylor model.
    let pb = Problem::new(scenario("walk", PlannerFile::default())).unwrap();
    let p = random_p(&pb, 11);
    let ev = pb.evaluate(&pb.variables(&p), false);
    let order = pb.sc.planner.taylor_order;
    let mut checked = 0;
    for b in &pb.blocks {
        let multicontact::problem::BlockKind::Interval { phase, interval } = b.kind else {
            continue;
        };
        let functions = pb.inequality_function_rows(b);
        let ends = if interval == 0 { 2 } else { 1 };
        let (s0, s1) = pb.map.phases[phase].spline.interval_bounds(interval);
        let (start, _) = at_instant(&pb, &p, phase, interval, s0);
        let (end, _) = at_instant(&pb, &p, phase, interval, s1);
        for (f, rows) in functions.iter().enumerate() {
            let rows: Vec<usize> = rows.clone().collect();
            // The second of a mirrored pair (a two-sided bound) shares the first's
            // remainder rows.
            let shares = pb.rows[rows[0]].label.contains(" lower ")
                && matches!(pb.rows[rows[0]].family, Family::Torque | Family::Closure);
            assert_eq!(rows.len(), order + 1 + ends + if shares { 0 } else { 4 });
            let last = rows[order + ends];
            assert!(
                pb.rows[last].label.ends_with("at end"),
                "{}",
                pb.rows[last].label
            );
            assert!((ev.values[last] - end[f]).abs() < 1e-9 * (1.0 + end[f].abs()));
            if interval == 0 {
                let first = rows[order + 1];
                assert!(pb.rows[first].label.ends_with("at start"));
                assert!((ev.values[first] - start[f]).abs() < 1e-9 * (1.0 + start[f].abs()));
            }
            checked += 1;
        }
    }
    assert!(checked > 1000, "{checked}");
}

/// The solver's model of the Lagrangian (`Problem::weighted_row_hessians`, one matrix
/// per block, by forward differences of exact gradients) against central differences
/// of the whole problem's `Σ w_r ∇g_r` along a random direction: the blocks must carry
/// all of the rows' curvature and only theirs, and with the cost, the cost's. To 5e-7
/// of the largest entry: the rows' blocks erred by 1.1e-7 here at the planner's step
/// (3e-9), by 2.8e-6 at the old one (1e-7), and by 4.8e-10 by central differences at
/// 1e-6.
#[test]
fn block_hessians_carry_the_whole_curvature() {
    let pb = Problem::new(scenario("walk", PlannerFile::default())).unwrap();
    let x = pb.variables(&random_p(&pb, 5));
    let n = x.len();
    let mut rng = Rng::new(8);
    let w: Vec<f64> = (0..pb.rows.len())
        .map(|r| rng.next() / pb.rows[r].scale)
        .collect();
    let mut v = rng.vec(n, 1.0);
    for vi in v.iter_mut().skip(pb.n_params()) {
        *vi = 0.0;
    }
    let which = pb.curved_blocks();
    let apply = |hs: &[Vec<f64>]| -> Vec<f64> {
        let mut hv = vec![0.0; n];
        for (h, &b) in hs.iter().zip(&which) {
            let loc = &pb.blocks[b].locals;
            let k = loc.len();
            for i in 0..k {
                for j in 0..k {
                    hv[loc[i]] += h[i * k + j] * v[loc[j]];
                }
            }
        }
        hv
    };
    let rows_only = apply(&pb.weighted_row_hessians(&x, &w, &which, None));
    let jtw = |x: &[f64]| -> Vec<f64> {
        let mut g = vec![0.0; n];
        for &(r, c, val) in &pb.evaluate(x, true).jacobian {
            g[c] += w[r] * val;
        }
        g
    };
    let eps = 1e-6;
    let shifted = |s: f64| -> Vec<f64> { x.iter().zip(&v).map(|(a, b)| a + s * b).collect() };
    let (gp, gm) = (jtw(&shifted(eps)), jtw(&shifted(-eps)));
    let reference: Vec<f64> = (0..n).map(|i| (gp[i] - gm[i]) / (2.0 * eps)).collect();
    let size = reference.iter().fold(0.0f64, |a, r| a.max(r.abs()));
    let worst = (0..n)
        .map(|i| (rows_only[i] - reference[i]).abs())
        .fold(0.0f64, f64::max);
    assert!(size > 1.0, "a curvature to check: {size:e}");
    assert!(
        worst <= 5e-7 * size,
        "block curvature off by {worst:e} of {size:e}"
    );
    // The cost's share: the Hessian of cw Σ r², against central differences of its
    // gradient 2 cw Jᵣᵀ r; it differs from Gauss-Newton's 2 cw JᵣᵀJᵣ by 2 cw Σ r ∇²r.
    let cw = 0.37;
    let with_cost = apply(&pb.weighted_row_hessians(&x, &w, &which, Some(cw)));
    let cost_grad = |x: &[f64]| -> Vec<f64> {
        let ev = pb.evaluate(x, true);
        let mut g = vec![0.0; n];
        for &(r, c, val) in &ev.residual_jacobian {
            g[c] += 2.0 * cw * ev.residuals[r] * val;
        }
        g
    };
    let (cp, cm) = (cost_grad(&shifted(eps)), cost_grad(&shifted(-eps)));
    let cost_ref: Vec<f64> = (0..n).map(|i| (cp[i] - cm[i]) / (2.0 * eps)).collect();
    let ev = pb.evaluate(&x, true);
    let mut jv = vec![0.0; ev.residuals.len()];
    for &(r, c, val) in &ev.residual_jacobian {
        jv[r] += val * v[c];
    }
    let mut gn = vec![0.0; n];
    for &(r, c, val) in &ev.residual_jacobian {
        gn[c] += 2.0 * cw * val * jv[r];
    }
    let cost_size = cost_ref.iter().fold(0.0f64, |a, r| a.max(r.abs()));
    let worst = (0..n)
        .map(|i| (with_cost[i] - rows_only[i] - cost_ref[i]).abs())
        .fold(0.0f64, f64::max);
    assert!(cost_size > 0.0);
    assert!(
        worst <= 5e-7 * cost_size,
        "cost share off by {worst:e} of {cost_size:e}"
    );
    // And the second-order term is there: Gauss-Newton alone is measurably off.
    let gn_off = (0..n)
        .map(|i| (gn[i] - cost_ref[i]).abs())
        .fold(0.0f64, f64::max);
    assert!(
        gn_off > 1e-3 * cost_size,
        "Gauss-Newton off by only {gn_off:e}"
    );
    assert!(pb.cost_blocks_match_intervals());
}

#[test]
fn boundary_rows_do_not_repeat_the_closure_rows_beside_them() {
    // With `closure_anchor = "boundary"`, where a foot arrives or leaves, the adjacent
    // interval's closure rows are expanded at that boundary, and they with the joints'
    // continuity imply the foot's pose, velocity and acceleration there: the boundary
    // has no rows of its own for it. Beside centred closure rows those rows are nearly
    // dependent: at walk's posture guess the scaled equality Jacobian's smallest
    // singular value is 6.5e-7 of its largest (3.2e-3) with centred rows, 1.9e-5
    // (4.4e-2) with anchored ones.
    let ratio = |anchor: ClosureAnchor| {
        let planner = PlannerFile {
            closure_anchor: Some(anchor),
            ..Default::default()
        };
        let pb = Problem::new(scenario("walk", planner)).unwrap();
        let boundary_rows = pb
            .rows
            .iter()
            .filter(|r| r.label.contains("arrives") || r.label.contains("leaves"))
            .count();
        let p = pb.initial_guess(multicontact::problem::init::Init::Posture);
        let ev = pb.evaluate(&pb.variables(&p), true);
        let (_, j) = pb.scaled_equality_jacobian(&ev);
        let s = j.singular_values();
        (boundary_rows, s.min() / s.max())
    };
    let (rows, centred) = ratio(ClosureAnchor::Centre);
    assert_eq!(rows, 8 * 9);
    assert!(centred < 1e-6, "centred: {centred:.2e}");
    let (rows, anchored) = ratio(ClosureAnchor::Boundary);
    assert_eq!(rows, 0);
    assert!(anchored > 1e-5, "anchored: {anchored:.2e}");
}

#[test]
fn a_boundary_with_no_body_staying_keeps_its_rows() {
    // The anchored rows imply a body's arrival only through a body that stays in stance
    // across the boundary (it ties the two phases' computed bases together). On `step`
    // (which anchors them) every boundary has one; with the last phase's right foot
    // swapped for the left alone, boundary 2 has none and keeps its rows for both feet.
    let path = repo().join("scenarios/step.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let sc = Scenario::load(&path).unwrap();
    let labels = |text: &str| -> Vec<String> {
        let sc = Scenario::from_texts(&path, text, &sc.robot_file, &sc.robot_text, None).unwrap();
        Problem::new(sc)
            .unwrap()
            .rows
            .iter()
            .map(|r| r.label.clone())
            .collect()
    };
    let anchored = |ls: &[String], s: &str| ls.iter().filter(|l| l.ends_with(s)).count();
    let step = labels(&text);
    assert!(!step
        .iter()
        .any(|l| l.contains("arrives") || l.contains("leaves")));
    // Closure rows (x, y, θ of the left foot, #0-#3) at phase 0's end and phase 2's start.
    assert_eq!(anchored(&step, "at the end"), 12);
    assert_eq!(anchored(&step, "at the start"), 12);
    let swapped = text.replace(
        "stances = { left_foot = [0.6, 0.0, 0.0], right_foot = [0.3, 0.0, 0.0] }",
        "stances = { left_foot = [0.6, 0.0, 0.0] }",
    );
    assert_ne!(swapped, text);
    let ls = labels(&swapped);
    assert_eq!(
        ls.iter()
            .filter(|l| l.contains("arrives at the end of phase 1"))
            .count(),
        9
    );
    assert_eq!(
        ls.iter()
            .filter(|l| l.contains("leaves at the start of phase 2"))
            .count(),
        9
    );
    assert_eq!(anchored(&ls, "at the start"), 0);
    assert_eq!(anchored(&ls, "at the end"), 12);
}

/// Rows whose gradients are dependent and that can be active together make the QP's
/// active set degenerate (Clarabel failed on such QPs on walk). Two such sets existed:
/// a two-sided bound's upper and lower functions each had remainder rows, identical in
/// P (their high coefficients are negatives), each held by its own epigraph variable;
/// and a stance point's unilateral row beside its two cone rows, three rows on
/// `(f_n, f_t)` that are all active at a point with no force.
#[test]
fn no_inequality_rows_that_can_be_active_together_are_dependent() {
    let pb = Problem::new(scenario("walk", PlannerFile::default())).unwrap();
    let p = random_p(&pb, 5);
    let ev = pb.evaluate(&pb.variables(&p), true);
    let np = pb.n_params();
    let mut grads: Vec<Vec<(usize, f64)>> = vec![Vec::new(); pb.rows.len()];
    for &(r, c, v) in &ev.jacobian {
        if c < np && v != 0.0 {
            grads[r].push((c, v));
        }
    }
    for g in grads.iter_mut() {
        g.sort_by_key(|e| e.0);
    }
    // The same gradient and the same value: rows that are active together. (A gradient
    // that is round-off, as at a point with no remainder, is no row's direction.)
    let norm = |g: &[(usize, f64)]| g.iter().fold(0.0f64, |m, e| m.max(e.1.abs()));
    let same = |r: usize, s: usize| {
        let (a, b) = (&grads[r], &grads[s]);
        let scale = norm(a).max(norm(b));
        let mut diff: std::collections::BTreeMap<usize, f64> = Default::default();
        for &(c, v) in a {
            *diff.entry(c).or_default() += v;
        }
        for &(c, v) in b {
            *diff.entry(c).or_default() -= v;
        }
        scale > 1e-9
            && (ev.values[r] - ev.values[s]).abs() <= 1e-12 * (1.0 + ev.values[r].abs())
            && diff.values().all(|d| d.abs() <= 1e-10 * scale)
    };
    let (mut remainder_rows, mut end_points) = (0, 0);
    for b in &pb.blocks {
        // Remainder rows of one interval: none repeats another.
        let rem: Vec<usize> = b
            .rows
            .clone()
            .filter(|&r| pb.rows[r].label.contains("remainder"))
            .collect();
        remainder_rows += rem.len();
        for (i, &r) in rem.iter().enumerate() {
            for &s in &rem[i + 1..] {
                assert!(
                    !same(r, s),
                    "{} repeats {}",
                    pb.rows[s].label,
                    pb.rows[r].label
                );
            }
        }
        // Friction rows at one point of one interval end: as many as the unknowns
        // (f_n, f_t) they read, so that they stay independent at a point with no force.
        let ends: Vec<usize> = b
            .rows
            .clone()
            .filter(|&r| {
                pb.rows[r].family == Family::Friction && pb.rows[r].label.ends_with("at end")
            })
            .collect();
        let mut by_point: std::collections::BTreeMap<String, usize> = Default::default();
        for &r in &ends {
            let point = pb.rows[r].label.split(']').next().unwrap().to_string();
            *by_point.entry(point).or_default() += 1;
        }
        for (point, n) in by_point {
            assert_eq!(n, 2, "{point}]: {n} friction rows at one interval end");
            end_points += 1;
        }
    }
    assert!(
        remainder_rows > 1000 && end_points > 50,
        "{remainder_rows} {end_points}"
    );
}

/// At the motion's start and end the rest rows make a joint's three outer control
/// points equal, so only the outermost keeps the joint's bounds (three copies of one
/// bound, active together where a joint starts at its limit, were dependent with the
/// rest rows). The rows must then really hold the inner two to it.
#[test]
fn rest_rows_hold_the_control_points_whose_bounds_they_imply() {
    let pb = Problem::new(scenario("walk", PlannerFile::default())).unwrap();
    let map = &pb.map;
    let last = pb.sc.phases.len() - 1;
    let nc = map.phases[last].spline.n_control();
    let rest_rows: Vec<usize> = (0..pb.rows.len())
        .filter(|&r| pb.rows[r].label.contains(" at rest at "))
        .collect();
    assert_eq!(rest_rows.len(), 4 * pb.sc.model.n_joints());
    let mut p = random_p(&pb, 9);
    for j in 0..pb.sc.model.n_joints() {
        for (phase, outer, inner) in [(0, 0, [1, 2]), (last, nc - 1, [nc - 2, nc - 3])] {
            let bounded = map.joint(phase, j, outer);
            assert!(pb.lower()[bounded].is_finite() && pb.upper()[bounded].is_finite());
            for c in inner {
                let i = map.joint(phase, j, c);
                assert!(pb.lower()[i] == f64::NEG_INFINITY && pb.upper()[i] == f64::INFINITY);
                p[i] = p[bounded];
            }
        }
    }
    let rest = |p: &[f64]| -> f64 {
        let ev = pb.evaluate(&pb.variables(p), false);
        rest_rows
            .iter()
            .map(|&r| ev.values[r].abs())
            .fold(0.0, f64::max)
    };
    assert!(rest(&p) < 1e-9, "{}", rest(&p));
    // Any inner point off the outer one breaks a rest row, in proportion.
    for (phase, c) in [(0, 1), (0, 2), (last, nc - 2), (last, nc - 3)] {
        let mut q = p.clone();
        q[map.joint(phase, 1, c)] += 1e-3;
        assert!(rest(&q) > 1e-4, "phase {phase} control {c}: {}", rest(&q));
    }
}

/// `friction_margin = m` plans in the cone narrowed to `(1 − m) μ`: at every instant the
/// pair of cone functions of a point, `±f_t − μ' f_n`, keeps its difference `2 f_t` and
/// scales its sum `−2 μ' f_n` by `1 − m` (the forces themselves do not depend on μ).
#[test]
fn friction_margin_narrows_the_planned_cone() {
    let wide = Problem::new(scenario("walk", PlannerFile::default())).unwrap();
    let narrow = Problem::new(scenario(
        "walk",
        PlannerFile {
            friction_margin: Some(0.25),
            ..Default::default()
        },
    ))
    .unwrap();
    let p = random_p(&wide, 7);
    let mut pairs = 0;
    for b in &wide.blocks {
        let multicontact::problem::BlockKind::Interval { phase, interval } = b.kind else {
            continue;
        };
        let functions = wide.inequality_function_rows(b);
        let (s0, s1) = wide.map.phases[phase].spline.interval_bounds(interval);
        for s in [s0, 0.5 * (s0 + s1), s1] {
            let (gw, _) = at_instant(&wide, &p, phase, interval, s);
            let (gn, _) = at_instant(&narrow, &p, phase, interval, s);
            assert_eq!(gw.len(), gn.len());
            for f in 0..gw.len() {
                let info = &wide.rows[functions[f].start];
                if info.family != Family::Friction || !info.label.contains("cone +") {
                    continue;
                }
                // The "cone -" function of the same point follows its "cone +".
                let (wp, wm, np, nm) = (gw[f], gw[f + 1], gn[f], gn[f + 1]);
                let tol = 1e-9 * (1.0 + wp.abs() + wm.abs());
                assert!(
                    ((np - nm) - (wp - wm)).abs() <= tol,
                    "{}: tangential force changed",
                    info.label
                );
                assert!(
                    ((np + nm) - 0.75 * (wp + wm)).abs() <= tol,
                    "{}: sum {} against 0.75 × {}",
                    info.label,
                    np + nm,
                    wp + wm
                );
                pairs += 1;
            }
        }
    }
    assert!(pairs > 100, "only {pairs} friction pairs checked");
}

/// Why session 22's cartwheel (`tests/fixtures/cartwheel_back.toml`, the foot landing
/// at angle 0) has no solution (docs/cartwheel.md): its swing must pass the torso
/// upright over the hand. Near a base angle of −0.6 on the right hand alone the shoulder is at most
/// an arm's length (0.59 m) above the hand and the pelvis 0.2 m above the ground, and
/// legs that flex at most 1.9 rad at the hip or extend 0.5 rad point at least 0.27 rad
/// below the horizontal: the feet are in the ground whatever the other joints do. No
/// start of 300 finds a posture there, even with every link allowed the clearance onto
/// the ground, while postures on either side of that band are found.
#[test]
fn cartwheels_swing_passes_a_base_angle_where_no_posture_clears_the_ground() {
    use multicontact::model::reach::{posture_at_angle, Starts};
    let sc = Scenario::load(&repo().join("tests/fixtures/cartwheel_back.toml")).unwrap();
    let swing = &sc.phases[1];
    assert_eq!(
        swing.stances.len(),
        1,
        "the swing is on the right hand alone"
    );
    let slack = sc.planner.clearance;
    let mut rng = Starts::new(7);
    let mut at = |angle: f64| posture_at_angle(&sc, swing, angle, slack, &[], 300, &mut rng);
    for angle in [-1.5, -0.9, -0.3, 0.5] {
        let q = at(angle).unwrap_or_else(|| panic!("a posture at {angle} rad"));
        assert!((q[2] - angle).abs() < 1e-3);
    }
    for angle in [-0.62, -0.57] {
        assert!(at(angle).is_none(), "no posture at {angle} rad");
    }
}

/// Climb's first phase stands on both feet at one point: the second foot is held by
/// equal leg joints (`model::twin`), rows that vanish exactly when the joints agree,
/// and then the foot's pose is on its target too, where the pose rows would have lost
/// rank with the knees straight.
#[test]
fn a_foot_on_its_twins_target_is_held_by_equal_joints() {
    let pb = Problem::new(scenario("climb", PlannerFile::default())).unwrap();
    let m = &pb.sc.model;
    let joint = |n: &str| m.joints.iter().position(|j| j.name == n).unwrap();
    let twin_rows: Vec<usize> = (0..pb.rows.len())
        .filter(|&r| pb.rows[r].equality && pb.rows[r].label.contains("as its twin"))
        .collect();
    let per_interval = 3 * (pb.sc.planner.equality_order + 1);
    assert_eq!(twin_rows.len(), pb.sc.phases[0].intervals * per_interval);
    assert!(twin_rows.iter().all(|&r| pb.rows[r].phase == 0));
    assert!(pb.rows[twin_rows[0]].label.contains("left_hip = right_hip"));

    let mut p = random_p(&pb, 5);
    let sp = &pb.map.phases[0].spline;
    for side in ["hip", "knee", "ankle"] {
        let (l, r) = (
            joint(&format!("left_{side}")),
            joint(&format!("right_{side}")),
        );
        for c in 0..sp.n_control() {
            p[pb.map.joint(0, l, c)] = p[pb.map.joint(0, r, c)];
        }
    }
    let ev = pb.evaluate(&pb.variables(&p), false);
    for &r in &twin_rows {
        assert!(
            ev.values[r].abs() < 1e-12,
            "{}: {}",
            pb.rows[r].label,
            ev.values[r]
        );
    }
    // Equal joints put the left foot's frame on the right foot's, so the two residuals
    // agree; the computed base makes the residuals of a phase sum to zero, so where the
    // hand's rows hold, both feet are on their shared target.
    let index = |n: &str| {
        let body = m.contact_index(n).unwrap();
        pb.sc.phases[0]
            .stances
            .iter()
            .position(|s| s.body == body)
            .unwrap()
    };
    let (lf, rf, lh) = (index("left_foot"), index("right_foot"), index("left_hand"));
    let mut mo = Motion::<f64, 8>::new(&pb.sc);
    let (s0, s1) = sp.interval_bounds(1);
    for s in [0.1, 0.45, 0.9].map(|u| s0 + u * (s1 - s0)) {
        let at = At {
            phase: 0,
            interval: 1,
            s0: s,
            half: 0.0,
        };
        mo.eval(&pb.sc, &pb.map, at, &|i| p[i]);
        let r = |body: usize, a: usize| mo.closure[3 * body + a].c[0];
        for a in 0..3 {
            assert!(
                (r(lf, a) - r(rf, a)).abs() < 1e-12,
                "{} vs {}",
                r(lf, a),
                r(rf, a)
            );
            assert!((r(lf, a) + r(rf, a) + r(lh, a)).abs() < 1e-12);
        }
    }
    // A knee apart is a violated twin row, as it should be.
    p[pb.map.joint(0, joint("left_knee"), 2)] -= 0.01;
    let ev = pb.evaluate(&pb.variables(&p), false);
    assert!(twin_rows.iter().any(|&r| ev.values[r].abs() > 1e-4));
}

/// `boundary_units = "spline"` (climb's) divides the boundaries' velocity and
/// acceleration rows by what a control point makes of them in the shortest phase;
/// position rows and SI scenarios keep unit scales.
#[test]
fn spline_boundary_units_scale_the_derivative_rows() {
    use multicontact::model::scenario::BoundaryUnits;
    let with = |units| {
        let planner = PlannerFile {
            boundary_units: Some(units),
            ..Default::default()
        };
        Problem::new(scenario("climb", planner)).unwrap()
    };
    let (climb, spline) = (with(BoundaryUnits::Si), with(BoundaryUnits::Spline));
    // Degree 7, 4 intervals in 0.2 s at the least beside every inner boundary but the
    // first and the last (3 intervals).
    let (p, rate) = (7.0, 4.0 / 0.2);
    let scale = |pb: &Problem, label: &str| {
        let r = pb.rows.iter().find(|r| r.label == label).unwrap();
        assert_eq!(r.family, Family::Boundary);
        r.scale
    };
    for (what, spline_unit) in [
        ("position", 1.0),
        ("velocity", p * rate),
        ("acceleration", p * (p - 1.0) * rate * rate),
    ] {
        let label = format!("left_knee {what} continuous into phase 4");
        assert_eq!(scale(&climb, &label), 1.0);
        assert!((scale(&spline, &label) - spline_unit).abs() < 1e-9 * spline_unit);
    }
    let accel = "right_hand arrives at the end of phase 3: acceleration x";
    assert!((scale(&spline, accel) - p * (p - 1.0) * rate * rate).abs() < 1e-6);
    // The scenario file asks for them.
    let sc = Scenario::load(&repo().join("scenarios/climb.toml")).unwrap();
    assert_eq!(sc.planner.boundary_units, BoundaryUnits::Spline);
}

/// Issue 4's criterion for a converged plan: every inequality family within 1e-6 in its
/// own units at the dense samples, the closure within 1e-4 m and 1e-4 rad.
fn assert_meets_the_dense_criterion(v: &multicontact::problem::verify::Verification) {
    for (name, w) in [
        ("joint position", &v.joint_position),
        ("joint velocity", &v.joint_velocity),
        ("torque", &v.torque),
        ("friction", &v.friction),
        ("clearance", &v.clearance),
    ] {
        assert!(w.violation <= 1e-6, "{name}: {w:?}");
    }
    for w in [&v.closure_position, &v.closure_angle] {
        assert!(w.violation <= 1e-4, "closure: {w:?}");
    }
}

/// Climb in case 1 (β = 1), which the paper reports infeasible without internal forces
/// (Sec. IV-D), holds every friction cone in ours: the committed plan (session 37's 149
/// cold iterations, then session 39's 98 warm ones to convergence), verified densely.
/// At the optimum some cones are active, so their rows sit at the solver's tolerance,
/// not at 0. F1 with α = 10 weighs a tangential force's
/// square ten times a normal one's, so the uniform weights already press the hand into
/// the wall against the feet; with the same joints and α = 1 that squeeze shrinks and
/// the cones break.
#[test]
fn climb_in_case_one_holds_its_friction_cones_by_the_weighting_alone() {
    let path = repo().join("validation/plans/climb_case1.plan.json");
    let (pf, sc) = multicontact::log::read::load_plan(&path).expect("the committed plan");
    assert_eq!(sc.name, "climb");
    assert_eq!(sc.planner.case, 1);
    assert_eq!(sc.planner.tangential_weight, 10.0);
    assert_eq!(pf.status, "converged");
    let mut unit = sc.clone();
    let pb = Problem::new(sc).unwrap();
    let v = pb.verify(&pf.parameters, 201);
    assert_meets_the_dense_criterion(&v);
    // The squeeze: at the motion's start the hand's normal force on the wall is
    // horizontal and the feet's horizontal forces oppose it.
    let hand = pb
        .sc
        .model
        .contacts
        .iter()
        .position(|c| c.name == "left_hand")
        .unwrap();
    let mut r = multicontact::sim::reference::Reference::new(&pb, &pf.parameters);
    let s = r.sample(0.0);
    let (mut hand_fx, mut hand_fn, mut others_fx) = (0.0, 0.0, 0.0);
    for p in &s.points {
        if p.body == hand {
            hand_fx += p.force[0];
            hand_fn += p.normal;
        } else {
            others_fx += p.force[0];
        }
    }
    assert!(hand_fn > 200.0, "the hand's normal force {hand_fn} N");
    assert!(
        hand_fx < -200.0 && others_fx > 200.0,
        "{hand_fx} N against {others_fx} N"
    );
    unit.planner.tangential_weight = 1.0;
    let pb1 = Problem::new(unit).unwrap();
    let v1 = pb1.verify(&pf.parameters, 201);
    // 255.6 N at the right hand in phase 7.
    assert!(v1.friction.violation > 10.0, "{:?}", v1.friction);
}

/// `problem::handover`'s case-1 distribution is the planner's F2: at every boundary of
/// climb's converged case-1 plan, the wrench its forces make just before the boundary,
/// distributed by `handover::distribution` over the next phase's stance targets, is what
/// the dynamics give just after it; and no boundary of the plan has more room in both
/// sides' cones than the linear program's best.
#[test]
fn case_one_handover_is_the_planners_force_distribution_at_every_boundary() {
    use multicontact::problem::handover::{boundary_points, distribution, handover};
    let path = repo().join("validation/plans/climb_case1.plan.json");
    let (pf, sc) = multicontact::log::read::load_plan(&path).expect("the committed plan");
    let pb = Problem::new(sc).unwrap();
    let sc = &pb.sc;
    let mu = sc.planned_friction();
    let mut r = multicontact::sim::reference::Reference::new(&pb, &pf.parameters);
    let starts = r.phase_starts().to_vec();
    for k in 1..sc.phases.len() {
        let (before, after) = (r.sample(starts[k] - 1e-9), r.sample(starts[k] + 1e-9));
        assert_eq!((before.phase, after.phase), (k - 1, k));
        let mut w = [0.0; 3];
        for p in &before.points {
            w[0] += p.force[0];
            w[1] += p.force[1];
            w[2] += p.pos[0] * p.force[1] - p.pos[1] * p.force[0];
        }
        let points = boundary_points(sc, k);
        let maps = distribution(&points, sc.planner.tangential_weight);
        assert_eq!(points.len(), after.points.len());
        let mut worst = 0.0f64;
        for ((bp, m), p) in points.iter().zip(&maps).zip(&after.points) {
            assert_eq!((bp.body, bp.point), (p.body, p.point));
            for row in 0..2 {
                let f: f64 = (0..3).map(|j| m[row][j] * w[j]).sum();
                worst = worst.max((f - p.force[row]).abs());
            }
        }
        // Forces of hundreds of newtons, stance points within 1e-4 m of their targets.
        assert!(worst < 0.5, "boundary {k}: {worst} N off F2");
        let room = room_at_boundary(&before, &after, mu);
        let best = handover(sc, k).unwrap().margin;
        assert!(room >= -1e-9, "boundary {k}: the plan holds its cones");
        assert!(room <= best + 1e-3, "boundary {k}: {room} > {best}");
    }
}

/// The least cone margin `μ f_n − |f_t|` of both sides of a boundary, per unit of normal
/// load (both sides' normal forces summing to 2), as `handover` measures it.
fn room_at_boundary(
    before: &multicontact::sim::reference::Sample,
    after: &multicontact::sim::reference::Sample,
    mu: f64,
) -> f64 {
    let both = || before.points.iter().chain(&after.points);
    let load: f64 = both().map(|p| p.normal).sum::<f64>() / 2.0;
    let least = both()
        .map(|p| mu * p.normal - p.tangential.abs())
        .fold(f64::INFINITY, f64::min);
    least / load
}

/// Case 1 converges on a cartwheel whose touchdown leaves room (`handover`: +1.12e-2
/// landing at 1.3 m, against −2.69e-3 at the benchmark's 1.6 m): session 40's cold plan
/// of `scenarios/cartwheel_near.toml` (453 iterations, `remainder_trust = 100`) meets the
/// dense criterion, and at the touchdown it uses part of the room the program finds.
#[test]
fn cartwheel_near_converges_in_case_one() {
    use multicontact::problem::handover::handover;
    let path = repo().join("validation/plans/cartwheel_near_case1.plan.json");
    let (pf, sc) = multicontact::log::read::load_plan(&path).expect("the committed plan");
    assert_eq!((sc.name.as_str(), sc.planner.case), ("cartwheel_near", 1));
    assert_eq!(pf.status, "converged");
    let pb = Problem::new(sc).unwrap();
    assert_meets_the_dense_criterion(&pb.verify(&pf.parameters, 201));
    let mut r = multicontact::sim::reference::Reference::new(&pb, &pf.parameters);
    let t = r.phase_starts()[2];
    let (before, after) = (r.sample(t - 1e-9), r.sample(t + 1e-9));
    let room = room_at_boundary(&before, &after, pb.sc.friction);
    let best = handover(&pb.sc, 2).unwrap().margin;
    assert!(
        best > 1e-2 && (-1e-9..=best + 1e-3).contains(&room),
        "{room} of {best}"
    );
}

/// A committed plan of `validation/plans`, its problem and its cost.
fn committed_plan(name: &str) -> (multicontact::planner::PlanFile, Problem, f64) {
    let path = repo().join("validation/plans").join(name);
    let (pf, sc) = multicontact::log::read::load_plan(&path).expect("a committed plan");
    let pb = Problem::new(sc).unwrap();
    let cost = pb.evaluate(&pb.variables(&pf.parameters), false).cost;
    (pf, pb, cost)
}

/// Every committed plan (README, "The benchmark motions today") is a converged one that
/// meets the dense criterion, and on each motion with more than one case the costs fall
/// from case 1 to case 3 (the paper's order, Table IV).
#[test]
fn every_committed_plan_converged_and_holds_densely_in_the_papers_cost_order() {
    let dir = repo().join("validation/plans");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.ends_with(".plan.json"))
        .collect();
    names.sort();
    assert!(names.len() >= 8, "{names:?}");
    let mut costs: std::collections::BTreeMap<String, Vec<(u8, f64)>> = Default::default();
    for name in &names {
        let (pf, pb, cost) = committed_plan(name);
        assert_eq!(pf.status, "converged", "{name}");
        let v = pb.verify(&pf.parameters, 201);
        assert_meets_the_dense_criterion(&v);
        costs
            .entry(pb.sc.name.clone())
            .or_default()
            .push((pb.sc.planner.case, cost));
    }
    for (motion, mut by_case) in costs {
        by_case.sort_by_key(|&(case, _)| case);
        for pair in by_case.windows(2) {
            assert!(pair[0].1 > pair[1].1, "{motion}: {by_case:?}");
        }
    }
}

/// Climb in case 2, session 39's plan (warm-started from the case-3 plan across cases,
/// `ParamMap::carry`, and converged after 304 iterations over three runs): every
/// inequality holds densely, the closure is within 1e-4, and its cost lies between the
/// committed case-3 and case-1 plans', the paper's order (Table IV).
#[test]
fn climbs_case_two_plan_holds_densely_and_costs_between_cases_three_and_one() {
    let (pf, pb, cost2) = committed_plan("climb_case2.plan.json");
    assert_eq!((pb.sc.name.as_str(), pb.sc.planner.case), ("climb", 2));
    assert_eq!(pf.status, "converged");
    let v = pb.verify(&pf.parameters, 201);
    assert_meets_the_dense_criterion(&v);
    let (_, pb3, cost3) = committed_plan("climb.plan.json");
    let (_, pb1, cost1) = committed_plan("climb_case1.plan.json");
    assert_eq!((pb3.sc.planner.case, pb1.sc.planner.case), (3, 1));
    assert!(cost3 < cost2 && cost2 < cost1, "{cost3} {cost2} {cost1}");
}

/// cartwheel_near in cases 3 and 2 under `closure_anchor = "boundary"`: case 3 cold with
/// the paper's centre rows stalled on the touchdown interval's closure rows (scaled
/// violation 2e-6) and converged warm from there with the boundary rows (session 41);
/// case 2 converged cold in one run with them (session 43's plan, 15 971.82, after
/// session 42's, 15 971.88). Both meet the dense
/// criterion, and with case 1's plan the costs are in the paper's order (Table IV).
#[test]
fn cartwheel_near_converges_in_cases_three_and_two_in_the_papers_cost_order() {
    let mut costs = Vec::new();
    for case in [3, 2, 1] {
        let (pf, pb, cost) = committed_plan(&format!("cartwheel_near_case{case}.plan.json"));
        assert_eq!(
            (pb.sc.name.as_str(), pb.sc.planner.case),
            ("cartwheel_near", case)
        );
        assert_eq!(pf.status, "converged", "case {case}");
        if case != 1 {
            assert_eq!(
                pb.sc.planner.closure_anchor,
                multicontact::model::scenario::ClosureAnchor::Boundary
            );
            assert_meets_the_dense_criterion(&pb.verify(&pf.parameters, 201));
        }
        costs.push(cost);
    }
    assert!(costs[0] < costs[1] && costs[1] < costs[2], "{costs:?}");
}

/// Opposed rows (what the solver nets the multipliers of) are a two-sided bound's
/// Bernstein rows of one index, upper and lower: their gradients cancel on every
/// parameter and add on the one epigraph variable they share.
#[test]
fn opposed_rows_are_the_two_sides_of_one_bound() {
    use multicontact::solver::Nlp;
    use std::collections::BTreeMap;
    let pb = Problem::new(scenario("walk", PlannerFile::default())).unwrap();
    let p = random_p(&pb, 11);
    let ev = pb.evaluate(&pb.variables(&p), true);
    let mut grads: Vec<BTreeMap<usize, f64>> = vec![BTreeMap::new(); pb.rows.len()];
    for &(r, c, v) in &ev.jacobian {
        *grads[r].entry(c).or_default() += v;
    }
    let (mut bands, mut torques) = (0, 0);
    for (r, row) in pb.rows.iter().enumerate() {
        let Some(s) = pb.opposed_row(r) else {
            assert!(
                !(row.label.contains(" band ") || row.family == Family::Torque)
                    || !row.label.split(' ').next_back().unwrap().starts_with('#'),
                "{} has no opposed row",
                row.label
            );
            continue;
        };
        assert_eq!(pb.opposed_row(s), Some(r), "{}", row.label);
        assert_ne!(row.family, Family::Friction);
        if r > s {
            continue;
        }
        assert_eq!(
            row.label.replace(" upper ", " lower "),
            pb.rows[s].label,
            "{} against {}",
            row.label,
            pb.rows[s].label
        );
        let mut sum = grads[r].clone();
        for (&c, &v) in &grads[s] {
            *sum.entry(c).or_default() += v;
        }
        let scale = grads[r].values().fold(0.0f64, |m, v| m.max(v.abs()));
        let shared: Vec<usize> = sum
            .iter()
            .filter(|(_, v)| v.abs() > 1e-10 * scale)
            .map(|(&c, _)| c)
            .collect();
        assert_eq!(shared.len(), 1, "{}: {:?}", row.label, shared);
        assert!(shared[0] >= pb.n_params(), "{}", row.label);
        assert!((sum[&shared[0]] - 2.0).abs() < 1e-12);
        if row.label.contains(" band ") {
            bands += 1;
        } else {
            torques += 1;
        }
    }
    assert!(
        bands > 0 && torques > 0,
        "{bands} band and {torques} torque pairs"
    );
}
