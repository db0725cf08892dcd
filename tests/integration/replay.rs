//! The Rapier world against the model: state round trips, free flight against the
//! model's own RK4, and one step of joint dynamics against `M⁻¹(Γ − h)`.

use crate::util::{robot, Rng};
use multicontact::model::dynamics::{forward_dynamics, mass_matrix, momentum, rnea};
use multicontact::model::kinematics::{forward_kinematics, forward_velocities, link_pose};
use multicontact::model::{Model, Workspace};
use multicontact::sim::feedforward::FeedForward;
use multicontact::sim::world::{World, WorldSettings};

fn world(m: &Model, settings: WorldSettings) -> World {
    World::new(m, &[], 1.0, settings)
}

/// A world of `m` with its base pinned (no surfaces), stepping `h`, with Rapier's
/// implicit velocity-product forces or the replay's explicit ones.
fn pinned_world(m: &Model, h: f64, implicit_coriolis: bool) -> World {
    let settings = WorldSettings {
        dt: h,
        fixed_base: true,
        implicit_coriolis,
        ..Default::default()
    };
    world(m, settings)
}

fn random_state(m: &Model, rng: &mut Rng, speed: f64) -> (Vec<f64>, Vec<f64>) {
    let mut q = rng.vec(m.dof(), 0.8);
    q[0] += 0.3;
    q[1] += 1.0;
    (q, rng.vec(m.dof(), speed))
}

#[test]
fn state_round_trips_through_rapier() {
    for name in ["walker", "climber"] {
        let m = robot(name);
        let mut w = world(&m, WorldSettings::default());
        let mut ws = Workspace::new(&m);
        let mut rng = Rng::new(3);
        for _ in 0..5 {
            let (q, qd) = random_state(&m, &mut rng, 2.0);
            w.set_state(&q, &qd);
            let (q2, qd2) = (w.positions(), w.velocities());
            for i in 0..m.dof() {
                assert!(
                    (q[i] - q2[i]).abs() < 1e-12,
                    "{name} q[{i}]: {} vs {}",
                    q[i],
                    q2[i]
                );
                assert!(
                    (qd[i] - qd2[i]).abs() < 1e-12,
                    "{name} qd[{i}]: {} vs {}",
                    qd[i],
                    qd2[i]
                );
            }
            forward_kinematics(&m, &mut ws, &q);
            for (l, f) in w.link_frames().iter().enumerate() {
                let p = link_pose(&ws, l);
                let da = (p[2] - f[2]).rem_euclid(std::f64::consts::TAU);
                let da = da.min(std::f64::consts::TAU - da);
                assert!(
                    (p[0] - f[0]).hypot(p[1] - f[1]) < 1e-12 && da < 1e-12,
                    "{name} link {l}"
                );
            }
        }
    }
}

fn rk4(m: &Model, q: &[f64], qd: &[f64], dt: f64, steps: usize) -> (Vec<f64>, Vec<f64>) {
    let mut ws = Workspace::new(m);
    let tau = vec![0.0; m.dof()];
    let (mut q, mut v) = (q.to_vec(), qd.to_vec());
    let add = |a: &[f64], b: &[f64], h: f64| -> Vec<f64> {
        a.iter().zip(b).map(|(x, y)| x + h * y).collect()
    };
    for _ in 0..steps {
        let a1 = forward_dynamics(m, &mut ws, &q, &v, &tau);
        let (q2, v2) = (add(&q, &v, dt / 2.0), add(&v, &a1, dt / 2.0));
        let a2 = forward_dynamics(m, &mut ws, &q2, &v2, &tau);
        let (q3, v3) = (add(&q, &v2, dt / 2.0), add(&v, &a2, dt / 2.0));
        let a3 = forward_dynamics(m, &mut ws, &q3, &v3, &tau);
        let (q4, v4) = (add(&q, &v3, dt), add(&v, &a3, dt));
        let a4 = forward_dynamics(m, &mut ws, &q4, &v4, &tau);
        for i in 0..q.len() {
            q[i] += dt / 6.0 * (v[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i]);
            v[i] += dt / 6.0 * (a1[i] + 2.0 * a2[i] + 2.0 * a3[i] + a4[i]);
        }
    }
    (q, v)
}

fn momentum_of(m: &Model, q: &[f64], qd: &[f64]) -> [f64; 3] {
    let mut ws = Workspace::new(m);
    forward_kinematics(m, &mut ws, q);
    forward_velocities(m, &mut ws, qd);
    let (p, l) = momentum(m, &ws);
    // `momentum` is about the base origin, which moves: shift to the world origin.
    [p[0], p[1], l + q[0] * p[1] - q[1] * p[0]]
}

