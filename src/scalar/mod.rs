//! One scalar trait for every number the dynamics touches.
//!
//! Kinematics and dynamics are written once, generic over [`Scalar`], and run on
//! plain `f64`, on forward-mode [`Dual`] numbers (derivatives with respect to
//! parameters), on truncated [`Taylor`] series in time (the interval method) and on
//! their nesting (`Taylor<Dual<N>, K>`: time series whose coefficients carry
//! parameter derivatives).

mod dual;
mod taylor;

pub use dual::Dual;
pub use taylor::Taylor;

use std::fmt::Debug;
use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

/// The arithmetic the model needs. Mixed operations with `f64` constants are part of
/// the trait so that constants from the robot file never have to be lifted by hand.
pub trait Scalar:
    Copy
    + Debug
    + PartialEq
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
{
    /// A constant (all derivatives zero).
    fn cst(v: f64) -> Self;
    /// The plain value: the real part, or the series' constant term.
    fn re(&self) -> f64;
    fn sin_cos(self) -> (Self, Self);
    fn sqrt(self) -> Self;
    fn exp(self) -> Self;
    fn ln(self) -> Self;
    /// `atan2(self, x)`: the angle of the vector `(x, self)`.
    fn atan2(self, x: Self) -> Self;
    /// Every component finite (used to reject NaN at its source).
    fn is_finite(&self) -> bool;

    fn zero() -> Self {
        Self::cst(0.0)
    }
    fn one() -> Self {
        Self::cst(1.0)
    }
    fn sin(self) -> Self {
        self.sin_cos().0
    }
    fn cos(self) -> Self {
        self.sin_cos().1
    }
    fn recip(self) -> Self {
        Self::one() / self
    }
    fn powi(self, n: u32) -> Self {
        let mut r = Self::one();
        for _ in 0..n {
            r *= self;
        }
        r
    }
    /// `|x|`, smooth away from zero: the sign is taken from the value.
    fn abs(self) -> Self {
        if self.re() < 0.0 {
            -self
        } else {
            self
        }
    }
}

impl Scalar for f64 {
    #[inline]
    fn cst(v: f64) -> Self {
        v
    }
    #[inline]
    fn re(&self) -> f64 {
        *self
    }
    #[inline]
    fn sin_cos(self) -> (Self, Self) {
        f64::sin_cos(self)
    }
    #[inline]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline]
    fn exp(self) -> Self {
        f64::exp(self)
    }
    #[inline]
    fn ln(self) -> Self {
        f64::ln(self)
    }
    #[inline]
    fn atan2(self, x: Self) -> Self {
        f64::atan2(self, x)
    }
    #[inline]
    fn is_finite(&self) -> bool {
        f64::is_finite(*self)
    }
}
