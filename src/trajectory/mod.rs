//! Trajectory parameterisation: B-splines per phase and the layout of the parameter
//! vector P (METHOD.md §3).

pub mod bspline;
pub mod params;
