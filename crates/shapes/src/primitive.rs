//! Swept spheres: the building blocks of the test shapes.

use glam::DVec3;
use std::f64::consts::TAU;

/// A swept sphere: every point within `radius` of an axis curve (or, for a
/// [`Primitive::Slab`], of a flat region around one).
///
/// Swept spheres are used because their exact signed distance is cheap and
/// their curve skeleton is, by construction, the axis curve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Primitive {
    /// Points within `radius` of the segment `a`–`b`; a ball when `a == b`.
    Capsule {
        /// First end of the axis.
        a: DVec3,
        /// Second end of the axis.
        b: DVec3,
        /// Tube radius.
        radius: f64,
    },
    /// Points within `radius` of the circular arc
    /// `center + arc_radius · (cos t · u + sin t · v)` for `t` in `[0, sweep]`,
    /// with round caps; a closed circle (a torus) when `sweep >= 2π`.
    Arc {
        /// Centre of the circle the arc lies on.
        center: DVec3,
        /// Unit vector towards the arc's start.
        u: DVec3,
        /// Unit vector orthogonal to `u`, in the direction of increasing angle.
        v: DVec3,
        /// Radius of the axis circle.
        arc_radius: f64,
        /// Swept angle in radians, in `(0, 2π]`.
        sweep: f64,
        /// Tube radius.
        radius: f64,
    },
    /// A thin plate, like an armadillo's ear: points within `radius` of the
    /// flat stadium made of the points of the plane through `a` and `b`
    /// with normal `normal` that are within `half_width` of the segment
    /// `a`–`b`. Its medial surface is that stadium, whose own medial axis
    /// is the segment: the plate's curve skeleton is `a`–`b`, while the
    /// inscribed balls are only `radius` (the half thickness) across. Real
    /// scans have such parts, and on them a radius-relative spur rule is
    /// lenient, so they need a shape of their own.
    Slab {
        /// First end of the axis.
        a: DVec3,
        /// Second end of the axis.
        b: DVec3,
        /// Unit normal of the plate's plane, orthogonal to `b − a`.
        normal: DVec3,
        /// Half of the plate's width, in its plane across the axis.
        half_width: f64,
        /// Half of the plate's thickness.
        radius: f64,
    },
}

impl Primitive {
    /// A capsule around the segment `a`–`b`.
    pub fn capsule(a: DVec3, b: DVec3, radius: f64) -> Self {
        Self::Capsule { a, b, radius }
    }

    /// A ball, as a capsule of zero length so it joins a shape's skeleton as
    /// a single point.
    pub fn sphere(center: DVec3, radius: f64) -> Self {
        Self::Capsule { a: center, b: center, radius }
    }

    /// A tube around a circular arc starting in direction `u` and turning
    /// towards `v` by `sweep` radians. `u` and `v` need not be unit or
    /// orthogonal: they are orthonormalised here so callers can pass plane
    /// axes directly.
    pub fn arc(center: DVec3, u: DVec3, v: DVec3, arc_radius: f64, sweep: f64, radius: f64) -> Self {
        let u = u.normalize();
        let v = (v - u * v.dot(u)).normalize();
        Self::Arc { center, u, v, arc_radius, sweep: sweep.min(TAU), radius }
    }

    /// A plate around the segment `a`–`b` (see [`Primitive::Slab`]);
    /// `normal` is orthonormalised against the axis here.
    ///
    /// # Panics
    /// If `a == b` or `normal` is parallel to the axis.
    pub fn slab(a: DVec3, b: DVec3, normal: DVec3, half_width: f64, radius: f64) -> Self {
        let t = (b - a).normalize();
        let normal = (normal - t * normal.dot(t)).normalize();
        assert!(t.is_finite() && normal.is_finite(), "a slab needs an axis and a normal across it");
        Self::Slab { a, b, normal, half_width, radius }
    }

    /// A full circle tube (a torus) in the plane spanned by `u` and `v`.
    pub fn circle(center: DVec3, u: DVec3, v: DVec3, arc_radius: f64, radius: f64) -> Self {
        Self::arc(center, u, v, arc_radius, TAU, radius)
    }