/// Free flight without gravity or torque, Rapier (1 ms, 2 substeps) against RK4 at
/// 0.1 ms: the engine is first order, so its error after T = 0.5 s scales as dt.
fn free_flight_error(dt: f64) -> (f64, f64) {
    let m = robot("climber").with_gravity(0.0);
    let mut rng = Rng::new(11);
    let (q0, qd0) = random_state(&m, &mut rng, 1.0);
    // Two substeps: the bound below is for an integration step of dt/2.
    let settings = WorldSettings {
        dt,
        substeps: 2,
        ..Default::default()
    };
    let mut w = world(&m, settings);
    w.set_state(&q0, &qd0);
    let steps = (0.5 / dt).round() as usize;
    for _ in 0..steps {
        w.set_torques(&m, &vec![0.0; m.n_joints()]);
        w.step();
    }
    let (q, qd) = (w.positions(), w.velocities());
    let (qr, _) = rk4(&m, &q0, &qd0, 1e-4, 5000);
    let err = q
        .iter()
        .zip(&qr)
        .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
    let (p0, p1) = (momentum_of(&m, &q0, &qd0), momentum_of(&m, &q, &qd));
    let dp = (0..3).fold(0.0f64, |a, k| {
        a.max((p1[k] - p0[k]).abs() / p0[k].abs().max(1.0))
    });
    (err, dp)
}

#[test]
fn free_flight_matches_rk4_to_first_order_and_conserves_momentum() {
    let (e1, p1) = free_flight_error(1e-3);
    let (e2, p2) = free_flight_error(5e-4);
    eprintln!("free flight: coordinate error {e1:.3e} / {e2:.3e}, momentum {p1:.3e} / {p2:.3e} (1 ms / 0.5 ms)");
    // Rapier's multibody step is first order: its error after T must be of order
    // dt·T·|q̈| (|q̈| ~ 1 rad/s² here, so 5e-4 at 1 ms) and halve with dt. A wrong mass,
    // inertia, frame or a leftover damping gives an error that does not shrink with dt.
    assert!(e1 < 5e-4, "coordinate error {e1} at 1 ms");
    assert!(
        (e1 / e2 - 2.0).abs() < 0.3,
        "coordinate error ratio {}",
        e1 / e2
    );
    // Momentum is conserved to the same order (relative change 1e-4 at most, halving).
    assert!(p1 < 1e-4, "momentum change {p1} at 1 ms");
    assert!(
        (p1 / p2 - 2.0).abs() < 0.3,
        "momentum change ratio {}",
        p1 / p2
    );
}

#[test]
fn one_step_of_a_torque_pulse_matches_the_model() {
    let m = robot("walker");
    let n = m.n_joints();
    // One solver pass: with substeps, the later ones already see the velocity the first
    // gave (Coriolis terms of order (a·dt)², 1e-4 of a here).
    let settings = WorldSettings {
        dt: 1e-3,
        substeps: 1,
        fixed_base: true,
        ..Default::default()
    };
    let mut rng = Rng::new(5);
    for joint in 0..n {
        let mut w = world(&m, settings);
        let (q, _) = random_state(&m, &mut rng, 0.0);
        let qd = vec![0.0; m.dof()];
        w.set_state(&q, &qd);
        let mut tau = vec![0.0; n];
        tau[joint] = 40.0;
        w.set_torques(&m, &tau);
        w.step();
        let acc: Vec<f64> = w.velocities()[3..]
            .iter()
            .map(|v| v / settings.dt)
            .collect();
        // Fixed base: the joint block of M and of h.
        let mut ws = Workspace::new(&m);
        let dof = m.dof();
        let mut h = vec![0.0; dof];
        rnea(&m, &mut ws, &q, &qd, &vec![0.0; dof], &mut h);
        let mut mm = vec![0.0; dof * dof];
        mass_matrix(&m, &mut ws, &q, &mut mm);
        let mj = nalgebra::DMatrix::from_fn(n, n, |r, c| mm[(3 + r) * dof + 3 + c]);
        let rhs = nalgebra::DVector::from_fn(n, |r, _| tau[r] - h[3 + r]);
        let expect = mj.cholesky().unwrap().solve(&rhs);
        let scale = expect.amax();
        for r in 0..n {
            let err = (acc[r] - expect[r]).abs();
            assert!(
                err < 1e-6 * scale,
                "pulse on {joint}: joint {r} {} vs {}",
                acc[r],
                expect[r]
            );
        }
    }
}

/// One step of the fixed-base walker moving at joint rates up to 3 rad/s, fed the
/// inverse dynamics of an acceleration at the step's start state. With explicit
/// velocity-product forces (the default) Rapier's step is `M a = τ − c(q, v) − g`, the
/// model's own dynamics, to round-off; Rapier's stock implicit form is its own
/// approximation of `M a + c(q, v + h a) = τ − g`, which at these rates is off by up to
/// 0.3 rad/s² (docs/replay.md, session 29), and is asserted to differ so that the
/// switch is seen to act.
#[test]
fn one_step_of_a_moving_chain_is_the_models_dynamics_with_explicit_coriolis() {
    let m = robot("walker");
    let (dof, n) = (m.dof(), m.n_joints());
    let mut ws = Workspace::new(&m);
    let mut rng = Rng::new(17);
    let h = 1e-3;
    for trial in 0..4 {
        let (q, mut qd) = random_state(&m, &mut rng, 3.0);
        qd[..3].fill(0.0);
        let mut a = rng.vec(dof, 20.0);
        a[..3].fill(0.0);
        let mut d = vec![0.0; dof];
        rnea(&m, &mut ws, &q, &qd, &a, &mut d);
        let scale = a.iter().fold(0.0f64, |s, x| s.max(x.abs()));
        let mut errors = [0.0f64; 2];
        for (k, implicit) in [false, true].into_iter().enumerate() {
            let mut w = pinned_world(&m, h, implicit);
            w.set_state(&q, &qd);
            w.set_torques(&m, &d[3..]);
            w.step();
            let v = w.velocities();
            errors[k] = (0..n).fold(0.0f64, |e, j| {
                e.max(((v[3 + j] - qd[3 + j]) / h - a[3 + j]).abs())
            }) / scale;
        }
        eprintln!(
            "trial {trial}: relative acceleration error {:.2e} explicit, {:.2e} implicit",
            errors[0], errors[1]
        );
        // Round-off: velocities of a few rad/s differenced over 1 ms keep ~1e-15 / 1e-3
        // of 20 rad/s² (measured 8e-15 to 1.2e-14 relative).
        assert!(errors[0] < 1e-11, "explicit: {:e}", errors[0]);
        assert!(errors[1] > 1e-5, "implicit: {:e}", errors[1]);
    }
}

