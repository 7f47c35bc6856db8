//! Joining a body's pieces along its surface, through the parts the field
//! left without a maximum.
//!
//! A body is one solid, so its skeleton is one graph; but where a part is
//! thinner than the field resolves (a dendrite's tip, a vessel's finest
//! branches), its vertices' ascents fail over a stretch, no cluster lies
//! there and no mesh edge links the clusters on either side.
//! [`crate::connect::join_body_pieces`] joins such pieces by straight
//! segments inside the solid; along a curved or forked part none stays
//! inside, and the piece stayed apart (a neuron of one body gave three
//! components). Here the gap is crossed where the surface crosses it: a
//! short path over mesh edges from the piece to another piece of the same
//! body, each vertex on it lifted to the centre of its inscribed ball (the
//! medial point the failed ascent was climbing to), the lifted chain
//! thinned as far as it stays inside, and taken only if it does. Nothing
//! else moves: a body whose graph is one piece is left as it is.

use crate::cluster::Clusters;
use crate::connect::ClusterGraph;
use crate::graph::paths::{dijkstra, union, Adjacency, Search};
use glam::DVec3;
use rbfskel_mesh::union_find::find;

/// The mesh a body's pieces are bridged over.
pub struct Surface<'a> {
    /// Vertex positions.
    pub positions: &'a [DVec3],
    /// Vertex pairs a path may step along: the mesh's edges and the seams
    /// where one part enters another.
    pub edges: &'a [[u32; 2]],
    /// The body of each vertex (`u32::MAX`: none, never stepped on).
    pub vertex_body: &'a [u32],
}

/// Vertices of other pieces, each of a different cluster, a piece's search
/// along the surface collects before its bridges are tried, nearest first.
pub const BRIDGE_TARGETS: usize = 8;

