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
use multicontact::model::constrained::{constrained_acceleration, constraint_jacobian};
use multicontact::model::kinematics::{contact_frame, forward_kinematics};
use multicontact::model::Workspace;
use multicontact::problem::Problem;
use multicontact::sim::reference::Reference;
use nalgebra::DVector;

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
        forward_kinematics(&sc.model, &mut ws, &s.q);
        println!("t = {t:.4} s, phase {}", s.phase);
        {
            // The plan's own dynamics residual M q̈ + h − Sᵀτ − Σ Jₚᵀ Fₚ with its forces.
            use multicontact::model::dynamics::rnea;
            use multicontact::model::kinematics::point_jacobian;
            let m = &sc.model;
            let dof = m.dof();
            let mut inv = vec![0.0; dof];
            let mut ws2 = Workspace::<f64>::new(m);
            rnea(m, &mut ws2, &s.q, &s.qd, &s.qdd, &mut inv);
            let mut r: Vec<f64> = (0..dof)
                .map(|i| inv[i] - if i >= 3 { s.tau[i - 3] } else { 0.0 })
                .collect();
            let mut cols = vec![[0.0; 2]; dof];
            forward_kinematics(m, &mut ws2, &s.q);
            for pf in &s.points {
                point_jacobian(m, &ws2, m.contacts[pf.body].link, pf.pos, &mut cols);
                for j in 0..dof {
                    r[j] -= cols[j][0] * pf.force[0] + cols[j][1] * pf.force[1];
                }
            }
            let worst = r.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            let per_body: Vec<String> = sc.phases[s.phase]
                .stances
                .iter()
                .map(|st| {
                    let fnorm: f64 = s
                        .points
                        .iter()
                        .filter(|p| p.body == st.body)
                        .map(|p| p.normal)
                        .sum();
                    format!("{} {:.1} N", m.contacts[st.body].name, fnorm)
                })
                .collect();
            println!("  dynamics residual with the plan's forces: {worst:.3e}; planned normal forces: {}", per_body.join(", "));
        }
        for st in &sc.phases[s.phase].stances {
            let f = contact_frame(&sc.model, &ws, st.body);
            let surface = &sc.surfaces[st.surface];
            let n = surface.normal();
            let h = (f[0] - surface.from[0]) * n[0] + (f[1] - surface.from[1]) * n[1];
            let others: Vec<usize> = sc.phases[s.phase]
                .stances
                .iter()
                .map(|o| o.body)
                .filter(|&b| b != st.body)
                .collect();
            let a = constrained_acceleration(sc, &others, &s.q, &s.qd, &s.tau);
            // The frame's acceleration J a + J̇ q̇, J̇ q̇ by a difference along q̇.
            let eps = 1e-7;
            let qd = DVector::from_column_slice(&s.qd);
            let moved: Vec<f64> = s.q.iter().zip(&s.qd).map(|(q, v)| q + eps * v).collect();
            let j0 = constraint_jacobian(sc, &[st.body], &s.q);
            let j1 = constraint_jacobian(sc, &[st.body], &moved);
            let acc = &j0 * a + (&j1 - &j0) * &qd / eps;
            let normal_acc = acc[0] * n[0] + acc[1] * n[1];
            println!(
                "  {:<12} frame − target: {:+.3e} m {:+.3e} m {:+.3e} rad; height above {} {:+.3e} m; released, normal acceleration {:+.3e} m/s²",
                sc.model.contacts[st.body].name,
                f[0] - st.target[0],
                f[1] - st.target[1],
                f[2] - st.target[2],
                surface.name,
                h,
                normal_acc
            );
        }
    }
}