/// The consistent feed-forward of a prescribed joint motion (the walker, base pinned, no
/// contact, joints at up to 3 rad/s) against Rapier over 0.2 s. With explicit
/// velocity-product forces Rapier's step is symplectic Euler in its coordinates, which the
/// consistent torque inverts exactly, so every sample is met to round-off; with Rapier's
/// stock implicit forces (and the torque's `v⁺` variant for them) the joints end about
/// 1.5e-3 rad off (`examples/integrator_check`: 1.46e-3).
#[test]
fn the_consistent_torque_meets_every_sample_of_a_free_multibody_motion() {
    use multicontact::sim::feedforward::{engine_coordinates, ConsistentStep};
    use multicontact::sim::reference::Sample;
    let m = robot("walker");
    let (dof, nj) = (m.dof(), m.n_joints());
    let h = 1e-3;
    let sample = |t: f64| {
        let mut q = vec![0.0; dof];
        q[1] = 1.0;
        for j in 0..nj {
            let w = 6.0 + 2.0 * j as f64;
            q[3 + j] = 0.2 * (j as f64 - 2.5) / 3.0 + 3.0 / w * (w * t + 0.7 * j as f64).sin();
        }
        Sample {
            t,
            phase: 0,
            q,
            qd: vec![0.0; dof],
            qdd: vec![0.0; dof],
            tau: vec![0.0; nj],
            points: Vec::new(),
        }
    };
    let mut ws = Workspace::new(&m);
    let mut worst = [0.0f64; 2];
    for (k, implicit) in [false, true].into_iter().enumerate() {
        let mut w = pinned_world(&m, h, implicit);
        let (s0, sb) = (sample(0.0), sample(-h));
        let v0: Vec<f64> = (0..dof).map(|i| (s0.q[i] - sb.q[i]) / h).collect();
        w.set_state(&s0.q, &v0);
        let mut prev = engine_coordinates(&m, &sb.q);
        let mut now = s0;
        let mut tau = vec![0.0; nj];
        for step in 0..200 {
            let next = sample((step + 1) as f64 * h);
            let chi_next = engine_coordinates(&m, &next.q);
            ConsistentStep {
                prev: &prev,
                sample: &now,
                next: &chi_next,
                h,
                implicit_coriolis: implicit,
            }
            .torque(&m, &mut ws, &mut tau);
            w.set_torques(&m, &tau);
            w.step();
            let q = w.positions();
            for j in 0..nj {
                worst[k] = worst[k].max((q[3 + j] - next.q[3 + j]).abs());
            }
            prev = engine_coordinates(&m, &now.q);
            now = next;
        }
    }
    eprintln!(
        "consistent torque, free multibody over 0.2 s: {:.2e} rad explicit, {:.2e} implicit",
        worst[0], worst[1]
    );
    // Round-off: 200 steps of coordinates near 1 rad, each update exact to ~1e-16
    // (measured 1.1e-16 rad).
    assert!(worst[0] < 1e-12, "explicit: {:e}", worst[0]);
    assert!(worst[1] > 1e-4, "implicit: {:e}", worst[1]);
}

/// The walker standing still on its left foot: the initial guess of the balance fixture
/// is a constant static posture holding itself with the statics' torques, a plan built
/// by hand (no solver).
fn standing_plan() -> multicontact::problem::Problem {
    let sc = multicontact::model::Scenario::load(
        &crate::util::repo().join("tests/fixtures/balance.toml"),
    )
    .unwrap();
    multicontact::problem::Problem::new(sc).unwrap()
}

