//! Connecting the clusters (paper §4.3): two clusters are linked when the
//! source vertices of their members share a mesh edge.

use crate::graph::paths::{chain_back, union, Adjacency};
use crate::snake::{self, SnakeParams};
use crate::Skeleton;
use glam::DVec3;
use rayon::prelude::*;
use rbfskel_field::Field;

/// The cluster graph: links between clusters, each pair once, with the
/// number of mesh edges that support it.
#[derive(Clone, Debug, Default)]
pub struct ClusterGraph {
    /// Links `(a, b)`, `a < b`, sorted.
    pub links: Vec<[u32; 2]>,
    /// Mesh edges behind each link.
    pub support: Vec<u32>,
}

impl ClusterGraph {
    /// The links whose `keep` flag is set, with their support.
    pub fn retain(&self, keep: &[bool]) -> ClusterGraph {
        let mut out = ClusterGraph::default();
        for (k, _) in keep.iter().enumerate().filter(|(_, &kp)| kp) {
            out.links.push(self.links[k]);
            out.support.push(self.support[k]);
        }
        out
    }
}

/// Links clusters through mesh edges; `cluster_of[v]` is vertex v's cluster.
///
/// Thousands of mesh edges may join the same two clusters on a fine mesh;
/// they become one link, by sorting (deterministic and O(E log E)).
pub fn cluster_graph(mesh_edges: &[[u32; 2]], cluster_of: &[Option<u32>]) -> ClusterGraph {
    let mut pairs: Vec<[u32; 2]> = mesh_edges
        .par_iter()
        .filter_map(|e| {
            let (a, b) = (cluster_of[e[0] as usize]?, cluster_of[e[1] as usize]?);
            (a != b).then(|| [a.min(b), a.max(b)])
        })
        .collect();
    pairs.par_sort_unstable();
    let mut g = ClusterGraph::default();
    for p in pairs {
        if g.links.last() == Some(&p) {
            *g.support.last_mut().expect("pushed together") += 1;
        } else {
            g.links.push(p);
            g.support.push(1);
        }
    }
    g
}

/// Removes the shortcut edges of triangles: a link is dropped when some
/// cluster is linked to both its ends by shorter links.
///
/// On a tube, vertices of one ring shrink to two or three neighbouring
/// clusters along the axis, so the raw graph is a strip of triangles rather
/// than a curve; its longest edges are the shortcuts. Every link is judged on
/// the original graph (the result is independent of processing order) and the
/// rule keeps the graph's minimum spanning tree, so connectivity survives;
/// a real loop is much longer than three links and is kept.
pub fn remove_shortcuts(centres: &[DVec3], g: &ClusterGraph) -> ClusterGraph {
    let n = centres.len();
    let mut adj = crate::neighbours(n, &g.links);
    for a in &mut adj {
        a.sort_unstable();
    }
    let keep: Vec<bool> = g
        .links
        .par_iter()
        .map(|&[a, b]| {
            let lab = centres[a as usize].distance_squared(centres[b as usize]);
            // Walk the two sorted neighbour lists for common neighbours.
            let (na, nb) = (&adj[a as usize], &adj[b as usize]);
            let (mut i, mut j) = (0, 0);
            while i < na.len() && j < nb.len() {
                match na[i].cmp(&nb[j]) {
                    std::cmp::Ordering::Less => i += 1,
                    std::cmp::Ordering::Greater => j += 1,
                    std::cmp::Ordering::Equal => {
                        let c = centres[na[i] as usize];
                        if c.distance_squared(centres[a as usize]) < lab
                            && c.distance_squared(centres[b as usize]) < lab
                        {
                            return false;
                        }
                        i += 1;
                        j += 1;
                    }
                }
            }
            true
        })
        .collect();
    g.retain(&keep)
}

/// The solid [`build_skeleton`] keeps the links in.
#[derive(Clone, Copy)]
pub struct Solid<'a> {
    /// Which points are inside (winding number above ½).
    pub inside: &'a rbfskel_mesh::inside::InsideTest<'a>,
    /// The distance to the solid's surface.
    pub distance: &'a (dyn Fn(DVec3) -> f64 + Sync),
    /// The centre of the inscribed ball under a point, inside or out, where
    /// there is one.
    pub medial: &'a (dyn Fn(DVec3) -> Option<DVec3> + Sync),
}

/// Turns the cluster graph into a skeleton: cluster centres are nodes (the
/// local maxima), each link becomes a snake whose interior points are
/// further nodes. Snakes run in parallel; their results are placed in link
/// order, so node numbering is deterministic.
///
/// Links with `straight[k]` are drawn as straight lines instead (points
/// every `params.spacing`): a moved attachment (see
/// [`straighten_attachments`]) is the limb's axis continued into the body,
/// and a snake would bend it back onto the ridge the climbs followed.
/// The second result flags the nodes drawn on such lines.
///
/// A snake point outside the solid (`inside`) goes back to its place on
/// the straight link, which [`link_clusters`] found inside: the snake's
/// energy knows the field, not the surface, and in a part thinner than the
/// field resolves it can bend out. A link whose snake leaves the solid or
/// comes to its skin (`solid.distance`) where a
/// thin limb meets a thicker part is drawn along the limb's axis into
/// that part first ([`bend_grazing_links`]; its points are centred like
/// a snake's, not held like a straight link's: the bend is read from the
/// clusters, which in a thin limb lie off its axis); a point that neither
/// way keeps inside goes to its medial point, or is dropped (see
/// [`keep_snakes_inside`]).
pub fn build_skeleton(
    field: &dyn Field,
    centres: &[DVec3],
    g: &ClusterGraph,
    straight: &[bool],
    params: &SnakeParams,
    solid: &Solid,
) -> (Skeleton, Vec<bool>) {
    let Solid { inside, distance, medial } = *solid;
    let mut snakes: Vec<Vec<DVec3>> = g
        .links
        .par_iter()
        .enumerate()
        .map(|(k, &[a, b])| {
            let (pa, pb) = (centres[a as usize], centres[b as usize]);
            if straight.get(k).copied().unwrap_or(false) {
                let n = (pa.distance(pb) / params.spacing).ceil();
                let n = if n.is_finite() { (n as usize).clamp(1, 10_000) } else { 1 };
                (1..n).map(|i| pa.lerp(pb, i as f64 / n as f64)).collect()
            } else {
                snake::run(field, pa, pb, params)
            }
        })
        .collect();
    let bent = bend_grazing_links(centres, g, &snakes, params.spacing, &|pts| inside.flags(pts), distance);
    for (pts, b) in snakes.iter_mut().zip(&bent) {
        if let Some(b) = b {
            pts.clone_from(b);
        }
    }
    keep_snakes_inside(centres, g, &mut snakes, inside, medial);
    let mut sk = Skeleton { nodes: centres.to_vec(), is_maximum: vec![true; centres.len()], ..Default::default() };
    let mut on_straight = vec![false; centres.len()];
    for (k, (&[a, b], pts)) in g.links.iter().zip(&snakes).enumerate() {
        let mut prev = a;
        for &p in pts {
            let id = sk.nodes.len() as u32;
            sk.nodes.push(p);
            sk.is_maximum.push(false);
            on_straight.push(straight.get(k).copied().unwrap_or(false));
            sk.edges.push([prev.min(id), prev.max(id)]);
            prev = id;
        }
        sk.edges.push([prev.min(b), prev.max(b)]);
    }
    sk.edges.sort_unstable();
    sk.edges.dedup();
    (sk, on_straight)
}

