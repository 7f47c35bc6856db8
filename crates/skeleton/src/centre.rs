//! Centring the skeleton on the inscribed balls: each point climbs the
//! distance to the surface, across its curve.
//!
//! Why: the field's ridge is the skeleton only where a part is a tube. In a
//! thick, flattened part (a torso, whose medial structure is a sheet) the
//! ridge is a plateau: the climbs stop all over it, the clusters scatter,
//! and which path through them survives the clean-up changes with the
//! smallest change of the input: a junction in such a part wanders between
//! two meshes of the same shape at different resolutions. The distance to
//! the surface has a sharp ridge there (the inscribed balls' centres), and
//! it is a property of the surface alone, so the same shape at any
//! resolution gives the same ridge.
//!
//! Each point moves in the plane perpendicular to its curve (a junction in
//! any direction) along the mean direction away from the nearby surface:
//! the surface samples within `band` times its distance. On a tube that
//! points straight to the axis; the mean over a band, rather than the one
//! closest point, keeps the climb from zig-zagging across the ridge and
//! averages out scan noise. A step is taken only if the exact distance to
//! the surface grows, so a point never leaves the solid; it moves at most
//! `max_move` of its starting radius, so it stays on its own part.
//!
//! Two kinds of point do not climb. Inside a body, a limb's branch is the
//! limb's axis continued to the body's: the inscribed balls there are the
//! body's, and climbing them pulls the limb's branch off its own axis
//! toward the body's. So the points of a leaf branch within one junction radius of
//! a junction are held, and so are the points of a link drawn straight
//! (see `connect::straighten_attachments`). A held stretch only follows its
//! two ends: its displacement is blended along it between theirs, so it
//! stays as straight as it was and meets its moved junction without a hook.
//! A branch between two junctions (a torso's axis) is the body's own, and
//! climbs.
//!
//! The measurements behind these choices are in `docs/TUNING.md`.
//!
//! The pipeline centres twice with [`centre`]: the clusters first, freely
//! (no edges yet, so nothing is held), before they are linked and pruned,
//! so that the cycles and spurs are judged on the shape's ridge; then the
//! finished skeleton, as above. The clusters of a leaf branch near its
//! junction ([`leaf_branch_near_junction`]) go back to where the field put
//! them once the graph is pruned, for the reason above, and before the
//! limbs' attachments are straightened from their direction.
//! `CentreParams::clusters` switches the first pass off.

use crate::graph::paths::Chain;
use glam::DVec3;
use rayon::prelude::*;
use rbfskel_mesh::spatial::PointIndex;

/// How far and how finely the points climb.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct CentreParams {
    /// Whether to centre at all.
    pub enabled: bool,
    /// Whether the clusters are centred too, before they are linked and
    /// pruned (see the module's documentation). On a coarse mesh whose
    /// parts touch each other it can cost branches: the field's own places
    /// keep the parts apart where the distance's ridge joins them.
    pub clusters: bool,
    /// Whether the clusters of a plate or a flat bar go to the middle of
    /// its width ([`crate::sheets`]), where the inscribed balls cannot
    /// centre them: every point of a flat part's medial sheet is a ball's
    /// centre. Only with `clusters`.
    pub flat: bool,
    /// Surface samples within this many distances of a point pull it.
    pub band: f64,
    /// Step, as a fraction of the point's distance to the surface.
    pub step: f64,
    /// Largest move, as a fraction of the starting distance.
    pub max_move: f64,
    /// Steps per point.
    pub iterations: usize,
    /// Points of a leaf branch within this many of a junction's radii of
    /// it are held (they follow their stretch's ends instead of climbing).
    pub leaf_hold: f64,
    /// Spacing of the surface samples that pull the points, cube units:
    /// finer than any part the field resolves, and a bound on the cost at
    /// any vertex count.
    pub sample_spacing: f64,
}

impl Default for CentreParams {
    fn default() -> Self {
        Self {
            enabled: true,
            clusters: true,
            flat: true,
            band: 1.2,
            step: 0.1,
            max_move: 0.5,
            iterations: 20,
            leaf_hold: 1.0,
            sample_spacing: 0.01,
        }
    }
}