/// Bridges the pieces of each body's cluster graph `g` over `surface`
/// (see the module doc). `clusters.of_point` maps the surface's vertices
/// to clusters; `lift(v)` is vertex `v`'s medial point, `None` where that
/// is not inside; `inside(points)` flags the points in the solid, and a
/// bridge's segments are sampled every `step`; `spacing` is the distance
/// between the clusters a bridge adds (the cluster range). A bridge's
/// vertices join its new clusters, each the one at or before it along the
/// path. Pieces are taken smallest first cluster index first, each bridged
/// to the nearest other piece along the surface whose chain stays inside
/// (of the [`BRIDGE_TARGETS`] nearest); deterministic. Returns
/// the graph with the bridges' links and the number of bridges.
pub fn bridge_body_pieces(
    clusters: &mut Clusters,
    g: &ClusterGraph,
    surface: &Surface,
    lift: &(dyn Fn(u32) -> Option<DVec3> + Sync),
    inside: &dyn Fn(&[DVec3]) -> Vec<bool>,
    step: f64,
    spacing: f64,
) -> (ClusterGraph, usize) {
    let n_clusters = clusters.centres.len();
    let mut body_of = clusters.groups(surface.vertex_body);
    let mut parent: Vec<u32> = (0..n_clusters as u32).collect();
    for l in &g.links {
        union(&mut parent, l[0], l[1]);
    }
    let mut out = g.clone();
    let mut tried = vec![false; n_clusters];
    if next_piece(&mut parent, &body_of, &tried).is_none() {
        return (out, 0);
    }
    let n = surface.positions.len();
    let root = n as u32;
    let n_edges = surface.edges.len() as u32;
    let mut adj = Adjacency::new(n + 1, surface.edges, None);
    let mut bridges = 0;
    // The first piece (by its lowest cluster) of a body still split that
    // has not been tried.
    while let Some(piece) = next_piece(&mut parent, &body_of, &tried) {
        tried[piece as usize] = true;
        let body = body_of[piece as usize];
        // Each vertex's piece (its cluster's root), for the search.
        let piece_of: Vec<u32> =
            clusters.of_point.iter().map(|c| c.map_or(u32::MAX, |c| find(&mut parent, c))).collect();
        let sources: Vec<u32> = (0..n as u32).filter(|&v| piece_of[v as usize] == piece).collect();
        adj.links[n] = (0..sources.len() as u32).map(|k| n_edges + k).collect();
        adj.nodes[n] = sources;
        let search = Search { adj: &adj, limit: f64::INFINITY, prefer_lower_link: true };
        let other = |v: u32| {
            let r = piece_of[v as usize];
            r != u32::MAX && r != piece && body_of[r as usize] == body
        };
        // The nearest vertices of other pieces, one per cluster: the
        // nearest one's path can cut a fork's crotch outside where a
        // farther one's runs along the tube.
        let mut targets: Vec<u32> = Vec::new();
        let mut seen = std::collections::BTreeSet::new();
        let reached = dijkstra(
            &search,
            root,
            |k, from, to| {
                if k >= n_edges {
                    return Some(0.0);
                }
                // Paths end at another piece, never pass through one.
                (surface.vertex_body[to as usize] == body && !other(from))
                    .then(|| surface.positions[from as usize].distance(surface.positions[to as usize]))
            },
            |s| {
                if s.node != root && other(s.node) && seen.insert(clusters.of_point[s.node as usize]) {
                    targets.push(s.node);
                }
                targets.len() < BRIDGE_TARGETS
            },
        );
        let found = targets.iter().find_map(|&target| {
            // The path, target back to its source, then turned round.
            let mut path = vec![target];
            let mut v = target;
            while let Some((_, Some(k))) = reached.get(&v).copied() {
                if k >= n_edges {
                    break;
                }
                let [a, b] = surface.edges[k as usize];
                v = if a == v { b } else { a };
                path.push(v);
            }
            path.reverse();
            let (from, to) = (clusters.of_point[path[0] as usize]?, clusters.of_point[target as usize]?);
            let inner = path[1..path.len() - 1].to_vec();
            let ends = (clusters.centres[from as usize], clusters.centres[to as usize]);
            let (points, member) = thinned_chain(&inner, lift, inside, ends, step, spacing)?;
            Some((from, to, inner, points, member))
        });
        let Some((from, to, inner, points, member)) = found else { continue };
        let first_new = clusters.centres.len() as u32;
        for (k, &p) in points.iter().enumerate() {
            clusters.centres.push(p);
            clusters.peak_value.push(f64::NEG_INFINITY);
            clusters.size.push(member.iter().filter(|&&m| m == k).count() as u32);
            parent.push(first_new + k as u32);
            body_of.push(body);
        }
        for (&v, &m) in inner.iter().zip(&member) {
            if m != usize::MAX {
                clusters.of_point[v as usize] = Some(first_new + m as u32);
            }
        }
        let ids: Vec<u32> =
            std::iter::once(from).chain((0..points.len() as u32).map(|k| first_new + k)).chain([to]).collect();
        for w in ids.windows(2) {
            out.links.push([w[0].min(w[1]), w[0].max(w[1])]);
            out.support.push(0);
            union(&mut parent, w[0], w[1]);
        }
        tried.resize(parent.len(), true);
        // The joined piece looks again: its other side may reach a piece
        // its first search did not.
        let joined = find(&mut parent, from);
        tried[joined as usize] = false;
        bridges += 1;
    }
    let mut both: Vec<([u32; 2], u32)> = out.links.into_iter().zip(out.support).collect();
    both.sort_unstable();
    both.dedup_by_key(|x| x.0);
    (ClusterGraph { links: both.iter().map(|x| x.0).collect(), support: both.iter().map(|x| x.1).collect() }, bridges)
}

