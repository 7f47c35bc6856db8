//! How far the solid reaches across a sheet: the measurement behind the
//! clean-up's sheet rules, traced with the nearest-surface query
//! (`rbfskel_mesh::spatial::SurfaceDistance::closest` in the pipeline).

use glam::DVec3;

/// How [`sheet_reach`] traces its rays.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct ReachParams {
    /// Rays, evenly spread around the plane across the nearest-surface
    /// direction. Enough that a sheet's narrowest way across is within a
    /// few degrees of one of them.
    pub rays: u32,
    /// A ray ends where it comes within this share of the start point's own
    /// distance of the surface (dimensionless). Sphere tracing only
    /// approaches the surface; a looser stop ends rays short in a thin
    /// sheet, a tighter one spends steps creeping along it.
    pub stop_share: f64,
    /// Sphere-tracing steps per ray: a bound on the cost, for a ray
    /// grazing the surface.
    pub max_steps: u32,
    /// Longest ray, in the mesh's units as given (the pipeline's cube is 2
    /// across): beyond any leaf branch the reach is compared with.
    pub cap: f64,
}

impl Default for ReachParams {
    fn default() -> Self {
        Self { rays: 16, stop_share: 0.25, max_steps: 64, cap: 2.0 }
    }
}

/// How far the solid reaches from `p` across the direction to its nearest
/// surface point: the shortest of `rays` rays in the plane orthogonal to
/// that direction, traced with `closest` (the nearest surface point and
/// its distance) until they come within `stop_share` of `p`'s own distance
/// of the surface, and at most `cap` long. In a tube or a ball that is
/// about the inscribed radius; in a sheet it is the distance to the
/// sheet's rim, while the inscribed radius is only its half thickness.
///
/// No crate traces rays against a triangle soup through a kd-tree of
/// vertices; sphere tracing with the nearest-point query the pipeline
/// already has costs a few dozen queries per point.
pub fn sheet_reach(p: DVec3, closest: &dyn Fn(DVec3) -> Option<(DVec3, f64)>, params: &ReachParams) -> f64 {
    let Some((q, r0)) = closest(p) else { return 0.0 };
    let n = p - q;
    if r0.is_nan() || r0 <= 0.0 || !n.is_finite() || n.length_squared() == 0.0 {
        return r0.max(0.0);
    }
    let n = n.normalize();
    let u = n.any_orthonormal_vector();
    let v = n.cross(u);
    let eps = params.stop_share * r0;
    let mut best = params.cap.max(r0);
    let half_turn = 0.5 * params.rays as f64;
    for k in 0..params.rays {
        let a = k as f64 * std::f64::consts::PI / half_turn;
        let dir = a.cos() * u + a.sin() * v;
        let mut t = 0.0;
        for _ in 0..params.max_steps {
            if t >= best {
                break;
            }
            let d = closest(p + dir * t).map_or(0.0, |(_, d)| d);
            if d < eps {
                break;
            }
            t += d;
        }
        best = best.min(t);
    }
    best.max(r0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reach_is_the_radius_in_a_tube_and_the_half_width_in_a_plate() {
        // A long tube of radius 0.1 around the x axis.
        let tube = |p: DVec3| {
            let radial = DVec3::new(0.0, p.y, p.z);
            let l = radial.length();
            let dir = if l > 0.0 { radial / l } else { DVec3::Y };
            Some((DVec3::new(p.x, 0.0, 0.0) + dir * 0.1, (0.1 - l).abs()))
        };
        // A plate 0.04 thick, 0.4 wide (x) and 2 long (y).
        let half = DVec3::new(0.2, 1.0, 0.02);
        let plate = |p: DVec3| {
            let gap = half - p.abs();
            let (axis, d) = if gap.x <= gap.y && gap.x <= gap.z {
                (0, gap.x)
            } else if gap.y <= gap.z {
                (1, gap.y)
            } else {
                (2, gap.z)
            };
            let mut q = p;
            q[axis] = half[axis].copysign(p[axis]);
            Some((q, d.abs()))
        };
        let params = ReachParams::default();
        let on_axis = sheet_reach(DVec3::new(0.0, 0.0, 0.001), &tube, &params);
        assert!((0.075..=0.1 + 1e-9).contains(&on_axis), "tube: {on_axis}");
        let mid = sheet_reach(DVec3::new(0.0, 0.0, 0.0005), &plate, &params);
        assert!((0.18..=0.2 + 1e-9).contains(&mid), "plate: {mid}");
        // Nearer the rim the reach is the distance to it, and it is never
        // below the inscribed radius.
        let off = sheet_reach(DVec3::new(0.15, 0.0, 0.0005), &plate, &params);
        assert!((0.03..=0.05 + 1e-9).contains(&off), "plate off the midline: {off}");
    }
}