/// Surface samples for [`centre`]: points on the surface, one per grid cell
/// of `spacing`, so the cost and the averaging do not grow with the vertex
/// count.
pub struct SurfaceSamples {
    points: Vec<DVec3>,
    index: PointIndex,
    spacing: f64,
}

impl SurfaceSamples {
    /// Samples `points` (the surface's vertices) at `spacing`.
    pub fn new(points: &[DVec3], spacing: f64) -> Self {
        let (_, reps) = rbfskel_mesh::spatial::grid_groups(points, |_| 0, spacing);
        let points: Vec<DVec3> = reps.iter().map(|&i| points[i]).collect();
        Self { index: PointIndex::new(&points), points, spacing }
    }

    /// Mean unit direction from the samples within `reach` of `p` to `p`.
    fn away(&self, p: DVec3, reach: f64) -> DVec3 {
        let mut sum = DVec3::ZERO;
        let mut n = 0usize;
        for (i, _) in self.index.within(p, reach) {
            let d = p - self.points[i];
            let l = d.length();
            if l > 0.0 && l.is_finite() {
                sum += d / l;
                n += 1;
            }
        }
        if n == 0 {
            DVec3::ZERO
        } else {
            sum / n as f64
        }
    }
}

/// Whether each point is on a leaf branch (a chain with a leaf at one end)
/// within `hold` times a junction's radius of that junction.
pub fn leaf_branch_near_junction(
    nodes: &[DVec3],
    adj: &[Vec<u32>],
    distance: &(dyn Fn(DVec3) -> f64 + Sync),
    hold: f64,
) -> Vec<bool> {
    let junctions: Vec<(DVec3, f64)> =
        (0..nodes.len()).filter(|&i| adj[i].len() >= 3).map(|i| (nodes[i], distance(nodes[i]))).collect();
    let mut on_leaf_branch = vec![false; nodes.len()];
    for leaf in (0..nodes.len()).filter(|&i| adj[i].len() == 1) {
        on_leaf_branch[leaf] = true;
        for v in Chain::new(adj, leaf as u32, adj[leaf][0]) {
            let v = v as usize;
            if adj[v].len() != 2 || on_leaf_branch[v] {
                break;
            }
            on_leaf_branch[v] = true;
        }
    }
    (0..nodes.len())
        .map(|i| on_leaf_branch[i] && junctions.iter().any(|&(c, r)| c.distance(nodes[i]) < hold * r))
        .collect()
}

/// `x0` moved up the distance to the surface, across `tangent` if given
/// (see the module's documentation).
fn climb(
    x0: DVec3,
    tangent: Option<DVec3>,
    samples: &SurfaceSamples,
    distance: &(dyn Fn(DVec3) -> f64 + Sync),
    params: &CentreParams,
) -> DVec3 {
    let r0 = distance(x0);
    if !(r0.is_finite() && r0 > 0.0) {
        return x0;
    }
    let (mut x, mut r) = (x0, r0);
    let mut step = params.step;
    for _ in 0..params.iterations {
        let mut g = samples.away(x, params.band * r + samples.spacing);
        if let Some(t) = tangent {
            g -= t * g.dot(t);
        }
        let Some(dir) = g.try_normalize() else { break };
        let y = x + dir * (step * r);
        if y.distance(x0) > params.max_move * r0 {
            step *= 0.5;
            continue;
        }
        let ry = distance(y);
        if ry > r {
            (x, r) = (y, ry);
        } else {
            step *= 0.5;
        }
    }
    x
}

