//! Cleaning the cluster graph into a curve skeleton: short cycles, spurs
//! and forks.
//!
//! Documented rules, all in units of the local radius r (the distance
//! from a cluster to the surface), so they do not depend on the mesh's scale
//! or resolution:
//!
//! * **Short cycles.** A cycle shorter than `cycle_factor · 2π · r̄` (r̄ the
//!   largest radius on it) cannot go around a hole of the shape: a loop of a
//!   handle has to encircle a tube at least as thick as the local radius. Such
//!   cycles appear where the vertices of a thick part shrink to two parallel
//!   rows of clusters, or where a part's medial structure is a sheet (a
//!   torso). The links of a shortest-path forest from each component's
//!   deepest cluster, where a link costs its length over its radius to the
//!   6th power, always stay: the path between two deep places follows the
//!   deep corridor between them whatever the clusters' scatter. Every other
//!   link stays only if the shortest cycle it closes is long. Removing a
//!   link outside the forest keeps the graph connected.
//! * **Loops beyond the genus.** A closed component keeps at most as many
//!   independent loops as its surface's genus; the extra ones are opened at
//!   links outside the forest, the least plausible handle first.
//! * **Spurs.** A leaf branch (from a leaf to the first junction) shorter
//!   than `spur_factor · r_j`, r_j the junction's radius, ends inside the
//!   junction's own inscribed ball scaled by the factor: it is a bump on the
//!   surface, not a limb. So is a leaf branch of any length whose every
//!   cluster lies inside `cover_factor` (1.25) inscribed radii of a linked
//!   cluster off the branch (a strand beside a noisy leg's axis); such
//!   strands are judged shortest first, each without the clusters of those
//!   already going, so that of two rows side by side the longer stays
//!   (judged together, each in the other's balls, both went and took the
//!   part's end with them). Its clusters are merged
//!   into the junction. Real limbs stick out of the body by more than the
//!   body's radius. A leaf branch shorter than `min_length` goes too,
//!   whatever the radius: the pipeline sets it to the field's RBF radius,
//!   the smallest part the field resolves. In a thin sheet (an ear) the
//!   radius is the sheet's thickness, and the radius rule alone let the
//!   armadillo at 416k vertices keep three forks of one or two clusters in
//!   its ears (21 leaves against 18 at 26k). When every leaf branch of a
//!   fork is to go in the same round, the longest stays and goes on as the
//!   limb's end; otherwise the fork would become a leaf and the next round
//!   would eat the limb back toward the body.
//!
//! * **Sheets.** In a thin sheet (an ear) the inscribed radius is half the
//!   thickness everywhere, while the sheet reaches much further in its own
//!   plane. [`prune_with_reach`] takes that reach ([`sheet_reach`]) per
//!   cluster: the spur rule compares a leaf branch with `spur_factor`
//!   times the junction's reach instead of its radius (a strand to the
//!   sheet's rim ends inside the sheet), the balls of the strand rule are
//!   discs of that reach less the radius, where that is more than the
//!   radius (a strand along the rim lies inside the sheet that the midline
//!   stands for), and the depth forest counts half
//!   the reach as depth where that is more than the radius (so its paths
//!   keep to the sheet's midline). In tubes and balls the reach is about
//!   the radius and nothing changes.
//!
//! * **Forks.** Two limbs that merge just before entering a body fork at a
//!   cluster linked straight to the body's junction; a fork thinner than 3/4
//!   of that junction's radius and within 1.25 of its radii goes into it
//!   (the limbs join the body's axis themselves).
//!
//! All can be switched off (`--no-prune`).

use crate::connect::ClusterGraph;
use glam::DVec3;
use rbfskel_mesh::spatial::PointIndex;
use rbfskel_mesh::union_find::find;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// Parameters of the clean-up.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct PruneParams {
    /// Whether to clean at all.
    pub enabled: bool,
    /// Cycles shorter than this many local circumferences are removed.
    pub cycle_factor: f64,
    /// Leaf branches shorter than this many junction radii are removed.
    pub spur_factor: f64,
    /// Leaf branches whose every cluster lies within this many inscribed
    /// radii of a linked cluster off the branch are removed.
    pub cover_factor: f64,
    /// Leaf branches shorter than this are removed whatever the radius
    /// (the mesh's units as given to [`prune`]). The pipeline raises it to
    /// the field's RBF radius: the field does not resolve a part shorter
    /// than its kernel.
    pub min_length: f64,
}

impl Default for PruneParams {
    fn default() -> Self {
        Self { enabled: true, cycle_factor: 1.0, spur_factor: 1.5, cover_factor: 1.25, min_length: 0.0 }
    }
}

/// What the clean-up removed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct PruneStats {
    /// Links removed to break short cycles.
    pub cycle_links: usize,
    /// Links removed because the component had more loops than its genus.
    pub genus_links: usize,
    /// Clusters merged away as spurs.
    pub spur_clusters: usize,
    /// Isolated clusters merged into their component's nearest cluster.
    pub isolated: usize,
    /// Forks merged into the deeper junction whose ball holds them.
    pub fork_clusters: usize,
}

fn adjacency(n: usize, links: &[[u32; 2]], alive: &[bool]) -> Vec<Vec<u32>> {
    let mut adj = vec![Vec::new(); n];
    for (k, l) in links.iter().enumerate() {
        if alive[k] {
            adj[l[0] as usize].push(k as u32);
            adj[l[1] as usize].push(k as u32);
        }
    }
    adj
}

