//! Cleaning the cluster graph into a curve skeleton, as a sequence of
//! named rules, each in its own module and each a documented function.
//! All work in units of the local radius r (the distance from a cluster
//! to the surface), so they do not depend on the mesh's scale or
//! resolution:
//!
//! 1. **Depth forest** ([`forest`]): a shortest-path forest from each
//!    component's deepest cluster, a link costing its length over its
//!    radius to the `depth_power`. Its links always stay: the path between
//!    two deep places follows the deep corridor between them whatever the
//!    clusters' scatter. In a sheet, `reach_share` of a cluster's reach
//!    across the sheet counts as its depth, so the paths keep to the
//!    sheet's midline.
//! 2. **Short cycles** ([`cycles::break_short_cycles`]): a cycle shorter
//!    than `cycle_factor · 2π · r̄` (r̄ the largest radius on it) cannot go
//!    around a hole of the shape: a loop of a handle has to encircle a tube
//!    at least as thick as the local radius. Every link outside the forest
//!    stays only if the shortest cycle it closes is long; removing such a
//!    link keeps the graph connected.
//! 3. **Loops beyond the genus** ([`cycles::open_loops_beyond_genus`]): a
//!    closed component keeps at most as many independent loops as its
//!    surface's genus; the extra ones are opened at links outside the
//!    forest, the least plausible handle first.
//! 4. **Spurs and strands** ([`spurs`]): a leaf branch (from a leaf to the
//!    first junction) shorter than `spur_factor` times the junction's
//!    radius (in a sheet, its reach) ends inside the junction's own
//!    inscribed ball: a bump on the surface, not a limb; so does one
//!    shorter than `min_length`, the smallest part the field resolves,
//!    unless it is a tube `limb_aspect` times longer than it is wide. A
//!    leaf branch of any length whose every cluster lies inside
//!    `cover_factor` inscribed radii of a linked cluster off the branch is
//!    a strand beside another branch's axis; strands are judged shortest
//!    first, each without the clusters of those already going. When every
//!    leaf branch of a fork is to go in the same round, the longest stays
//!    and goes on as the limb's end. Isolated clusters merge into their
//!    component's nearest linked cluster.
//! 5. **Forks** ([`forks`]): a fork thinner than `fork_radius_ratio` of the
//!    junction it is linked to and within `fork_reach` of its radii goes
//!    into it (the limbs join the body's axis themselves).
//!
//! The measurements behind each default are in `docs/TUNING.md`. All can
//! be switched off (`--no-prune`).

mod cycles;
mod forest;
mod forks;
mod spurs;
/// The clusters that stand for themselves after pruning, renumbered.
#[derive(Clone, Debug)]
pub struct Kept {
    /// Their centres.
    pub centres: Vec<DVec3>,
    /// Their radii.
    pub radius: Vec<f64>,
    /// The pruned links between them.
    pub links: ClusterGraph,
    /// For each kept node, the cluster it was.
    pub cluster: Vec<usize>,
    /// For each cluster, the kept node it went into.
    pub node_of_cluster: Vec<u32>,
}

/// Renumbers the clusters that are their own target (see [`prune`]), in
/// order, with the links between them.
pub fn keep(centres: &[DVec3], radius: &[f64], pruned: &ClusterGraph, target: &[u32]) -> Kept {
    let mut new_id = vec![u32::MAX; target.len()];
    let mut kept = Kept {
        centres: Vec::new(),
        radius: Vec::new(),
        links: ClusterGraph::default(),
        cluster: Vec::new(),
        node_of_cluster: Vec::new(),
    };
    for (c, &t) in target.iter().enumerate() {
        if t as usize == c {
            new_id[c] = kept.centres.len() as u32;
            kept.centres.push(centres[c]);
            kept.radius.push(radius[c]);
            kept.cluster.push(c);
        }
    }
    let renumber = |l: &[u32; 2]| {
        let (a, b) = (new_id[l[0] as usize], new_id[l[1] as usize]);
        [a.min(b), a.max(b)]
    };
    kept.links = ClusterGraph { links: pruned.links.iter().map(renumber).collect(), support: pruned.support.clone() };
    kept.node_of_cluster = target.iter().map(|&t| new_id[t as usize]).collect();
    kept
}

#[cfg(test)]
mod tests;

