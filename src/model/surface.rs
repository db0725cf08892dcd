//! Environment surfaces: segments whose outward normal is the left of from→to.

/// Points behind a surface deeper than this (m) are taken to be on another side of the
/// solid it bounds, and points past its ends by more than [`SURFACE_END_MARGIN`] (m)
/// likewise: the surface does not concern them.
pub const SURFACE_DEPTH: f64 = 0.5;
pub const SURFACE_END_MARGIN: f64 = 0.1;

#[derive(Debug, Clone, PartialEq)]
pub struct Surface {
    pub name: String,
    pub from: [f64; 2],
    pub to: [f64; 2],
}

impl Surface {
    pub fn new(name: &str, from: [f64; 2], to: [f64; 2]) -> Self {
        Surface {
            name: name.to_string(),
            from,
            to,
        }
    }
    pub fn length(&self) -> f64 {
        let d = self.direction_raw();
        (d[0] * d[0] + d[1] * d[1]).sqrt()
    }
    fn direction_raw(&self) -> [f64; 2] {
        [self.to[0] - self.from[0], self.to[1] - self.from[1]]
    }
    /// Unit tangent from→to.
    pub fn tangent(&self) -> [f64; 2] {
        let d = self.direction_raw();
        let l = self.length();
        [d[0] / l, d[1] / l]
    }
    /// Unit outward normal: the tangent turned a quarter counter-clockwise.
    pub fn normal(&self) -> [f64; 2] {
        let t = self.tangent();
        [-t[1], t[0]]
    }
    /// The angle of a contact frame resting on this surface (its x axis the tangent).
    pub fn angle(&self) -> f64 {
        let d = self.direction_raw();
        d[1].atan2(d[0])
    }
    /// Where `p` projects along the surface, in m from `from`.
    pub fn along(&self, p: [f64; 2]) -> f64 {
        let t = self.tangent();
        (p[0] - self.from[0]) * t[0] + (p[1] - self.from[1]) * t[1]
    }
    /// Signed height of `p` above the surface's line (positive on the outward side).
    pub fn height(&self, p: [f64; 2]) -> f64 {
        let n = self.normal();
        (p[0] - self.from[0]) * n[0] + (p[1] - self.from[1]) * n[1]
    }
    /// Euclidean distance from `p` to the segment.
    pub fn distance_to_segment(&self, p: [f64; 2]) -> f64 {
        let s = self.along(p).clamp(0.0, self.length());
        let t = self.tangent();
        let q = [self.from[0] + s * t[0], self.from[1] + s * t[1]];
        ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt()
    }
    /// Whether a point within `spread` (m) of `p` may be over (or under) this surface:
    /// along it, past its ends by at most [`SURFACE_END_MARGIN`], and no deeper behind it
    /// than [`SURFACE_DEPTH`]. Clearance constraints and checks apply only then.
    pub fn concerns(&self, p: [f64; 2], spread: f64) -> bool {
        let s = self.along(p);
        s >= -SURFACE_END_MARGIN - spread
            && s <= self.length() + SURFACE_END_MARGIN + spread
            && self.height(p) > -SURFACE_DEPTH - spread
    }
}
