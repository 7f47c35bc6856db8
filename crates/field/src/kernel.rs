//! The paper's inverse multiquadric kernel, w(r) = (r² + c²)^(−1/2).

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