/// Joins the pieces of each body's cluster graph `g` where a piece's end,
/// carried on along its own axis, passes a cluster of another piece: a
/// thin limb meeting a thick part off its centre (a stick figure's leg on
/// its body, a neck entering a head from the side), whose climbs failed
/// near the crease, is left apart by [`crate::connect::join_body_pieces`]
/// (the straight segment from the limb's end to the body's nearest
/// cluster cuts out of the solid across the crease) and by
/// [`bridge_body_pieces`] (a limb of slivers has no vertices along it to
/// lift). The limb's axis runs on into the thick part: the join goes from
/// the end along it to the point nearest the other cluster, then across.
/// `positions` and `vertex_body` are the surface's vertices and their
/// bodies; the turning point becomes a cluster whose member is the
/// unclustered vertex of its body nearest to it (else the nearest vertex
/// of a cluster with others), so it has a body. Candidates are each end's
/// [`crate::connect::JOIN_CANDIDATES`] nearest clusters of other pieces of
/// its body (looked for past its own piece's), taken Kruskal style by the join's length, then by their
/// ends, both segments sampled every `step` and taken only inside:
/// deterministic. Returns the graph with the joins' links and their number.
pub fn bridge_along_ends(
    clusters: &mut Clusters,
    g: &ClusterGraph,
    positions: &[DVec3],
    vertex_body: &[u32],
    inside: &dyn Fn(&[DVec3]) -> Vec<bool>,
    step: f64,
) -> (ClusterGraph, usize) {
    let n = clusters.centres.len();
    let group = clusters.groups(vertex_body);
    let mut parent: Vec<u32> = (0..n as u32).collect();
    for l in &g.links {
        union(&mut parent, l[0], l[1]);
    }
    let mut out = g.clone();
    let split = crate::connect::split_groups(&mut parent, &group);
    if split.is_empty() {
        return (out, 0);
    }
    let mut nbrs: Vec<Vec<u32>> = vec![Vec::new(); n];
    for &[a, b] in &g.links {
        nbrs[a as usize].push(b);
        nbrs[b as usize].push(a);
    }
    let members: Vec<u32> = (0..n as u32).filter(|&c| split.contains(&group[c as usize])).collect();
    let index = rbfskel_mesh::spatial::PointIndex::new(
        &members.iter().map(|&c| clusters.centres[c as usize]).collect::<Vec<_>>(),
    );
    let roots: Vec<u32> = (0..n as u32).map(|c| find(&mut parent, c)).collect();
    // Each piece's size: an end's nearest clusters are mostly its own
    // piece's, so it looks that many further.
    let mut piece_size = vec![0usize; n];
    for &r in &roots {
        piece_size[r as usize] += 1;
    }
    let centres = &clusters.centres;
    let clear = |a: DVec3, b: DVec3| {
        let k = (a.distance(b) / step).ceil().max(1.0) as usize;
        let pts: Vec<DVec3> = (1..=k).map(|i| a.lerp(b, i as f64 / k as f64)).collect();
        inside(&pts).iter().all(|&f| f)
    };
    let mut candidates: Vec<(f64, u32, u32, DVec3)> = members
        .iter()
        .filter(|&&a| nbrs[a as usize].len() == 1)
        .flat_map(|&a| {
            let pa = centres[a as usize];
            let d = crate::connect::end_axis(&nbrs, centres, a, u32::MAX);
            index
                .nearest_n(pa, crate::connect::JOIN_CANDIDATES + piece_size[roots[a as usize] as usize])
                .into_iter()
                .map(|(k, _)| members[k])
                .filter(|&b| group[a as usize] == group[b as usize] && roots[a as usize] != roots[b as usize])
                .take(crate::connect::JOIN_CANDIDATES)
                .filter_map(move |b| d.map(|d| (a, b, d)))
                .collect::<Vec<_>>()
        })
        .filter_map(|(a, b, d)| {
            // The join runs along the axis only as far as it must: to the
            // first of END_AXIS_STEPS points from which the way across to
            // `b` stays inside, at most to the point nearest `b`.
            let (pa, pb) = (centres[a as usize], centres[b as usize]);
            let reach = (pb - pa).dot(d);
            if reach <= 0.0 {
                return None;
            }
            let dt = (reach / crate::connect::END_AXIS_STEPS as f64).max(step);
            let mut t = dt.min(reach);
            while t <= reach + 1e-12 {
                let m = pa + t * d;
                if clear(pa, m) && clear(m, pb) {
                    return Some((t + m.distance(pb), a, b, m));
                }
                if !clear(pa, m) {
                    return None;
                }
                t += dt;
            }
            None
        })
        .collect();
    if candidates.is_empty() {
        return (out, 0);
    }
    candidates.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)).then(x.2.cmp(&y.2)));
    // Each turning point's member: a vertex of its body, unclustered first.
    let index_of = |ids: &[u32]| {
        rbfskel_mesh::spatial::PointIndex::new(&ids.iter().map(|&v| positions[v as usize]).collect::<Vec<_>>())
    };
    let free: Vec<u32> = (0..positions.len() as u32).filter(|&v| clusters.of_point[v as usize].is_none()).collect();
    let free_index = index_of(&free);
    // The clustered vertices, indexed only if a turn finds no free one (a
    // scan's millions).
    let mut taken: Option<(Vec<u32>, rbfskel_mesh::spatial::PointIndex)> = None;
    let mut added = 0;
    for (_, a, b, m) in candidates {
        if find(&mut parent, a) == find(&mut parent, b) {
            continue;
        }
        let body = group[a as usize];
        let nearest_of = |index: &rbfskel_mesh::spatial::PointIndex, ids: &[u32]| {
            index.nearest_n(m, 64).into_iter().map(|(k, _)| ids[k]).find(|&v| {
                vertex_body[v as usize] == body
                    && clusters.of_point[v as usize].is_none_or(|c| clusters.size[c as usize] > 1)
            })
        };
        let v = nearest_of(&free_index, &free).or_else(|| {
            let (ids, index) = taken.get_or_insert_with(|| {
                let ids: Vec<u32> =
                    (0..positions.len() as u32).filter(|&v| clusters.of_point[v as usize].is_some()).collect();
                let index = index_of(&ids);
                (ids, index)
            });
            nearest_of(index, ids)
        });
        let Some(v) = v else { continue };
        if let Some(c) = clusters.of_point[v as usize] {
            clusters.size[c as usize] -= 1;
        }
        let id = clusters.centres.len() as u32;
        clusters.centres.push(m);
        clusters.peak_value.push(f64::NEG_INFINITY);
        clusters.size.push(1);
        clusters.of_point[v as usize] = Some(id);
        parent.push(id);
        for l in [[a.min(id), a.max(id)], [b.min(id), b.max(id)]] {
            union(&mut parent, l[0], l[1]);
            out.links.push(l);
            out.support.push(0);
        }
        added += 1;
    }
    let mut both: Vec<([u32; 2], u32)> = out.links.into_iter().zip(out.support).collect();
    both.sort_unstable();
    both.dedup_by_key(|x| x.0);
    (ClusterGraph { links: both.iter().map(|x| x.0).collect(), support: both.iter().map(|x| x.1).collect() }, added)
}

