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
    let (r0, _, dirs) = match rays_from(p, closest, params) {
        Ok(start) => start,
        Err(reach) => return reach,
    };
    let eps = params.stop_share * r0;
    let mut best = params.cap.max(r0);
    for dir in dirs {
        best = best.min(march(p, dir, best, eps, params.max_steps, closest).0);
    }
    best.max(r0)
}

/// Sphere-traces the ray from `p` along `dir` until it comes within `eps`
/// of the surface, passes `limit`, or takes `max_steps` steps: its length,
/// and the surface point it came to (`None` where it stopped short of
/// one).
pub(crate) fn march(
    p: DVec3,
    dir: DVec3,
    limit: f64,
    eps: f64,
    max_steps: u32,
    closest: &dyn Fn(DVec3) -> Option<(DVec3, f64)>,
) -> (f64, Option<DVec3>) {
    let mut t = 0.0;
    for _ in 0..max_steps {
        if t >= limit {
            break;
        }
        let Some((q, d)) = closest(p + dir * t) else { break };
        if d < eps {
            return (t, Some(q));
        }
        t += d;
    }
    (t, None)
}

/// Where the rays of [`sheet_reach`] start from `p`: its distance to the
/// surface, the unit direction away from the nearest surface point, and
/// the rays, evenly spread in the plane across it. `Err` holds the reach
/// of a point with no such direction (on the surface, or with no surface).
fn rays_from(
    p: DVec3,
    closest: &dyn Fn(DVec3) -> Option<(DVec3, f64)>,
    params: &ReachParams,
) -> Result<(f64, DVec3, Vec<DVec3>), f64> {
    let Some((q, r0)) = closest(p) else { return Err(0.0) };
    let n = p - q;
    if r0.is_nan() || r0 <= 0.0 || !n.is_finite() || n.length_squared() == 0.0 {
        return Err(r0.max(0.0));
    }
    let n = n.normalize();
    let u = n.any_orthonormal_vector();
    let v = n.cross(u);
    let half_turn = 0.5 * params.rays as f64;
    let dirs = (0..params.rays)
        .map(|k| {
            let a = k as f64 * std::f64::consts::PI / half_turn;
            a.cos() * u + a.sin() * v
        })
        .collect();
    Ok((r0, n, dirs))
}

/// A point is on a sheet, for [`sheet_reach_along`], when [`sheet_reach`]
/// reads more than this many times its distance to the surface
/// (dimensionless): a tube or a ball reads about 1.
pub const SHEET_RATIO: f64 = 2.0;

/// Steps [`sheet_reach_along`] walks between two re-centrings onto the
/// sheet's middle: a straight step of the half thickness h leaves the
/// middle of a sheet curved with radius R by about (k h)² / 2R after k of
/// them, a small share of h while k h is small against R.
const RECENTRE_EVERY: u32 = 4;

