//! The graph toolkit that the clean-up, the connection and the centring
//! share: adjacency, chain walks, leaf branches, shortest paths and
//! union-find (over [`rbfskel_mesh::union_find`]).
//!
//! Everything is deterministic: neighbours are listed in link order, walks
//! take the first neighbour that is not the one they came from, and the
//! shortest-path search breaks ties by node index.

use rbfskel_mesh::union_find::find;
use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap};

/// Each node's neighbours and the links that reach them, in link order
/// (a link `[a, b]` is listed at `a`, then at `b`).
#[derive(Clone, Debug, Default)]
pub struct Adjacency {
    /// `nodes[v]`: the neighbours of `v`.
    pub nodes: Vec<Vec<u32>>,
    /// `links[v][i]`: the link from `v` to `nodes[v][i]`.
    pub links: Vec<Vec<u32>>,
}

impl Adjacency {
    /// The adjacency of `n` nodes over the links whose `alive` flag is set
    /// (all of them when `alive` is `None`).
    pub fn new(n: usize, links: &[[u32; 2]], alive: Option<&[bool]>) -> Self {
        let mut adj = Self { nodes: vec![Vec::new(); n], links: vec![Vec::new(); n] };
        for (k, &[a, b]) in links.iter().enumerate() {
            if alive.is_none_or(|alive| alive[k]) {
                adj.push(a, b, k as u32);
                adj.push(b, a, k as u32);
            }
        }
        adj
    }

    /// Number of links at `v`.
    pub fn degree(&self, v: u32) -> usize {
        self.nodes[v as usize].len()
    }

    /// Lists link `k` from `v` to `u` last among `v`'s.
    pub fn push(&mut self, v: u32, u: u32, k: u32) {
        self.nodes[v as usize].push(u);
        self.links[v as usize].push(k);
    }

    /// Drops link `k` from `v`'s list.
    pub fn remove_link(&mut self, v: u32, k: u32) {
        let v = v as usize;
        let keep: Vec<bool> = self.links[v].iter().map(|&kk| kk != k).collect();
        let mut flags = keep.iter();
        self.nodes[v].retain(|_| *flags.next().expect("same length"));
        self.links[v].retain(|&kk| kk != k);
    }

    /// Link `k` at `v` now leads to `u` (it keeps its place in the list).
    pub fn relink(&mut self, v: u32, k: u32, u: u32) {
        let v = v as usize;
        for (node, _) in self.nodes[v].iter_mut().zip(&self.links[v]).filter(|(_, &kk)| kk == k) {
            *node = u;
        }
    }

    /// The link between `v` and `u`, if any (the first one listed).
    pub fn link_between(&self, v: u32, u: u32) -> Option<u32> {
        let at = self.nodes[v as usize].iter().position(|&x| x == u)?;
        Some(self.links[v as usize][at])
    }

    /// The chain from `from` through its neighbour `first` (see [`Chain`]).
    pub fn chain(&self, from: u32, first: u32) -> Chain<'_> {
        Chain::new(&self.nodes, from, first)
    }
}

/// The other end of link `l` from `v`.
pub fn other_end(l: [u32; 2], v: u32) -> u32 {
    if l[0] == v {
        l[1]
    } else {
        l[0]
    }
}

/// A walk along a chain of degree-2 nodes: from `from` to its neighbour
/// `first`, and on through each node of degree 2 to its neighbour other
/// than the one the walk came from. Yields every node reached, the last
/// one being the first of degree other than 2, or `from` again on a
/// closed loop; the caller stops earlier where it has walked far enough.
pub struct Chain<'a> {
    adj: &'a [Vec<u32>],
    start: u32,
    prev: u32,
    next: Option<u32>,
}

impl<'a> Chain<'a> {
    /// The walk from `from` through `first`, over neighbour lists `adj`.
    pub fn new(adj: &'a [Vec<u32>], from: u32, first: u32) -> Self {
        Self { adj, start: from, prev: from, next: Some(first) }
    }
}