/// The skeleton's points moved onto the ridge of the distance to the
/// surface (see the module's documentation). `distance` is the exact
/// distance to the surface; points where it is not finite and positive
/// stay. Those flagged in `fixed`, and a leaf branch's points near its
/// junction, are held: they follow the ends of their stretch.
pub fn centre(
    nodes: &[DVec3],
    edges: &[[u32; 2]],
    fixed: &[bool],
    samples: &SurfaceSamples,
    distance: &(dyn Fn(DVec3) -> f64 + Sync),
    params: &CentreParams,
) -> Vec<DVec3> {
    if !params.enabled {
        return nodes.to_vec();
    }
    let adj = crate::neighbours(nodes.len(), edges);
    let near = leaf_branch_near_junction(nodes, &adj, distance, params.leaf_hold);
    let held: Vec<bool> = (0..nodes.len()).map(|i| fixed.get(i).copied().unwrap_or(false) || near[i]).collect();
    let mut out: Vec<DVec3> = (0..nodes.len())
        .into_par_iter()
        .map(|i| {
            let x0 = nodes[i];
            if held[i] {
                return x0;
            }
            // The curve's direction: through a chain point's neighbours, along
            // a leaf's one edge; a junction has none and moves freely.
            let tangent = match adj[i].as_slice() {
                [a, b] => (nodes[*b as usize] - nodes[*a as usize]).try_normalize(),
                [a] => (nodes[*a as usize] - x0).try_normalize(),
                _ => None,
            };
            climb(x0, tangent, samples, distance, params)
        })
        .collect();
    // A held chain follows the points on either side of it: its
    // displacement is blended along it from one end's to the other's, so a
    // straight link stays straight between its moved ends and a limb's held
    // stretch meets its junction where that went, with no hook.
    let mut done = vec![false; nodes.len()];
    for start in 0..nodes.len() {
        if !held[start] || done[start] || adj[start].len() != 2 {
            continue;
        }
        // Walk both ways through held chain points to the chain's two ends.
        let mut ends = [0usize; 2];
        let mut sides: [Vec<usize>; 2] = [Vec::new(), Vec::new()];
        for (side, &first) in adj[start].iter().enumerate() {
            ends[side] = start;
            for v in Chain::new(&adj, start as u32, first) {
                let v = v as usize;
                if !held[v] || adj[v].len() != 2 || v == start {
                    ends[side] = v;
                    break;
                }
                sides[side].push(v);
            }
        }
        if ends[0] == start || ends[1] == start {
            continue; // a closed loop of held points: nothing to follow
        }
        let chain: Vec<usize> = sides[0].iter().rev().copied().chain([start]).chain(sides[1].iter().copied()).collect();
        let mut along = Vec::with_capacity(chain.len());
        let mut s = 0.0;
        let mut prev = ends[0];
        for &c in &chain {
            s += nodes[c].distance(nodes[prev]);
            along.push(s);
            prev = c;
        }
        let total = s + nodes[ends[1]].distance(nodes[prev]);
        let (d0, d1) = (out[ends[0]] - nodes[ends[0]], out[ends[1]] - nodes[ends[1]]);
        for (&c, &sc) in chain.iter().zip(&along) {
            let t = if total > 0.0 { sc / total } else { 0.5 };
            out[c] = nodes[c] + d0.lerp(d1, t);
            done[c] = true;
        }
    }
    out
}

/// [`onto_axis`]'s bound: a point nearer the surface than this share of
/// the inscribed ball it sits in is off the medial axis. On the clean test
/// shapes and the real meshes no cluster is under 0.5 (`docs/TUNING.md`).
pub const WALL_SHARE: f64 = 0.5;

/// For each point nearer the surface than `share` of the inscribed ball
/// touching the surface at its closest point, that ball's centre; `None`
/// for the others. A point on the medial axis is as far from the surface
/// as its ball's radius. A maximum of the field at a part's wall (where a
/// coarse or uneven sample gave the field a bump) is not, and centring,
/// whose moves are bounded by the point's own distance to keep it on its
/// part, cannot take it across the part.
///
/// `closest` gives a point's closest surface point and distance, `ball` the
/// inscribed ball (centre, radius) at a surface point with an outward
/// normal, of at most the given radius, where its centre is inside, and
/// `is_inside` the solid. The ball is first sought no larger than the one
/// the test needs (most points sit on the axis, and a ball shrinking from
/// a cube unit against millions of triangles is slow: docs/TUNING.md). A
/// point
/// whose closest surface point is not on the solid's boundary (just
/// outside it, a quarter of the ball's radius along the normal, is still
/// inside: a face of a soup buried in another part) is left alone.
pub fn onto_axis(
    points: &[DVec3],
    closest: &(dyn Fn(DVec3) -> Option<(DVec3, f64)> + Sync),
    ball: &(dyn Fn(DVec3, DVec3, f64) -> Option<(DVec3, f64)> + Sync),
    is_inside: &(dyn Fn(DVec3) -> bool + Sync),
    share: f64,
) -> Vec<Option<DVec3>> {
    points
        .par_iter()
        .map(|&p| {
            let (q, d) = closest(p)?;
            let n = ((q - p) / d).try_normalize()?;
            // A ball that stays under d / share leaves the point where it
            // is; only one that reaches the bound is sought whole.
            let bound = d / share;
            if ball(q, n, bound).is_some_and(|(_, r)| r < bound * (1.0 - 1e-6)) {
                return None;
            }
            let (c, r) = ball(q, n, 1.0)?;
            (d < share * r && !is_inside(q + 0.25 * r * n)).then_some(c)
        })
        .collect()
}

