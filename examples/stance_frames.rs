//! `cargo run --release --example stance_frames -- PLAN T...`: at each time T, every
//! planned stance body's contact frame against its target (x, y, θ) and the height of
//! the frame's origin above its surface line, from the plan's own kinematics. A replay
//! restarted at T starts from exactly this state, so a stance body that Rapier finds
//! unloaded at a window's start shows here whether the plan put it on its surface.
//! Also, per stance body, the normal acceleration of its frame when it alone is released
//! (the other stance bodies held, the plan's torques): negative, it would press into its
//! surface, so its contact must carry load; positive, it would leave it, and a contact
//! solve may leave it unloaded. First, the plan's own dynamics residual
//! `M q̈ + h − Sᵀτ − Σ Jₚᵀ Fₚ` with its contact forces, and those forces per body.
use multicontact::model::constrained::{
    constrained_acceleration, constraint_bias, constraint_jacobian,
};
use multicontact::model::dynamics::rnea;
use multicontact::model::kinematics::{contact_frame, forward_kinematics, point_jacobian};
use multicontact::model::{Scenario, Workspace};
use multicontact::problem::Problem;
use multicontact::sim::reference::{Reference, Sample};

/// The largest entry of `M q̈ + h − Sᵀτ − Σ Jₚᵀ Fₚ` at the plan's sample `s`.
fn dynamics_residual(sc: &Scenario, ws: &mut Workspace<f64>, s: &Sample) -> f64 {
    let m = &sc.model;
    let dof = m.dof();
    let mut inverse = vec![0.0; dof];
    rnea(m, ws, &s.q, &s.qd, &s.qdd, &mut inverse);
    let mut residual: Vec<f64> = (0..dof)
        .map(|i| inverse[i] - if i >= 3 { s.tau[i - 3] } else { 0.0 })
        .collect();
    forward_kinematics(m, ws, &s.q);
    let mut cols = vec![[0.0; 2]; dof];
    for p in &s.points {
        point_jacobian(m, ws, m.contacts[p.body].link, p.pos, &mut cols);
        for (r, c) in residual.iter_mut().zip(&cols) {
            *r -= c[0] * p.force[0] + c[1] * p.force[1];
        }
    }
    residual.iter().fold(0.0f64, |a, v| a.max(v.abs()))
}

/// The acceleration `J a + J̇ q̇` of `body`'s frame along `normal` when the other stance
/// bodies of `s`'s phase are held and `body` is free.
fn released_normal_acceleration(sc: &Scenario, s: &Sample, body: usize, normal: [f64; 2]) -> f64 {
    let others: Vec<usize> = sc.phases[s.phase]
        .stances
        .iter()
        .map(|o| o.body)
        .filter(|&b| b != body)
        .collect();
    let a = constrained_acceleration(sc, &others, &s.q, &s.qd, &s.tau);
    let acc = constraint_jacobian(sc, &[body], &s.q) * a;
    let bias = constraint_bias(sc, &[body], &s.q, &s.qd);
    (acc[0] + bias[0]) * normal[0] + (acc[1] + bias[1]) * normal[1]
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let path = args.get(1).expect("PLAN");
    let (pf, sc) = multicontact::log::read::load_plan(std::path::Path::new(path)).expect("plan");
    let problem = Problem::new(sc).expect("problem");
    let mut r = Reference::new(&problem, &pf.parameters);
    let sc = &problem.sc;
    let mut ws = Workspace::<f64>::new(&sc.model);
    for t in args[2..].iter().map(|a| a.parse::<f64>().expect("T")) {
        let s = r.sample(t);
        let worst = dynamics_residual(sc, &mut ws, &s);
        let stances = &sc.phases[s.phase].stances;
        let forces: Vec<String> = stances
            .iter()
            .map(|st| {
                let normal: f64 = s
                    .points
                    .iter()
                    .filter(|p| p.body == st.body)
                    .map(|p| p.normal)
                    .sum();
                format!("{} {normal:.1} N", sc.model.contacts[st.body].name)
            })
            .collect();
        println!("t = {t:.4} s, phase {}", s.phase);
        println!(
            "  dynamics residual with the plan's forces: {worst:.3e}; planned normal forces: {}",
            forces.join(", ")
        );
        // `dynamics_residual` left the workspace at the sample's configuration.
        for st in stances {
            let f = contact_frame(&sc.model, &ws, st.body);
            let surface = &sc.surfaces[st.surface];
            let n = surface.normal();
            let h = (f[0] - surface.from[0]) * n[0] + (f[1] - surface.from[1]) * n[1];
            println!(
                "  {:<12} frame − target: {:+.3e} m {:+.3e} m {:+.3e} rad; height above {} {:+.3e} m; released, normal acceleration {:+.3e} m/s²",
                sc.model.contacts[st.body].name,
                f[0] - st.target[0],
                f[1] - st.target[1],
                f[2] - st.target[2],
                surface.name,
                h,
                released_normal_acceleration(sc, &s, st.body, n)
            );
        }
    }
}
