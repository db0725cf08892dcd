//! Truncated Taylor series in one variable (time), with coefficients of any
//! [`Scalar`]: `x(t) = Σ_{k<N} c[k] (t − t₀)^k`, order `N − 1`.
//!
//! The order is a compile-time constant: the series is then a `Copy` stack array, the
//! O(N²) recurrences unroll, and `Taylor<Dual<M>, N>` costs no allocation. A run-time
//! `taylor_order` is served by dispatching to one of a fixed set of monomorphisations.
//!
//! Every operation uses the standard recurrences (Griewank & Walther, *Evaluating
//! Derivatives*, ch. 13), exact up to round-off for the truncated order.

use super::Scalar;
use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Taylor<S: Scalar, const N: usize> {
    pub c: [S; N],
}

impl<S: Scalar, const N: usize> Taylor<S, N> {
    /// The independent variable `t` expanded at `t₀`: `t₀ + 1·(t − t₀)`.
    pub fn variable(t0: S) -> Self {
        let mut c = [S::zero(); N];
        c[0] = t0;
        if N > 1 {
            c[1] = S::one();
        }
        Taylor { c }
    }
    pub fn from_coeffs(c: [S; N]) -> Self {
        Taylor { c }
    }
    /// The lifted constant `v`.
    pub fn constant(v: S) -> Self {
        let mut c = [S::zero(); N];
        c[0] = v;
        Taylor { c }
    }
    /// The `k`-th derivative at `t₀`: `k! c[k]`.
    pub fn derivative(&self, k: usize) -> S {
        let mut f = 1.0;
        for i in 2..=k {
            f *= i as f64;
        }
        self.c[k] * f
    }
    /// The series' time derivative, truncated to the same length (its top coefficient
    /// is unknown and set to zero).
    pub fn d_dt(&self) -> Self {
        let mut c = [S::zero(); N];
        for k in 0..N.saturating_sub(1) {
            c[k] = self.c[k + 1] * (k + 1) as f64;
        }
        Taylor { c }
    }
    /// Every coefficient multiplied by `s` (cheaper than a series product).
    #[inline]
    pub fn scale(mut self, s: S) -> Self {
        for x in &mut self.c {
            *x *= s;
        }
        self
    }
    /// The polynomial evaluated at `t − t₀ = dt` (Horner).
    pub fn eval(&self, dt: f64) -> S {
        let mut r = S::zero();
        for k in (0..N).rev() {
            r = r * dt + self.c[k];
        }
        r
    }
}

impl<S: Scalar, const N: usize> Add for Taylor<S, N> {
    type Output = Self;
    #[inline]
    fn add(mut self, o: Self) -> Self {
        self += o;
        self
    }
}
impl<S: Scalar, const N: usize> AddAssign for Taylor<S, N> {
    #[inline]
    fn add_assign(&mut self, o: Self) {
        for k in 0..N {
            self.c[k] += o.c[k];
        }
    }
}
impl<S: Scalar, const N: usize> Sub for Taylor<S, N> {
    type Output = Self;
    #[inline]
    fn sub(mut self, o: Self) -> Self {
        self -= o;
        self
    }
}
impl<S: Scalar, const N: usize> SubAssign for Taylor<S, N> {
    #[inline]
    fn sub_assign(&mut self, o: Self) {
        for k in 0..N {
            self.c[k] -= o.c[k];
        }
    }
}
impl<S: Scalar, const N: usize> Mul for Taylor<S, N> {
    type Output = Self;
    #[inline]
    fn mul(self, o: Self) -> Self {
        let mut c = [S::zero(); N];
        for k in 0..N {
            let mut acc = S::zero();
            for j in 0..=k {
                acc += self.c[j] * o.c[k - j];
            }
            c[k] = acc;
        }
        Taylor { c }
    }
}
impl<S: Scalar, const N: usize> MulAssign for Taylor<S, N> {
    #[inline]
    fn mul_assign(&mut self, o: Self) {
        *self = *self * o;
    }
}
impl<S: Scalar, const N: usize> Div for Taylor<S, N> {
    type Output = Self;
    #[inline]
    fn div(self, o: Self) -> Self {
        // c = a / b  ⇔  a = b c:  c_k = (a_k − Σ_{j=1..k} b_j c_{k−j}) / b_0
        let inv = o.c[0].recip();
        let mut c = [S::zero(); N];
        for k in 0..N {
            let mut acc = self.c[k];
            for j in 1..=k {
                acc -= o.c[j] * c[k - j];
            }
            c[k] = acc * inv;
        }
        Taylor { c }
    }
}
impl<S: Scalar, const N: usize> Neg for Taylor<S, N> {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        let mut c = self.c;
        for x in &mut c {
            *x = -*x;
        }
        Taylor { c }
    }
}
impl<S: Scalar, const N: usize> Add<f64> for Taylor<S, N> {
    type Output = Self;
    #[inline]
    fn add(mut self, o: f64) -> Self {
        self.c[0] = self.c[0] + o;
        self
    }
}
impl<S: Scalar, const N: usize> Sub<f64> for Taylor<S, N> {
    type Output = Self;
    #[inline]
    fn sub(mut self, o: f64) -> Self {
        self.c[0] = self.c[0] - o;
        self
    }
}
impl<S: Scalar, const N: usize> Mul<f64> for Taylor<S, N> {
    type Output = Self;
    #[inline]
    fn mul(mut self, o: f64) -> Self {
        for x in &mut self.c {
            *x = *x * o;
        }
        self
    }
}
impl<S: Scalar, const N: usize> Div<f64> for Taylor<S, N> {
    type Output = Self;
    #[inline]
    fn div(self, o: f64) -> Self {
        self * (1.0 / o)
    }
}

