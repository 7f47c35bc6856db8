//! Leaves traced on along the tubes they end in, to the tubes' ends.
//!
//! A tube thinner than the field resolves (a tentacle's tip, a dendrite, a
//! tail narrowing to a point) has no maxima of its own where it is
//! thinnest, so its branch stops where the clusters stop, often well short
//! of its end. The medial axis goes on there all the same, and the exact
//! inscribed balls find it at any thickness: from a leaf, a step ahead of
//! half the local radius, then onto the centre of the ball touching the
//! surface nearest that point, and again, until the nearest surface lies
//! ahead (the tube's cap), the ball grows (the tube opens into a bigger
//! part), the way turns sharply, or the part is a sheet (its reach across
//! is over twice its radius). The step follows the thickness, so a tube a
//! hundredth of the kernel is traced as finely as a thick one.
//!
//! Written here because it is the skeleton's own medial rule: no crate
//! traces a medial axis through a triangle mesh's inscribed balls.

use crate::graph::paths::chain_back;
use glam::DVec3;
use rayon::prelude::*;

/// Steps between two readings of the reach across.
const SHEET_CHECK_EVERY: usize = 4;

/// How leaves are traced on.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct TraceParams {
    /// Whether to trace at all (`--no-extend` turns it off with the leaf walk).
    pub enabled: bool,
    /// Step ahead, in local radii: fine enough that the next point's
    /// nearest surface is on the same stretch of the tube.
    pub step_radii: f64,
    /// The trace ends where the nearest surface lies ahead of it by more
    /// than this cosine (37°): the cap's inscribed ball. Not looser: where
    /// a tube steps down to a thinner one, the thicker one's rim is half
    /// ahead (60°) of a point just past the step.
    pub ahead_cos: f64,
    /// ... or where a step turns the way by more than this (a cosine): a
    /// fork or a corner, not a tube going on.
    pub turn_cos: f64,
    /// ... or where the ball grows past this many times the leaf's: the
    /// tube opens into a bigger part.
    pub max_growth: f64,
    /// ... or where the ball shrinks by more than this share of the step
    /// (a cone's half angle of 27°): a faceted cap, whose inscribed balls
    /// run on towards its vertices, not a tapering tube.
    pub max_taper: f64,
    /// ... or where the reach across is over this many radii: a sheet, not
    /// a tube.
    pub sheet_ratio: f64,
    /// ... or where the ball is under this share of the leaf's: a tip
    /// narrowing to a point, or a coarse polyhedron's corner (whose balls
    /// run on into its vertex), is followed no further.
    pub min_radius_share: f64,
    /// A trace whose ball shrinks by more than this share of its length
    /// overall is dropped: it followed the rounding of a limb's tip (a
    /// finger's, whose tessellations differ at every resolution), not a
    /// tube going on; a thin tube keeps its radius or tapers slowly.
    pub max_mean_taper: f64,
    /// Steps per leaf at most: a bound on the cost.
    pub max_steps: usize,
}

impl Default for TraceParams {
    fn default() -> Self {
        Self {
            enabled: true,
            step_radii: 0.5,
            ahead_cos: 0.8,
            turn_cos: std::f64::consts::FRAC_1_SQRT_2,
            max_growth: 1.25,
            max_taper: 0.5,
            sheet_ratio: 2.0,
            min_radius_share: 0.25,
            max_mean_taper: 0.1,
            max_steps: 2000,
        }
    }
}

/// The solid's queries a trace takes.
pub struct Medial<'a> {
    /// A point's closest surface point and distance.
    pub closest: &'a (dyn Fn(DVec3) -> Option<(DVec3, f64)> + Sync),
    /// The inscribed ball (centre, radius) touching the surface at a point
    /// with an outward normal, where that centre is inside.
    pub ball: &'a (dyn Fn(DVec3, DVec3) -> Option<(DVec3, f64)> + Sync),
    /// A point's reach across its part (`reach::sheet_reach`).
    pub across: &'a (dyn Fn(DVec3) -> f64 + Sync),
}