/// Replays the standing plan under `world` and checks its segments against bounds for a
/// contact of `world.contact_frequency` (0: rigid).
fn standing_still_holds(world: WorldSettings) {
    use multicontact::problem::init::Init;
    use multicontact::sim::replays::{run_replays, ReplayPlan};
    let problem = standing_plan();
    let p = problem.initial_guess(Init::Posture);
    let mut plan = ReplayPlan::default();
    plan.settings.world = world;
    // Sampled torques, so that the ideal engine's yardstick runs beside every window;
    // on exact statics they are the consistent ones to 1e-8 N m (the next test).
    plan.settings.feed_forward = FeedForward::Sampled;
    let r = run_replays(&problem, &p, &plan, |_, _, _| {});
    let (dp, da, dj) = r.segment_drift();
    let slip = r.windows.iter().fold(0.0f64, |a, s| a.max(s.contacts.slip));
    let margin = r
        .windows
        .iter()
        .fold(1.0f64, |a, s| a.min(s.contacts.min_simulated_margin));
    let model = r.linearised[0].rate;
    let f = world.contact_frequency;
    let ideal = r.windows.iter().fold(0.0f64, |a, s| {
        let d = s
            .ideal_engine
            .expect("an open-loop replay of sampled torques has the ideal engine beside it");
        a.max(d.base_position).max(d.base_angle).max(d.joint)
    });
    // Exact statics with exact contacts: the ideal engine has nothing to drift from but
    // round-off (4e-15 measured), so everything Rapier drifts is Rapier's.
    assert!(
        ideal < 1e-10,
        "the ideal engine drifts {ideal} on exact statics"
    );
    eprintln!(
        "standing ({} substeps, {f} Hz): segment drift {dp:.2e} m {da:.2e} rad joints {dj:.2e} rad, \
         slip {slip:.2e} m, margin {margin:.3}, growth {:?} vs linearised {model:.2} 1/s, \
         diverged at {:?}",
        world.substeps,
        r.whole.growth.map(|g| g.rate),
        r.whole.time_to_divergence
    );
    // A foot under a normal force inside its cone sticks: with the contact solve
    // converged and friction in its bias pass too, the slip is round-off (2e-11 m).
    // Rapier's one sweep without bias friction let it creep 1.1e-6 m here, and 3 mm in
    // 0.1 s under step's loaded landing foot.
    assert!(slip < 1e-8, "slip {slip} m");
    assert!(
        margin > 0.9,
        "a pure normal force stays inside the cone: {margin}"
    );
    if f == 0.0 {
        // Rigid contacts started from the plan's forces: Rapier holds exact statics as
        // the ideal engine does, to the contact solve's convergence (measured 5.7e-11 m,
        // 1.3e-10 rad, 2.6e-9 rad joints over 0.2 s, through an amplification of
        // e^{0.2 λ} ≈ 200). Soft contacts of 1 kHz drifted 3.2e-5 m, 6.9e-5 rad and
        // 1.5e-3 rad here; 16 sweeps 3.0e-5 m.
        assert!(dp < 1e-8, "segment base drift {dp} m");
        assert!(da < 1e-8, "segment base angle drift {da} rad");
        assert!(dj < 1e-7, "segment joint drift {dj} rad");
        // With little but round-off to amplify, the open-loop motion does not diverge
        // within its 0.5 s: e^{0.5 λ} ≈ 4e5 turns a start error of 2e-10 into 1e-4 m
        // (measured 1.4e-5 m).
        assert_eq!(r.whole.time_to_divergence, None, "diverged");
        let last = r.whole_run.last().expect("a whole-motion replay");
        assert!(
            last.metrics.base_position < 1e-4,
            "whole motion off by {} m",
            last.metrics.base_position
        );
        return;
    }
    // Soft contacts: what drifts is the engine's first error (the contact's compliance,
    // g/ω²: 6e-8 m at 2 kHz, which the robot sags into) amplified by the unstable mode
    // over 0.2 s (e^{0.2 λ} ≈ 200 at λ ≈ 26/s). Measured at 2 kHz (2 substeps): 2.5e-5
    // m, 4.0e-5 rad, 6.1e-4 rad joints; the bounds allow about three times that, scaled
    // as the compliance (1/f²). Rapier's default softness (60 Hz: 7e-4 m) or a leftover
    // joint damping break them.
    let scale = (2000.0 / f).powi(2);
    assert!(dp < 8e-5 * scale, "segment base drift {dp} m");
    assert!(da < 1.2e-4 * scale, "segment base angle drift {da} rad");
    assert!(dj < 2e-3 * scale, "segment joint drift {dj} rad");
    // Open-loop divergence is the model's own instability, not an engine artefact.
    assert!(
        r.whole.time_to_divergence.is_some(),
        "an unstable posture must diverge"
    );
    let lambda = r.whole.growth.expect("a growth fit").rate;
    assert!(
        (lambda - model).abs() < 0.2 * model,
        "λ {lambda} vs linearised {model}"
    );
}

#[test]
fn standing_still_segments_hold_and_divergence_is_the_models_instability() {
    // The defaults (rigid contacts), and the soft 2 kHz contact that 2 substeps allow,
    // whose sag seeds the instability the whole-motion replay then measures.
    standing_still_holds(WorldSettings::default());
    standing_still_holds(WorldSettings {
        substeps: 2,
        contact_frequency: 2000.0,
        ..Default::default()
    });
}