/// Splits the edges that leave the solid at their midpoints, and returns
/// how many it added (appended, in edge order). An edge is sampled every
/// half the smaller distance to the surface at its ends (`distance`; at
/// least `step`), so a chord cannot cross a tube thinner than that
/// between samples; `inside` flags the samples. Its new node is
/// `medial(midpoint)`, the centre of the inscribed ball there, and an edge
/// whose midpoint has none inside, or one within a quarter of the edge of
/// an end, is kept as it is. A chord across a fork
/// of tubes thinner than the snake spacing, or round a bend the bend rule
/// does not split (a sheet's), is taken back onto the axis; an edge that
/// stays inside is never touched.
pub fn split_exits(
    nodes: &mut Vec<DVec3>,
    edges: &mut Vec<[u32; 2]>,
    distance: &(dyn Fn(DVec3) -> f64 + Sync),
    inside: &dyn Fn(&[DVec3]) -> Vec<bool>,
    medial: &(dyn Fn(DVec3) -> Option<DVec3> + Sync),
    step: f64,
) -> usize {
    let d: Vec<f64> = nodes.par_iter().map(|&p| distance(p)).collect();
    let mut samples = Vec::new();
    let mut ranges = Vec::with_capacity(edges.len());
    for &[a, b] in edges.iter() {
        let (pa, pb) = (nodes[a as usize], nodes[b as usize]);
        let spacing = (0.5 * d[a as usize].min(d[b as usize])).max(step / 8.0);
        let n = (pa.distance(pb) / spacing).ceil().clamp(1.0, MAX_EXIT_SAMPLES as f64) as usize;
        let start = samples.len();
        samples.extend((1..n).map(|k| pa.lerp(pb, k as f64 / n as f64)));
        ranges.push(start..samples.len());
    }
    let flags = inside(&samples);
    let exits: Vec<usize> = (0..edges.len()).filter(|&k| flags[ranges[k].clone()].iter().any(|&f| !f)).collect();
    let mids: Vec<Option<DVec3>> = exits
        .par_iter()
        .map(|&k| {
            let (pa, pb) = (nodes[edges[k][0] as usize], nodes[edges[k][1] as usize]);
            // A node that lands by an end splits nothing off the chord.
            let far = 0.25 * pa.distance(pb);
            medial(pa.lerp(pb, 0.5)).filter(|m| m.distance(pa) > far && m.distance(pb) > far)
        })
        .collect();
    let mut split = vec![None; edges.len()];
    for (&k, m) in exits.iter().zip(mids) {
        split[k] = m;
    }
    let mut added = 0;
    let mut out = Vec::with_capacity(edges.len());
    for (k, &[a, b]) in edges.iter().enumerate() {
        match split[k] {
            Some(m) => {
                let i = nodes.len() as u32;
                nodes.push(m);
                added += 1;
                out.extend([[a, i], [b, i]]);
            }
            None => out.push([a, b]),
        }
    }
    out.sort_unstable();
    *edges = out;
    added
}

/// Samples along one edge at most, for [`split_exits`]: an edge of a
/// large part between nodes by the surface is not sampled finer than this.
pub const MAX_EXIT_SAMPLES: usize = 256;