/// The direction of the axis of the branch beyond `x` (not through its
/// neighbour `skip`), into `x`: from the cluster [`END_AXIS_LINKS`] back
/// along its chain (or the junction or end before) to `x`. `None` where
/// `x` has no other neighbour.
pub fn end_axis(nbrs: &[Vec<u32>], centres: &[DVec3], x: u32, skip: u32) -> Option<DVec3> {
    let mut others = nbrs[x as usize].iter().filter(|&&c| c != skip);
    let (mut prev, mut cur) = (x, *others.next()?);
    for _ in 1..END_AXIS_LINKS {
        let n = &nbrs[cur as usize];
        if n.len() != 2 {
            break;
        }
        let next = if n[0] == prev { n[1] } else { n[0] };
        (prev, cur) = (cur, next);
    }
    (centres[x as usize] - centres[cur as usize]).try_normalize()
}

/// Links back from a branch's end over which [`end_axis`] reads its
/// direction: enough to steady it against one cluster's jitter, few
/// enough to stay on the end's own limb.
pub const END_AXIS_LINKS: usize = 3;

/// Points along an end's axis [`bend_grazing_links`] (and
/// [`crate::bridge::bridge_along_ends`]) try to turn at, for each link.
pub const END_AXIS_STEPS: usize = 16;

/// For each link whose snake `snakes[k]` leaves the solid or comes nearer
/// the surface than [`SHALLOW_SHARE`] of its thinner end's distance, the
/// points of the link drawn along one end's own axis, continued, to the
/// first of [`END_AXIS_STEPS`] points from which the way across to the
/// other end keeps that depth, then across (points every `spacing`);
/// `None` for the others and where no such turn exists. A thin limb
/// meeting a thick part off its centre (a stick figure's leg on its body)
/// is linked from its first cluster to the body's centre by a chord that
/// grazes the crease, and the field there, too coarse for the limb, pulls
/// the snake to the skin; the limb's axis runs on into the body.
/// Of the two ends, the shorter way; an end must continue a chain.
fn bend_grazing_links(
    centres: &[DVec3],
    g: &ClusterGraph,
    snakes: &[Vec<DVec3>],
    spacing: f64,
    inside: &(dyn Fn(&[DVec3]) -> Vec<bool> + Sync),
    distance: &(dyn Fn(DVec3) -> f64 + Sync),
) -> Vec<Option<Vec<DVec3>>> {
    let all: Vec<DVec3> = snakes.iter().flatten().copied().collect();
    let is_in = inside(&all);
    let depth: Vec<f64> = all.par_iter().map(|&p| distance(p)).collect();
    // The ends' depths, read only for links with points to judge (a
    // finished skeleton's are its few exiting edges).
    let mut judged = vec![false; centres.len()];
    for (&[a, b], pts) in g.links.iter().zip(snakes) {
        if !pts.is_empty() {
            judged[a as usize] = true;
            judged[b as usize] = true;
        }
    }
    let end_depth: Vec<f64> =
        centres.par_iter().zip(&judged).map(|(&p, &j)| if j { distance(p) } else { f64::NAN }).collect();
    let mut start = Vec::with_capacity(snakes.len());
    let mut i = 0;
    for pts in snakes {
        start.push(i);
        i += pts.len();
    }
    let mut nbrs: Vec<Vec<u32>> = vec![Vec::new(); centres.len()];
    for &[a, b] in &g.links {
        nbrs[a as usize].push(b);
        nbrs[b as usize].push(a);
    }
    // Inside and at least `floor` deep, sampled every half spacing.
    let deep = |p: DVec3, q: DVec3, floor: f64| {
        let n = (p.distance(q) / (0.5 * spacing)).ceil().clamp(1.0, 4096.0) as usize;
        let pts: Vec<DVec3> = (1..=n).map(|j| p.lerp(q, j as f64 / n as f64)).collect();
        pts.iter().all(|&s| distance(s) >= floor) && inside(&pts).iter().all(|&f| f)
    };
    let line = |p: DVec3, q: DVec3| {
        let n = (p.distance(q) / spacing).ceil().clamp(1.0, 10_000.0) as usize;
        (1..n).map(move |j| p.lerp(q, j as f64 / n as f64))
    };
    g.links
        .par_iter()
        .enumerate()
        .map(|(k, &[a, b])| {
            let r = start[k]..start[k] + snakes[k].len();
            if r.is_empty() {
                return None;
            }
            let floor = SHALLOW_SHARE * end_depth[a as usize].min(end_depth[b as usize]);
            if r.clone().all(|i| is_in[i] && depth[i] >= floor) {
                return None;
            }
            [(a, b), (b, a)]
                .into_iter()
                .filter_map(|(x, y)| {
                    let d = end_axis(&nbrs, centres, x, y)?;
                    let (px, py) = (centres[x as usize], centres[y as usize]);
                    let dt = px.distance(py) / END_AXIS_STEPS as f64;
                    (1..=END_AXIS_STEPS).map(|s| px + s as f64 * dt * d).find_map(|e| {
                        if !deep(px, e, SHALLOW_SHARE * end_depth[x as usize]) {
                            return Some(None);
                        }
                        deep(e, py, floor).then(|| Some((px.distance(e) + e.distance(py), x, e)))
                    })?
                })
                .min_by(|p, q| p.0.total_cmp(&q.0))
                .map(|(_, x, e)| {
                    let (pa, pb) = (centres[a as usize], centres[b as usize]);
                    let mut pts: Vec<DVec3> = if x == a { line(pa, e).collect() } else { line(pb, e).collect() };
                    pts.push(e);
                    let rest: Vec<DVec3> = if x == a { line(e, pb).collect() } else { line(e, pa).collect() };
                    pts.extend(rest);
                    if x == b {
                        pts.reverse();
                    }
                    pts
                })
        })
        .collect()
}