impl Iterator for Chain<'_> {
    type Item = u32;

    fn next(&mut self) -> Option<u32> {
        let cur = self.next?;
        let around = &self.adj[cur as usize];
        self.next = (around.len() == 2 && cur != self.start)
            .then(|| around.iter().copied().find(|&u| u != self.prev).unwrap_or(around[0]));
        self.prev = cur;
        Some(cur)
    }
}

/// A leaf branch: the chain from a leaf to the first junction (a node of
/// degree 3 or more).
#[derive(Clone, Debug, PartialEq)]
pub struct LeafBranch {
    /// Its nodes from the leaf on, the junction excluded.
    pub nodes: Vec<u32>,
    /// Its links, from the leaf's on.
    pub links: Vec<u32>,
    /// The junction it ends at.
    pub junction: u32,
    /// Its length: the sum of its links' lengths, from the leaf on.
    pub length: f64,
}

impl LeafBranch {
    /// The branch from `leaf` (degree 1), `link_len` giving each link's
    /// length; `None` when the chain ends at another leaf instead of a
    /// junction.
    pub fn from_leaf(adj: &Adjacency, leaf: u32, link_len: impl Fn(u32) -> f64) -> Option<Self> {
        let mut branch = Self { nodes: vec![leaf], links: Vec::new(), junction: leaf, length: 0.0 };
        let mut prev = leaf;
        for v in adj.chain(leaf, adj.nodes[leaf as usize][0]) {
            let k = adj.link_between(prev, v).expect("a walk follows links");
            branch.length = if branch.links.is_empty() { link_len(k) } else { branch.length + link_len(k) };
            branch.links.push(k);
            if adj.degree(v) == 2 && v != leaf {
                branch.nodes.push(v);
            } else {
                branch.junction = v;
            }
            prev = v;
        }
        (adj.degree(branch.junction) >= 3).then_some(branch)
    }
}

/// Every leaf branch, by leaf index, from the leaves not `skip`ped.
pub fn leaf_branches(adj: &Adjacency, skip: &[bool], link_len: impl Fn(u32) -> f64) -> Vec<LeafBranch> {
    (0..adj.nodes.len() as u32)
        .filter(|&v| !skip[v as usize] && adj.degree(v) == 1)
        .filter_map(|leaf| LeafBranch::from_leaf(adj, leaf, &link_len))
        .collect()
}

/// Joins the sets of `a` and `b`, the larger root under the smaller (so a
/// root is always the lowest index of its set); whether they were apart.
pub fn union(parent: &mut [u32], a: u32, b: u32) -> bool {
    let (a, b) = (find(parent, a), find(parent, b));
    if a != b {
        parent[a.max(b) as usize] = a.min(b);
    }
    a != b
}

/// A node settled by [`dijkstra`]: its distance and the link it was
/// reached by (`None` at the root).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settled {
    /// The node.
    pub node: u32,
    /// Its distance from the root.
    pub dist: f64,
    /// The link of its shortest path's last step.
    pub via: Option<u32>,
}

/// How [`dijkstra`] weighs and breaks ties.
pub struct Search<'a> {
    /// The adjacency searched.
    pub adj: &'a Adjacency,
    /// The search ends (settling nothing more) once the nearest node left
    /// is further than this.
    pub limit: f64,
    /// On equal distances, whether a lower link index takes over a node's
    /// last step.
    pub prefer_lower_link: bool,
}