    /// Tube radius.
    pub fn radius(&self) -> f64 {
        match *self {
            Self::Capsule { radius, .. } | Self::Arc { radius, .. } | Self::Slab { radius, .. } => radius,
        }
    }

    /// Whether the axis is a closed curve (a full circle).
    pub fn is_closed(&self) -> bool {
        matches!(*self, Self::Arc { sweep, .. } if sweep >= TAU)
    }

    /// Whether the axis is a single point (a ball).
    pub fn is_point(&self) -> bool {
        matches!(*self, Self::Capsule { a, b, .. } if a == b)
    }

    /// Length of the axis curve.
    pub fn axis_length(&self) -> f64 {
        match *self {
            Self::Capsule { a, b, .. } | Self::Slab { a, b, .. } => (b - a).length(),
            Self::Arc { arc_radius, sweep, .. } => arc_radius * sweep,
        }
    }

    /// The axis point at parameter `t` in `[0, 1]` (proportional to arc
    /// length).
    pub fn axis_point(&self, t: f64) -> DVec3 {
        match *self {
            Self::Capsule { a, b, .. } | Self::Slab { a, b, .. } => a + (b - a) * t,
            Self::Arc { center, u, v, arc_radius, sweep, .. } => {
                let (s, c) = (t * sweep).sin_cos();
                center + arc_radius * (c * u + s * v)
            }
        }
    }

    /// Parameter in `[0, 1]` of the axis point closest to `p`.
    pub fn axis_param(&self, p: DVec3) -> f64 {
        match *self {
            Self::Capsule { a, b, .. } | Self::Slab { a, b, .. } => {
                let ab = b - a;
                let l2 = ab.length_squared();
                if l2 == 0.0 {
                    0.0
                } else {
                    ((p - a).dot(ab) / l2).clamp(0.0, 1.0)
                }
            }
            Self::Arc { center, u, v, sweep, .. } => {
                let q = p - center;
                let (x, y) = (q.dot(u), q.dot(v));
                if x == 0.0 && y == 0.0 {
                    // On the circle's axis every circle point is equally
                    // close; the start is as good as any.
                    return 0.0;
                }
                let mut phi = y.atan2(x);
                if phi < 0.0 {
                    phi += TAU;
                }
                if phi <= sweep {
                    return phi / sweep;
                }
                // Outside the arc's angular range the closest arc point is
                // one of the ends.
                let d0 = (p - self.axis_point(0.0)).length_squared();
                let d1 = (p - self.axis_point(1.0)).length_squared();
                if d1 < d0 {
                    1.0
                } else {
                    0.0
                }
            }
        }
    }

    /// The axis point closest to `p`.
    pub fn closest_axis_point(&self, p: DVec3) -> DVec3 {
        self.axis_point(self.axis_param(p))
    }

    /// The point of the swept set (the axis, or a slab's stadium) closest
    /// to `p`.
    fn closest_core_point(&self, p: DVec3) -> DVec3 {
        let c = self.closest_axis_point(p);
        match *self {
            Self::Slab { normal, half_width, .. } => {
                // The stadium is convex and flat: its closest point to p is
                // its closest point to p's projection onto its plane.
                let q = p - normal * (p - c).dot(normal);
                let d = q - c;
                let l = d.length();
                if l <= half_width {
                    q
                } else {
                    c + d * (half_width / l)
                }
            }
            _ => c,
        }
    }

    /// Signed distance to the primitive's surface (negative inside).
    pub fn sdf(&self, p: DVec3) -> f64 {
        (p - self.closest_core_point(p)).length() - self.radius()
    }

    /// Signed distance and its gradient, the outward unit normal of the
    /// closest surface point. The gradient is zero on the axis itself, where
    /// it is undefined.
    pub fn sdf_grad(&self, p: DVec3) -> (f64, DVec3) {
        let d = p - self.closest_core_point(p);
        let l = d.length();
        let g = if l > 0.0 { d / l } else { DVec3::ZERO };
        (l - self.radius(), g)
    }