/// Draws each edge of a finished skeleton that still leaves the solid
/// (sampled every half `spacing`) along one end's axis into the part it
/// meets, as [`bend_grazing_links`] draws a link, its new points `spacing`
/// apart appended to `nodes`; returns how many edges were bent. A chord
/// from a thin limb's end to a body's centre that grazes the crease is
/// not split onto the axis by [`crate::centre::split_exits`] when the
/// medial point of its middle is the body's centre, one of its ends.
pub fn bend_exiting_edges(
    nodes: &mut Vec<DVec3>,
    edges: &mut Vec<[u32; 2]>,
    spacing: f64,
    inside: &(dyn Fn(&[DVec3]) -> Vec<bool> + Sync),
    distance: &(dyn Fn(DVec3) -> f64 + Sync),
) -> usize {
    let chord = |p: DVec3, q: DVec3| {
        let n = (p.distance(q) / (0.5 * spacing)).ceil().clamp(1.0, 4096.0) as usize;
        (1..n).map(move |j| p.lerp(q, j as f64 / n as f64))
    };
    let samples: Vec<Vec<DVec3>> =
        edges.iter().map(|&[a, b]| chord(nodes[a as usize], nodes[b as usize]).collect()).collect();
    let flags = inside(&samples.iter().flatten().copied().collect::<Vec<_>>());
    let mut i = 0;
    let exiting: Vec<Vec<DVec3>> = samples
        .into_iter()
        .map(|pts| {
            let out = flags[i..i + pts.len()].iter().any(|&f| !f);
            i += pts.len();
            if out {
                pts
            } else {
                Vec::new()
            }
        })
        .collect();
    if exiting.iter().all(Vec::is_empty) {
        return 0;
    }
    let g = ClusterGraph { links: edges.clone(), support: vec![0; edges.len()] };
    let bent = bend_grazing_links(nodes, &g, &exiting, spacing, inside, distance);
    let mut out = Vec::with_capacity(edges.len());
    let mut n_bent = 0;
    for (&[a, b], pts) in edges.iter().zip(bent) {
        let Some(pts) = pts else {
            out.push([a, b]);
            continue;
        };
        let mut prev = a;
        for p in pts {
            let id = nodes.len() as u32;
            nodes.push(p);
            out.push([prev.min(id), prev.max(id)]);
            prev = id;
        }
        out.push([prev.min(b), prev.max(b)]);
        n_bent += 1;
    }
    out.sort_unstable();
    *edges = out;
    n_bent
}

/// A snake point nearer the surface than this share of its thinner end's
/// distance has left the axis: see [`bend_grazing_links`].
pub const SHALLOW_SHARE: f64 = 0.5;

/// Moves each snake point outside the solid to the point of the straight
/// link at the same share of the snake's points, where that is inside;
/// else to its medial point (`medial`: the centre of the inscribed ball
/// under it) where that is inside; else drops it. A link across a thin
/// limb's crease that [`bend_grazing_links`] found no way round has its
/// chord outside too.
fn keep_snakes_inside(
    centres: &[DVec3],
    g: &ClusterGraph,
    snakes: &mut [Vec<DVec3>],
    inside: &rbfskel_mesh::inside::InsideTest,
    medial: &(dyn Fn(DVec3) -> Option<DVec3> + Sync),
) {
    let all: Vec<DVec3> = snakes.iter().flatten().copied().collect();
    let is_in = inside.flags(&all);
    if is_in.iter().all(|&b| b) {
        return;
    }
    let mut chord = Vec::new();
    let mut at = Vec::new();
    let mut i = 0;
    for (k, pts) in snakes.iter().enumerate() {
        let [a, b] = g.links[k].map(|c| centres[c as usize]);
        for j in 0..pts.len() {
            if !is_in[i] {
                chord.push(a.lerp(b, (j + 1) as f64 / (pts.len() + 1) as f64));
                at.push((k, j));
            }
            i += 1;
        }
    }
    let chord_in = inside.flags(&chord);
    let mut dropped = vec![Vec::new(); snakes.len()];
    for ((&(k, j), p), ok) in at.iter().zip(chord).zip(chord_in) {
        if ok {
            snakes[k][j] = p;
        } else if let Some(m) = medial(snakes[k][j]).filter(|&m| inside.winding(m) > 0.5) {
            snakes[k][j] = m;
        } else {
            dropped[k].push(j);
        }
    }
    for (pts, gone) in snakes.iter_mut().zip(dropped) {
        for j in gone.into_iter().rev() {
            pts.remove(j);
        }
    }
}

/// Points every `step` along each link (ends excluded), and the range of
/// each link's points in the returned list: what [`remove_exiting_links`]
/// needs tested.
pub fn link_samples(centres: &[DVec3], g: &ClusterGraph, step: f64) -> (Vec<DVec3>, Vec<std::ops::Range<usize>>) {
    let mut pts = Vec::new();
    let mut ranges = Vec::with_capacity(g.links.len());
    for &[a, b] in &g.links {
        let (pa, pb) = (centres[a as usize], centres[b as usize]);
        let n = (pa.distance(pb) / step).ceil().max(1.0) as usize;
        let start = pts.len();
        pts.extend((1..n).map(|k| pa.lerp(pb, k as f64 / n as f64)));
        ranges.push(start..pts.len());
    }
    (pts, ranges)
}

/// Removes links that leave the shape, unless the link is needed to keep
/// its component connected. `depth[k]` scores link k: the lowest field value
/// along it, or −∞ where a sample is outside the mesh; a link exits when
/// its score is below `min_value`.
///
/// Mesh edges join clusters across narrow gaps, for instance between two
/// legs where they meet the body; the segment between such clusters crosses
/// the outside, and a skeleton point outside the shape is wrong by
/// definition. Needed links are put back from the deepest down, Kruskal
/// style, so the choice is deterministic.
pub fn remove_exiting_links(n_clusters: usize, g: &ClusterGraph, depth: &[f64], min_value: f64) -> ClusterGraph {
    let low = depth;
    let mut parent: Vec<u32> = (0..n_clusters as u32).collect();
    let mut keep = vec![false; g.links.len()];
    for (k, l) in g.links.iter().enumerate() {
        if low[k] >= min_value {
            keep[k] = true;
            union(&mut parent, l[0], l[1]);
        }
    }
    let mut exiting: Vec<usize> = (0..g.links.len()).filter(|&k| !keep[k]).collect();
    exiting.sort_by(|&a, &b| low[b].total_cmp(&low[a]).then(a.cmp(&b)));
    for k in exiting {
        let l = g.links[k];
        if union(&mut parent, l[0], l[1]) {
            keep[k] = true;
        }
    }
    g.retain(&keep)
}

/// The thresholds of [`straighten_attachments`].
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct StraightenParams {
    /// Whether to straighten at all (`--no-straighten` turns it off).
    pub enabled: bool,
    /// The cosine gain that counts as a clear margin (dimensionless): a
    /// candidate must be this much more in line with the branch than the
    /// junction it replaces, so noise in the branch's direction never moves
    /// an attachment that is already fine.
    pub min_gain: f64,
    /// ... or the share of the off-axis part 1 − cos that the candidate may
    /// keep at most (dimensionless): near straight ahead no cosine gain of
    /// `min_gain` can be had, yet a junction off the axis is still worth
    /// moving.
    pub off_axis_share: f64,
    /// Candidates lie within this many times the link's length of the
    /// branch's end (dimensionless): a limb entering a body obliquely meets
    /// the body's axis several clusters from the junction its climbs made.
    pub search_range: f64,
    /// Clusters examined around one junction at the most (a count): bounds
    /// the search, far above the clusters within `search_range` of a
    /// limb's end on any mesh seen.
    pub max_candidates: usize,
}