/// How far the solid reaches from `p` across the direction to its nearest
/// surface point: the shortest of 16 rays in the plane orthogonal to that
/// direction, traced with `closest` (the nearest surface point and its
/// distance) until they come within a quarter of `p`'s own distance of
/// the surface, and at most `cap` long. In a tube or a ball that is about
/// the inscribed radius; in a sheet (an ear, a flat torso) it is the
/// distance to the sheet's rim, while the inscribed radius is only its
/// half thickness.
///
/// No crate traces rays against a triangle soup through a kd-tree of
/// vertices; sphere tracing with the nearest-point query the pipeline
/// already has costs a few dozen queries per point.
pub fn sheet_reach(p: DVec3, closest: &dyn Fn(DVec3) -> Option<(DVec3, f64)>, cap: f64) -> f64 {
    let Some((q, r0)) = closest(p) else { return 0.0 };
    let n = p - q;
    if r0.is_nan() || r0 <= 0.0 || !n.is_finite() || n.length_squared() == 0.0 {
        return r0.max(0.0);
    }
    let n = n.normalize();
    let u = n.any_orthonormal_vector();
    let v = n.cross(u);
    let eps = 0.25 * r0;
    let mut best = cap.max(r0);
    for k in 0..16 {
        let a = k as f64 * std::f64::consts::PI / 8.0;
        let dir = a.cos() * u + a.sin() * v;
        let mut t = 0.0;
        for _ in 0..64 {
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

/// A leaf branch: its clusters from the leaf on, its links, the junction
/// it ends at, and its length.
type LeafBranch = (Vec<u32>, Vec<u32>, u32, f64);

/// Share of a cluster's [`sheet_reach`] that counts as its depth in the
/// depth forest, where it is more than the radius. In a sheet the radius is
/// the same everywhere (the half thickness), so a forest by radius alone
/// fans out over the whole sheet; by reach its paths keep to the sheet's
/// midline, which is the sheet's curve skeleton. Measured: with the whole
/// reach the armadillo's skeletons at 104k-1.66M vertices went from
/// 1.25-1.83% to 2.7-3.5% of the diagonal from the 26k one (its flat chest
/// pulled the trunk aside); with half of it they are node for node the
/// same as by radius alone, and the sheet still thins to its midline.
pub const REACH_SHARE: f64 = 0.5;

/// Cleans the graph; returns the kept links and, for every cluster, the
/// cluster that now stands for it (itself if kept).
pub fn prune(
    centres: &[DVec3],
    radius: &[f64],
    group: &[u32],
    max_loops: &[Option<usize>],
    g: &ClusterGraph,
    params: &PruneParams,
) -> (ClusterGraph, Vec<u32>, PruneStats) {
    prune_with_reach(centres, radius, radius, group, max_loops, g, params)
}

/// [`prune`] with each cluster's `reach` (see [`sheet_reach`]; at least
/// its radius) for the spur and strand rules and, as [`REACH_SHARE`] of
/// it, the depth forest: in a sheet the inscribed radius is the half
/// thickness, and a strand across the sheet is long by it but ends inside
/// the sheet.
pub fn prune_with_reach(
    centres: &[DVec3],
    radius: &[f64],
    reach: &[f64],
    group: &[u32],
    max_loops: &[Option<usize>],
    g: &ClusterGraph,
    params: &PruneParams,
) -> (ClusterGraph, Vec<u32>, PruneStats) {
    let n = centres.len();
    let mut stats = PruneStats::default();
    let mut target: Vec<u32> = (0..n as u32).collect();
    if !params.enabled {
        return (g.clone(), target, stats);
    }
    let len = |l: &[u32; 2]| centres[l[0] as usize].distance(centres[l[1] as usize]);
    let mut alive = vec![true; g.links.len()];

    // Short cycles. The links of a shortest-path forest grown from each
    // component's deepest cluster stay (a link costing its length over its
    // mean radius to the power DEPTH_POWER, so paths keep to the deep
    // middle of a part); every other link closes a cycle and stays only if
    // that cycle is long enough to go around a hole. Judged deepest link
    // first against the forest and the links kept so far.
    let depth = |l: &[u32; 2]| radius[l[0] as usize].min(radius[l[1] as usize]);
    let forest_depth: Vec<f64> = radius.iter().zip(reach).map(|(&r, &w)| r.max(REACH_SHARE * w)).collect();
    let in_tree = depth_tree(centres, &forest_depth, &g.links, n);
    alive.copy_from_slice(&in_tree);
    let mut others: Vec<usize> = (0..g.links.len()).filter(|&k| !in_tree[k]).collect();
    others.sort_by(|&a, &b| depth(&g.links[b]).total_cmp(&depth(&g.links[a])).then(a.cmp(&b)));
    let mut adj = adjacency(n, &g.links, &alive);
    for k in others {
        let [a, b] = g.links[k];
        let lk = len(&g.links[k]);
        let rmax = radius[a as usize].max(radius[b as usize]);
        let limit = params.cycle_factor * std::f64::consts::TAU * rmax * 2.0;
        let short = shortest_other_path(centres, radius, &g.links, &adj, &alive, k, limit).is_some_and(
            |(path_len, path_rmax)| path_len + lk < params.cycle_factor * std::f64::consts::TAU * path_rmax.max(rmax),
        );
        if short {
            stats.cycle_links += 1;
        } else {
            alive[k] = true;
            adj[a as usize].push(k as u32);
            adj[b as usize].push(k as u32);
        }
    }

    // Loops beyond the shape's genus: a closed surface of genus g bounds a
    // solid whose curve skeleton has g independent loops, so any more are
    // artefacts (ladders across a thick part, links between touching parts).
    // Only links outside the depth forest are candidates, so its deep paths
    // stay whole and a cycle is opened where the forest's two fronts met
    // (cutting a forest link moved the armadillo's skeleton at 104k and
    // 416k vertices 0.11-0.15% of the diagonal further from the 26k one).
    // The least plausible handle goes first: the link whose shortest cycle
    // is shortest relative to the largest radius on it (ties: longer link,
    // then lower index).
    loop {
        let adj_now = adjacency(n, &g.links, &alive);
        let loops = loops_per_group(n, group, &g.links, &alive, max_loops.len());
        let over: Vec<usize> = (0..max_loops.len()).filter(|&c| max_loops[c].is_some_and(|m| loops[c] > m)).collect();
        if over.is_empty() {
            break;
        }
        let mut best: Option<(f64, f64, usize)> = None;
        for (k, l) in g.links.iter().enumerate() {
            if !alive[k] || in_tree[k] || !over.contains(&(group[l[0] as usize] as usize)) {
                continue;
            }
            let lk = len(l);
            if let Some((p, r)) = shortest_other_path(centres, radius, &g.links, &adj_now, &alive, k, f64::INFINITY) {
                let r = r.max(radius[l[0] as usize]).max(radius[l[1] as usize]).max(1e-12);
                let score = (p + lk) / r;
                let better =
                    best.is_none_or(|(bs, bl, bk)| score < bs || (score == bs && (lk > bl || (lk == bl && k < bk))));
                if better {
                    best = Some((score, lk, k));
                }
            }
        }
        let Some((_, _, k)) = best else { break };
        alive[k] = false;
        stats.genus_links += 1;
    }

    // Spurs, in rounds until nothing changes: each round judges every leaf
    // branch on the same graph.
    let mut removed = vec![false; n];
    let index = PointIndex::new(centres);
    // The balls' radii: in a sheet its reach less its half thickness, the
    // in-plane disc that the sheet's midline stands for. Where the reach is
    // under twice the radius (tubes, balls, a fist's fingers curled onto
    // its palm) that is the radius itself. With the whole reach the
    // 1.2k-vertex fist lost its fingers (3 leaves, deviation 0.62 against
    // 4 and 0.41 before, 2 and 0.83 against 8 and 0.24 with
    // --no-centre-clusters); with this it keeps them (5 and 0.33, 7 and
    // 0.27) and the eared shape still thins to one leaf per part.
    let ball: Vec<f64> = radius.iter().zip(reach).map(|(&r, &w)| r.max(w - r)).collect();
    let r_max = ball.iter().copied().filter(|r| r.is_finite()).fold(0.0, f64::max);
    // Whether every cluster of a branch lies inside the inscribed ball (in
    // a sheet, the disc of its reach), scaled by `cover_factor`, of a
    // linked cluster off the branch and not going in this round: then the
    // branch never leaves the solid that the rest of the skeleton already
    // stands for. On a noisy scan a leg's clusters can split into two
    // strands for a stretch, and the strand that ends is such a branch,
    // however long. The factor is measured: at 1.0 the 400k noisy
    // quadruped kept a 0.2-long strand whose end lay 1.07 radii from the
    // leg's clusters; at 1.5 the armadillo at 104k lost real leaves
    // (`cargo xtask quality`).
    let cover = params.cover_factor;
    let within_other_balls = |path: &[u32], adj: &[Vec<u32>], gone: &[bool]| {
        path.iter().all(|&p| {
            let pc = centres[p as usize];
            index.within(pc, cover * r_max).iter().any(|&(q, d2)| {
                !path.contains(&(q as u32)) && !adj[q].is_empty() && !gone[q] && d2 < (cover * ball[q]).powi(2)
            })
        })
    };
    let mut gone = vec![false; n];
    loop {
        let adj = adjacency(n, &g.links, &alive);
        gone.fill(false);
        let deg = |v: usize| adj[v].len();
        let other = |k: u32, v: u32| {
            let l = g.links[k as usize];
            if l[0] == v {
                l[1]
            } else {
                l[0]
            }
        };
        // The leaf branches to go, and those too long for the length rules
        // that the balls rule may still take.
        let mut cut: Vec<LeafBranch> = Vec::new();
        let mut long: Vec<LeafBranch> = Vec::new();
        for leaf in 0..n as u32 {
            if removed[leaf as usize] || deg(leaf as usize) != 1 {
                continue;
            }
            let mut path = vec![leaf];
            let mut links = Vec::new();
            let mut prev_link = adj[leaf as usize][0];
            let mut cur = other(prev_link, leaf);
            links.push(prev_link);
            let mut length = len(&g.links[prev_link as usize]);
            while deg(cur as usize) == 2 {
                path.push(cur);
                let next = adj[cur as usize].iter().copied().find(|&k| k != prev_link).expect("degree 2");
                length += len(&g.links[next as usize]);
                links.push(next);
                prev_link = next;
                cur = other(next, cur);
            }
            if deg(cur as usize) < 3 {
                continue;
            }
            if length < params.spur_factor * reach[cur as usize] || length < params.min_length {
                cut.push((path, links, cur, length));
            } else {
                long.push((path, links, cur, length));
            }
        }
        // Two strands side by side (a thick part's clusters in two rows)
        // each lie in the other's balls; judged on the same graph both
        // would go and take the part with them (the eared shape's body at
        // 160k vertices lost its end that way). So the long branches are
        // judged by the balls rule shortest first, without the clusters of
        // those already going: of two rows the longer stays.
        for c in &cut {
            c.0.iter().for_each(|&v| gone[v as usize] = true);
        }
        long.sort_by(|a, b| a.3.total_cmp(&b.3).then(a.0[0].cmp(&b.0[0])));
        for c in long {
            if within_other_balls(&c.0, &adj, &gone) {
                c.0.iter().for_each(|&v| gone[v as usize] = true);
                cut.push(c);
            }
        }
        // A junction keeps at least two branches: when every leaf branch of
        // a fork is short (the two prongs at a limb's end), the longest one
        // stays and goes on as the limb's end, instead of the fork becoming
        // a leaf whose own branch the next round would judge.
        cut.sort_by(|a, b| a.2.cmp(&b.2).then(b.3.total_cmp(&a.3)).then(a.0[0].cmp(&b.0[0])));
        let mut spared = Vec::with_capacity(cut.len());
        for fork in cut.chunk_by(|a, b| a.2 == b.2) {
            let keep = (2 + fork.len()).saturating_sub(deg(fork[0].2 as usize));
            spared.extend((0..fork.len()).map(|k| k < keep));
        }
        let cut: Vec<_> = cut.into_iter().zip(spared).filter(|(_, s)| !s).map(|(c, _)| c).collect();
        if cut.is_empty() {
            break;
        }
        for (path, links, junction, _) in cut {
            for k in links {
                alive[k as usize] = false;
            }
            for v in path {
                removed[v as usize] = true;
                target[v as usize] = junction;
                stats.spur_clusters += 1;
            }
        }
    }

    // Isolated clusters in a component that has linked clusters are noise:
    // merge each into the nearest linked cluster of its own component.
    let adj = adjacency(n, &g.links, &alive);
    let linked: Vec<u32> = (0..n as u32).filter(|&v| !adj[v as usize].is_empty()).collect();
    for v in 0..n {
        if removed[v] || !adj[v].is_empty() {
            continue;
        }
        let near = linked.iter().copied().filter(|&u| group[u as usize] == group[v]).min_by(|&a, &b| {
            centres[a as usize]
                .distance_squared(centres[v])
                .total_cmp(&centres[b as usize].distance_squared(centres[v]))
                .then(a.cmp(&b))
        });
        if let Some(u) = near {
            target[v] = u;
            removed[v] = true;
            stats.isolated += 1;
        }
    }
    let mut out = g.retain(&alive);
    merge_forks(centres, radius, &mut out, &mut target, &mut stats);
    // Follow chains (a spur merged into a junction that itself went away).
    for v in 0..n {
        let mut t = target[v];
        for _ in 0..n {
            if target[t as usize] == t {
                break;
            }
            t = target[t as usize];
        }
        target[v] = t;
    }
    (out, target, stats)
}

/// Forks inside a deeper junction's ball go into it. Two limbs that merge
/// just before entering a body (a pair of legs, two fingers parting at the
/// palm's surface) fork at a cluster linked straight to the body's junction;
/// when that fork is clearly thinner (radius below 3/4 of the junction's)
/// and lies within 1.25 of the junction's radii, its other links move to the
/// junction and the fork cluster merges into it. Its link to the junction is
/// a tree edge, so components and loops do not change; a merge that would
/// duplicate a link is skipped.
fn merge_forks(centres: &[DVec3], radius: &[f64], g: &mut ClusterGraph, target: &mut [u32], stats: &mut PruneStats) {
    let n = centres.len();
    loop {
        let mut adj: Vec<Vec<usize>> = vec![Vec::new(); n];
        for (k, l) in g.links.iter().enumerate() {
            adj[l[0] as usize].push(k);
            adj[l[1] as usize].push(k);
        }
        let other = |k: usize, v: usize| {
            let l = g.links[k];
            if l[0] as usize == v {
                l[1] as usize
            } else {
                l[0] as usize
            }
        };
        // The first fork in index order, so the result is deterministic.
        let found = (0..n).find_map(|f| {
            if adj[f].len() < 3 {
                return None;
            }
            adj[f].iter().find_map(|&k| {
                let j = other(k, f);
                let ok = adj[j].len() >= 3
                    && radius[f] < 0.75 * radius[j]
                    && centres[f].distance(centres[j]) <= 1.25 * radius[j]
                    && adj[f].iter().all(|&kk| kk == k || !adj[j].iter().any(|&kj| other(kj, j) == other(kk, f)));
                ok.then_some((f, j, k))
            })
        });
        let Some((f, j, k)) = found else { break };
        let mut links: Vec<([u32; 2], u32)> = Vec::with_capacity(g.links.len() - 1);
        for (kk, (&l, &s)) in g.links.iter().zip(&g.support).enumerate() {
            if kk == k {
                continue;
            }
            let l = l.map(|v| if v as usize == f { j as u32 } else { v });
            links.push(([l[0].min(l[1]), l[0].max(l[1])], s));
        }
        links.sort_unstable();
        *g = ClusterGraph { links: links.iter().map(|x| x.0).collect(), support: links.iter().map(|x| x.1).collect() };
        target[f] = j as u32;
        stats.fork_clusters += 1;
    }
}

/// How strongly the short-cycle forest prefers deep links: a link costs its
/// length over its mean radius to this power. Measured on the armadillo's
/// four levels from `cargo xtask bench` (`rbfskel skeleton` on each,
/// Hausdorff distance to the 26k skeleton): with centring, powers 2, 4 and
/// 8 gave 3.3–4.5% of the diagonal and 6 gave 2.6–3.0%; before centring,
/// powers 1 and 2 spread the leaf counts by 4 (19/23/21/20), 6 by 2.
const DEPTH_POWER: i32 = 6;

/// Links of a shortest-path forest grown from each component's deepest
/// cluster (ties: lowest index), a link costing its length over its mean
/// radius to the power [`DEPTH_POWER`]. A shortest path between two deep
/// places follows the deep corridor between them, which moves little when
/// the clusters do; cutting cycles link by link, shallowest first, kept
/// whichever chain of a sheet-like part happened to lose its shallowest
/// link last.
fn depth_tree(centres: &[DVec3], radius: &[f64], links: &[[u32; 2]], n: usize) -> Vec<bool> {
    let alive = vec![true; links.len()];
    let adj = adjacency(n, links, &alive);
    let mut done = vec![false; n];
    let mut dist = vec![f64::INFINITY; n];
    let mut via: Vec<Option<u32>> = vec![None; n];
    let mut order: Vec<u32> = (0..n as u32).collect();
    order.sort_by(|&a, &b| radius[b as usize].total_cmp(&radius[a as usize]).then(a.cmp(&b)));
    let mut in_tree = vec![false; links.len()];
    for root in order {
        if done[root as usize] {
            continue;
        }
        dist[root as usize] = 0.0;
        let mut heap = BinaryHeap::new();
        heap.push((Reverse(OrdF(0.0)), root));
        while let Some((Reverse(OrdF(d)), v)) = heap.pop() {
            if done[v as usize] {
                continue;
            }
            done[v as usize] = true;
            if let Some(k) = via[v as usize] {
                in_tree[k as usize] = true;
            }
            for &k in &adj[v as usize] {
                let l = links[k as usize];
                let u = if l[0] == v { l[1] } else { l[0] };
                let r = 0.5 * (radius[v as usize] + radius[u as usize]);
                let w = centres[v as usize].distance(centres[u as usize]) / r.max(1e-12).powi(DEPTH_POWER);
                let nd = d + w;
                if !done[u as usize]
                    && (nd < dist[u as usize] || (nd == dist[u as usize] && via[u as usize].is_some_and(|x| k < x)))
                {
                    dist[u as usize] = nd;
                    via[u as usize] = Some(k);
                    heap.push((Reverse(OrdF(nd)), u));
                }
            }
        }
    }
    in_tree
}

/// Independent loops (E − V + C) of the alive graph in each group.
fn loops_per_group(n: usize, group: &[u32], links: &[[u32; 2]], alive: &[bool], n_groups: usize) -> Vec<usize> {
    let mut parent: Vec<u32> = (0..n as u32).collect();
    let mut e = vec![0i64; n_groups];
    for (k, l) in links.iter().enumerate() {
        if alive[k] {
            e[group[l[0] as usize] as usize] += 1;
            let (a, b) = (find(&mut parent, l[0]), find(&mut parent, l[1]));
            if a != b {
                parent[a.max(b) as usize] = a.min(b);
            }
        }
    }
    let mut v = vec![0i64; n_groups];
    let mut c = vec![0i64; n_groups];
    for (i, &gi) in group.iter().enumerate().take(n) {
        let gi = gi as usize;
        if gi >= n_groups {
            continue;
        }
        v[gi] += 1;
        if find(&mut parent, i as u32) == i as u32 {
            c[gi] += 1;
        }
    }
    (0..n_groups).map(|g| (e[g] - v[g] + c[g]).max(0) as usize).collect()
}

/// Length of the shortest path between the ends of link `skip` that does
/// not use it, and the largest radius on that path; `None` beyond `limit`.
fn shortest_other_path(
    centres: &[DVec3],
    radius: &[f64],
    links: &[[u32; 2]],
    adj: &[Vec<u32>],
    alive: &[bool],
    skip: usize,
    limit: f64,
) -> Option<(f64, f64)> {
    let [src, dst] = links[skip];
    let mut dist: std::collections::HashMap<u32, (f64, f64)> = std::collections::HashMap::new();
    let mut heap = BinaryHeap::new();
    dist.insert(src, (0.0, radius[src as usize]));
    heap.push((Reverse(OrdF(0.0)), src));
    while let Some((Reverse(OrdF(d)), v)) = heap.pop() {
        if d > limit {
            return None;
        }
        let (dv, rv) = dist[&v];
        if d > dv {
            continue;
        }
        if v == dst {
            return Some((dv, rv));
        }
        for &k in &adj[v as usize] {
            if k as usize == skip || !alive[k as usize] {
                continue;
            }
            let l = links[k as usize];
            let u = if l[0] == v { l[1] } else { l[0] };
            let nd = dv + centres[v as usize].distance(centres[u as usize]);
            let better = dist.get(&u).is_none_or(|&(du, _)| nd < du);
            if better {
                dist.insert(u, (nd, rv.max(radius[u as usize])));
                heap.push((Reverse(OrdF(nd)), u));
            }
        }
    }
    None
}

struct OrdF(f64);
impl PartialEq for OrdF {
    fn eq(&self, o: &Self) -> bool {
        self.0.total_cmp(&o.0).is_eq()
    }
}
impl Eq for OrdF {}
impl PartialOrd for OrdF {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for OrdF {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&o.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn loops_beyond_the_genus_are_cut_shortest_first() {
        // Two rings sharing node 0: a big one (the real handle) and a small
        // one that is still longer than the short-cycle rule catches.
        let big = 40u32;
        let mut c: Vec<DVec3> = (0..big)
            .map(|i| {
                let t = i as f64 / big as f64 * std::f64::consts::TAU;
                DVec3::new(t.cos(), t.sin(), 0.0)
            })
            .collect();
        let mut links: Vec<[u32; 2]> = (0..big).map(|i| [i.min((i + 1) % big), i.max((i + 1) % big)]).collect();
        let small = 12u32;
        for i in 1..small {
            let t = i as f64 / small as f64 * std::f64::consts::TAU;
            c.push(DVec3::new(1.0 + 0.3 - 0.3 * t.cos(), 0.0, 0.3 * t.sin()));
        }
        let ids: Vec<u32> = std::iter::once(0).chain(big..big + small - 1).chain(std::iter::once(0)).collect();
        for w in ids.windows(2) {
            links.push([w[0].min(w[1]), w[0].max(w[1])]);
        }
        let r = vec![0.05; c.len()];
        let p = PruneParams { spur_factor: 0.0, ..Default::default() };
        let (g, _, stats) = prune(&c, &r, &vec![0; c.len()], &[Some(1)], &graph(&links), &p);
        assert_eq!(stats.genus_links, 1);
        // The big ring survives whole.
        for i in 0..big {
            assert!(g.links.contains(&[i.min((i + 1) % big), i.max((i + 1) % big)]));
        }
        let (_, _, none) = prune(&c, &r, &vec![0; c.len()], &[None], &graph(&links), &p);
        assert_eq!(none.genus_links, 0);
    }

    /// The clusters that some kept link touches.
    fn linked(g: &ClusterGraph) -> std::collections::HashSet<u32> {
        g.links.iter().flatten().copied().collect()
    }

    fn graph(links: &[[u32; 2]]) -> ClusterGraph {
        ClusterGraph { links: links.to_vec(), support: vec![1; links.len()] }
    }

    #[test]
    fn of_two_rows_side_by_side_the_longer_stays() {
        // A trunk along x from −1 to 0 (radius 0.1), a limb up +y from its
        // end, and two rows of clusters 0.02 apart along +x, as a thick
        // part's clusters can fall: row A from the trunk's end (0, 0) to
        // x = 1.0, row B from the trunk's node at x = −0.1 to x = 0.95, so
        // 0.05 longer. Each row lies in the other's balls, both are long,
        // and they leave the trunk at different junctions (so the fork rule
        // spares neither).
        let mut c: Vec<DVec3> = (0..=20).map(|i| DVec3::new(-1.0 + 0.05 * i as f64, 0.0, 0.0)).collect();
        let mut links: Vec<[u32; 2]> = (0..20).map(|i| [i, i + 1]).collect();
        let mut chain = |from: u32, pts: Vec<DVec3>, c: &mut Vec<DVec3>| {
            let mut prev = from;
            for p in pts {
                c.push(p);
                let id = c.len() as u32 - 1;
                links.push([prev, id]);
                prev = id;
            }
            prev
        };
        chain(20, (1..=20).map(|i| DVec3::new(0.0, 0.05 * i as f64, 0.0)).collect(), &mut c);
        let end_a = chain(20, (1..=20).map(|i| DVec3::new(0.05 * i as f64, 0.0, 0.0)).collect(), &mut c);
        let end_b = chain(18, (-1..=19).map(|i| DVec3::new(0.05 * i as f64, 0.02, 0.0)).collect(), &mut c);
        let r = vec![0.1; c.len()];
        let (g, target, _) = prune(&c, &r, &vec![0; c.len()], &[None], &graph(&links), &PruneParams::default());
        let kept = linked(&g);
        assert!(kept.contains(&end_b), "the longer row stays whole");
        assert!(!kept.contains(&end_a) && target[end_a as usize] == 20, "the shorter row goes into its junction");
    }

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
        let on_axis = sheet_reach(DVec3::new(0.0, 0.0, 0.001), &tube, 2.0);
        assert!((0.075..=0.1 + 1e-9).contains(&on_axis), "tube: {on_axis}");
        let mid = sheet_reach(DVec3::new(0.0, 0.0, 0.0005), &plate, 2.0);
        assert!((0.18..=0.2 + 1e-9).contains(&mid), "plate: {mid}");
        // Nearer the rim the reach is the distance to it, and it is never
        // below the inscribed radius.
        let off = sheet_reach(DVec3::new(0.15, 0.0, 0.0005), &plate, 2.0);
        assert!((0.03..=0.05 + 1e-9).contains(&off), "plate off the midline: {off}");
    }

    #[test]
    fn a_sheet_thins_to_its_midline_when_spurs_are_judged_by_reach() {
        // A body along x (radius 0.2) and, above it, a plate (radius 0.02:
        // half its thickness) shaped like an ear, the points within 0.2 of
        // the segment (0, 0.25)-(0, 0.8). Its clusters lie on a grid 0.05
        // apart with every neighbour linked, as a sheet's clusters are;
        // their reach is the distance to the plate's rim. Each column's
        // foot is linked to the body.
        let mut c: Vec<DVec3> = (0..=40).map(|i| DVec3::new(-1.0 + 0.05 * i as f64, 0.0, 0.0)).collect();
        let mut r = vec![0.2; c.len()];
        let mut reach = r.clone();
        let mut links = Vec::new();
        for i in 0..40u32 {
            links.push([i, i + 1]);
        }
        let first = c.len() as u32;
        let mut at = std::collections::HashMap::new();
        for row in 0..16i32 {
            for col in -4..=4i32 {
                let p = DVec3::new(0.05 * col as f64, 0.25 + 0.05 * row as f64, 0.0);
                let axis = DVec3::new(0.0, p.y.clamp(0.25, 0.8), 0.0);
                if p.distance(axis) > 0.2 + 1e-9 {
                    continue;
                }
                at.insert((col, row), c.len() as u32);
                c.push(p);
                r.push(0.02);
                reach.push((0.2 - p.distance(axis)).max(0.02));
            }
        }
        for (&(col, row), &v) in &at {
            for next in [(col + 1, row), (col, row + 1)] {
                if let Some(&u) = at.get(&next) {
                    links.push([v, u]);
                }
            }
            if row == 0 {
                links.push([(20 + col) as u32, v]);
            }
        }
        links.sort_unstable();
        let p = PruneParams::default();
        let leaves_on_the_plate = |g: &ClusterGraph| {
            let mut deg = vec![0; c.len()];
            for l in &g.links {
                deg[l[0] as usize] += 1;
                deg[l[1] as usize] += 1;
            }
            (first as usize..c.len()).filter(|&v| deg[v] == 1).map(|v| c[v]).collect::<Vec<_>>()
        };
        let (g, _, _) = prune_with_reach(&c, &r, &reach, &vec![0; c.len()], &[Some(0)], &graph(&links), &p);
        let leaves = leaves_on_the_plate(&g);
        assert_eq!(leaves.len(), 1, "one sheet, one leaf: {leaves:?}");
        assert!(leaves[0].y >= 0.9 && leaves[0].x.abs() <= 0.1, "the leaf is the plate's tip: {leaves:?}");
        // Judged by the radius alone the sheet keeps strands to its rim.
        let (g, _, _) = prune(&c, &r, &vec![0; c.len()], &[Some(0)], &graph(&links), &p);
        assert!(leaves_on_the_plate(&g).len() > 1);
    }

    #[test]
    fn of_two_rails_the_deeper_one_is_kept() {
        // A ladder along x: rail A (radius 0.2) at y = 0, rail B (radius
        // 0.15) at y = 0.1, rungs between them. Every cycle is short; the
        // skeleton must run along the deeper rail, whatever the rungs' order.
        let n = 20u32;
        let mut c: Vec<DVec3> = (0..n).map(|i| DVec3::new(i as f64 * 0.05, 0.0, 0.0)).collect();
        c.extend((0..n).map(|i| DVec3::new(i as f64 * 0.05, 0.1, 0.0)));
        let mut r = vec![0.2; n as usize];
        r.extend(vec![0.15; n as usize]);
        let mut links: Vec<[u32; 2]> = Vec::new();
        for i in 0..n - 1 {
            links.push([i, i + 1]);
            links.push([n + i, n + i + 1]);
        }
        for i in 0..n {
            links.push([i, n + i]);
        }
        let (g, target, _) = prune(&c, &r, &vec![0; c.len()], &[Some(0)], &graph(&links), &PruneParams::default());
        let used = linked(&g);
        // Its two end clusters may go as spurs (0.05 long beside a 0.2
        // radius). At an end, the last rung and the rail's end are two short
        // prongs of one fork, and the longer stays: B's end cluster may end
        // the skeleton, 0.1 off A's end, well inside its ball.
        assert!((1..n - 1).all(|i| used.contains(&i)), "rail A is whole: {:?}", g.links);
        assert!(used.iter().all(|&v| v <= n || v == 2 * n - 1), "nothing of rail B is left: {:?}", g.links);
        assert!((n + 1..2 * n - 1).all(|v| target[v as usize] < n), "rail B merged into rail A");
    }

    #[test]
    fn a_short_spur_goes_and_a_long_limb_stays() {
        // A path 0..10 along x (radius 0.1) with a short spur at 5 (length
        // 0.1) and a long branch at 2 (length 1.0).
        let mut c: Vec<DVec3> = (0..10).map(|i| DVec3::new(i as f64 * 0.1, 0.0, 0.0)).collect();
        c.push(DVec3::new(0.5, 0.1, 0.0)); // 10: spur tip
        for k in 1..=5 {
            c.push(DVec3::new(0.2, -0.2 * k as f64, 0.0)); // 11..15: limb
        }
        let mut links: Vec<[u32; 2]> = (0..9).map(|i| [i, i + 1]).collect();
        links.push([5, 10]);
        links.push([2, 11]);
        for k in 11..15 {
            links.push([k, k + 1]);
        }
        let r = vec![0.1; c.len()];
        let (g, target, stats) = prune(&c, &r, &vec![0; c.len()], &[None], &graph(&links), &PruneParams::default());
        assert_eq!(stats.spur_clusters, 1);
        assert_eq!(target[10], 5);
        assert!(g.links.contains(&[14, 15]));
        assert!(!g.links.contains(&[5, 10]));
    }

    /// A body along x (radius 0.1) and, from its node 5, a limb along +y
    /// (radius 0.05, 8 clusters 0.05 apart) ending in a fork of two prongs,
    /// of `prong` and `prong + 1` clusters 0.028 apart.
    fn limb_with_forked_end(prong: u32) -> (Vec<DVec3>, Vec<f64>, Vec<[u32; 2]>, u32, u32) {
        let mut c: Vec<DVec3> = (0..10).map(|i| DVec3::new(i as f64 * 0.1, 0.0, 0.0)).collect();
        let mut r = vec![0.1; c.len()];
        let mut links: Vec<[u32; 2]> = (0..9).map(|i| [i, i + 1]).collect();
        let limb0 = c.len() as u32;
        for k in 1..=8 {
            c.push(DVec3::new(0.5, 0.05 * k as f64, 0.0));
        }
        links.push([5, limb0]);
        for k in limb0..limb0 + 7 {
            links.push([k, k + 1]);
        }
        let fork = limb0 + 7;
        let mut tips = [0u32; 2];
        for (side, (dx, n)) in [(-0.02, prong), (0.02, prong + 1)].into_iter().enumerate() {
            let mut prev = fork;
            for k in 1..=n {
                let id = c.len() as u32;
                c.push(DVec3::new(0.5 + dx * k as f64, 0.4 + 0.02 * k as f64, 0.0));
                links.push([prev.min(id), prev.max(id)]);
                prev = id;
            }
            tips[side] = prev;
        }
        r.resize(c.len(), 0.05);
        (c, r, links, tips[0], tips[1])
    }

    #[test]
    fn of_two_short_prongs_at_a_limbs_end_the_longer_stays() {
        // Both prongs are shorter than 1.5 fork radii. Cut together in one
        // round, the fork would become the limb's leaf and the next round
        // would eat the limb back to the body.
        let (c, r, links, short, long) = limb_with_forked_end(1);
        let (g, target, _) = prune(&c, &r, &vec![0; c.len()], &[None], &graph(&links), &PruneParams::default());
        let used = linked(&g);
        assert!(used.contains(&long), "the longer prong is the limb's end: {:?}", g.links);
        assert!(!used.contains(&short));
        assert_eq!(target[short as usize], 17, "the shorter prong goes into the fork");
        assert!((10..18).all(|v| used.contains(&v)), "the limb is whole");
    }

    #[test]
    fn a_branch_shorter_than_the_floor_goes_whatever_its_radius() {
        // Prongs of 3 and 4 clusters (0.085 and 0.113 long) against a fork
        // radius of 0.05: long by the radius rule, short by a 0.25 floor
        // (the field's resolution, in the pipeline).
        let (c, r, links, short, long) = limb_with_forked_end(3);
        let leaves = |p: &PruneParams| {
            let (g, _, _) = prune(&c, &r, &vec![0; c.len()], &[None], &graph(&links), p);
            let used = linked(&g);
            (used.contains(&short), used.contains(&long))
        };
        assert_eq!(leaves(&PruneParams::default()), (true, true));
        assert_eq!(leaves(&PruneParams { min_length: 0.25, ..Default::default() }), (false, true));
    }

    #[test]
    fn a_long_strand_beside_a_limb_goes_and_the_limb_stays() {
        // A leg along −y (radius 0.07, clusters 0.03 apart) and, from its
        // node 10, a second strand running beside it 0.04 off for 0.3: far
        // longer than the spur length rule allows, but inside the leg.
        let mut c: Vec<DVec3> = (0..25).map(|i| DVec3::new(0.0, -0.03 * i as f64, 0.0)).collect();
        let mut links: Vec<[u32; 2]> = (0..24).map(|i| [i, i + 1]).collect();
        let first = c.len() as u32;
        for k in 1..=10 {
            c.push(DVec3::new(0.04, -0.3 - 0.03 * k as f64, 0.0));
        }
        links.push([10, first]);
        for k in first..first + 9 {
            links.push([k, k + 1]);
        }
        let r = vec![0.07; c.len()];
        let p = PruneParams { spur_factor: 1.5, ..Default::default() };
        let (g, target, stats) = prune(&c, &r, &vec![0; c.len()], &[None], &graph(&links), &p);
        assert_eq!(stats.spur_clusters, 10);
        assert!(target[first as usize..].iter().all(|&t| t == 10));
        assert!(g.links.contains(&[0, 1]) && g.links.contains(&[23, 24]), "the leg keeps both ends");
        // Off the leg (0.2 beside it), the same strand is a limb.
        for p in &mut c[first as usize..] {
            p.x = 0.2;
        }
        let (_, _, stats) = prune(&c, &r, &vec![0; c.len()], &[None], &graph(&links), &p);
        assert_eq!(stats.spur_clusters, 0);
    }

    /// A body along x (radius 0.2) and, `depth` below its node 5, a fork
    /// (radius 0.08) linked straight to it, with two legs of 5 clusters.
    fn body_with_fork(depth: f64) -> (Vec<DVec3>, Vec<f64>, ClusterGraph) {
        let mut c: Vec<DVec3> = (0..=10).map(|i| DVec3::new(0.1 * i as f64, 0.0, 0.0)).collect();
        let mut r = vec![0.2; c.len()];
        let mut links: Vec<[u32; 2]> = (0..10).map(|i| [i, i + 1]).collect();
        let fork = c.len() as u32;
        c.push(DVec3::new(0.5, -depth, 0.0));
        r.push(0.08);
        links.push([5, fork]);
        for z in [-1.0, 1.0] {
            let mut prev = fork;
            for k in 1..=5 {
                let id = c.len() as u32;
                c.push(DVec3::new(0.5, -depth - 0.1 * k as f64, 0.05 * z * k as f64));
                r.push(0.07);
                links.push([prev, id]);
                prev = id;
            }
        }
        (c, r, graph(&links))
    }

    #[test]
    fn a_fork_just_below_the_body_goes_into_its_junction() {
        let (c, r, g) = body_with_fork(0.22);
        let (out, target, stats) = prune(&c, &r, &vec![0; c.len()], &[None], &g, &PruneParams::default());
        assert_eq!(stats.fork_clusters, 1);
        assert_eq!(target[11], 5);
        // Both legs now start at the body's node 5; nothing else changed.
        assert!(out.links.contains(&[5, 12]) && out.links.contains(&[5, 17]), "{:?}", out.links);
        assert_eq!(out.links.len(), g.links.len() - 1);
        assert!(out.links.iter().all(|l| !l.contains(&11)));
    }

    #[test]
    fn a_fork_well_below_the_body_stays() {
        let (c, r, g) = body_with_fork(0.3);
        let (out, target, stats) = prune(&c, &r, &vec![0; c.len()], &[None], &g, &PruneParams::default());
        assert_eq!(stats.fork_clusters, 0);
        assert_eq!(target[11], 11);
        assert_eq!(out.links, g.links);
    }

    #[test]
    fn a_small_cycle_is_broken_and_a_big_one_kept() {
        // A big ring (radius 1, tube radius 0.1) with a small square on it.
        let n = 40u32;
        let mut c: Vec<DVec3> = (0..n)
            .map(|i| {
                let t = i as f64 / n as f64 * std::f64::consts::TAU;
                DVec3::new(t.cos(), t.sin(), 0.0)
            })
            .collect();
        let mut links: Vec<[u32; 2]> = (0..n).map(|i| [i.min((i + 1) % n), i.max((i + 1) % n)]).collect();
        c.push(c[0] + DVec3::new(0.0, 0.0, 0.1));
        c.push(c[1] + DVec3::new(0.0, 0.0, 0.1));
        links.push([0, n]);
        links.push([n, n + 1]);
        links.push([1, n + 1]);
        let r = vec![0.1; c.len()];
        let (g, _, stats) = prune(
            &c,
            &r,
            &vec![0; c.len()],
            &[None],
            &graph(&links),
            &PruneParams { spur_factor: 0.0, ..Default::default() },
        );
        assert_eq!(stats.cycle_links, 1);
        // One loop left: E − V + C over the used nodes (the square's
        // remnant may go as a spur beside the ring).
        let used = linked(&g);
        assert!(used.len() >= n as usize, "the ring is whole");
        assert_eq!(g.links.len(), used.len(), "one loop: as many links as nodes");
    }
}
