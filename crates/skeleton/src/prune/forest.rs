//! The depth forest: the links that the short-cycle and genus rules never
//! cut.

use super::{Clusters, PruneParams};
use crate::graph::paths::{dijkstra, Adjacency, Search};

/// Links of a shortest-path forest grown from each component's deepest
/// cluster (ties: lowest index), a link costing its length over its mean
/// depth to the power `depth_power`; a cluster's depth is its radius, or
/// `reach_share` of its reach where that is more. A shortest path between
/// two deep places follows the deep corridor between them, which moves
/// little when the clusters do; cutting cycles link by link, shallowest
/// first, kept whichever chain of a sheet-like part happened to lose its
/// shallowest link last.
pub(super) fn depth_forest(c: &Clusters, params: &PruneParams) -> Vec<bool> {
    let depth: Vec<f64> = c.radius.iter().zip(c.reach).map(|(&r, &w)| r.max(params.reach_share * w)).collect();
    let n = c.centres.len();
    let adj = Adjacency::new(n, c.links, None);
    let search = Search { adj: &adj, limit: f64::INFINITY, prefer_lower_link: true };
    let mut done = vec![false; n];
    let mut order: Vec<u32> = (0..n as u32).collect();
    order.sort_by(|&a, &b| depth[b as usize].total_cmp(&depth[a as usize]).then(a.cmp(&b)));
    let mut in_tree = vec![false; c.links.len()];
    let weight = |_, v: u32, u: u32| {
        let r = 0.5 * (depth[v as usize] + depth[u as usize]);
        Some(c.centres[v as usize].distance(c.centres[u as usize]) / r.max(1e-12).powi(params.depth_power))
    };
    for root in order {
        if done[root as usize] {
            continue;
        }
        dijkstra(&search, root, weight, |s| {
            done[s.node as usize] = true;
            if let Some(k) = s.via {
                in_tree[k as usize] = true;
            }
            true
        });
    }
    in_tree
}