impl Default for StraightenParams {
    fn default() -> Self {
        Self { enabled: true, min_gain: 0.05, off_axis_share: 0.5, search_range: 1.5, max_candidates: 256 }
    }
}

/// Moves the attachment of a branch to where the branch, continued
/// straight, meets the rest of the skeleton.
///
/// A limb joins a thicker part at the cluster its rim vertices happened to
/// climb to, and inside a thick body those climbs curve toward the body's
/// highest part: a leg then joins the body's end diagonally instead of the
/// body's axis above it. For each link from the last cluster `t` of a
/// branch to a junction `j`, the branch's direction `d` is taken over its
/// last `max(radius[j], reach_floor)` of length: the part of the limb just
/// outside the body, whatever the resolution. The clusters reached from
/// `j` on its other branches within `search_range` × |j − t| of `t` are
/// candidates, and the link moves to the one most in line with `d` when
/// that is more in line than `j` by a clear margin: a cosine gain of
/// `min_gain`, or the off-axis part 1 − cos cut to `off_axis_share` of
/// it, whichever is easier. With the defaults the second is easier for a
/// junction within about 26° of straight ahead, and within about 18° it is
/// the only one possible (a gain of 0.05 on a cosine above 0.95 cannot be
/// had). A candidate thinner than `t` is never taken: a limb joins a body
/// at least as thick as itself. Links are judged in order on the graph as
/// it stands, so the result is deterministic; the number of links and the
/// connectivity do not change (a candidate is reached from `j` without the
/// moved link), so neither do components or loops. Also returns, for each
/// returned link, the link it replaced if it was moved.
pub fn straighten_attachments(
    centres: &[DVec3],
    radius: &[f64],
    g: &ClusterGraph,
    reach_floor: f64,
    params: &StraightenParams,
) -> (ClusterGraph, Vec<Option<[u32; 2]>>) {
    let reach: Vec<f64> = radius.iter().map(|r| r.max(reach_floor)).collect();
    let mut links = g.links.clone();
    let mut moved: Vec<Option<[u32; 2]>> = vec![None; links.len()];
    // Kept up to date as links move, so the pass is linear in the links.
    let mut adj = Adjacency::new(centres.len(), &links, None);
    for k in 0..links.len() {
        let ku = k as u32;
        for (t, j) in [(links[k][0], links[k][1]), (links[k][1], links[k][0])] {
            if adj.degree(j) < 3 || adj.degree(t) != 2 {
                continue;
            }
            // Walk back along t's branch for its direction.
            let at = adj.links[t as usize].iter().position(|&kk| kk != ku).expect("degree 2");
            let back = chain_back(&adj.nodes, centres, t, adj.nodes[t as usize][at], reach[j as usize]);
            let d = (centres[t as usize] - centres[back as usize]).normalize_or_zero();
            let c = best_attachment(centres, radius, &adj, (t, j, ku), d, params);
            if c != j {
                moved[k] = Some(links[k]);
                links[k] = [t.min(c), t.max(c)];
                adj.remove_link(j, ku);
                adj.push(c, t, ku);
                adj.relink(t, ku, c);
                break;
            }
        }
    }
    let mut out: Vec<([u32; 2], u32, Option<[u32; 2]>)> =
        links.into_iter().zip(g.support.iter().copied()).zip(moved).map(|((l, s), m)| (l, s, m)).collect();
    out.sort_unstable();
    (
        ClusterGraph { links: out.iter().map(|x| x.0).collect(), support: out.iter().map(|x| x.1).collect() },
        out.iter().map(|x| x.2).collect(),
    )
}

/// The cluster that the branch ending at `t`, in direction `d`, should
/// attach to instead of `j` through link `k` (see
/// [`straighten_attachments`]); `j` itself when none is clearly better.
fn best_attachment(
    centres: &[DVec3],
    radius: &[f64],
    adj: &Adjacency,
    (t, j, k): (u32, u32, u32),
    d: DVec3,
    params: &StraightenParams,
) -> u32 {
    let (pt, pj) = (centres[t as usize], centres[j as usize]);
    let along = |c: DVec3| (c - pt).normalize_or_zero().dot(d);
    let limit = params.search_range * pt.distance(pj);
    // A clear margin: a cosine gain of `min_gain`, or an off-axis part
    // 1 − cos cut to `off_axis_share`, whichever is easier.
    let cj = along(pj);
    let mut best = ((cj + params.min_gain).min(1.0 - params.off_axis_share * (1.0 - cj)), j);
    // Candidates: the clusters reached from j, without the moved link,
    // within `limit` of t (a bounded search: the clusters near a junction,
    // however finely the limb's body is clustered).
    let mut seen = vec![j];
    let mut stack = vec![j];
    while let Some(u) = stack.pop() {
        for (&c, &kc) in adj.nodes[u as usize].iter().zip(&adj.links[u as usize]) {
            if kc == k || c == t || seen.contains(&c) || seen.len() >= params.max_candidates {
                continue;
            }
            let pc = centres[c as usize];
            if pc.distance(pt) > limit {
                continue;
            }
            seen.push(c);
            stack.push(c);
            // Never onto a cluster t already links to (the moved link would
            // be a duplicate), nor onto a thinner part than the branch's own
            // end: a limb joins a body at least as thick as itself.
            if adj.nodes[t as usize].contains(&c) || radius[c as usize] < radius[t as usize] {
                continue;
            }
            let s = along(pc);
            if s > best.0 {
                best = (s, c);
            }
        }
    }
    best.1
}

/// The thresholds of [`extend_leaves`].
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct ExtendParams {
    /// Whether to carry leaves on at all (`--no-extend` turns it off).
    pub enabled: bool,
    /// A leaf moves on while its closest surface point lies more than 60°
    /// from straight ahead: while the component of the direction to it
    /// along the branch stays below this (a cosine). Beyond, the surface
    /// ahead is the limb's end cap: the inscribed ball touches it.
    pub ahead_cos: f64,
    /// ... and while the point is no nearer the surface than this share of
    /// the leaf's own radius (dimensionless), so a leaf never walks out
    /// along a narrowing tip.
    pub min_radius_share: f64,
    /// The furthest a leaf moves, in its own radii: the walk is a
    /// correction of where the climbs stopped, not a new branch.
    pub max_travel: f64,
    /// The walk's longest step, in the leaf's own radii: the step given
    /// follows the cluster range, which on a limb thinner than the field's
    /// resolution is most of the limb's radius, and a walk that stops at
    /// the first step past the cap's centre then ends that far short of it.
    pub max_step_radii: f64,
}

