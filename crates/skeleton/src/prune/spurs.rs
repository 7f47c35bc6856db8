//! Spurs and strands: leaf branches that are not limbs.

use super::{Clusters, PruneParams, PruneStats};
use crate::graph::paths::{leaf_branches, Adjacency, LeafBranch};
use rbfskel_mesh::spatial::PointIndex;

/// The spur and strand rules, in rounds until nothing changes; each round
/// judges every leaf branch on the same graph. A branch goes when it is
/// short ([`is_spur`]) or lies inside the balls of the rest
/// ([`within_other_balls`], judged shortest first without the branches
/// already going, so that of two rows side by side the longer stays), but
/// a junction keeps at least two branches ([`spare_longest_prongs`]). Its
/// links go and its clusters merge into its junction.
pub(super) fn cut_spurs(
    c: &Clusters,
    params: &PruneParams,
    alive: &mut [bool],
    removed: &mut [bool],
    target: &mut [u32],
    stats: &mut PruneStats,
) {
    let n = c.centres.len();
    let index = PointIndex::new(c.centres);
    let ball = strand_balls(c.radius, c.reach);
    let r_max = ball.iter().copied().filter(|r| r.is_finite()).fold(0.0, f64::max);
    let balls = Balls { index: &index, radius: &ball, max: r_max, cover: params.cover_factor };
    let mut gone = vec![false; n];
    loop {
        let adj = Adjacency::new(n, c.links, Some(alive));
        gone.fill(false);
        let (mut cut, mut long): (Vec<LeafBranch>, Vec<LeafBranch>) =
            leaf_branches(&adj, removed, |k| c.len(k)).into_iter().partition(|b| is_spur(b, c.reach, params));
        for b in &cut {
            b.nodes.iter().for_each(|&v| gone[v as usize] = true);
        }
        long.sort_by(|a, b| a.length.total_cmp(&b.length).then(a.nodes[0].cmp(&b.nodes[0])));
        for b in long {
            if within_other_balls(c, &balls, &b.nodes, &adj, &gone) {
                b.nodes.iter().for_each(|&v| gone[v as usize] = true);
                cut.push(b);
            }
        }
        let cut = spare_longest_prongs(cut, &adj);
        if cut.is_empty() {
            break;
        }
        for b in cut {
            for k in b.links {
                alive[k as usize] = false;
            }
            for v in b.nodes {
                removed[v as usize] = true;
                target[v as usize] = b.junction;
                stats.spur_clusters += 1;
            }
        }
    }
}

/// The length rules: a leaf branch shorter than `spur_factor` times its
/// junction's reach (its radius, but in a sheet the distance to the
/// sheet's rim) ends inside the junction's own inscribed ball, a bump on
/// the surface and not a limb (real limbs stick out of the body by more
/// than the body's radius); one shorter than `min_length` is below what
/// the field resolves, unless it is a tube several times longer than its
/// own reach (`limb_aspect`): the floor is the kernel's width, and a twig
/// thinner than that is still a limb when it is long for its width.
fn is_spur(b: &LeafBranch, reach: &[f64], params: &PruneParams) -> bool {
    let widest = b.nodes.iter().map(|&v| reach[v as usize]).filter(|r| r.is_finite()).fold(0.0, f64::max);
    b.length < params.spur_factor * reach[b.junction as usize]
        || (b.length < params.min_length && b.length <= params.limb_aspect * widest)
}

/// The strand rule's balls: the radius, or in a sheet its reach less its
/// half thickness, the in-plane disc that the sheet's midline stands for.
/// Where the reach is under twice the radius (tubes, balls, parts touching
/// each other) that is the radius itself, so the rule does not reach
/// across to a neighbouring part.
fn strand_balls(radius: &[f64], reach: &[f64]) -> Vec<f64> {
    radius.iter().zip(reach).map(|(&r, &w)| r.max(w - r)).collect()
}

/// The strand rule's balls, indexed.
struct Balls<'a> {
    index: &'a PointIndex,
    radius: &'a [f64],
    /// The largest finite ball: how far to look.
    max: f64,
    /// `cover_factor`.
    cover: f64,
}

/// The strand rule: whether every cluster of `path` lies inside the ball
/// (see [`strand_balls`]), scaled by `cover`, of a linked cluster off the
/// branch and not `gone`. Then the branch never leaves the solid that the
/// rest of the skeleton already stands for: on a noisy scan a part's
/// clusters can split into two strands for a stretch, and the strand that
/// ends is such a branch, however long.
fn within_other_balls(c: &Clusters, balls: &Balls, path: &[u32], adj: &Adjacency, gone: &[bool]) -> bool {
    let (ball, cover) = (balls.radius, balls.cover);
    path.iter().all(|&p| {
        let pc = c.centres[p as usize];
        balls.index.within(pc, cover * balls.max).iter().any(|&(q, d2)| {
            !path.contains(&(q as u32)) && adj.degree(q as u32) != 0 && !gone[q] && d2 < (cover * ball[q]).powi(2)
        })
    })
}

/// A junction keeps at least two branches: when every leaf branch of a
/// fork is to go (the two prongs at a limb's end), the longest stays and
/// goes on as the limb's end, instead of the fork becoming a leaf whose
/// own branch the next round would eat back toward the body. Returns the
/// branches that go.
fn spare_longest_prongs(mut cut: Vec<LeafBranch>, adj: &Adjacency) -> Vec<LeafBranch> {
    cut.sort_by(|a, b| {
        a.junction.cmp(&b.junction).then(b.length.total_cmp(&a.length)).then(a.nodes[0].cmp(&b.nodes[0]))
    });
    let mut spared = Vec::with_capacity(cut.len());
    for fork in cut.chunk_by(|a, b| a.junction == b.junction) {
        let keep = (2 + fork.len()).saturating_sub(adj.degree(fork[0].junction));
        spared.extend((0..fork.len()).map(|k| k < keep));
    }
    cut.into_iter().zip(spared).filter(|(_, s)| !s).map(|(b, _)| b).collect()
}

/// Isolated clusters in a component that has linked clusters are noise:
/// each merges into the nearest linked cluster of its own group.
pub(super) fn merge_isolated(
    c: &Clusters,
    group: &[u32],
    alive: &[bool],
    removed: &mut [bool],
    target: &mut [u32],
    stats: &mut PruneStats,
) {
    let n = c.centres.len();
    let centres = c.centres;
    let adj = Adjacency::new(n, c.links, Some(alive));
    let linked: Vec<u32> = (0..n as u32).filter(|&v| adj.degree(v) != 0).collect();
    for v in 0..n {
        if removed[v] || adj.degree(v as u32) != 0 {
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
}