    /// Axis-aligned bounds `(min, max)` of the solid, slightly conservative
    /// for arcs.
    pub fn bounds(&self) -> (DVec3, DVec3) {
        let r = DVec3::splat(self.radius());
        match *self {
            Self::Capsule { a, b, .. } => (a.min(b) - r, a.max(b) + r),
            Self::Slab { a, b, half_width, .. } => {
                let pad = r + DVec3::splat(half_width);
                (a.min(b) - pad, a.max(b) + pad)
            }
            Self::Arc { arc_radius, .. } => {
                const N: usize = 1024;
                let (mut lo, mut hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
                for i in 0..=N {
                    let p = self.axis_point(i as f64 / N as f64);
                    lo = lo.min(p);
                    hi = hi.max(p);
                }
                // Between samples the arc bulges out by at most its sagitta,
                // R(1 − cos(step/2)) < R·step²/8 ≈ 5e-6 R.
                let pad = r + DVec3::splat(1e-4 * arc_radius);
                (lo - pad, hi + pad)
            }
        }
    }

    /// Surface area of the primitive on its own (ignoring overlaps with
    /// others).
    pub fn area(&self) -> f64 {
        let r = self.radius();
        if let Self::Slab { half_width: w, .. } = *self {
            // Both faces of the stadium plus the half-tube around its rim.
            let (l, pi) = (self.axis_length(), std::f64::consts::PI);
            return 2.0 * (2.0 * w * l + pi * w * w) + pi * r * (2.0 * l + TAU * w);
        }
        let tube = TAU * r * self.axis_length();
        if self.is_closed() {
            tube
        } else {
            tube + 2.0 * TAU * r * r
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// A random point of the box `lo`..`hi`.
    fn random_in(s: &mut u64, lo: DVec3, hi: DVec3) -> DVec3 {
        let u = DVec3::new(crate::rng::uniform(s), crate::rng::uniform(s), crate::rng::uniform(s));
        lo + u * (hi - lo)
    }

    #[test]
    fn slab_distance_matches_brute_force() {
        let slab = Primitive::slab(DVec3::ZERO, DVec3::Y, DVec3::new(0.0, 0.3, 1.0), 0.2, 0.03);
        let Primitive::Slab { normal, .. } = slab else { unreachable!() };
        let across = DVec3::Y.cross(normal);
        let mut s = 999u64;
        for _ in 0..500 {
            let p = random_in(&mut s, DVec3::new(-0.5, -0.5, -0.5), DVec3::new(0.5, 1.5, 0.5));
            // The stadium sampled densely: segments across the axis, and
            // half discs (sampled as whole ones: the inner half is inside
            // the stadium anyway) at its ends.
            let mut brute = f64::INFINITY;
            for i in 0..=400 {
                let c = DVec3::Y * (i as f64 / 400.0);
                for j in -40..=40 {
                    let w = 0.2 * j as f64 / 40.0;
                    brute = brute.min((p - c - across * w).length());
                    if i == 0 || i == 400 {
                        for k in 0..64 {
                            let a = k as f64 * TAU / 64.0;
                            let q = c + (a.cos() * across + a.sin() * DVec3::Y) * w;
                            brute = brute.min((p - q).length());
                        }
                    }
                }
            }
            let d = slab.sdf(p) + 0.03;
            assert!(d <= brute + 1e-12 && brute - d < 5e-3, "{p} {d} {brute}");
        }
    }

    #[test]
    fn arc_distance_matches_brute_force() {
        let arc = Primitive::arc(DVec3::ZERO, DVec3::X, DVec3::Y, 0.7, PI, 0.15);
        let mut s = 12345u64;
        for _ in 0..2000 {
            let p = random_in(&mut s, DVec3::splat(-1.0), DVec3::ONE);
            let brute =
                (0..=20000).map(|i| (p - arc.axis_point(i as f64 / 20000.0)).length()).fold(f64::INFINITY, f64::min);
            let d = arc.sdf(p) + 0.15;
            assert!(d <= brute + 1e-12 && brute - d < 1e-6, "{p} {d} {brute}");
        }
    }
}