impl Default for ExtendParams {
    fn default() -> Self {
        Self { enabled: true, ahead_cos: 0.5, min_radius_share: 0.5, max_travel: 2.0, max_step_radii: 0.1 }
    }
}

/// Carries each leaf cluster on to where its limb's medial axis ends.
///
/// The climbs from a limb's end cap stop where the field stops rising, and
/// on a limb that widens into its body the field keeps rising along the
/// axis, so the leaf cluster sits well inside. The end of a medial axis is
/// where the nearest surface stops being beside the axis and lies ahead of
/// it (the inscribed ball touches the cap). So from each leaf `t`, along
/// its branch's direction over its last `reach` of length, the leaf moves
/// on in steps of `step` (at most `max_step_radii` of its radius) while the closest surface point of the next
/// position lies more than `acos(ahead_cos)` away from straight ahead and
/// the point is no nearer the surface than `min_radius_share` of the
/// leaf's own radius, at most `max_travel` radii in all. `closest` gives a
/// point's closest surface point and distance. A leaf already at its end
/// (every well-shaped tip) does not move; links and connectivity never
/// change.
pub fn extend_leaves(
    centres: &[DVec3],
    g: &ClusterGraph,
    reach: f64,
    step: f64,
    closest: &(dyn Fn(DVec3) -> Option<(DVec3, f64)> + Sync),
    params: &ExtendParams,
) -> Vec<DVec3> {
    let n = centres.len();
    let adj = crate::neighbours(n, &g.links);
    let ahead = |q: DVec3, d: DVec3| closest(q).map(|(s, r)| ((s - q).dot(d) / r.max(1e-300), r));
    let moved: Vec<Option<DVec3>> = (0..n)
        .into_par_iter()
        .map(|t| {
            if adj[t].len() != 1 || step <= 0.0 {
                return None;
            }
            // Walk back along the branch for its direction.
            let back = chain_back(&adj, centres, t as u32, adj[t][0], reach);
            let d = (centres[t] - centres[back as usize]).normalize_or_zero();
            if d == DVec3::ZERO {
                return None;
            }
            let (a0, r0) = ahead(centres[t], d)?;
            if a0 >= params.ahead_cos || !r0.is_finite() || r0 <= 0.0 {
                return None;
            }
            let mut last = centres[t];
            let step = step.min(params.max_step_radii * r0);
            let max_steps = (params.max_travel * r0 / step).ceil().min(10_000.0) as usize;
            for k in 1..=max_steps {
                let q = centres[t] + d * (k as f64 * step);
                match ahead(q, d) {
                    Some((a, r)) if a < params.ahead_cos && r >= params.min_radius_share * r0 => last = q,
                    _ => break,
                }
            }
            (last != centres[t]).then_some(last)
        })
        .collect();
    centres.iter().zip(moved).map(|(&c, m)| m.unwrap_or(c)).collect()
}

/// Links the clusters whose vertices share a mesh edge, then drops the
/// links that leave the solid or dip below `min_value` of the field (the
/// field alone can bridge a narrow gap between two limbs), then the
/// shortcuts across triangles. Returns the links as first made and as kept.
///
/// Exiting links go first: the shortcut rule would otherwise keep an
/// exiting link and drop the good one of the same triangle. Each link is
/// scored by its lowest field value along it, sampled every `step`, and −∞
/// where a sample is outside the solid (`inside`).
pub fn link_clusters(
    field: &dyn Field,
    centres: &[DVec3],
    cluster_of: &[Option<u32>],
    mesh_edges: &[[u32; 2]],
    inside: &rbfskel_mesh::inside::InsideTest,
    step: f64,
    min_value: f64,
) -> (ClusterGraph, ClusterGraph) {
    let raw = cluster_graph(mesh_edges, cluster_of);
    let (pts, ranges) = link_samples(centres, &raw, step);
    let value = field.values(&pts);
    let is_in = inside.flags(&pts);
    let depth: Vec<f64> = ranges
        .iter()
        .map(|r| r.clone().map(|i| if is_in[i] { value[i] } else { f64::NEG_INFINITY }).fold(f64::INFINITY, f64::min))
        .collect();
    let kept = remove_exiting_links(centres.len(), &raw, &depth, min_value);
    let kept = remove_shortcuts(centres, &kept);
    (raw, kept)
}

/// The groups (bodies; `u32::MAX`, none, left out) whose clusters lie in
/// more than one piece of the union-find forest `parent`.
pub(crate) fn split_groups(parent: &mut [u32], group: &[u32]) -> std::collections::BTreeSet<u32> {
    let mut first_root: std::collections::BTreeMap<u32, u32> = Default::default();
    let mut split = std::collections::BTreeSet::new();
    for c in 0..group.len() as u32 {
        let r = rbfskel_mesh::union_find::find(parent, c);
        let g = group[c as usize];
        if g != u32::MAX && *first_root.entry(g).or_insert(r) != r {
            split.insert(g);
        }
    }
    split
}

/// Clusters examined around each cluster by [`join_body_pieces`]: its
/// nearest ones, of any piece.
pub const JOIN_CANDIDATES: usize = 16;

/// Joins the pieces of each body's cluster graph into one, and returns
/// the graph with the links added and how many were. A body is one
/// connected solid, so its skeleton is one connected graph; links from
/// mesh edges leave it in pieces where the climbs between them failed (a
/// part thinner than the field resolves, a crossing of two parts whose
/// vertices near it climbed into the thicker one). Pieces are joined
/// Kruskal style, shortest first, by segments between a cluster and one
/// of its [`JOIN_CANDIDATES`] nearest in another piece of the same body
/// (`group[c]`), each segment sampled every `step` and taken only if it
/// stays inside the solid: a piece with no such neighbour stays apart.
/// Deterministic: candidates are ordered by length, then by their ends.
pub fn join_body_pieces(
    centres: &[DVec3],
    g: &ClusterGraph,
    group: &[u32],
    inside: &rbfskel_mesh::inside::InsideTest,
    step: f64,
) -> (ClusterGraph, usize) {
    let n = centres.len();
    let mut parent: Vec<u32> = (0..n as u32).collect();
    for l in &g.links {
        union(&mut parent, l[0], l[1]);
    }
    let split = split_groups(&mut parent, group);
    if split.is_empty() {
        return (g.clone(), 0);
    }
    let members: Vec<u32> = (0..n as u32).filter(|&c| split.contains(&group[c as usize])).collect();
    let index =
        rbfskel_mesh::spatial::PointIndex::new(&members.iter().map(|&c| centres[c as usize]).collect::<Vec<_>>());
    let roots: Vec<u32> = {
        let mut p = parent.clone();
        (0..n as u32).map(|c| rbfskel_mesh::union_find::find(&mut p, c)).collect()
    };
    let mut candidates: Vec<(f64, u32, u32)> = members
        .par_iter()
        .flat_map_iter(|&a| {
            index
                .nearest_n(centres[a as usize], JOIN_CANDIDATES + 1)
                .into_iter()
                .map(|(k, d2)| (d2, members[k]))
                .filter(|&(_, b)| {
                    a < b && group[a as usize] == group[b as usize] && roots[a as usize] != roots[b as usize]
                })
                .map(|(d2, b)| (d2, a, b))
                .collect::<Vec<_>>()
        })
        .collect();
    candidates.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)).then(x.2.cmp(&y.2)));
    let mut out: Vec<([u32; 2], u32)> = g.links.iter().copied().zip(g.support.iter().copied()).collect();
    let mut added = 0;
    for (_, a, b) in candidates {
        if rbfskel_mesh::union_find::find(&mut parent, a) == rbfskel_mesh::union_find::find(&mut parent, b) {
            continue;
        }
        let one = ClusterGraph { links: vec![[a, b]], support: vec![0] };
        let (pts, _) = link_samples(centres, &one, step);
        if inside.flags(&pts).iter().all(|&f| f) {
            union(&mut parent, a, b);
            out.push(([a, b], 0));
            added += 1;
        }
    }
    out.sort_unstable();
    (ClusterGraph { links: out.iter().map(|x| x.0).collect(), support: out.iter().map(|x| x.1).collect() }, added)
}

