//! Connecting the clusters (paper §4.3): two clusters are linked when the
//! source vertices of their members share a mesh edge.

use crate::snake::{self, SnakeParams};
use crate::Skeleton;
use glam::DVec3;
use rayon::prelude::*;
use rbfskel_field::Field;
use rbfskel_mesh::union_find::find;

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
pub fn build_skeleton(
    field: &dyn Field,
    centres: &[DVec3],
    g: &ClusterGraph,
    straight: &[bool],
    params: &SnakeParams,
) -> (Skeleton, Vec<bool>) {
    let snakes: Vec<Vec<DVec3>> = g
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
            let (a, b) = (find(&mut parent, l[0]), find(&mut parent, l[1]));
            if a != b {
                parent[a.max(b) as usize] = a.min(b);
            }
        }
    }
    let mut exiting: Vec<usize> = (0..g.links.len()).filter(|&k| !keep[k]).collect();
    exiting.sort_by(|&a, &b| low[b].total_cmp(&low[a]).then(a.cmp(&b)));
    for k in exiting {
        let l = g.links[k];
        let (a, b) = (find(&mut parent, l[0]), find(&mut parent, l[1]));
        if a != b {
            parent[a.max(b) as usize] = a.min(b);
            keep[k] = true;
        }
    }
    g.retain(&keep)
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
/// `j` on its other branches within 1.5 × |j − t| of `t` are candidates (a
/// thumb entering a palm obliquely meets the palm's axis several clusters
/// below the junction its climbs made), and the link moves to the one most
/// in line with `d` when that is more in line than `j` by a clear margin:
/// a cosine gain of `min_gain`, or the off-axis part 1 − cos at least
/// halved, whichever is easier. The second is easier for a junction within
/// about 26° of straight ahead, and within about 18° it is the only one
/// possible (a gain of 0.05 on a cosine above 0.95 cannot be had). The
/// hand's thumb at 400k vertices needed the second: its junction lay at
/// cosine 0.960 and the palm-axis cluster on the thumb's axis continued at
/// 0.984. A candidate thinner than `t` is never taken: a limb joins a body
/// at least as thick as itself. Links are judged in order on the
/// graph as it stands, so the result is deterministic; the number of links
/// and the connectivity do not change (a candidate is reached from `j`
/// without the moved link), so neither do components or loops. Also
/// returns, for each returned link, the link it replaced if it was moved.
pub fn straighten_attachments(
    centres: &[DVec3],
    radius: &[f64],
    g: &ClusterGraph,
    reach_floor: f64,
    min_gain: f64,
) -> (ClusterGraph, Vec<Option<[u32; 2]>>) {
    let reach: Vec<f64> = radius.iter().map(|r| r.max(reach_floor)).collect();
    // Bounds the search around one junction: far more clusters than lie
    // within 1.5 × |j − t| of a limb's end on any mesh seen.
    const MAX_CANDIDATES: usize = 256;
    let n = centres.len();
    let mut links = g.links.clone();
    let mut moved: Vec<Option<[u32; 2]>> = vec![None; links.len()];
    // Kept up to date as links move, so the pass is linear in the links.
    let mut adj: Vec<Vec<(u32, usize)>> = vec![Vec::new(); n];
    for (k, l) in links.iter().enumerate() {
        adj[l[0] as usize].push((l[1], k));
        adj[l[1] as usize].push((l[0], k));
    }
    // By index: the loop rewrites links[k] while adj borrows nothing of it.
    #[allow(clippy::needless_range_loop)]
    for k in 0..links.len() {
        for (t, j) in [(links[k][0], links[k][1]), (links[k][1], links[k][0])] {
            if adj[j as usize].len() < 3 || adj[t as usize].len() != 2 {
                continue;
            }
            // Walk back along t's branch for its direction.
            let (mut prev, mut cur) = (t, adj[t as usize].iter().find(|&&(_, kk)| kk != k).expect("degree 2").0);
            let mut walked = centres[t as usize].distance(centres[cur as usize]);
            while walked < reach[j as usize] && adj[cur as usize].len() == 2 && cur != t {
                let next = adj[cur as usize].iter().find(|&&(v, _)| v != prev).expect("degree 2").0;
                walked += centres[cur as usize].distance(centres[next as usize]);
                (prev, cur) = (cur, next);
            }
            let (pt, pj) = (centres[t as usize], centres[j as usize]);
            let d = (pt - centres[cur as usize]).normalize_or_zero();
            let along = |c: DVec3| (c - pt).normalize_or_zero().dot(d);
            let limit = 1.5 * pt.distance(pj);
            // A clear margin: a cosine gain of `min_gain`, or an off-axis part
            // 1 − cos at least halved, whichever is easier (see above).
            let cj = along(pj);
            let mut best = ((cj + min_gain).min(1.0 - 0.5 * (1.0 - cj)), j);
            // Candidates: the clusters reached from j, without the moved
            // link, within `limit` of t (a bounded search: the clusters near
            // a junction, however finely the limb's body is clustered).
            let mut seen = vec![j];
            let mut stack = vec![j];
            while let Some(u) = stack.pop() {
                for &(c, kc) in &adj[u as usize] {
                    if kc == k || c == t || seen.contains(&c) || seen.len() >= MAX_CANDIDATES {
                        continue;
                    }
                    let pc = centres[c as usize];
                    if pc.distance(pt) > limit {
                        continue;
                    }
                    seen.push(c);
                    stack.push(c);
                    // Never onto a cluster t already links to: the moved
                    // link would be a duplicate.
                    if adj[t as usize].iter().any(|&(v, _)| v == c) {
                        continue;
                    }
                    // Never onto a thinner part than the branch's own end: a
                    // limb joins a body at least as thick as itself. Without
                    // this the armadillo's torso, at 26k and 416k vertices,
                    // was drawn on past the head's junction to an ear's.
                    if radius[c as usize] < radius[t as usize] {
                        continue;
                    }
                    let s = along(pc);
                    if s > best.0 {
                        best = (s, c);
                    }
                }
            }
            if best.1 != j {
                let c = best.1;
                moved[k] = Some(links[k]);
                links[k] = [t.min(c), t.max(c)];
                adj[j as usize].retain(|&(_, kk)| kk != k);
                adj[c as usize].push((t, k));
                for e in adj[t as usize].iter_mut().filter(|e| e.1 == k) {
                    e.0 = c;
                }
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

/// Carries each leaf cluster on to where its limb's medial axis ends.
///
/// The climbs from a limb's end cap stop where the field stops rising, and
/// on a limb that widens into its body (a forearm into a palm) the field
/// keeps rising along the axis, so the leaf cluster sits well inside: the
/// forearm's leaf ended 1.3 radii short of its axis's end. The end of a
/// medial axis is where the nearest surface stops being beside the axis and
/// lies ahead of it (the inscribed ball touches the cap). So from each leaf
/// `t`, along its branch's direction over its last `reach` of length, the
/// leaf moves on in steps of `step` while the closest surface point of the
/// next position lies more than 60° away from straight ahead (its direction
/// from the point has a component below one half along the branch) and the
/// point is no nearer the surface than half the leaf's own radius, at most
/// twice that radius in all. `closest` gives a point's closest surface
/// point and distance. A leaf already at its end (every well-shaped tip) does not
/// move; links and connectivity never change.
pub fn extend_leaves(
    centres: &[DVec3],
    g: &ClusterGraph,
    reach: f64,
    step: f64,
    closest: &(dyn Fn(DVec3) -> Option<(DVec3, f64)> + Sync),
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
            let (mut prev, mut cur) = (t as u32, adj[t][0]);
            let mut walked = centres[t].distance(centres[cur as usize]);
            while walked < reach && adj[cur as usize].len() == 2 {
                let next = if adj[cur as usize][0] == prev { adj[cur as usize][1] } else { adj[cur as usize][0] };
                if next as usize == t {
                    break;
                }
                walked += centres[cur as usize].distance(centres[next as usize]);
                (prev, cur) = (cur, next);
            }
            let d = (centres[t] - centres[cur as usize]).normalize_or_zero();
            if d == DVec3::ZERO {
                return None;
            }
            let (a0, r0) = ahead(centres[t], d)?;
            if a0 >= 0.5 || !r0.is_finite() || r0 <= 0.0 {
                return None;
            }
            let mut last = centres[t];
            let max_steps = (2.0 * r0 / step).ceil().min(10_000.0) as usize;
            for k in 1..=max_steps {
                let q = centres[t] + d * (k as f64 * step);
                match ahead(q, d) {
                    Some((a, r)) if a < 0.5 && r >= 0.5 * r0 => last = q,
                    _ => break,
                }
            }
            (last != centres[t]).then_some(last)
        })
        .collect();
    centres.iter().zip(moved).map(|(&c, m)| m.unwrap_or(c)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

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

    /// The leg's top (0.4, -0.2) linked diagonally to the body's node at x = 0.6.
    fn body_and_diagonal_leg() -> (Vec<DVec3>, ClusterGraph) {
        body_and_leg(-0.6, 6)
    }

    #[test]
    fn a_leg_joining_the_body_diagonally_is_moved_in_line() {
        let (centres, g) = body_and_diagonal_leg();
        let top = centres.len() as u32 - 1;
        let (s, moved) = straighten_attachments(&centres, &vec![0.1; centres.len()], &g, 0.25, 0.1);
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
        let (s, moved) = straighten_attachments(&centres, &radius, &g, 0.25, 0.1);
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
        let (s, _) = straighten_attachments(&centres, &vec![0.1; centres.len()], &g, 0.25, 0.1);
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
        let (s, moved) = straighten_attachments(&centres, &vec![0.1; centres.len()], &g, 0.25, 0.1);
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

    #[test]
    fn leaves_short_of_a_limbs_end_go_on_to_it_and_leaves_at_it_stay() {
        // A path along the axis ending 0.3 short of one end and at the other.
        let centres: Vec<DVec3> = (0..=7).map(|i| DVec3::new(0.3 + 0.1 * i as f64, 0.0, 0.0)).collect();
        let links: Vec<[u32; 2]> = (0..7).map(|i| [i, i + 1]).collect();
        let g = ClusterGraph { support: vec![1; links.len()], links };
        let out = extend_leaves(&centres, &g, 0.3, 0.01, &capsule_closest);
        assert!(out[0].x < 0.02 && out[0].x > -0.01, "{}", out[0]);
        assert!(out[0].y.abs() < 1e-12 && out[0].z.abs() < 1e-12);
        assert_eq!(out[7], centres[7], "a leaf at the axis's end stays");
        assert_eq!(&out[1..7], &centres[1..7], "only leaves move");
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