/// The root of the first untried piece of a body still in several pieces.
fn next_piece(parent: &mut [u32], body_of: &[u32], tried: &[bool]) -> Option<u32> {
    let mut roots: std::collections::BTreeMap<u32, std::collections::BTreeSet<u32>> = Default::default();
    for c in 0..body_of.len() as u32 {
        if body_of[c as usize] != u32::MAX {
            let r = find(parent, c);
            roots.entry(body_of[c as usize]).or_default().insert(r);
        }
    }
    roots.values().filter(|r| r.len() > 1).flat_map(|r| r.iter().copied()).filter(|&r| !tried[r as usize]).min()
}

/// The lifted points of the path's inner vertices, thinned: from `start`,
/// the chain runs to the farthest next lifted point that keeps the
/// segment inside the solid (sampled every `step`) and no longer than
/// `spacing`, and last to `end`. Thinned by the solid itself rather than by
/// one spacing: round a fork of tubes thinner than the cluster range the
/// chain keeps every vertex's point it needs. With which point each vertex
/// joins (`usize::MAX`: none, its lift is not inside or comes before the
/// first point). `None` when no chain stays inside.
fn thinned_chain(
    inner: &[u32],
    lift: &(dyn Fn(u32) -> Option<DVec3> + Sync),
    inside: &dyn Fn(&[DVec3]) -> Vec<bool>,
    (start, end): (DVec3, DVec3),
    step: f64,
    spacing: f64,
) -> Option<(Vec<DVec3>, Vec<usize>)> {
    let lifted: Vec<(usize, DVec3)> = inner.iter().enumerate().filter_map(|(i, &v)| lift(v).map(|p| (i, p))).collect();
    let clear = |a: DVec3, b: DVec3| {
        let n = (a.distance(b) / step).ceil().max(1.0) as usize;
        let pts: Vec<DVec3> = (1..n).map(|k| a.lerp(b, k as f64 / n as f64)).collect();
        inside(&pts).iter().all(|&f| f)
    };
    let mut kept: Vec<usize> = Vec::new();
    let mut cur = start;
    let mut j = 0;
    while j < lifted.len() {
        if cur.distance(end) <= spacing && clear(cur, end) {
            break;
        }
        let mut far = None;
        for (k, &(_, p)) in lifted.iter().enumerate().skip(j) {
            if cur.distance(p) > spacing && far.is_some() || !clear(cur, p) {
                break;
            }
            far = Some(k);
        }
        let k = far?;
        kept.push(k);
        cur = lifted[k].1;
        j = k + 1;
    }
    if !clear(cur, end) {
        return None;
    }
    let points: Vec<DVec3> = kept.iter().map(|&k| lifted[k].1).collect();
    let mut member = vec![usize::MAX; inner.len()];
    for (m, &k) in kept.iter().enumerate() {
        let to = kept.get(m + 1).map_or(inner.len(), |&n| lifted[n].0);
        for slot in &mut member[lifted[k].0..to] {
            *slot = m;
        }
    }
    Some((points, member))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Bridges a strip of 11 surface vertices along x, 1 above an axis
    /// at y = 0 that every vertex lifts to: the first two and last two
    /// climbed to a cluster each, the rest failed. `body` gives each
    /// vertex's body, `inside` the solid. Returns the strip's positions,
    /// the clusters after and the bridged graph and count.
    fn bridged(body: &[u32], inside: &dyn Fn(&[DVec3]) -> Vec<bool>) -> (Vec<DVec3>, Clusters, ClusterGraph, usize) {
        let n = 11u32;
        let positions: Vec<DVec3> = (0..n).map(|i| DVec3::new(i as f64 / (n - 1) as f64, 1.0, 0.0)).collect();
        let edges: Vec<[u32; 2]> = (0..n - 1).map(|i| [i, i + 1]).collect();
        let mut of_point = vec![None; n as usize];
        for v in [0, 1] {
            of_point[v] = Some(0);
        }
        for v in [n - 2, n - 1] {
            of_point[v as usize] = Some(1);
        }
        let mut clusters = Clusters {
            centres: vec![DVec3::new(0.05, 0.0, 0.0), DVec3::new(0.95, 0.0, 0.0)],
            peak_value: vec![1.0, 1.0],
            of_point,
            size: vec![2, 2],
        };
        let surface = Surface { positions: &positions, edges: &edges, vertex_body: body };
        let axis = |v: u32| Some(DVec3::new(positions[v as usize].x, 0.0, 0.0));
        let (g, bridges) =
            bridge_body_pieces(&mut clusters, &ClusterGraph::default(), &surface, &axis, inside, 0.01, 0.3);
        (positions, clusters, g, bridges)
    }

    #[test]
    fn pieces_of_one_body_are_bridged_along_the_axis_under_the_failed_vertices() {
        let inside = |pts: &[DVec3]| pts.iter().map(|p| p.y.abs() < 0.5).collect();
        let (positions, clusters, g, n) = bridged(&[0; 11], &inside);
        assert_eq!(n, 1);
        // A chain from cluster 0 to cluster 1 through the new ones.
        let mut parent: Vec<u32> = (0..clusters.centres.len() as u32).collect();
        for l in &g.links {
            union(&mut parent, l[0], l[1]);
        }
        assert_eq!(find(&mut parent, 1), find(&mut parent, 0));
        assert_eq!(g.links.len(), clusters.centres.len() - 1);
        assert!(clusters.centres.len() >= 4, "{} clusters", clusters.centres.len());
        for c in &clusters.centres[2..] {
            assert!(c.y.abs() < 1e-12 && c.x > 0.05 && c.x < 0.95, "{c}");
        }
        // The failed vertices now map to the bridge's clusters, each near its own.
        for (p, c) in positions.iter().zip(&clusters.of_point).take(8).skip(3) {
            let c = c.expect("mapped");
            assert!(c >= 2 && (clusters.centres[c as usize].x - p.x).abs() <= 0.3);
        }
    }

    #[test]
    fn a_bridge_that_would_leave_the_solid_is_not_built() {
        // A gap in the solid across the middle.
        let inside = |pts: &[DVec3]| pts.iter().map(|p| !(0.45..0.55).contains(&p.x)).collect();
        let (_, clusters, g, n) = bridged(&[0; 11], &inside);
        assert_eq!((n, g.links.len(), clusters.centres.len()), (0, 0, 2));
        assert!(clusters.of_point[2..9].iter().all(|c| c.is_none()));
    }

    #[test]
    fn a_limbs_piece_meeting_a_body_off_its_centre_is_joined_along_its_axis() {
        let (inside, distance) = crate::connect::tests::ball_and_limb();
        // The ball's centre alone, and the limb's clusters up its axis; a
        // vertex at each, and one whose climb failed by the crease.
        let mut positions = vec![DVec3::ZERO];
        positions.extend([1.2, 1.5, 1.8].map(|y| DVec3::new(0.5, y, 0.0)));
        positions.push(DVec3::new(0.55, 0.95, 0.05));
        let mut clusters = Clusters {
            centres: positions[..4].to_vec(),
            peak_value: vec![1.0; 4],
            of_point: vec![Some(0), Some(1), Some(2), Some(3), None],
            size: vec![1; 4],
        };
        let g = ClusterGraph { links: vec![[1, 2], [2, 3]], support: vec![1, 1] };
        let all_inside = |pts: &[DVec3]| pts.iter().all(|&p| inside(&[p])[0]);
        // The straight way from the limb's end to the centre cuts the crease.
        let chord: Vec<DVec3> = (1..100).map(|i| positions[1].lerp(DVec3::ZERO, i as f64 / 100.0)).collect();
        assert!(!all_inside(&chord));
        let (joined, n) = bridge_along_ends(&mut clusters, &g, &positions, &[0; 5], &inside, 0.01);
        assert_eq!(n, 1);
        assert_eq!(clusters.centres.len(), 5);
        let m = clusters.centres[4];
        // The turn is on the limb's axis, below its end, clear of the
        // crease.
        assert!((m.x - 0.5).abs() < 1e-9 && m.z.abs() < 1e-9 && m.y < 1.2 && m.y > 0.5, "{m}");
        assert!(distance(m) > 0.05, "{m}");
        assert_eq!(joined.links, [[0, 4], [1, 2], [1, 4], [2, 3]]);
        // Its member is the failed vertex, so it belongs to the body.
        assert_eq!((clusters.of_point[4], clusters.size[4]), (Some(4), 1));
        // A body already in one piece is left as it is.
        let (again, n) = bridge_along_ends(&mut clusters, &joined, &positions, &[0; 5], &inside, 0.01);
        assert_eq!((n, again.links), (0, joined.links));
    }

    #[test]
    fn a_long_limbs_end_looks_past_its_own_clusters() {
        let (inside, _) = crate::connect::tests::ball_and_limb();
        // Twenty-five clusters up the limb, 0.02 apart: the end's nearest
        // clusters are all its own; the ball's centre is 1.3 away.
        let mut positions = vec![DVec3::ZERO];
        positions.extend((0..25).map(|k| DVec3::new(0.5, 1.2 + 0.02 * k as f64, 0.0)));
        positions.push(DVec3::new(0.55, 0.95, 0.05));
        let n = positions.len();
        let mut of_point: Vec<Option<u32>> = (0..n as u32 - 1).map(Some).collect();
        of_point.push(None);
        let mut clusters = Clusters {
            centres: positions[..n - 1].to_vec(),
            peak_value: vec![1.0; n - 1],
            of_point,
            size: vec![1; n - 1],
        };
        let links: Vec<[u32; 2]> = (1..25).map(|k| [k, k + 1]).collect();
        let g = ClusterGraph { support: vec![1; links.len()], links };
        let (joined, added) = bridge_along_ends(&mut clusters, &g, &positions, &vec![0; n], &inside, 0.01);
        assert_eq!(added, 1);
        assert!(joined.links.contains(&[0, 26]) && joined.links.contains(&[1, 26]), "{:?}", joined.links);
    }

    #[test]
    fn no_path_is_taken_over_another_body() {
        let mut body = vec![0; 11];
        body[5] = 1;
        let (_, clusters, g, n) = bridged(&body, &|pts: &[DVec3]| vec![true; pts.len()]);
        assert_eq!((n, g.links.len(), clusters.centres.len()), (0, 0, 2));
    }
}
