//! Cycles: the short-cycle rule and the genus rule.

use super::{Clusters, PruneParams, PruneStats};
use crate::graph::paths::{dijkstra, other_end, union, Adjacency, Search};
use rayon::prelude::*;
use rbfskel_mesh::union_find::find;

/// The short-cycle rule. The links of the depth forest (`in_tree`) stay;
/// every other link closes a cycle and stays only if that cycle is at
/// least `cycle_factor` local circumferences long (the largest radius on
/// it), long enough to go around a hole: a handle's loop encircles a tube
/// at least as thick as the local radius. Short cycles appear where a
/// thick part's vertices shrink to two parallel rows of clusters, or where
/// a part's medial structure is a sheet. Judged deepest link first against
/// the forest and the links kept so far. Returns which links are alive.
pub(super) fn break_short_cycles(
    c: &Clusters,
    in_tree: &[bool],
    params: &PruneParams,
    stats: &mut PruneStats,
) -> Vec<bool> {
    let (radius, links) = (c.radius, c.links);
    let depth = |l: &[u32; 2]| radius[l[0] as usize].min(radius[l[1] as usize]);
    let mut alive = in_tree.to_vec();
    let mut others: Vec<usize> = (0..links.len()).filter(|&k| !in_tree[k]).collect();
    others.sort_by(|&a, &b| depth(&links[b]).total_cmp(&depth(&links[a])).then(a.cmp(&b)));
    let mut adj = Adjacency::new(c.centres.len(), links, Some(&alive));
    let circumference = params.cycle_factor * std::f64::consts::TAU;
    for k in others {
        let [a, b] = links[k];
        let lk = c.len(k as u32);
        let rmax = radius[a as usize].max(radius[b as usize]);
        let limit = circumference * rmax * params.cycle_search;
        let short = shortest_other_path(c, &adj, &alive, k, limit)
            .is_some_and(|(path_len, path_rmax, _)| path_len + lk < circumference * path_rmax.max(rmax));
        if short {
            stats.cycle_links += 1;
        } else {
            alive[k] = true;
            adj.push(a, b, k as u32);
            adj.push(b, a, k as u32);
        }
    }
    alive
}

/// The genus rule: a closed surface of genus g bounds a solid whose curve
/// skeleton has g independent loops, so any more in a component
/// (`max_loops` per group) are artefacts: ladders across a thick part,
/// links between touching parts. Only links outside the depth forest are
/// candidates, so its deep paths stay whole and a cycle is opened where
/// the forest's two fronts met; cutting a forest link moves the skeleton
/// with the resolution. The least plausible handle goes first: the link
/// whose shortest cycle is shortest relative to the largest radius on it
/// (ties: longer link, then lower index).
pub(super) fn open_loops_beyond_genus(
    c: &Clusters,
    in_tree: &[bool],
    group: &[u32],
    max_loops: &[Option<usize>],
    alive: &mut [bool],
    stats: &mut PruneStats,
) {
    let (radius, links) = (c.radius, c.links);
    let n = c.centres.len();
    let adj = Adjacency::new(n, links, Some(alive));
    let candidates: Vec<usize> = (0..links.len()).filter(|&k| alive[k] && !in_tree[k]).collect();
    // Each candidate's score, its link length and the links of its
    // shortest other path. Taking a link away only lengthens paths, so a
    // cached path that does not use the removed link is still the
    // shortest: only the candidates whose path used it are searched again.
    // Without the cache every round searched from every candidate, a
    // cost of rounds × candidates × graph (seconds on a sheet-like part
    // with hundreds of excess loops). A candidate with no other path is a
    // bridge and stays one.
    let score_of = |k: usize, alive: &[bool]| -> Option<(f64, f64, Vec<u32>)> {
        let l = links[k];
        let lk = c.len(k as u32);
        let (p, r, path) = shortest_other_path(c, &adj, alive, k, f64::INFINITY)?;
        let r = r.max(radius[l[0] as usize]).max(radius[l[1] as usize]).max(1e-12);
        Some(((p + lk) / r, lk, path))
    };
    let mut cached: Vec<Option<(f64, f64, Vec<u32>)>> = {
        let alive_now: &[bool] = alive;
        candidates.par_iter().map(|&k| score_of(k, alive_now)).collect()
    };
    loop {
        let loops = loops_per_group(n, group, links, alive, max_loops.len());
        let over: Vec<usize> = (0..max_loops.len()).filter(|&g| max_loops[g].is_some_and(|m| loops[g] > m)).collect();
        if over.is_empty() {
            break;
        }
        let mut best: Option<(f64, f64, usize)> = None;
        for (slot, &k) in candidates.iter().enumerate() {
            if !alive[k] || !over.contains(&(group[links[k][0] as usize] as usize)) {
                continue;
            }
            if let Some((score, lk, _)) = cached[slot] {
                let better =
                    best.is_none_or(|(bs, bl, bk)| score < bs || (score == bs && (lk > bl || (lk == bl && k < bk))));
                if better {
                    best = Some((score, lk, k));
                }
            }
        }
        let Some((_, _, removed)) = best else { break };
        alive[removed] = false;
        stats.genus_links += 1;
        let stale: Vec<usize> = (0..candidates.len())
            .filter(|&slot| {
                alive[candidates[slot]]
                    && cached[slot].as_ref().is_some_and(|(_, _, path)| path.contains(&(removed as u32)))
            })
            .collect();
        let alive_now: &[bool] = alive;
        let fresh: Vec<_> = stale.par_iter().map(|&slot| score_of(candidates[slot], alive_now)).collect();
        for (slot, entry) in stale.into_iter().zip(fresh) {
            cached[slot] = entry;
        }
    }
}