use crate::connect::ClusterGraph;
pub use crate::reach::{sheet_reach, sheet_reach_along, ReachParams};
use glam::DVec3;

/// Parameters of the clean-up.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct PruneParams {
    /// Whether to clean at all.
    pub enabled: bool,
    /// Cycles shorter than this many local circumferences are removed.
    pub cycle_factor: f64,
    /// How far the short-cycle rule looks for a link's other path, in
    /// multiples of the longest cycle it could cut at the link's own
    /// radius (dimensionless). A bound on the search, so that judging a
    /// link costs the clusters near it, not the whole graph; a path that
    /// long is only short against a far thicker part on it.
    pub cycle_search: f64,
    /// The depth forest's preference for deep links: a link costs its
    /// length over its mean radius to this power (dimensionless). Low
    /// powers let the forest's paths cut across a thick part's shallow
    /// clusters, so which of two parallel rows survives changes with the
    /// resolution.
    pub depth_power: i32,
    /// Share of a cluster's reach across a sheet that counts as its depth
    /// in the depth forest, where it is more than the radius
    /// (dimensionless). In a sheet the radius is the same everywhere, and
    /// a forest by radius alone fans out over the whole sheet; the whole
    /// reach pulls a trunk aside toward a flat part beside it.
    pub reach_share: f64,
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
    /// ... unless the branch is longer than this many times the widest
    /// reach along it (dimensionless): a tube that long stands out of the
    /// body as a limb of its own, a twig or a finger thinner than the
    /// kernel, while in a sheet, whose reach is its breadth, a short fork
    /// is still below what the field resolves.
    pub limb_aspect: f64,
    /// A fork goes into the junction it is linked to only when its radius
    /// is below this share of the junction's (dimensionless): only a
    /// clearly thinner fork is a pair of limbs parting at the body's
    /// surface rather than a junction of the body itself.
    pub fork_radius_ratio: f64,
    /// ... and when it lies within this many of the junction's radii
    /// (dimensionless): inside the body's inscribed ball, where the limbs'
    /// own axes already join the body's.
    pub fork_reach: f64,
    /// How each cluster's reach across a sheet is traced (the pipeline's
    /// [`sheet_reach`] calls).
    pub reach: ReachParams,
}

impl Default for PruneParams {
    fn default() -> Self {
        Self {
            enabled: true,
            cycle_factor: 1.0,
            cycle_search: 2.0,
            depth_power: 6,
            reach_share: 0.5,
            spur_factor: 1.5,
            cover_factor: 1.25,
            min_length: 0.0,
            limb_aspect: 2.0,
            fork_radius_ratio: 0.75,
            fork_reach: 1.25,
            reach: ReachParams::default(),
        }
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

/// The clusters as the rules see them.
pub(crate) struct Clusters<'a> {
    pub centres: &'a [DVec3],
    pub radius: &'a [f64],
    pub reach: &'a [f64],
    pub links: &'a [[u32; 2]],
}

impl Clusters<'_> {
    /// Length of link `k`.
    pub fn len(&self, k: u32) -> f64 {
        let l = self.links[k as usize];
        self.centres[l[0] as usize].distance(self.centres[l[1] as usize])
    }
}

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
/// its radius) for the spur and strand rules and, as `reach_share` of it,
/// the depth forest: in a sheet the inscribed radius is the half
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
    let c = Clusters { centres, radius, reach, links: &g.links };
    let in_tree = forest::depth_forest(&c, params);
    let mut alive = cycles::break_short_cycles(&c, &in_tree, params, &mut stats);
    cycles::open_loops_beyond_genus(&c, &in_tree, group, max_loops, &mut alive, &mut stats);
    let mut removed = vec![false; n];
    spurs::cut_spurs(&c, params, &mut alive, &mut removed, &mut target, &mut stats);
    spurs::merge_isolated(&c, group, &alive, &mut removed, &mut target, &mut stats);
    let mut out = g.retain(&alive);
    forks::merge_forks(centres, radius, params, &mut out, &mut target, &mut stats);
    follow_targets(&mut target);
    (out, target, stats)
}

/// Follows chains of targets (a spur merged into a junction that itself
/// went away), so every cluster names a kept one.
fn follow_targets(target: &mut [u32]) {
    let n = target.len();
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
}