/// For each leaf of the graph (`nodes`, `edges`) that can be traced on,
/// the leaf and the medial points beyond it, in order, spaced at most
/// `spacing` (and at most four local radii) apart, the last the trace's
/// end. The leaf's way is read from its chain back over `reach` of length.
///
/// Deterministic: each leaf is traced on its own, in node order.
pub fn trace_leaves(
    nodes: &[DVec3],
    edges: &[[u32; 2]],
    reach: f64,
    spacing: f64,
    solid: &Medial,
    params: &TraceParams,
) -> Vec<(u32, Vec<DVec3>)> {
    if !params.enabled {
        return Vec::new();
    }
    let adj = crate::neighbours(nodes.len(), edges);
    let leaves: Vec<u32> = (0..nodes.len() as u32).filter(|&v| adj[v as usize].len() == 1).collect();
    leaves
        .par_iter()
        .filter_map(|&t| {
            let back = chain_back(&adj, nodes, t, adj[t as usize][0], reach);
            let way = (nodes[t as usize] - nodes[back as usize]).try_normalize()?;
            let (r0, path) = trace(nodes[t as usize], way, solid, params)?;
            let &(_, r_end) = path.last()?;
            let (length, _) =
                path.iter().fold((0.0, nodes[t as usize]), |(len, prev), &(p, _)| (len + prev.distance(p), p));
            if r0 - r_end > params.max_mean_taper * length {
                return None;
            }
            // Never empty: the trace's last point is always kept.
            Some((t, thin(nodes[t as usize], &path, spacing)))
        })
        .collect()
}

/// The distance of `start` to the surface, and the medial points from it
/// on along `way`, each with its ball's radius, until a stop of
/// [`TraceParams`]; `None` where `start` is on or past the surface.
fn trace(start: DVec3, way: DVec3, solid: &Medial, params: &TraceParams) -> Option<(f64, Vec<(DVec3, f64)>)> {
    let Medial { closest, ball, across } = *solid;
    let mut out = Vec::new();
    let (_, r0) = closest(start)?;
    if r0.is_nan() || r0 <= 0.0 {
        return None;
    }
    let (mut p, mut r, mut way) = (start, r0, way);
    for k in 0..params.max_steps {
        let ahead = p + way * (params.step_radii * r);
        let Some((q, d)) = closest(ahead) else { break };
        let Some(n) = ((q - ahead) / d).try_normalize() else { break };
        // The nearest surface ahead of the point: the cap.
        if n.dot(way) > params.ahead_cos {
            break;
        }
        let Some((c, rc)) = ball(q, n) else { break };
        let Some(next_way) = (c - p).try_normalize() else { break };
        let stop = next_way.dot(way) < params.turn_cos
            || rc > params.max_growth * r0
            || r - rc > params.max_taper * c.distance(p)
            || rc < params.min_radius_share * r0
            // The reach costs dozens of queries: read every few steps, a
            // part does not turn into a sheet within a few of its radii.
            || (k % SHEET_CHECK_EVERY == 0 && across(c) > params.sheet_ratio * rc);
        if stop {
            break;
        }
        out.push((c, rc));
        (p, r, way) = (c, rc, next_way);
    }
    Some((r0, out))
}

/// Appends each traced leaf's points to the graph as a chain from its
/// leaf, in order.
pub fn attach(nodes: &mut Vec<DVec3>, edges: &mut Vec<[u32; 2]>, traced: &[(u32, Vec<DVec3>)]) {
    for (leaf, pts) in traced {
        let mut prev = *leaf;
        for &p in pts {
            let i = nodes.len() as u32;
            nodes.push(p);
            edges.push([prev, i]);
            prev = i;
        }
    }
}