#[test]
fn consistent_feed_forward_is_the_sampled_torque_to_first_order() {
    use multicontact::problem::init::Init;
    use multicontact::sim::feedforward::consistent_torque;
    use multicontact::sim::reference::Reference;
    let problem = standing_plan();
    let mut p = problem.initial_guess(Init::Posture);
    let m = problem.sc.model.clone();
    let mut ws = Workspace::new(&m);
    let n = m.n_joints();
    let mut tau = vec![0.0; n];
    // Statics: every difference of a constant plan is zero up to round-off (1e-16 of
    // the coordinates over h² = 1e-6 s²: 1e-10 rad/s², some 1e-8 N m), so the
    // consistent torque is the plan's own.
    {
        let mut r = Reference::new(&problem, &p);
        let t = 0.37;
        let want = r.sample(t).tau;
        consistent_torque(&mut r, &mut ws, t, 1e-3, false, &mut tau);
        for j in 0..n {
            assert!(
                (tau[j] - want[j]).abs() < 1e-7,
                "joint {j}: {} vs {}",
                tau[j],
                want[j]
            );
        }
    }
    // Swing the free leg and bend the stance knee: the difference from the sampled
    // torque is O(h) (the velocity a backward difference, as the engine's update sees
    // it), so it halves
    // with h; a wrong base conversion or force correction leaves an O(1) part.
    let layout = &problem.map;
    let nc = layout.phases[0].spline.n_control();
    for j in 0..n {
        for c in 1..nc - 1 {
            p[layout.joint(0, j, c)] += 0.15 * ((j + 2 * c) as f64).sin();
        }
    }
    let mut r = Reference::new(&problem, &p);
    let mut gap = |h: f64| {
        let mut worst = 0.0f64;
        for k in 1..20 {
            let t = 0.05 * k as f64;
            let want = r.sample(t).tau;
            consistent_torque(&mut r, &mut ws, t, h, false, &mut tau);
            for j in 0..n {
                worst = worst.max((tau[j] - want[j]).abs());
            }
        }
        worst
    };
    let (g1, g2, g4) = (gap(1e-3), gap(5e-4), gap(2.5e-4));
    eprintln!("consistent - sampled torque: {g1:.3e} / {g2:.3e} / {g4:.3e} N m (1, 0.5, 0.25 ms)");
    assert!(g1 > 1e-6, "a moving plan's consistent torque differs: {g1}");
    assert!((g1 / g2 - 2.0).abs() < 0.2, "ratio {}", g1 / g2);
    assert!((g2 / g4 - 2.0).abs() < 0.2, "ratio {}", g2 / g4);
}

#[test]
fn replays_on_several_threads_give_the_serial_results_in_order() {
    use multicontact::problem::init::Init;
    use multicontact::sim::replays::{run_replays, ReplayPlan};
    // A moving plan (the free leg swung, the stance knee bent), so that every window
    // starts elsewhere and a result filed under the wrong window shows.
    let problem = standing_plan();
    let mut p = problem.initial_guess(Init::Posture);
    let layout = &problem.map;
    let nc = layout.phases[0].spline.n_control();
    for j in 0..problem.sc.model.n_joints() {
        for c in 1..nc - 1 {
            p[layout.joint(0, j, c)] += 0.05 * ((j + 2 * c) as f64).sin();
        }
    }
    let run = |threads: usize| {
        let plan = ReplayPlan {
            threads,
            ..Default::default()
        };
        let mut seen = Vec::new();
        let r = run_replays(&problem, &p, &plan, |what, done, total| {
            seen.push((what.to_string(), done, total))
        });
        (r, seen)
    };
    let (serial, seen1) = run(1);
    let (parallel, seen3) = run(3);
    assert!(
        serial.windows.len() >= 4,
        "{} windows",
        serial.windows.len()
    );
    let ends: Vec<f64> = serial.windows.iter().map(|s| s.base_position).collect();
    assert!(
        ends.windows(2).any(|w| w[0] != w[1]),
        "the windows must differ for the order to be checked: {ends:?}"
    );
    // Each window as replayed on its own, outside `run_replays`.
    {
        use multicontact::metrics::summary::summarize_segment;
        use multicontact::sim::reference::Reference;
        use multicontact::sim::replay::{replay, windows};
        let sc = &problem.sc;
        let settings = ReplayPlan::default().settings;
        let mut r = Reference::new(&problem, &p);
        let alone: Vec<_> = windows(r.duration(), ReplayPlan::default().segment)
            .into_iter()
            .map(|(a, b)| {
                let mut w = World::new(&sc.model, &sc.surfaces, sc.friction, settings.world);
                let mut s =
                    summarize_segment(&replay(&mut w, &mut r, a, b, &settings, false), None);
                // And the ideal engine's yardstick of the same window, which
                // `run_replays` computes only for Rapier fed as it is fed.
                if settings.feed_forward == FeedForward::Sampled {
                    s.ideal_engine = Some(multicontact::sim::ideal::replay_window(
                        &mut r,
                        a,
                        b,
                        settings.world.dt,
                        multicontact::sim::ideal::Integrator::Engine,
                        |_, _| {},
                    ));
                }
                s
            })
            .collect();
        assert_eq!(serial.windows, alone);
    }
    assert_eq!(serial.windows, parallel.windows);
    assert_eq!(serial.phases, parallel.phases);
    assert_eq!(serial.whole, parallel.whole);
    assert_eq!(serial.steps, parallel.steps);
    assert_eq!(serial.whole_run.steps.len(), parallel.whole_run.steps.len());
    let (a, b) = (
        serial.whole_run.last().unwrap(),
        parallel.whole_run.last().unwrap(),
    );
    assert_eq!((a.t, &a.q, &a.qd), (b.t, &b.q, &b.qd));
    // Progress counts every replay once, up to the total, whatever the order.
    for seen in [&seen1, &seen3] {
        let total = seen[0].2;
        assert_eq!(seen.len(), total);
        assert_eq!(
            seen.iter().map(|s| s.1).collect::<Vec<_>>(),
            (1..=total).collect::<Vec<_>>()
        );
    }
}

