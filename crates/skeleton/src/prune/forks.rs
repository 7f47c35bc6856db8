//! Forks just below a thicker junction.

use super::{PruneParams, PruneStats};
use crate::connect::ClusterGraph;
use crate::graph::paths::Adjacency;
use glam::DVec3;

/// Forks inside a deeper junction's ball go into it. Two limbs that merge
/// just before entering a body fork at a cluster linked straight to the
/// body's junction; when that fork is clearly thinner (radius below
/// `fork_radius_ratio` of the junction's) and lies within `fork_reach` of
/// the junction's radii, its other links move to the junction and the
/// fork cluster merges into it. Its link to the junction is a tree edge,
/// so components and loops do not change; a merge that would duplicate a
/// link is skipped. The first fork in index order goes first, so the
/// result is deterministic.
pub(super) fn merge_forks(
    centres: &[DVec3],
    radius: &[f64],
    params: &PruneParams,
    g: &mut ClusterGraph,
    target: &mut [u32],
    stats: &mut PruneStats,
) {
    let n = centres.len();
    loop {
        let adj = Adjacency::new(n, &g.links, None);
        let found = (0..n as u32).find_map(|f| {
            if adj.degree(f) < 3 {
                return None;
            }
            let (nf, kf) = (&adj.nodes[f as usize], &adj.links[f as usize]);
            nf.iter().zip(kf).find_map(|(&j, &k)| {
                let (fu, ju) = (f as usize, j as usize);
                let ok = adj.degree(j) >= 3
                    && radius[fu] < params.fork_radius_ratio * radius[ju]
                    && centres[fu].distance(centres[ju]) <= params.fork_reach * radius[ju]
                    && nf.iter().zip(kf).all(|(&u, &kk)| kk == k || !adj.nodes[ju].contains(&u));
                ok.then_some((fu, j, k as usize))
            })
        });
        let Some((f, j, k)) = found else { break };
        let mut links: Vec<([u32; 2], u32)> = Vec::with_capacity(g.links.len() - 1);
        for (kk, (&l, &s)) in g.links.iter().zip(&g.support).enumerate() {
            if kk == k {
                continue;
            }
            let l = l.map(|v| if v as usize == f { j } else { v });
            links.push(([l[0].min(l[1]), l[0].max(l[1])], s));
        }
        links.sort_unstable();
        *g = ClusterGraph { links: links.iter().map(|x| x.0).collect(), support: links.iter().map(|x| x.1).collect() };
        target[f] = j;
        stats.fork_clusters += 1;
    }
}