impl<S: Scalar, const N: usize> Scalar for Taylor<S, N> {
    fn cst(v: f64) -> Self {
        Self::constant(S::cst(v))
    }
    fn re(&self) -> f64 {
        self.c[0].re()
    }
    fn sin_cos(self) -> (Self, Self) {
        // s' = c a',  c' = −s a':  k s_k = Σ_{j=1..k} j a_j c_{k−j},  k c_k = −Σ j a_j s_{k−j}
        let (s0, c0) = self.c[0].sin_cos();
        let mut s = [S::zero(); N];
        let mut c = [S::zero(); N];
        s[0] = s0;
        c[0] = c0;
        for k in 1..N {
            let mut as_ = S::zero();
            let mut ac = S::zero();
            for j in 1..=k {
                let ja = self.c[j] * j as f64;
                as_ += ja * c[k - j];
                ac += ja * s[k - j];
            }
            s[k] = as_ / k as f64;
            c[k] = -ac / k as f64;
        }
        (Taylor { c: s }, Taylor { c })
    }
    fn sqrt(self) -> Self {
        // r² = a:  r_k = (a_k − Σ_{j=1..k−1} r_j r_{k−j}) / (2 r_0)
        let mut r = [S::zero(); N];
        r[0] = self.c[0].sqrt();
        let inv2 = (r[0] * 2.0).recip();
        for k in 1..N {
            let mut acc = self.c[k];
            for j in 1..k {
                acc -= r[j] * r[k - j];
            }
            r[k] = acc * inv2;
        }
        Taylor { c: r }
    }
    fn exp(self) -> Self {
        // e' = e a':  k e_k = Σ_{j=1..k} j a_j e_{k−j}
        let mut e = [S::zero(); N];
        e[0] = self.c[0].exp();
        for k in 1..N {
            let mut acc = S::zero();
            for j in 1..=k {
                acc += self.c[j] * e[k - j] * j as f64;
            }
            e[k] = acc / k as f64;
        }
        Taylor { c: e }
    }
    fn ln(self) -> Self {
        // l' = a'/a:  a_0 k l_k = k a_k − Σ_{j=1..k−1} j l_j a_{k−j}
        let mut l = [S::zero(); N];
        l[0] = self.c[0].ln();
        let inv = self.c[0].recip();
        for k in 1..N {
            let mut acc = self.c[k] * k as f64;
            for j in 1..k {
                acc -= l[j] * self.c[k - j] * j as f64;
            }
            l[k] = acc * inv / k as f64;
        }
        Taylor { c: l }
    }
    fn atan2(self, x: Self) -> Self {
        // θ' = (x y' − y x') / (x² + y²); integrate the series of θ' term by term.
        let y = self;
        let num = x * y.d_dt() - y * x.d_dt();
        let den = x * x + y * y;
        let rate = num / den;
        let mut c = [S::zero(); N];
        c[0] = y.c[0].atan2(x.c[0]);
        for k in 1..N {
            c[k] = rate.c[k - 1] / k as f64;
        }
        Taylor { c }
    }
    fn is_finite(&self) -> bool {
        self.c.iter().all(|x| x.is_finite())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scalar::Dual;

    type T = Taylor<f64, 9>;

    /// Coefficients of `f(t0 + h)` in `h`, by least squares on a dense symmetric
    /// sample: an independent check of the recurrences.
    fn fit_coeffs(f: impl Fn(f64) -> f64, t0: f64, n: usize) -> Vec<f64> {
        // Central finite differences of increasing order lose precision fast; a
        // polynomial fit of high degree on a tiny radius is far better conditioned.
        let deg = n + 6;
        let r = 0.05;
        let m = 200;
        let a = nalgebra::DMatrix::from_fn(m, deg + 1, |i, j| {
            let h = r * (2.0 * i as f64 / (m - 1) as f64 - 1.0);
            (h / r).powi(j as i32)
        });
        let b = nalgebra::DVector::from_fn(m, |i, _| {
            let h = r * (2.0 * i as f64 / (m - 1) as f64 - 1.0);
            f(t0 + h)
        });
        let sol = a.svd(true, true).solve(&b, 1e-14).unwrap();
        (0..n).map(|k| sol[k] / r.powi(k as i32)).collect()
    }

    fn check(series: T, f: impl Fn(f64) -> f64, t0: f64) {
        let fit = fit_coeffs(f, t0, 6);
        for (k, (got, want)) in series.c.iter().zip(fit.iter()).enumerate() {
            let tol = 1e-7 * (1.0 + want.abs()) * 10f64.powi(k as i32 / 2);
            assert!((got - want).abs() < tol, "coeff {k}: {got} vs {want}");
        }
    }

    #[test]
    fn elementary_functions_match_polynomial_fit() {
        let t0 = 0.3;
        let t = T::variable(t0);
        let u = t * t * 0.5 + t * 2.0 + 1.0;
        let uf = |s: f64| 0.5 * s * s + 2.0 * s + 1.0;
        check(u.sin(), |s| uf(s).sin(), t0);
        check(u.cos(), |s| uf(s).cos(), t0);
        check(u.sqrt(), |s| uf(s).sqrt(), t0);
        check(u.exp(), |s| uf(s).exp(), t0);
        check(u.ln(), |s| uf(s).ln(), t0);
        check(u.recip(), |s| 1.0 / uf(s), t0);
        check(u.sin().atan2(t - 1.0), |s| uf(s).sin().atan2(s - 1.0), t0);
        check(
            u * u.cos() / (t + 3.0),
            |s| uf(s) * uf(s).cos() / (s + 3.0),
            t0,
        );
    }

    #[test]
    fn exact_on_polynomials() {
        // (1 + 2h)^3 = 1 + 6h + 12h² + 8h³ exactly, and nothing above.
        let h = T::variable(0.0);
        let p = (h * 2.0 + 1.0).powi(3);
        assert_eq!(&p.c[..5], &[1.0, 6.0, 12.0, 8.0, 0.0]);
        assert_eq!(p.derivative(3), 48.0);
        assert!((p.eval(0.5) - 8.0).abs() < 1e-14);
    }

    #[test]
    fn nests_with_duals() {
        // d/dp of the t-coefficients of sin(p t) at t0 = 0 is known in closed form:
        // sin(p t) = p t − p³t³/6 + …  ⇒ ∂c1/∂p = 1, ∂c3/∂p = −p²/2.
        let p = 1.3;
        let t = Taylor::<Dual<1>, 5>::variable(Dual::cst(0.0));
        let s = (t * Taylor::constant(Dual::var(p, 0))).sin();
        assert!((s.c[1].eps[0] - 1.0).abs() < 1e-14);
        assert!((s.c[3].eps[0] + p * p / 2.0).abs() < 1e-14);
        assert!((s.c[3].re + p * p * p / 6.0).abs() < 1e-14);
    }
}