#[test]
fn the_step_that_straddles_a_touchdown_is_not_judged_for_force() {
    use multicontact::metrics::summary::summarize_segment;
    use multicontact::problem::init::Init;
    use multicontact::sim::reference::Reference;
    use multicontact::sim::replay::{replay, ReplaySettings};
    // `step`'s guess: stop-and-go through static postures, whose phase 2 puts a foot
    // down. The durations are moved off the 1 ms grid so that the touchdown falls
    // inside a step, as on a planned motion.
    let sc = multicontact::model::Scenario::load(&crate::util::repo().join("scenarios/step.toml"))
        .unwrap();
    let problem = multicontact::problem::Problem::new(sc).unwrap();
    let mut p = problem.initial_guess(Init::Posture);
    for ph in &problem.map.phases {
        p[ph.duration] += 3.7e-4;
    }
    let sc = &problem.sc;
    let k = (1..sc.phases.len())
        .find(|&k| {
            sc.phases[k]
                .stances
                .iter()
                .any(|s| sc.phases[k - 1].stance_of(s.body).is_none())
        })
        .expect("a touchdown");
    let arriving: Vec<usize> = sc.phases[k]
        .stances
        .iter()
        .map(|s| s.body)
        .filter(|&b| sc.phases[k - 1].stance_of(b).is_none())
        .collect();
    let mut r = Reference::new(&problem, &p);
    let t_down = r.phase_starts()[k];
    let settings = ReplaySettings::default();
    let dt = settings.world.dt;
    let mut w = World::new(&sc.model, &sc.surfaces, sc.friction, settings.world);
    let run = replay(
        &mut w,
        &mut r,
        t_down - 0.0102,
        t_down + 0.0102,
        &settings,
        false,
    );
    let straddling: Vec<_> = run
        .steps
        .iter()
        .filter(|s| s.metrics.bodies.iter().any(|b| b.arriving))
        .collect();
    assert_eq!(straddling.len(), 1, "one step holds the touchdown");
    let s = straddling[0];
    assert!(
        s.t - dt < t_down && t_down <= s.t,
        "the touchdown at {t_down} s is inside the step ending at {} s",
        s.t
    );
    for b in &s.metrics.bodies {
        assert_eq!(b.arriving, arriving.contains(&b.body), "body {}", b.body);
    }
    // Whatever force the straddling step shows, the summary judges only the others.
    let judged = |steps: Vec<multicontact::sim::replay::Step>| {
        let run = multicontact::sim::replay::Run {
            steps,
            ..run.clone()
        };
        summarize_segment(&run, None).contacts
    };
    let at = run.steps.iter().position(|x| x.t == s.t).unwrap();
    let unload = |steps: &mut [multicontact::sim::replay::Step], i: usize| {
        for b in steps[i].metrics.bodies.iter_mut() {
            if arriving.contains(&b.body) {
                b.simulated = [0.0, 0.0];
                b.simulated_margin = -1.0;
            }
        }
    };
    // Every body-step loaded inside its cone, but for the touchdown's.
    let mut steps = run.steps.clone();
    for b in steps.iter_mut().flat_map(|x| x.metrics.bodies.iter_mut()) {
        b.simulated = [100.0, 0.0];
        b.simulated_margin = 0.5;
    }
    unload(&mut steps, at);
    let c = judged(steps.clone());
    assert_eq!(c.min_simulated_margin, 0.5);
    assert_eq!(c.longest_unloaded, 0.0);
    // The same unloaded step one step later is a step of stance, and judged.
    unload(&mut steps, at + 1);
    let c = judged(steps);
    assert_eq!(c.min_simulated_margin, -1.0);
    assert!(
        (c.longest_unloaded - dt).abs() < 1e-9,
        "{}",
        c.longest_unloaded
    );
}