/// Splits the edges of a bend drawn by chords coarser than it is thick,
/// at their midpoints, and returns how many it added (appended, in edge
/// order). A chord of length s turning by θ at a chain node follows
/// an arc of bend radius s / θ and cuts inside it by about s·θ / 8: an
/// edge goes where that is over `share` of the distance to the surface at
/// either end (`distance`), and both ends are in a tube: the solid reaches
/// across the curve no farther than `tube_reach` times that distance
/// (`reach`, [`crate::reach::sheet_reach`]: in a tube about its radius,
/// in a sheet the way to its rim). A ring or a bend as thin as a few snake
/// spacings (a small torus drawn by 8 chords cut inside its axis by a
/// fifth of its tube radius) is drawn finer; a straight limb, however
/// thin, is left as it is, and so is a sheet's zig-zag, which no finer
/// chord puts on a curve. The new nodes lie on the chords: the caller
/// centres them.
pub fn split_coarse_bends(
    nodes: &mut Vec<DVec3>,
    edges: &mut Vec<[u32; 2]>,
    distance: &(dyn Fn(DVec3) -> f64 + Sync),
    reach: &(dyn Fn(DVec3) -> f64 + Sync),
    share: f64,
    tube_reach: f64,
) -> usize {
    let adj = crate::neighbours(nodes.len(), edges);
    // The turn at each chain node: the angle between its two edges.
    let turn: Vec<f64> = (0..nodes.len())
        .map(|i| match adj[i].as_slice() {
            [a, b] => {
                let (u, v) = (nodes[i] - nodes[*a as usize], nodes[*b as usize] - nodes[i]);
                u.try_normalize().zip(v.try_normalize()).map_or(0.0, |(u, v)| u.dot(v).clamp(-1.0, 1.0).acos())
            }
            _ => 0.0,
        })
        .collect();
    // Each node's distance, and then its reach, asked once however many
    // edges it ends: only where an edge's chord turns, and only where it
    // cuts in too far.
    let cut: Vec<f64> = edges
        .iter()
        .map(|&[a, b]| nodes[a as usize].distance(nodes[b as usize]) * turn[a as usize].max(turn[b as usize]) / 8.0)
        .collect();
    let at_ends = |keep: &dyn Fn(usize) -> bool| {
        let mut flag = vec![false; nodes.len()];
        for (k, &[a, b]) in edges.iter().enumerate() {
            if keep(k) {
                flag[a as usize] = true;
                flag[b as usize] = true;
            }
        }
        flag
    };
    let asked = |flag: Vec<bool>, f: &(dyn Fn(DVec3) -> f64 + Sync)| -> Vec<f64> {
        flag.par_iter().zip(nodes.par_iter()).map(|(&on, &p)| if on { f(p) } else { f64::NAN }).collect()
    };
    let d = asked(at_ends(&|k| cut[k] > 0.0), distance);
    let too_far = |k: usize| {
        let [a, b] = edges[k].map(|v| v as usize);
        cut[k] > 0.0 && cut[k] > share * d[a].min(d[b])
    };
    let r = asked(at_ends(&too_far), reach);
    let mut added = 0;
    let mut out = Vec::with_capacity(edges.len());
    for (k, &[a, b]) in edges.iter().enumerate() {
        let (ia, ib) = (a as usize, b as usize);
        if too_far(k) && r[ia] <= tube_reach * d[ia] && r[ib] <= tube_reach * d[ib] {
            let m = nodes.len() as u32;
            nodes.push(nodes[ia].lerp(nodes[ib], 0.5));
            added += 1;
            out.extend([[a, m], [b, m]]);
        } else {
            out.push([a, b]);
        }
    }
    out.sort_unstable();
    *edges = out;
    added
}