/// Dijkstra's shortest paths from `root`: `weight(link, from, to)` gives a
/// step's length (`None`: the link is not used); `settle` sees each node
/// as its distance becomes final, nearest first (ties: higher index
/// first), and returns `false` to stop. Returns every node reached with
/// its distance and last link. Sparse: its cost is that of the nodes it
/// reaches, whatever the graph's size.
pub fn dijkstra(
    search: &Search,
    root: u32,
    mut weight: impl FnMut(u32, u32, u32) -> Option<f64>,
    mut settle: impl FnMut(Settled) -> bool,
) -> HashMap<u32, (f64, Option<u32>)> {
    let mut best: HashMap<u32, (f64, Option<u32>)> = HashMap::from([(root, (0.0, None))]);
    let mut done: HashMap<u32, ()> = HashMap::new();
    let mut heap = BinaryHeap::from([(Reverse(OrdF(0.0)), root)]);
    while let Some((Reverse(OrdF(d)), v)) = heap.pop() {
        if d > search.limit {
            break;
        }
        if done.insert(v, ()).is_some() {
            continue;
        }
        let (dv, via) = best[&v];
        if !settle(Settled { node: v, dist: dv, via }) {
            break;
        }
        let adj = search.adj;
        for (&u, &k) in adj.nodes[v as usize].iter().zip(&adj.links[v as usize]) {
            let Some(w) = weight(k, v, u) else { continue };
            let nd = dv + w;
            if done.contains_key(&u) {
                continue;
            }
            let better = best
                .get(&u)
                .is_none_or(|&(du, vu)| nd < du || (search.prefer_lower_link && nd == du && vu.is_some_and(|x| k < x)));
            if better {
                best.insert(u, (nd, Some(k)));
                heap.push((Reverse(OrdF(nd)), u));
            }
        }
    }
    best
}

/// An `f64` ordered by `total_cmp`, for the heap.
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