/// Moved attachments are drawn straight (see [`build_skeleton`]); one whose
/// segment would leave the solid (a limb entering a curved body) goes back
/// to the link it replaced, where that link is not already present.
/// Returns the links and which are straight.
pub fn keep_straight_links_inside(
    inside: &rbfskel_mesh::inside::InsideTest,
    centres: &[DVec3],
    g: ClusterGraph,
    was: Vec<Option<[u32; 2]>>,
    step: f64,
) -> (ClusterGraph, Vec<bool>) {
    let moved: Vec<usize> = (0..g.links.len()).filter(|&k| was[k].is_some()).collect();
    let mut exits = vec![false; g.links.len()];
    if !moved.is_empty() {
        let sub = ClusterGraph {
            links: moved.iter().map(|&k| g.links[k]).collect(),
            support: moved.iter().map(|&k| g.support[k]).collect(),
        };
        let (pts, ranges) = link_samples(centres, &sub, step);
        let is_in = inside.flags(&pts);
        for (&k, r) in moved.iter().zip(ranges) {
            exits[k] = !is_in[r].iter().all(|&b| b);
        }
    }
    let present: std::collections::HashSet<[u32; 2]> = g.links.iter().copied().collect();
    let mut out: Vec<([u32; 2], u32, bool)> = g
        .links
        .iter()
        .zip(&g.support)
        .zip(&was)
        .enumerate()
        .map(|(k, ((&l, &s), w))| match w {
            Some(orig) if exits[k] && !present.contains(orig) => (*orig, s, false),
            Some(_) => (l, s, true),
            None => (l, s, false),
        })
        .collect();
    out.sort_unstable();
    (
        ClusterGraph { links: out.iter().map(|x| x.0).collect(), support: out.iter().map(|x| x.1).collect() },
        out.iter().map(|x| x.2).collect(),
    )
}

/// [`extend_leaves`] kept inside the solid: a leaf whose new place is
/// outside (past a tip, or out through an opening of an open surface)
/// stays where it was.
pub fn extend_leaves_inside(
    centres: &[DVec3],
    g: &ClusterGraph,
    reach: f64,
    step: f64,
    closest: &(dyn Fn(DVec3) -> Option<(DVec3, f64)> + Sync),
    inside: &rbfskel_mesh::inside::InsideTest,
    params: &ExtendParams,
) -> Vec<DVec3> {
    let ext = extend_leaves(centres, g, reach, step, closest, params);
    let moved: Vec<usize> = (0..centres.len()).filter(|&i| ext[i] != centres[i]).collect();
    let ok = inside.flags(&moved.iter().map(|&i| ext[i]).collect::<Vec<_>>());
    let mut out = centres.to_vec();
    for (&i, ok) in moved.iter().zip(ok) {
        if ok {
            out[i] = ext[i];
        }
    }
    out
}