/// The trace's points kept no farther apart than `spacing` or four local
/// radii, and its last.
fn thin(start: DVec3, path: &[(DVec3, f64)], spacing: f64) -> Vec<DVec3> {
    let mut kept = Vec::new();
    let mut last = start;
    for (k, &(p, r)) in path.iter().enumerate() {
        let next_too_far = path.get(k + 1).is_none_or(|&(q, _)| q.distance(last) > spacing.min(4.0 * r));
        if next_too_far {
            kept.push(p);
            last = p;
        }
    }
    kept
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_leaf_in_a_narrowing_tube_is_traced_on_its_axis_to_near_the_tip() {
        // A cone along +x from radius 0.1 at x = 0 to a point at x = 2:
        // a taper of 0.05, a thin tube narrowing.
        let (r0, len) = (0.1f64, 2.0f64);
        let slope = (r0 / len).atan();
        // The cone's wall, radius(x) = r0 (1 − x / len), and its base disc
        // at x = 0.
        let closest = move |p: DVec3| {
            let rho = (p.y * p.y + p.z * p.z).sqrt();
            let radial = if rho > 0.0 { DVec3::new(0.0, p.y / rho, p.z / rho) } else { DVec3::Y };
            // In the (x, rho) plane the wall runs from (0, r0) to (len, 0).
            let (a, b) = (glam::DVec2::new(0.0, r0), glam::DVec2::new(len, 0.0));
            let pp = glam::DVec2::new(p.x, rho);
            let t = ((pp - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
            let w = a + (b - a) * t;
            let wall = DVec3::new(w.x, 0.0, 0.0) + radial * w.y;
            let base = radial * rho.min(r0);
            let q = if wall.distance(p) <= base.distance(p) { wall } else { base };
            Some((q, q.distance(p)))
        };
        // The ball touching the wall at q: its centre on the axis, along
        // the inward normal.
        let ball = move |q: DVec3, n: DVec3| {
            let rho = (q.y * q.y + q.z * q.z).sqrt();
            let r = rho / slope.cos();
            let c = q - n * r;
            (c.x > 0.0 && c.x < len).then_some((c, r))
        };
        let across = |_p: DVec3| 0.0;
        let solid = Medial { closest: &closest, ball: &ball, across: &across };
        let nodes: Vec<DVec3> = (0..5).map(|i| DVec3::new(0.2 + 0.1 * i as f64, 0.0, 0.0)).collect();
        let edges: Vec<[u32; 2]> = (0..4).map(|i| [i, i + 1]).collect();
        let out = trace_leaves(&nodes, &edges, 0.3, 0.1, &solid, &TraceParams::default());
        // The leaf at x = 0.6 goes on towards the apex (the one at 0.2
        // towards the base, where the medial axis meets its rim).
        let (_, pts) = out.iter().find(|(leaf, _)| *leaf == 4).expect("the leaf towards the apex is traced");
        let end = *pts.last().unwrap();
        // From x = 0.6 (radius 0.07) to where the radius is a quarter of
        // that (x = 1.65), the cone's apex at 2.
        assert!(end.x > 1.6 && end.x < 1.7, "the trace stopped at {end}");
        for p in pts {
            assert!(p.y.hypot(p.z) < 1e-9, "{p} is off the axis");
        }
        for w in pts.windows(2) {
            assert!(w[0].distance(w[1]) <= 0.1 + 1e-12, "{} apart", w[0].distance(w[1]));
        }
    }

    #[test]
    fn a_leaf_at_its_tubes_cap_near_it_or_in_a_sheet_stays() {
        // A capsule of radius 0.2 around (0,0,0)–(3,0,0).
        let closest = |p: DVec3| {
            let a = DVec3::new(p.x.clamp(0.0, 3.0), 0.0, 0.0);
            let dir = (p - a).try_normalize().unwrap_or(DVec3::Y);
            let q = a + dir * 0.2;
            Some((q, q.distance(p)))
        };
        let ball = |q: DVec3, n: DVec3| Some((q - n * 0.2, 0.2));
        let none = |_p: DVec3| 0.0;
        let tube = Medial { closest: &closest, ball: &ball, across: &none };
        let params = TraceParams::default();
        let path = |from: f64, to: f64, n: u32| {
            let nodes: Vec<DVec3> =
                (0..=n).map(|i| DVec3::new(from + (to - from) * i as f64 / n as f64, 0.0, 0.0)).collect();
            let edges: Vec<[u32; 2]> = (0..n).map(|i| [i, i + 1]).collect();
            (nodes, edges)
        };
        let (nodes, edges) = path(0.0, 3.0, 6);
        assert!(trace_leaves(&nodes, &edges, 0.4, 0.1, &tube, &params).is_empty(), "leaves at the caps' centres moved");
        // Far short of both caps, in a sheet: not traced.
        let (nodes, edges) = path(0.8, 1.6, 4);
        let wide = |_p: DVec3| 1.0;
        let sheet = Medial { closest: &closest, ball: &ball, across: &wide };
        assert!(trace_leaves(&nodes, &edges, 0.4, 0.1, &sheet, &params).is_empty());
        // The same in a tube: both leaves go on to their caps' centres.
        let out = trace_leaves(&nodes, &edges, 0.4, 0.1, &tube, &params);
        let ends: Vec<f64> = out.iter().map(|(_, p)| p.last().unwrap().x).collect();
        assert_eq!(ends.len(), 2, "{out:?}");
        assert!(ends.iter().any(|&x| x < 0.1) && ends.iter().any(|&x| x > 2.9), "{ends:?}");
    }
}