/// Puts the points of leaf branches near their junction (see
/// [`leaf_branch_near_junction`]) back at `field_places`, with their radii.
///
/// A limb's branch inside a body is the limb's axis continued: centred,
/// its points lie on the body's inscribed balls, and a straightening that
/// takes the limb's direction from them would take the body's. The field's
/// ridge follows the limb, so the field's places are put back before it.
pub fn restore_near_junctions(
    points: &mut [DVec3],
    radius: &mut [f64],
    links: &[[u32; 2]],
    field_places: &[DVec3],
    distance: &(dyn Fn(DVec3) -> f64 + Sync),
    hold: f64,
) {
    let adj = crate::neighbours(points.len(), links);
    let near = leaf_branch_near_junction(points, &adj, distance, hold);
    for k in (0..points.len()).filter(|&k| near[k]) {
        points[k] = field_places[k];
        radius[k] = distance(points[k]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points on a cylinder of radius `rad` around the z axis.
    fn cylinder(rad: f64) -> Vec<DVec3> {
        let mut p = Vec::new();
        for k in 0..200 {
            for a in 0..64 {
                let t = a as f64 / 64.0 * std::f64::consts::TAU;
                p.push(DVec3::new(rad * t.cos(), rad * t.sin(), -1.0 + k as f64 * 0.01));
            }
        }
        p
    }

    #[test]
    fn a_point_at_a_tubes_wall_goes_to_its_axis_and_one_on_it_or_near_it_stays() {
        // An infinite tube of radius 0.2 around the z axis.
        let rad = 0.2;
        let closest = |p: DVec3| {
            let r = p.truncate().length();
            let q = (p.truncate() / r * rad).extend(p.z);
            Some((q, (rad - r).abs()))
        };
        let ball = |q: DVec3, n: DVec3, max_r: f64| Some((q - rad.min(max_r) * n, rad.min(max_r)));
        let inside = |p: DVec3| p.truncate().length() < rad;
        let pts = [DVec3::new(0.01, 0.0, 0.3), DVec3::new(0.0, 0.19, -0.2), DVec3::new(0.06, 0.0, 0.0)];
        let to = onto_axis(&pts, &closest, &ball, &inside, WALL_SHARE);
        assert_eq!(to[0], None, "near the axis: its own distance is most of the ball's");
        let moved = to[1].expect("0.01 from the wall of a tube 0.2 thick");
        assert!(moved.distance(DVec3::new(0.0, 0.0, -0.2)) < 1e-12, "{moved}");
        assert_eq!(to[2], None, "0.14 from the wall: over half the ball");
        // The same wall buried in another part: the solid goes on past it.
        let to = onto_axis(&pts, &closest, &ball, &|p: DVec3| p.truncate().length() < 2.0 * rad, WALL_SHARE);
        assert_eq!(to[1], None, "a buried face is no wall");
    }

    #[test]
    fn points_beside_a_tubes_axis_move_onto_it_and_not_along_it() {
        let rad = 0.2;
        let s = SurfaceSamples::new(&cylinder(rad), 0.005);
        let dist = |p: DVec3| rad - (p.x * p.x + p.y * p.y).sqrt();
        let nodes: Vec<DVec3> = (0..5).map(|k| DVec3::new(0.06, -0.03, -0.2 + 0.1 * k as f64)).collect();
        let edges: Vec<[u32; 2]> = (0..4).map(|k| [k, k + 1]).collect();
        let out = centre(&nodes, &edges, &[], &s, &dist, &CentreParams::default());
        for (a, b) in nodes.iter().zip(&out) {
            assert!(b.truncate().length() < 0.02 * rad, "{b} should be on the axis");
            assert!((a.z - b.z).abs() < 1e-9, "a chain point moved along its curve: {a} -> {b}");
        }
        let off = CentreParams { enabled: false, ..CentreParams::default() };
        assert_eq!(centre(&nodes, &edges, &[], &s, &dist, &off), nodes);
    }

    #[test]
    fn a_held_point_follows_the_points_on_either_side_of_it() {
        let rad = 0.2;
        let s = SurfaceSamples::new(&cylinder(rad), 0.005);
        let dist = |p: DVec3| rad - (p.x * p.x + p.y * p.y).sqrt();
        let nodes: Vec<DVec3> = (0..5).map(|k| DVec3::new(0.06, 0.0, -0.2 + 0.1 * k as f64)).collect();
        let edges: Vec<[u32; 2]> = (0..4).map(|k| [k, k + 1]).collect();
        let fixed = [false, false, true, false, false];
        let out = centre(&nodes, &edges, &fixed, &s, &dist, &CentreParams::default());
        // Its neighbours went to the axis, and so did it, without climbing.
        for p in &out {
            assert!(p.truncate().length() < 0.02 * rad, "{p} should be on the axis");
        }
        assert!((out[2].z - nodes[2].z).abs() < 1e-9);
    }

    #[test]
    fn only_a_leaf_branchs_points_near_its_junction_are_near() {
        // A junction at the origin (radius 0.2 everywhere) with a leaf
        // branch along +x, and a chain along -x to a second junction at
        // x = -1 that has two leaf branches of its own.
        let mut nodes: Vec<DVec3> = (1..=5).map(|i| DVec3::new(0.1 * i as f64, 0.0, 0.0)).collect();
        nodes.push(DVec3::ZERO); // 5: junction
        nodes.extend((1..=9).map(|i| DVec3::new(-0.1 * i as f64, 0.0, 0.0))); // 6..14
        nodes.push(DVec3::new(-1.0, 0.0, 0.0)); // 15: junction
        nodes.push(DVec3::new(-1.0, 0.1, 0.0)); // 16: leaf
        nodes.push(DVec3::new(-1.0, -0.1, 0.0)); // 17: leaf
        nodes.push(DVec3::new(0.0, 0.1, 0.0)); // 18: leaf on junction 5
        let mut edges: Vec<[u32; 2]> = (0..4).map(|i| [i, i + 1]).collect();
        edges.extend([[0, 5], [5, 6], [14, 15], [15, 16], [15, 17], [5, 18]]);
        edges.extend((6..14).map(|i| [i, i + 1]));
        let adj = crate::neighbours(nodes.len(), &edges);
        let near = leaf_branch_near_junction(&nodes, &adj, &|_| 0.2, 1.0);
        // On the leaf branch along +x: within 0.2 of the junction, not beyond.
        assert!(near[0] && !near[1] && !near[4]);
        // The chain between the junctions is no leaf branch, even beside one.
        assert!((6..15).all(|i| !near[i]));
        assert!(near[16] && near[17] && near[18]);
        assert!(!near[5] && !near[15], "junctions are not on a leaf branch");
    }

    #[test]
    fn a_point_never_moves_beyond_its_share_of_its_radius() {
        let rad = 0.2;
        let s = SurfaceSamples::new(&cylinder(rad), 0.005);
        let dist = |p: DVec3| rad - (p.x * p.x + p.y * p.y).sqrt();
        let x0 = DVec3::new(0.15, 0.0, 0.0);
        let p = CentreParams { max_move: 0.5, ..CentreParams::default() };
        let out = centre(&[x0], &[], &[], &s, &dist, &p);
        assert!(out[0].distance(x0) <= 0.5 * dist(x0) + 1e-12);
        assert!(dist(out[0]) > dist(x0), "it climbed");
    }

    /// The solid is a bent tube of radius 0.1 along (−1, 0) → (0, 1) →
    /// (1, 0), and a straight one apart along y = −1: a chord across the
    /// bend goes back onto its axis; the straight edge is left alone.
    #[test]
    fn a_chord_that_leaves_the_solid_is_split_onto_the_axis() {
        let axis = [DVec3::new(-1.0, 0.0, 0.0), DVec3::new(0.0, 1.0, 0.0), DVec3::new(1.0, 0.0, 0.0)];
        let onto = |p: DVec3, a: DVec3, b: DVec3| {
            a + (b - a) * ((p - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0)
        };
        let nearest = |p: DVec3| {
            let (u, w) = (onto(p, axis[0], axis[1]), onto(p, axis[1], axis[2]));
            if u.distance(p) <= w.distance(p) {
                u
            } else {
                w
            }
        };
        let straight = |p: DVec3| onto(p, DVec3::new(-1.0, -1.0, 0.0), DVec3::new(1.0, -1.0, 0.0));
        let distance = |p: DVec3| (0.1 - nearest(p).distance(p)).max(0.1 - straight(p).distance(p));
        let inside = |pts: &[DVec3]| pts.iter().map(|&p| distance(p) > 0.0).collect();
        let medial = |p: DVec3| Some(nearest(p)).filter(|&m| m.distance(p) < 1.0);
        let mut nodes = vec![axis[0], axis[2], DVec3::new(-0.9, -1.0, 0.0), DVec3::new(0.9, -1.0, 0.0)];
        let mut edges = vec![[0, 1], [2, 3]];
        for _ in 0..8 {
            if split_exits(&mut nodes, &mut edges, &distance, &inside, &medial, 0.01) == 0 {
                break;
            }
        }
        assert!(edges.contains(&[2, 3]), "the straight edge was split: {edges:?}");
        for &[a, b] in &edges {
            let (pa, pb) = (nodes[a as usize], nodes[b as usize]);
            let pts: Vec<DVec3> = (1..100).map(|k| pa.lerp(pb, k as f64 / 100.0)).collect();
            assert!(inside(&pts).iter().all(|&f| f), "{pa} - {pb} leaves the solid");
        }
        assert!(nodes[4..].iter().all(|p| nearest(*p).distance(*p) < 1e-9), "new nodes off the axis");
    }
}