/// The node about `length` back along the chain from `from` through its
/// neighbour `first` (see [`Chain`]): the first one at or beyond that
/// walked length, or where the chain ends, short of coming back to
/// `from`. Where a branch's direction is taken over its last stretch.
pub fn chain_back(adj: &[Vec<u32>], centres: &[glam::DVec3], from: u32, first: u32, length: f64) -> u32 {
    let (mut cur, mut walked) = (from, 0.0);
    for v in Chain::new(adj, from, first) {
        if v == from {
            break;
        }
        walked += centres[cur as usize].distance(centres[v as usize]);
        cur = v;
        // Walked on only while short of `length` (a NaN length stops).
        if walked < length {
            continue;
        }
        break;
    }
    cur
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    /// A path 0 – 1 – … – (n − 1) along x, one apart.
    fn path(n: u32) -> (Vec<DVec3>, Vec<[u32; 2]>) {
        ((0..n).map(|i| DVec3::new(i as f64, 0.0, 0.0)).collect(), (0..n - 1).map(|i| [i, i + 1]).collect())
    }

    #[test]
    fn a_chain_walk_runs_a_path_to_its_end_and_stops_at_a_junction() {
        let (_, mut links) = path(6);
        let adj = Adjacency::new(6, &links, None);
        assert_eq!(adj.chain(0, 1).collect::<Vec<_>>(), vec![1, 2, 3, 4, 5]);
        assert_eq!(adj.chain(3, 2).collect::<Vec<_>>(), vec![2, 1, 0]);
        // A branch 2 – 6 – 7 makes 2 a junction: walks stop there.
        links.extend([[2, 6], [6, 7]]);
        let adj = Adjacency::new(8, &links, None);
        assert_eq!(adj.chain(0, 1).collect::<Vec<_>>(), vec![1, 2]);
        assert_eq!(adj.chain(7, 6).collect::<Vec<_>>(), vec![6, 2]);
        // Around a closed loop the walk comes back to its start and stops.
        let ring: Vec<[u32; 2]> = vec![[0, 1], [1, 2], [2, 3], [0, 3]];
        let adj = Adjacency::new(4, &ring, None);
        assert_eq!(adj.chain(0, 1).collect::<Vec<_>>(), vec![1, 2, 3, 0]);
    }

    #[test]
    fn chain_back_stops_at_the_length_or_the_chains_end() {
        let (c, links) = path(6);
        let adj = Adjacency::new(6, &links, None);
        assert_eq!(chain_back(&adj.nodes, &c, 0, 1, 2.5), 3);
        assert_eq!(chain_back(&adj.nodes, &c, 0, 1, 2.0), 2);
        assert_eq!(chain_back(&adj.nodes, &c, 0, 1, 99.0), 5);
    }

    #[test]
    fn a_star_has_one_leaf_branch_per_arm() {
        // Centre 0; arms of 1, 2 and 3 links.
        let links: Vec<[u32; 2]> = vec![[0, 1], [0, 2], [2, 3], [0, 4], [4, 5], [5, 6]];
        let c: Vec<DVec3> = (0..7).map(|i| DVec3::new(i as f64, 0.0, 0.0)).collect();
        let adj = Adjacency::new(7, &links, None);
        let len = |k: u32| c[links[k as usize][0] as usize].distance(c[links[k as usize][1] as usize]);
        let b = leaf_branches(&adj, &[false; 7], len);
        assert_eq!(b.len(), 3);
        assert_eq!((b[0].nodes.clone(), b[0].links.clone(), b[0].junction), (vec![1], vec![0], 0));
        assert_eq!((b[1].nodes.clone(), b[1].links.clone(), b[1].junction), (vec![3, 2], vec![2, 1], 0));
        assert_eq!((b[2].nodes.clone(), b[2].links.clone(), b[2].junction), (vec![6, 5, 4], vec![5, 4, 3], 0));
        assert_eq!(b[2].length, 2.0 + 4.0);
        // A lone path has no junction, so no leaf branch.
        let (c, links) = path(4);
        let adj = Adjacency::new(4, &links, None);
        assert!(leaf_branches(&adj, &[false; 4], |k| c[k as usize].x).is_empty());
    }

    #[test]
    fn union_keeps_the_lowest_index_as_root() {
        let mut parent: Vec<u32> = (0..5).collect();
        assert!(union(&mut parent, 3, 1));
        assert!(union(&mut parent, 4, 3));
        assert!(!union(&mut parent, 1, 4));
        assert_eq!((0..5).map(|v| find(&mut parent, v)).collect::<Vec<_>>(), vec![0, 1, 2, 1, 1]);
    }

    #[test]
    fn dijkstra_agrees_with_brute_force_on_random_graphs() {
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut next = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..50 {
            let n = 2 + (next() * 10.0) as u32;
            let mut links = Vec::new();
            for a in 0..n {
                for b in a + 1..n {
                    if next() < 0.3 {
                        links.push([a, b]);
                    }
                }
            }
            let w: Vec<f64> = links.iter().map(|_| next()).collect();
            // Bellman–Ford, the brute force.
            let mut brute = vec![f64::INFINITY; n as usize];
            brute[0] = 0.0;
            for _ in 0..n {
                for (k, &[a, b]) in links.iter().enumerate() {
                    let (a, b) = (a as usize, b as usize);
                    brute[b] = brute[b].min(brute[a] + w[k]);
                    brute[a] = brute[a].min(brute[b] + w[k]);
                }
            }
            let adj = Adjacency::new(n as usize, &links, None);
            let search = Search { adj: &adj, limit: f64::INFINITY, prefer_lower_link: false };
            let mut last = 0.0;
            let best = dijkstra(
                &search,
                0,
                |k, _, _| Some(w[k as usize]),
                |s| {
                    assert!(s.dist >= last, "settled nearest first");
                    last = s.dist;
                    true
                },
            );
            for v in 0..n {
                let got = best.get(&v).map_or(f64::INFINITY, |x| x.0);
                assert!(
                    (got - brute[v as usize]).abs() < 1e-12 || got == brute[v as usize],
                    "{got} vs {}",
                    brute[v as usize]
                );
                // The last link of each path leads to a node that much nearer.
                if let Some(&(d, Some(k))) = best.get(&v) {
                    let u = other_end(links[k as usize], v);
                    assert!((best[&u].0 + w[k as usize] - d).abs() < 1e-12);
                }
            }
        }
    }
}
