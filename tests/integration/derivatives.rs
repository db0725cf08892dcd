//! Dual and Taylor-mode derivatives of kinematics and dynamics against finite
//! differences and dense polynomial fits.

use crate::util::{fit_coeffs, robot, Rng};
use multicontact::model::dynamics::rnea;
use multicontact::model::kinematics::{
    angle_jacobian, contact_frame, contact_point, forward_kinematics, point_jacobian,
};
use multicontact::model::{Model, Workspace};
use multicontact::scalar::{Dual, Scalar, Taylor};

fn rnea_f64(m: &Model, q: &[f64], v: &[f64], a: &[f64]) -> Vec<f64> {
    let mut ws = Workspace::new(m);
    let mut d = vec![0.0; m.dof()];
    rnea(m, &mut ws, q, v, a, &mut d);
    d
}

#[test]
fn dual_rnea_matches_central_differences() {
    for name in ["walker", "climber"] {
        let m = robot(name);
        let dof = m.dof();
        let mut rng = Rng::new(21);
        let (q, v, a) = (rng.vec(dof, 1.0), rng.vec(dof, 2.0), rng.vec(dof, 4.0));
        let (dq, dv, da) = (rng.vec(dof, 1.0), rng.vec(dof, 1.0), rng.vec(dof, 1.0));
        // Three directions at once: along dq, dv, da.
        let lift = |x: &[f64], d: &[f64], k: usize| -> Vec<Dual<3>> {
            x.iter()
                .zip(d)
                .map(|(&x, &d)| {
                    let mut e = [0.0; 3];
                    e[k] = d;
                    Dual::new(x, e)
                })
                .collect()
        };
        let mut ws = Workspace::<Dual<3>>::new(&m);
        let mut out = vec![Dual::cst(0.0); dof];
        rnea(
            &m,
            &mut ws,
            &lift(&q, &dq, 0),
            &lift(&v, &dv, 1),
            &lift(&a, &da, 2),
            &mut out,
        );
        let h = 1e-6;
        let shift = |x: &[f64], d: &[f64], s: f64| -> Vec<f64> {
            x.iter().zip(d).map(|(x, d)| x + s * d).collect()
        };
        let fd = [
            (
                rnea_f64(&m, &shift(&q, &dq, h), &v, &a),
                rnea_f64(&m, &shift(&q, &dq, -h), &v, &a),
            ),
            (
                rnea_f64(&m, &q, &shift(&v, &dv, h), &a),
                rnea_f64(&m, &q, &shift(&v, &dv, -h), &a),
            ),
            (
                rnea_f64(&m, &q, &v, &shift(&a, &da, h)),
                rnea_f64(&m, &q, &v, &shift(&a, &da, -h)),
            ),
        ];
        for (k, (p, n)) in fd.iter().enumerate() {
            for r in 0..dof {
                let want = (p[r] - n[r]) / (2.0 * h);
                let got = out[r].eps[k];
                assert!(
                    (got - want).abs() < 1e-6 * (1.0 + want.abs()),
                    "{name} dir {k} row {r}: {got} vs {want}"
                );
            }
        }
    }
}

#[test]
fn contact_jacobians_match_dual_derivatives() {
    for name in ["walker", "climber"] {
        let m = robot(name);
        let dof = m.dof();
        let mut rng = Rng::new(4);
        let q = rng.vec(dof, 1.0);
        let mut ws = Workspace::<f64>::new(&m);
        forward_kinematics(&m, &mut ws, &q);
        let mut wd = Workspace::<Dual<1>>::new(&m);
        let mut jac = vec![[0.0; 2]; dof];
        let mut ajac = vec![0.0; dof];
        for b in 0..m.contacts.len() {
            let link = m.contacts[b].link;
            angle_jacobian(&m, link, &mut ajac);
            for p in 0..m.contacts[b].points.len() {
                let pos = contact_point(&m, &ws, b, p);
                point_jacobian(&m, &ws, link, pos, &mut jac);
                for c in 0..dof {
                    let qd: Vec<Dual<1>> = (0..dof)
                        .map(|i| {
                            if i == c {
                                Dual::var(q[i], 0)
                            } else {
                                Dual::cst(q[i])
                            }
                        })
                        .collect();
                    forward_kinematics(&m, &mut wd, &qd);
                    let pd = contact_point(&m, &wd, b, p);
                    let fd = contact_frame(&m, &wd, b);
                    assert!(
                        (pd[0].eps[0] - jac[c][0]).abs() < 1e-13,
                        "{name} body {b} point {p} col {c} x"
                    );
                    assert!(
                        (pd[1].eps[0] - jac[c][1]).abs() < 1e-13,
                        "{name} body {b} point {p} col {c} y"
                    );
                    assert!(
                        (fd[2].eps[0] - ajac[c]).abs() < 1e-15,
                        "{name} body {b} angle col {c}"
                    );
                }
            }
        }
    }
}

/// A polynomial trajectory for every coordinate, with exact derivatives.
struct Poly {
    c: Vec<[f64; 5]>,
}