#[test]
fn the_models_own_dynamics_follow_the_plan_and_an_ideal_engine_drifts_first_order() {
    use multicontact::problem::init::Init;
    use multicontact::sim::ideal::{replay_window, Integrator};
    use multicontact::sim::reference::Reference;
    // `step`'s guess in its single-support phase: the joints blend between two static
    // postures while the base follows from the stance foot and the forces and torques
    // from the floating-base dynamics, so the plan is consistent with the model's
    // dynamics by construction, whether or not it is optimal.
    let sc = multicontact::model::Scenario::load(&crate::util::repo().join("scenarios/step.toml"))
        .unwrap();
    let problem = multicontact::problem::Problem::new(sc).unwrap();
    let p = problem.initial_guess(Init::Posture);
    let k = (0..problem.sc.phases.len())
        .find(|&k| problem.sc.phases[k].stances.len() == 1)
        .expect("a single-support phase");
    let mut r = Reference::new(&problem, &p);
    let (start, duration) = (r.phase_starts()[k], r.phase_durations()[k]);
    let (t0, t1) = (start + 0.3 * duration, start + 0.3 * duration + 0.2);
    assert!(t1 < start + duration);
    let mut end = |h: f64, i: Integrator| replay_window(&mut r, t0, t1, h, i, |_, _| {}).joint;
    let (r1, r2) = (end(1e-3, Integrator::Rk4), end(5e-4, Integrator::Rk4));
    let (e1, e2) = (end(1e-3, Integrator::Engine), end(5e-4, Integrator::Engine));
    let lag = end(1e-3, Integrator::EngineLagCorrected);
    // RK4 converges onto the plan at fourth order (measured 8.8e-8 and 5.5e-9 rad): the
    // plan is a solution of the model's dynamics. A torque or force that did not match
    // them would leave a drift that no step size removes.
    let rk4_order = (r1 / r2).log2();
    assert!(
        rk4_order > 3.5,
        "RK4 order {rk4_order:.2} ({r1:.3e}, {r2:.3e})"
    );
    assert!(r2 < 1e-7, "RK4 at 0.5 ms ends {r2:.3e} rad off the plan");
    // The ideal engine's drift is its discretisation, first order in the step
    // (measured 4.1e-2 and 2.0e-2 rad).
    let order = (e1 / e2).log2();
    assert!(
        (0.8..1.2).contains(&order),
        "engine order {order:.2} ({e1:.3e}, {e2:.3e})"
    );
    // The lag-corrected torque takes out its first-order term (measured 8.0e-5 rad).
    assert!(lag < 0.01 * e1, "lag-corrected {lag:.3e} against {e1:.3e}");
    // Contacts at the velocity level, as Rapier's, are first order too, with their own
    // constant (measured 4.3e-2 and 2.2e-2 rad).
    let (v1, v2) = (
        end(1e-3, Integrator::EngineVelocityContact),
        end(5e-4, Integrator::EngineVelocityContact),
    );
    eprintln!("velocity-level contacts: {v1:.3e} {v2:.3e}; engine {e1:.3e} {e2:.3e}");
    let order = (v1 / v2).log2();
    assert!(
        (0.8..1.2).contains(&order),
        "velocity-level contacts: order {order:.2} ({v1:.3e}, {v2:.3e})"
    );
    // Most of their error is the rest they impose at the step's start configuration,
    // `J(q_k) v⁺ = 0`, where the plan's velocity at the step's middle has
    // `J(q_k) q̇(t_k + h/2) = −h/2 J̇q̇ + O(h²)`: aimed at that instead, they drift 14×
    // less here (measured 3.1e-3 against 4.3e-2 rad; on walk's two worst windows 1.1
    // and 0.9 mrad against 45 and 77).
    let targeted = end(1e-3, Integrator::EngineVelocityContactTargeted);
    eprintln!("targeted velocity-level contacts: {targeted:.3e}");
    assert!(
        targeted < 0.1 * v1,
        "targeted {targeted:.3e} against {v1:.3e}"
    );
}

#[test]
fn a_sliding_stance_foot_is_held_to_the_surfaces_friction_cone() {
    use multicontact::metrics::step::margin;
    use multicontact::problem::init::Init;
    use multicontact::sim::reference::Reference;
    // The standing walker on a nearly frictionless ground, its hip pushed: the foot
    // slides flat (it turns by less than the 1° within which Rapier keeps tracking a
    // manifold), so Rapier's Coulomb clamp is active on it. The cone it clamps to is
    // about the contact normal; if that turned with the foot (a tracked manifold keeps
    // its normal in collider 1's frame), the force would leave the ground's cone by about
    // the foot's turn over μ: with the foot as collider 1 the least margin against the
    // ground was −0.245 here, and 18 steps saturated instead of 73.
    let problem = standing_plan();
    let sc = &problem.sc;
    let p = problem.initial_guess(Init::Posture);
    let mut r = Reference::new(&problem, &p);
    let s = r.sample(0.0);
    let mu = 0.002;
    let mut w = World::new(&sc.model, &sc.surfaces, mu, WorldSettings::default());
    w.set_state(&s.q, &vec![0.0; s.qd.len()]);
    let link = sc.model.contacts[0].link;
    let foot0 = w.link_frames()[link][2];
    let mut tau = s.tau.clone();
    tau[0] += 3.0;
    let (mut least, mut saturated, mut tilt) = (f64::INFINITY, 0, 0.0f64);
    for _ in 0..100 {
        w.set_torques(&sc.model, &tau);
        w.step();
        let (mut fx, mut fy) = (0.0, 0.0);
        for c in w.contacts().iter().filter(|c| c.body == Some(0)) {
            fx += c.force[0];
            fy += c.force[1];
        }
        if fy <= 0.0 {
            continue;
        }
        let m = margin(mu, fy, fx);
        least = least.min(m);
        if m < 1e-9 {
            saturated += 1;
        }
        tilt = tilt.max((w.link_frames()[link][2] - foot0).abs());
    }
    eprintln!("sliding foot: {saturated} saturated steps, least margin {least:.3e}, foot turned up to {tilt:.2e} rad");
    assert!(
        saturated > 50,
        "the foot must slide: {saturated} saturated steps"
    );
    assert!(
        tilt > 1e-6 && tilt < 1f64.to_radians(),
        "the foot must turn a little, within Rapier's tracking, while it slides: {tilt} rad"
    );
    // Only the clamp's round-off is left (−2.2e-16).
    assert!(
        least > -1e-12,
        "least margin against the ground's cone {least}"
    );
}