/// Independent loops (E − V + C) of the alive graph in each group.
fn loops_per_group(n: usize, group: &[u32], links: &[[u32; 2]], alive: &[bool], n_groups: usize) -> Vec<usize> {
    let mut parent: Vec<u32> = (0..n as u32).collect();
    let mut e = vec![0i64; n_groups];
    for (k, l) in links.iter().enumerate() {
        if alive[k] {
            e[group[l[0] as usize] as usize] += 1;
            union(&mut parent, l[0], l[1]);
        }
    }
    let mut v = vec![0i64; n_groups];
    let mut comps = vec![0i64; n_groups];
    for (i, &gi) in group.iter().enumerate().take(n) {
        let gi = gi as usize;
        if gi >= n_groups {
            continue;
        }
        v[gi] += 1;
        if find(&mut parent, i as u32) == i as u32 {
            comps[gi] += 1;
        }
    }
    (0..n_groups).map(|g| (e[g] - v[g] + comps[g]).max(0) as usize).collect()
}

/// Length of the shortest path between the ends of link `skip` over the
/// alive links but that one, the largest radius on that path, and the
/// path's links; `None` beyond `limit`.
fn shortest_other_path(
    c: &Clusters,
    adj: &Adjacency,
    alive: &[bool],
    skip: usize,
    limit: f64,
) -> Option<(f64, f64, Vec<u32>)> {
    let [src, dst] = c.links[skip];
    let search = Search { adj, limit, prefer_lower_link: false };
    let mut found = None;
    let step = |k: u32, v: u32, u: u32| {
        (k as usize != skip && alive[k as usize]).then(|| c.centres[v as usize].distance(c.centres[u as usize]))
    };
    let best = dijkstra(&search, src, step, |s| {
        if s.node == dst {
            found = Some(s.dist);
        }
        s.node != dst
    });
    let dist = found?;
    let (mut cur, mut rmax, mut path) = (dst, c.radius[dst as usize], Vec::new());
    while let Some(&(_, Some(k))) = best.get(&cur) {
        path.push(k);
        cur = other_end(c.links[k as usize], cur);
        rmax = rmax.max(c.radius[cur as usize]);
    }
    Some((dist, rmax, path))
}