impl Poly {
    fn random(dof: usize, rng: &mut Rng) -> Self {
        Poly {
            c: (0..dof)
                .map(|_| {
                    [
                        rng.next(),
                        rng.next() * 1.5,
                        rng.next() * 2.0,
                        rng.next() * 2.0,
                        rng.next(),
                    ]
                })
                .collect(),
        }
    }
    /// k-th derivative of every coordinate at t.
    fn eval(&self, t: f64, k: usize) -> Vec<f64> {
        self.c
            .iter()
            .map(|c| {
                (k..5)
                    .map(|i| {
                        let f: f64 = ((i - k + 1)..=i).map(|x| x as f64).product();
                        c[i] * f * t.powi((i - k) as i32)
                    })
                    .sum()
            })
            .collect()
    }
    /// The k-th derivative as a Taylor series at t0.
    fn series<const N: usize>(&self, t0: f64, k: usize) -> Vec<Taylor<f64, N>> {
        let t = Taylor::<f64, N>::variable(t0);
        self.c
            .iter()
            .map(|c| {
                let mut acc = Taylor::<f64, N>::cst(0.0);
                for i in (k..5).rev() {
                    let f: f64 = ((i - k + 1)..=i).map(|x| x as f64).product();
                    acc = acc * t + c[i] * f;
                }
                acc
            })
            .collect()
    }
}

#[test]
fn taylor_kinematics_and_dynamics_match_dense_fits() {
    const N: usize = 9;
    let t0 = 0.4;
    for name in ["walker", "climber"] {
        let m = robot(name);
        let dof = m.dof();
        let traj = Poly::random(dof, &mut Rng::new(9));
        let (q, v, a) = (
            traj.series::<N>(t0, 0),
            traj.series::<N>(t0, 1),
            traj.series::<N>(t0, 2),
        );
        let mut wt = Workspace::<Taylor<f64, N>>::new(&m);
        let mut out = vec![Taylor::cst(0.0); dof];
        rnea(&m, &mut wt, &q, &v, &a, &mut out);
        forward_kinematics(&m, &mut wt, &q);
        let frames: Vec<[Taylor<f64, N>; 3]> = (0..m.contacts.len())
            .map(|b| contact_frame(&m, &wt, b))
            .collect();
        let compare = |label: String, series: &Taylor<f64, N>, f: &dyn Fn(f64) -> f64| {
            let fit = fit_coeffs(f, t0, 7);
            for (k, want) in fit.iter().enumerate() {
                let got = series.c[k];
                let tol = 1e-9 * (1.0 + want.abs()) * 3f64.powi(k as i32);
                assert!(
                    (got - want).abs() < tol,
                    "{label} coeff {k}: {got} vs {want}"
                );
            }
        };
        for r in 0..dof {
            compare(format!("{name} D[{r}]"), &out[r], &|t| {
                rnea_f64(&m, &traj.eval(t, 0), &traj.eval(t, 1), &traj.eval(t, 2))[r]
            });
        }
        for (b, fr) in frames.iter().enumerate() {
            for k in 0..3 {
                compare(format!("{name} frame {b}[{k}]"), &fr[k], &|t| {
                    let mut ws = Workspace::<f64>::new(&m);
                    forward_kinematics(&m, &mut ws, &traj.eval(t, 0));
                    contact_frame(&m, &ws, b)[k]
                });
            }
        }
    }
}

/// `Taylor<Dual>`: parameter derivatives of time coefficients, against finite
/// differences of the `Taylor<f64>` coefficients.
#[test]
fn nested_taylor_dual_matches_differences_of_coefficients() {
    const N: usize = 6;
    let m = robot("walker");
    let dof = m.dof();
    let traj = Poly::random(dof, &mut Rng::new(13));
    let t0 = 0.2;
    // The parameter p scales the trajectory's linear coefficient of coordinate 4.
    let coeffs = |p: f64| -> Vec<Taylor<f64, N>> {
        let mut s = traj.series::<N>(t0, 0);
        s[4].c[1] += p;
        s
    };
    let run = |q: Vec<Taylor<f64, N>>| -> Vec<Taylor<f64, N>> {
        let v: Vec<_> = q.iter().map(|x| x.d_dt()).collect();
        let a: Vec<_> = v.iter().map(|x| x.d_dt()).collect();
        let mut ws = Workspace::new(&m);
        let mut out = vec![Taylor::cst(0.0); dof];
        rnea(&m, &mut ws, &q, &v, &a, &mut out);
        out
    };
    let lifted: Vec<Taylor<Dual<1>, N>> = coeffs(0.0)
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let mut c = [Dual::cst(0.0); N];
            for k in 0..N {
                c[k] = Dual::cst(s.c[k]);
            }
            if i == 4 {
                c[1] = Dual::var(s.c[1], 0);
            }
            Taylor::from_coeffs(c)
        })
        .collect();
    let v: Vec<_> = lifted.iter().map(|x| x.d_dt()).collect();
    let a: Vec<_> = v.iter().map(|x| x.d_dt()).collect();
    let mut ws = Workspace::new(&m);
    let mut out = vec![Taylor::<Dual<1>, N>::cst(0.0); dof];
    rnea(&m, &mut ws, &lifted, &v, &a, &mut out);
    let h = 1e-6;
    let (p, n) = (run(coeffs(h)), run(coeffs(-h)));
    for r in 0..dof {
        for k in 0..N - 2 {
            let want = (p[r].c[k] - n[r].c[k]) / (2.0 * h);
            let got = out[r].c[k].eps[0];
            assert!(
                (got - want).abs() < 1e-6 * (1.0 + want.abs()),
                "D[{r}] coeff {k}: {got} vs {want}"
            );
        }
    }
}