/// Gives every vertex whose own ascent reached no cluster (it escaped or
/// stalled) the node of the nearest vertex, in mesh edges, that has one, so
/// that the paper's M(q) is defined on the whole surface. Ties go to the
/// lower-numbered source. Returns how many vertices were given a node.
///
/// Vertices on no triangle, and bodies none of whose vertices reached a
/// cluster, have no such neighbour and stay `None`.
pub fn map_every_vertex(mesh_edges: &[[u32; 2]], node: &mut [Option<u32>]) -> usize {
    let n = node.len();
    let mut adj_start = vec![0usize; n + 1];
    for e in mesh_edges {
        adj_start[e[0] as usize + 1] += 1;
        adj_start[e[1] as usize + 1] += 1;
    }
    for i in 0..n {
        adj_start[i + 1] += adj_start[i];
    }
    let mut fill = adj_start.clone();
    let mut adj = vec![0u32; adj_start[n]];
    for e in mesh_edges {
        for (a, b) in [(e[0], e[1]), (e[1], e[0])] {
            adj[fill[a as usize]] = b;
            fill[a as usize] += 1;
        }
    }
    let mut queue: std::collections::VecDeque<u32> = (0..n as u32).filter(|&v| node[v as usize].is_some()).collect();
    let mut given = 0;
    while let Some(v) = queue.pop_front() {
        let value = node[v as usize];
        for &w in &adj[adj_start[v as usize]..adj_start[v as usize + 1]] {
            if node[w as usize].is_none() {
                node[w as usize] = value;
                given += 1;
                queue.push_back(w);
            }
        }
    }
    given
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    #[test]
    fn a_bodys_pieces_are_joined_inside_the_solid_and_only_there() {
        use rbfskel_mesh::TriMesh;
        let bar = TriMesh::cuboid(DVec3::new(1.0, 0.1, 0.1));
        let inside = rbfskel_mesh::inside::InsideTest::new(&bar);
        // Two pieces along the bar, and a cluster above it (outside the
        // solid between): the pieces are joined by their nearest ends.
        let centres: Vec<DVec3> = [-0.8, -0.4, 0.3, 0.8].iter().map(|&x| DVec3::new(x, 0.0, 0.0)).collect();
        let g = ClusterGraph { links: vec![[0, 1], [2, 3]], support: vec![1, 1] };
        let (joined, added) = join_body_pieces(&centres, &g, &[0; 4], &inside, 0.02);
        assert_eq!(added, 1);
        assert_eq!(joined.links, [[0, 1], [1, 2], [2, 3]]);
        // Different bodies are never joined.
        let (_, added) = join_body_pieces(&centres, &g, &[0, 0, 1, 1], &inside, 0.02);
        assert_eq!(added, 0);
        // A piece reached only by segments that leave the solid stays apart
        // (here it is wholly above the bar).
        let mut off = centres.clone();
        off[2] = DVec3::new(0.3, 0.5, 0.0);
        off[3] = DVec3::new(0.8, 0.5, 0.0);
        let (_, added) = join_body_pieces(&off, &g, &[0; 4], &inside, 0.02);
        assert_eq!(added, 0);
    }

    /// A ball of radius 1 at the origin and a limb of radius 0.1 along
    /// x = 0.5, z = 0 from y = 0.5 to y = 2.5: the limb meets the ball off
    /// its centre. Inside flags and the distance to the union's surface (as
    /// the larger of the two parts' depths: exact away from the crease).
    pub(crate) fn ball_and_limb() -> (impl Fn(&[DVec3]) -> Vec<bool> + Sync, impl Fn(DVec3) -> f64 + Sync) {
        let depth = |p: DVec3| {
            let ball = 1.0 - p.length();
            let limb = if (0.5..=2.5).contains(&p.y) { 0.1 - DVec3::new(p.x - 0.5, 0.0, p.z).length() } else { -1.0 };
            ball.max(limb)
        };
        (move |pts: &[DVec3]| pts.iter().map(|&p| depth(p) > 0.0).collect(), move |p: DVec3| depth(p).abs())
    }

    #[test]
    fn a_link_grazing_the_crease_of_a_limb_is_drawn_along_the_limbs_axis() {
        let (inside, distance) = ball_and_limb();
        // The body's centre, then the limb's clusters up its axis.
        let mut centres = vec![DVec3::ZERO];
        centres.extend([1.1, 1.4, 1.7, 2.0].map(|y| DVec3::new(0.5, y, 0.0)));
        let g = ClusterGraph { links: vec![[0, 1], [1, 2], [2, 3], [3, 4]], support: vec![1; 4] };
        let line = |a: DVec3, b: DVec3| -> Vec<DVec3> { (1..10).map(|i| a.lerp(b, i as f64 / 10.0)).collect() };
        // Snakes on the chords: the first grazes the crease.
        let snakes: Vec<Vec<DVec3>> =
            g.links.iter().map(|l| line(centres[l[0] as usize], centres[l[1] as usize])).collect();
        assert!(snakes[0].iter().any(|&p| distance(p) < 0.05 || !inside(&[p])[0]));
        let bent = bend_grazing_links(&centres, &g, &snakes, 0.05, &inside, &distance);
        assert!(bent[1..].iter().all(Option::is_none), "the limb's own links stay");
        let pts = bent[0].as_ref().expect("the grazing link is bent");
        // From the centre to the limb: every point inside and deep, the
        // last stretch on the limb's axis, in order.
        assert!(pts.iter().all(|&p| inside(&[p])[0] && distance(p) >= 0.05), "{pts:?}");
        let on_axis: Vec<&DVec3> = pts.iter().filter(|p| (p.x - 0.5).abs() < 1e-9).collect();
        assert!(on_axis.len() >= 2 && on_axis.iter().all(|p| p.y < 1.1 && p.y > 0.5), "{pts:?}");
        assert!(pts.windows(2).all(|w| w[1].y >= w[0].y - 1e-9), "ordered from the centre: {pts:?}");
        // A link whose snake stays deep is left alone.
        let far = vec![DVec3::new(0.5, 1.4, 0.0), DVec3::new(0.5, 2.0, 0.0)];
        let g1 = ClusterGraph { links: vec![[0, 1]], support: vec![1] };
        assert!(bend_grazing_links(&far, &g1, &[line(far[0], far[1])], 0.05, &inside, &distance)[0].is_none());
    }

    #[test]
    fn a_skeleton_edge_leaving_across_a_limbs_crease_is_drawn_along_the_limb() {
        let (inside, distance) = ball_and_limb();
        let mut nodes = vec![DVec3::ZERO];
        nodes.extend([1.3, 1.6, 1.9].map(|y| DVec3::new(0.5, y, 0.0)));
        let mut edges = vec![[0, 1], [1, 2], [2, 3]];
        let samples = |nodes: &[DVec3], edges: &[[u32; 2]]| -> Vec<DVec3> {
            edges
                .iter()
                .flat_map(|&[a, b]| {
                    let (p, q) = (nodes[a as usize], nodes[b as usize]);
                    (1..50).map(move |i| p.lerp(q, i as f64 / 50.0))
                })
                .collect()
        };
        assert!(!inside(&samples(&nodes, &edges)).iter().all(|&f| f), "the chord leaves the solid");
        assert_eq!(bend_exiting_edges(&mut nodes, &mut edges, 0.05, &inside, &distance), 1);
        assert!(inside(&samples(&nodes, &edges)).iter().all(|&f| f), "{nodes:?}");
        assert!(nodes[4..].iter().any(|p| (p.x - 0.5).abs() < 1e-9 && p.y < 1.3), "no point on the limb's axis");
        // Still one chain from the centre to the limb's end.
        assert_eq!(edges.len(), nodes.len() - 1);
        assert_eq!(bend_exiting_edges(&mut nodes, &mut edges, 0.05, &inside, &distance), 0);
    }

    #[test]
    fn every_vertex_of_a_body_gets_its_nearest_node_along_edges() {
        // A path 0-1-2-3-4 with nodes at 0 and 4, and an isolated vertex 5.
        let edges = [[0, 1], [1, 2], [2, 3], [3, 4]];
        let mut node = vec![Some(7), None, None, None, Some(9), None];
        assert_eq!(map_every_vertex(&edges, &mut node), 3);
        // 2 is as near both: the lower-numbered source wins.
        assert_eq!(node, [Some(7), Some(7), Some(7), Some(9), Some(9), None]);
    }

    #[test]
    fn a_strip_of_triangles_becomes_a_path() {
        // Clusters along a line with links to the next and the one after.
        let centres: Vec<DVec3> = (0..10).map(|i| DVec3::new(i as f64, 0.01 * (i % 2) as f64, 0.0)).collect();
        let mut links = Vec::new();
        for i in 0..10u32 {
            if i + 1 < 10 {
                links.push([i, i + 1]);
            }
            if i + 2 < 10 {
                links.push([i, i + 2]);
            }
        }
        let g = ClusterGraph { support: vec![1; links.len()], links };
        let p = remove_shortcuts(&centres, &g);
        assert_eq!(p.links, (0..9u32).map(|i| [i, i + 1]).collect::<Vec<_>>());
    }

    #[test]
    fn a_long_loop_is_kept() {
        let n = 24;
        let centres: Vec<DVec3> = (0..n)
            .map(|i| {
                DVec3::new(
                    (i as f64 / n as f64 * std::f64::consts::TAU).cos(),
                    (i as f64 / n as f64 * std::f64::consts::TAU).sin(),
                    0.0,
                )
            })
            .collect();
        let mut links: Vec<[u32; 2]> =
            (0..n as u32).map(|i| [i.min((i + 1) % n as u32), i.max((i + 1) % n as u32)]).collect();
        links.sort_unstable();
        let g = ClusterGraph { support: vec![1; links.len()], links: links.clone() };
        assert_eq!(remove_shortcuts(&centres, &g).links, links);
    }

    /// A body chain along x (nodes every 0.1), a leg of five clusters coming
    /// up at x = 0.4 from y = `bottom`, whose top is linked to body node
    /// `joined`.
    fn body_and_leg(bottom: f64, joined: u32) -> (Vec<DVec3>, ClusterGraph) {
        let mut centres: Vec<DVec3> = (0..=8).map(|i| DVec3::new(0.1 * i as f64, 0.0, 0.0)).collect();
        let mut links: Vec<[u32; 2]> = (0..8).map(|i| [i, i + 1]).collect();
        let leg0 = centres.len() as u32;
        for k in 0..5 {
            centres.push(DVec3::new(0.4, bottom + 0.1 * k as f64, 0.0));
        }
        for k in 0..4 {
            links.push([leg0 + k, leg0 + k + 1]);
        }
        links.push([joined, leg0 + 4]);
        links.sort_unstable();
        (centres, ClusterGraph { support: vec![1; links.len()], links })
    }

    /// [`straighten_attachments`] over 0.25 at least, a cosine gain of 0.1.
    fn straighten(centres: &[DVec3], radius: &[f64], g: &ClusterGraph) -> (ClusterGraph, Vec<Option<[u32; 2]>>) {
        straighten_attachments(centres, radius, g, 0.25, &StraightenParams { min_gain: 0.1, ..Default::default() })
    }

    /// The leg's top (0.4, -0.2) linked diagonally to the body's node at x = 0.6.
    fn body_and_diagonal_leg() -> (Vec<DVec3>, ClusterGraph) {
        body_and_leg(-0.6, 6)
    }

    #[test]
    fn a_leg_joining_the_body_diagonally_is_moved_in_line() {
        let (centres, g) = body_and_diagonal_leg();
        let top = centres.len() as u32 - 1;
        let (s, moved) = straighten(&centres, &vec![0.1; centres.len()], &g);
        assert_eq!(s.links.len(), g.links.len());
        assert!(s.links.contains(&[4, top]), "{:?}", s.links);
        assert!(!s.links.contains(&[6, top]));
        // Only the moved link is drawn straight.
        let k = s.links.iter().position(|&l| l == [4, top]).unwrap();
        assert_eq!(moved.iter().filter(|m| m.is_some()).count(), 1);
        assert_eq!(moved[k], Some([6, top]));
    }

    #[test]
    fn a_branch_is_never_moved_onto_a_thinner_part() {
        // The diagonal leg of the test above, but the body clusters in line
        // with it are thinner than the leg's end: a limb joins a body at
        // least as thick as itself, so the link stays where it is.
        let (centres, g) = body_and_diagonal_leg();
        let top = centres.len() as u32 - 1;
        let mut radius = vec![0.1; centres.len()];
        for r in &mut radius[..6] {
            *r = 0.05;
        }
        let (s, moved) = straighten(&centres, &radius, &g);
        assert!(s.links.contains(&[6, top]), "{:?}", s.links);
        assert!(moved.iter().all(|m| m.is_none()));
    }

    #[test]
    fn a_leg_joining_nearly_in_line_is_moved_onto_its_axis() {
        // The leg's top at (0.4, -0.3) is linked to the body's node at x =
        // 0.5, 18° off its axis (cosine 0.949): no cosine gain of 0.1 is
        // possible, but the node at x = 0.4 lies on the axis continued.
        let (centres, g) = body_and_leg(-0.7, 5);
        let top = centres.len() as u32 - 1;
        let (s, _) = straighten(&centres, &vec![0.1; centres.len()], &g);
        assert!(s.links.contains(&[4, top]), "{:?}", s.links);
        assert!(!s.links.contains(&[5, top]));
    }

    #[test]
    fn a_leg_joining_in_line_stays() {
        let (centres, mut g) = body_and_diagonal_leg();
        let top = centres.len() as u32 - 1;
        let k = g.links.iter().position(|&l| l == [6, top]).unwrap();
        g.links[k] = [4, top];
        g.links.sort_unstable();
        let (s, moved) = straighten(&centres, &vec![0.1; centres.len()], &g);
        assert_eq!(s.links, g.links);
        assert!(moved.iter().all(|m| m.is_none()));
    }

    /// The closest surface point of a capsule of radius 0.2 around
    /// (0,0,0)–(1,0,0), for points inside it.
    fn capsule_closest(p: DVec3) -> Option<(DVec3, f64)> {
        let q = DVec3::new(p.x.clamp(0.0, 1.0), 0.0, 0.0);
        let dir = (p - q).try_normalize().unwrap_or(DVec3::Y);
        let s = q + dir * 0.2;
        Some((s, s.distance(p)))
    }

    /// A path along [`capsule_closest`]'s axis from x = 0.3 to its end at
    /// x = 1: 0.3 short of one cap's centre, at the other's.
    fn short_of_one_end() -> (Vec<DVec3>, ClusterGraph) {
        let centres: Vec<DVec3> = (0..=7).map(|i| DVec3::new(0.3 + 0.1 * i as f64, 0.0, 0.0)).collect();
        let links: Vec<[u32; 2]> = (0..7).map(|i| [i, i + 1]).collect();
        (centres, ClusterGraph { support: vec![1; links.len()], links })
    }

    #[test]
    fn leaves_short_of_a_limbs_end_go_on_to_it_and_leaves_at_it_stay() {
        let (centres, g) = short_of_one_end();
        let out = extend_leaves(&centres, &g, 0.3, 0.01, &capsule_closest, &ExtendParams::default());
        assert!(out[0].x < 0.02 && out[0].x > -0.01, "{}", out[0]);
        assert!(out[0].y.abs() < 1e-12 && out[0].z.abs() < 1e-12);
        assert_eq!(out[7], centres[7], "a leaf at the axis's end stays");
        assert_eq!(&out[1..7], &centres[1..7], "only leaves move");
    }

    #[test]
    fn a_leaf_of_a_limb_thinner_than_its_step_still_reaches_the_caps_centre() {
        // Capsule radius 0.2; the leaf starts 0.3 short of the cap's centre
        // and the step given (0.25) is most of the radius: a walk in such
        // steps stops 0.3 short (its first step lands past the centre).
        let (centres, g) = short_of_one_end();
        let out = extend_leaves(&centres, &g, 0.3, 0.25, &capsule_closest, &ExtendParams::default());
        assert!(out[0].x.abs() < 0.1 * 0.2, "{}: more than a tenth of the radius from the cap's centre", out[0]);
    }

    #[test]
    fn many_mesh_edges_between_two_clusters_make_one_link() {
        let edges: Vec<[u32; 2]> = (0..100).map(|i| [2 * i, 2 * i + 1]).collect();
        let of: Vec<Option<u32>> = (0..200).map(|v| Some((v % 2) as u32)).collect();
        let g = cluster_graph(&edges, &of);
        assert_eq!(g.links, vec![[0, 1]]);
        assert_eq!(g.support, vec![100]);
    }
}
