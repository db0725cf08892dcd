//! Shared helpers: the repository's robots, random states, polynomial fits.

use multicontact::model::Model;
use std::path::{Path, PathBuf};

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub fn robot(name: &str) -> Model {
    Model::load(&repo().join("scenarios/robots").join(format!("{name}.toml"))).expect("robot loads")
}

/// Deterministic pseudo-random numbers in [-1, 1).
pub struct Rng(u64);
impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    pub fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
    pub fn vec(&mut self, n: usize, scale: f64) -> Vec<f64> {
        (0..n).map(|_| self.next() * scale).collect()
    }
}

/// Taylor coefficients of `f` at `t0` by a least-squares polynomial fit of high degree
/// on a small symmetric radius: an independent reference for Taylor-mode AD.
pub fn fit_coeffs(f: impl Fn(f64) -> f64, t0: f64, n: usize) -> Vec<f64> {
    // Chebyshev nodes keep the high-degree fit well conditioned.
    let deg = n + 14;
    let r = 0.15;
    let m = 400;
    let hs: Vec<f64> = (0..m)
        .map(|i| r * (std::f64::consts::PI * (i as f64 + 0.5) / m as f64).cos())
        .collect();
    let a = nalgebra::DMatrix::from_fn(m, deg + 1, |i, j| (hs[i] / r).powi(j as i32));
    let b = nalgebra::DVector::from_fn(m, |i, _| f(t0 + hs[i]));
    let sol = a.svd(true, true).solve(&b, 1e-15).expect("fit");
    (0..n).map(|k| sol[k] / r.powi(k as i32)).collect()
}

/// A fresh directory under the system temp dir for one test, removed when dropped
/// (kept when the test fails, so that what it wrote can be looked at).
pub fn temp_dir(name: &str) -> TempDir {
    let d = std::env::temp_dir().join(format!("multicontact-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    TempDir(d)
}

pub struct TempDir(PathBuf);

impl std::ops::Deref for TempDir {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<Path> for TempDir {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

/// Runs the binary; returns (exit code, stdout, stderr).
pub fn run(args: &[&str], cwd: &Path) -> (i32, String, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_multicontact"))
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("binary runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}
