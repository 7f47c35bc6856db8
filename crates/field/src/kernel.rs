//! Radial kernels: the paper's inverse multiquadric, w(r) = (r² + c²)^(−1/2),
//! and Wendland's compactly supported C² function for the global sparse fit.

use glam::DVec3;

/// Inverse multiquadric with "RBF radius" `c` (paper §3.1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InverseMultiquadric {
    /// The control radius c, in cube units.
    pub c: f64,
}

impl InverseMultiquadric {
    /// w(|d|) for the offset `d = x − centre`.
    #[inline]
    pub fn value(&self, d: DVec3) -> f64 {
        (d.length_squared() + self.c * self.c).sqrt().recip()
    }

    /// w and ∇ₓw for the offset `d = x − centre`: ∇w = −d (|d|² + c²)^(−3/2).
    #[inline]
    pub fn value_gradient(&self, d: DVec3) -> (f64, DVec3) {
        let w = self.value(d);
        (w, -d * (w * w * w))
    }
}

/// Wendland's C² function φ(r/s) = (1 − r/s)⁴(4r/s + 1), zero beyond the
/// support `s`: the compactly supported kernel of [`crate::csrbf`]. Strictly
/// positive definite in three dimensions, so a system built from it with
/// λ > 0 on the diagonal is symmetric positive definite.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WendlandC2 {
    /// The support radius s, in cube units.
    pub support: f64,
}

impl WendlandC2 {
    /// φ for the squared distance `d2` between a point and a centre.
    #[inline]
    pub fn value_sq(&self, d2: f64) -> f64 {
        let t = d2.sqrt() / self.support;
        if t >= 1.0 {
            return 0.0;
        }
        let u = 1.0 - t;
        let u2 = u * u;
        u2 * u2 * (4.0 * t + 1.0)
    }

    /// φ and ∇ₓφ for the offset `d = x − centre`. Since
    /// dφ/dr = −20 r (1 − r/s)³ / s², the gradient −20 (1 − r/s)³ d / s²
    /// needs no division by r and is smooth through the centre.
    #[inline]
    pub fn value_gradient(&self, d: DVec3) -> (f64, DVec3) {
        let t = d.length() / self.support;
        if t >= 1.0 {
            return (0.0, DVec3::ZERO);
        }
        let u = 1.0 - t;
        let u3 = u * u * u;
        (u3 * u * (4.0 * t + 1.0), d * (-20.0 * u3 / (self.support * self.support)))
    }
}