#[test]
fn a_seeded_contact_solve_starts_from_the_plans_forces() {
    use multicontact::problem::init::Init;
    use multicontact::sim::reference::Reference;
    let problem = standing_plan();
    let p = problem.initial_guess(Init::Posture);
    let mut r = Reference::new(&problem, &p);
    let s0 = r.sample(0.1);
    let sc = &problem.sc;
    let planned: f64 = s0.points.iter().map(|pf| pf.force[1]).sum();
    let first_step_force = |seed: bool, sweeps: usize| {
        let settings = WorldSettings {
            pgs_iterations: sweeps,
            ..Default::default()
        };
        let dt = settings.dt;
        let mut w = World::new(&sc.model, &sc.surfaces, sc.friction, settings);
        w.set_state(&s0.q, &s0.qd);
        if seed {
            let seeded = w.seed_contacts(&s0.q, &s0.qd, &s0.points).unwrap();
            assert_eq!(seeded, 2, "the stance foot's two corners");
            let held: f64 = w.warm_starts().iter().map(|ws| ws.normal).sum();
            assert!(
                (held / dt - planned).abs() < 1e-9 * planned,
                "warm starts hold {} N against {planned} N planned",
                held / dt
            );
            let q = w.positions();
            assert!(
                q.iter().zip(&s0.q).all(|(a, b)| (a - b).abs() < 1e-12),
                "the priming step is undone"
            );
        }
        w.set_torques(&sc.model, &s0.tau);
        w.step();
        w.contacts().iter().map(|c| c.force[1]).sum::<f64>()
    };
    // One sweep is far from converged, so what the first solve starts from shows; the
    // converged solve (64 sweeps) is the same from either start.
    let converged = first_step_force(false, 64);
    let (seeded, cold) = (first_step_force(true, 1), first_step_force(false, 1));
    eprintln!(
        "first step's normal force: planned {planned:.3} N, converged {converged:.3}, \
         one sweep seeded {seeded:.3}, cold {cold:.3}"
    );
    assert!(
        (first_step_force(true, 64) - converged).abs() < 1e-6 * converged,
        "a seed changes the converged solve"
    );
    assert!(
        (cold - converged).abs() > 10.0 * (seeded - converged).abs(),
        "one sweep from the seed lands at {seeded} N, from zero at {cold} N, against {converged} N converged"
    );
}

#[test]
fn a_sticking_hand_is_held_in_place_under_the_swinging_body() {
    use multicontact::metrics::summary::summarize_segment;
    use multicontact::problem::Problem;
    use multicontact::sim::reference::Reference;
    use multicontact::sim::replay::{replay, ReplaySettings};
    // The committed cartwheel plan's 0.8-1.0 s window: the body swings over the right
    // hand onto the foot. Stock Rapier's rows hold the hand's velocity at zero at each
    // step's start and let it creep by its velocity-product acceleration times h²/2 per
    // step (0.66 mm in this window, above the 0.5 mm threshold, and halving with the
    // step); holding its displacement over the step (`sim::sticking`) leaves 100 times
    // less.
    let path = crate::util::repo().join("validation/plans/cartwheel.plan.json");
    let (pf, sc) = multicontact::log::read::load_plan(&path).unwrap();
    let problem = Problem::new(sc).unwrap();
    let mut r = Reference::new(&problem, &pf.parameters);
    let sc = &problem.sc;
    let slip = |hold_sticking: bool, r: &mut Reference| {
        let mut settings = ReplaySettings::default();
        settings.world.hold_sticking = hold_sticking;
        let mut w = World::new(&sc.model, &sc.surfaces, sc.friction, settings.world);
        summarize_segment(&replay(&mut w, r, 0.8, 1.0, &settings, false), None)
    };
    assert!(
        WorldSettings::default().hold_sticking,
        "the replay's default"
    );
    let (held, stock) = (slip(true, &mut r), slip(false, &mut r));
    assert!(
        stock.contacts.slip > 4e-4,
        "stock Rapier's creep: {}",
        stock.contacts.slip
    );
    assert!(
        held.contacts.slip < 2e-5 && held.contacts.slip * 30.0 < stock.contacts.slip,
        "held {} against stock {}",
        held.contacts.slip,
        stock.contacts.slip
    );
    // The creep dragged the arm: the joints end the window closer to the plan too.
    assert!(
        held.joint < stock.joint,
        "joints {} against {}",
        held.joint,
        stock.joint
    );
}