/// [`sheet_reach`] for a point on a curved sheet (a pipe's wall, a bent
/// plate, a mushroom's cap): a straight ray leaves a sheet of half
/// thickness h curved with radius R through a face after about √(2Rh),
/// long before its rim. Each ray that ends at a face (the surface it comes
/// to faces along the start's nearest-surface direction, not across it as
/// a rim does) is walked again along the sheet: re-centred every few steps
/// halfway between the two faces (the far one read from across the near
/// one) and turned to run along it; where the faces are far apart (the
/// sheet meets a thicker part) it goes on straight. A point that is not
/// on a sheet ([`SHEET_RATIO`]) gets [`sheet_reach`], and so does a flat
/// sheet, whose rays all end at its rim.
pub fn sheet_reach_along(p: DVec3, closest: &dyn Fn(DVec3) -> Option<(DVec3, f64)>, params: &ReachParams) -> f64 {
    let (r0, n, dirs) = match rays_from(p, closest, params) {
        Ok(start) => start,
        Err(reach) => return reach,
    };
    let eps = params.stop_share * r0;
    let cap = params.cap.max(r0);
    // Straight, as `sheet_reach`, each ray to its end: its length and
    // whether it ended at a face.
    let rays: Vec<(f64, bool)> = dirs
        .iter()
        .map(|&dir| {
            let (t, at) = march(p, dir, cap, eps, params.max_steps, closest);
            let facing =
                at.is_some_and(|q| (p + dir * t - q).try_normalize().is_some_and(|m| m.dot(n).abs() > FACE_COS));
            (t.min(cap), facing)
        })
        .collect();
    let straight = rays.iter().map(|r| r.0).fold(cap, f64::min).max(r0);
    if straight <= SHEET_RATIO * r0 {
        return straight;
    }
    // The rays that reached a rim first: a walk stops once it is longer.
    let mut best = rays.iter().filter(|r| !r.1).map(|r| r.0).fold(cap, f64::min);
    for (&dir0, &(t0, facing)) in dirs.iter().zip(&rays) {
        if !facing || t0 >= best {
            continue;
        }
        let (mut x, mut dir, mut t) = (p, dir0, 0.0);
        // Forward steps, as many as a straight ray's; the re-centrings
        // come on top.
        let mut steps = 0;
        while steps < params.max_steps && t < best {
            let Some((qx, d)) = closest(x) else { break };
            if d < eps {
                break;
            }
            steps += 1;
            if steps % RECENTRE_EVERY == 0 {
                // The far face from the point as far again from the near
                // face: its distance there is the far face's, when the
                // sheet is thinner than three times the near distance.
                if let Some(into) = (x - qx).try_normalize() {
                    let beyond = closest(x + into * d).map_or(f64::INFINITY, |(_, e)| e);
                    // Only between two faces of a sheet about as thick as
                    // at the start: elsewhere the ray runs straight on.
                    if beyond < 2.0 * d && 2.0 * d + beyond < 4.0 * r0 {
                        x += into * 0.5 * beyond;
                        dir = (dir - into * dir.dot(into)).try_normalize().unwrap_or(dir);
                    }
                }
            }
            x += dir * d;
            t += d;
        }
        best = best.min(t.max(t0));
    }
    // A walk a little longer than the straight rays is their own error (a
    // ray stops a quarter radius short of the rim, a tilted one grazes a
    // face): on a flat sheet, the straight reach stands.
    if best > ALONG_GAIN * straight {
        best
    } else {
        straight
    }
}

/// How much longer than [`sheet_reach`] the walk along the sheet must
/// read for [`sheet_reach_along`] to take it (dimensionless): a curved
/// sheet's straight rays read a fraction of its reach (a pipe's wall about
/// half), a flat sheet's walks within a tenth of them.
pub const ALONG_GAIN: f64 = 1.25;

/// A ray ends at a face rather than at a rim, for [`sheet_reach_along`],
/// when the surface it comes to faces within this cosine of the start's
/// nearest-surface direction: a sheet's face is parallel to it, a rim
/// across it.
const FACE_COS: f64 = 0.5;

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
        // A flat sheet's and a tube's reach do not change along them.
        assert_eq!(sheet_reach_along(DVec3::new(0.0, 0.0, 0.0005), &plate, &params), mid);
        assert_eq!(sheet_reach_along(DVec3::new(0.0, 0.0, 0.001), &tube, &params), on_axis);
    }

    #[test]
    fn a_pipes_wall_reaches_to_its_rim_along_the_wall() {
        // A pipe along x: wall from radius 0.5 to 0.54, 0.6 long. Across
        // its axis the wall curves away from a straight ray, which leaves
        // it through the outer face after about √(2 · 0.52 · 0.02) ≈ 0.14;
        // along the wall the nearest rim is 0.3 away, down the axis.
        let (inner, outer, half) = (0.5, 0.54, 0.3);
        let pipe = |p: DVec3| {
            let radial = DVec3::new(0.0, p.y, p.z);
            let rho = radial.length();
            let dir = if rho > 0.0 { radial / rho } else { DVec3::Y };
            let candidates = [
                ((rho - inner).abs(), DVec3::new(p.x, 0.0, 0.0) + dir * inner),
                ((outer - rho).abs(), DVec3::new(p.x, 0.0, 0.0) + dir * outer),
                ((half - p.x.abs()).abs(), DVec3::new(half.copysign(p.x), p.y, p.z)),
            ];
            let (d, q) = candidates.into_iter().min_by(|a, b| a.0.total_cmp(&b.0)).unwrap();
            Some((q, d))
        };
        let params = ReachParams::default();
        let p = DVec3::new(0.0, 0.52, 0.0005);
        let straight = sheet_reach(p, &pipe, &params);
        assert!((0.1..0.2).contains(&straight), "straight: {straight}");
        let along = sheet_reach_along(p, &pipe, &params);
        assert!((0.27..=0.3 + 1e-9).contains(&along), "along the wall: {along}");
    }
}
