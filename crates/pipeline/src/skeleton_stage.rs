//! The skeleton stage of a run: from the converged ascents to the
//! finished skeleton in the input's coordinates (clusters, links, pruning,
//! attachments, snakes, centring).

use crate::{Params, Resolved};
use glam::DVec3;
use rayon::prelude::*;
use rbfskel_field::Field;
use rbfskel_mesh::spatial::SurfaceDistance;
use rbfskel_mesh::{Components, CubeMesh, EdgeTopology};
use rbfskel_skeleton::centre::{self, SurfaceSamples};
use rbfskel_skeleton::prune::{PruneParams, PruneStats};
use rbfskel_skeleton::snake::SnakeParams;
use rbfskel_skeleton::{cluster, connect, prune, shrink, Skeleton};

/// What the skeleton stage made.
pub(crate) struct Built {
    /// The skeleton, in the input's coordinates, with radii and the vertex
    /// map.
    pub skeleton: Skeleton,
    /// Clusters (local maxima).
    pub n_clusters: usize,
    /// Links from mesh edges, before any was removed.
    pub n_links_raw: usize,
    /// Links kept.
    pub n_links: usize,
    /// What the clean-up removed.
    pub prune: PruneStats,
}

/// Builds the skeleton from the ascents `shrunk` of the vertices of
/// `prepared.cube`.
pub(crate) fn build(
    field: &dyn Field,
    prepared: &CubeMesh,
    comps: &Components,
    shrunk: &shrink::Shrunk,
    params: &Params,
    resolved: &Resolved,
) -> Built {
    let (cube, mesh, norm) = (&prepared.cube, &prepared.mesh, prepared.normalization);
    let cluster_range = resolved.cluster_range;
    let et = EdgeTopology::of(cube);
    let closed = et.n_boundary() == 0 && et.n_nonmanifold() == 0;
    let keep: Vec<bool> = shrunk.outcome.iter().map(|o| *o == shrink::Outcome::Converged).collect();
    let cube_dist = SurfaceDistance::new(cube);
    let mut clusters = cluster::cluster(&shrunk.positions, &shrunk.values, &keep, &comps.vertex_label, cluster_range);
    // The surface samples of the centring (see rbfskel_skeleton::centre),
    // every 0.01 in the cube: finer than any part the field resolves, and a
    // bound on the cost at any vertex count.
    let samples = params.centre.enabled.then(|| SurfaceSamples::new(cube.positions(), 0.01));
    // The clusters climb to the inscribed balls' centres before they are
    // linked and pruned, so the cycles, the depth forest and the spurs are
    // judged where the shape's own ridge is, not where the field's plateau
    // in a thick part happened to scatter them (the armadillo's skeletons
    // at 104k, 416k and 1.66M vertices went from 2.7-3.2% to within 2% of
    // the 26k one's, with this and the guards below).
    let uncentred = samples.as_ref().filter(|_| params.centre.clusters).map(|samples| {
        let field_places = clusters.centres.clone();
        clusters.centres =
            centre::centre(&clusters.centres, &[], &[], samples, &|p| cube_dist.distance(p), &params.centre);
        field_places
    });
    let edges = &et.edges;
    let raw = connect::cluster_graph(edges, &clusters.of_point);
    // Exiting links go first: the shortcut rule below would otherwise
    // keep an exiting link and drop the good one of the same triangle.
    let graph = raw.clone();
    // Score each link by its lowest field value, −∞ where it leaves a closed
    // mesh (the field alone can bridge a narrow gap between two limbs).
    let (link_pts, ranges) = connect::link_samples(&clusters.centres, &graph, params.shrink.step);
    let link_f = field.values(&link_pts);
    // Indexed once: the links, the straightened links and the moved leaves
    // are tested against it.
    let inside_test = closed.then(|| rbfskel_mesh::inside::InsideTest::new(cube));
    let link_in = match &inside_test {
        Some(t) => t.flags(&link_pts),
        None => vec![true; link_pts.len()],
    };
    let depth: Vec<f64> = ranges
        .iter()
        .map(|r| {
            r.clone().map(|i| if link_in[i] { link_f[i] } else { f64::NEG_INFINITY }).fold(f64::INFINITY, f64::min)
        })
        .collect();
    let graph =
        connect::remove_exiting_links(clusters.centres.len(), &graph, &depth, 0.5 * params.fit.constraints.inner_value);
    let graph = connect::remove_shortcuts(&clusters.centres, &graph);
    let crad: Vec<f64> = clusters.centres.par_iter().map(|&c| cube_dist.distance(c)).collect();
    let mut cgroup = vec![0u32; clusters.centres.len()];
    for (v, c) in clusters.of_point.iter().enumerate() {
        if let Some(c) = c {
            cgroup[*c as usize] = comps.vertex_label[v];
        }
    }
    let max_loops = comps.closed_genus(&et);
    // How far each cluster's part reaches across its thickness (see
    // prune::sheet_reach): a sheet's clusters are judged by it. Traced at
    // most the cube's size, beyond any leaf branch it is compared with.
    let reach: Vec<f64> = if params.prune.enabled {
        clusters
            .centres
            .par_iter()
            .map(|&c| prune::sheet_reach(c, &|p| cube_dist.closest(p), &params.prune.reach))
            .collect()
    } else {
        crad.clone()
    };
    let (pruned, target, prune_stats) = prune::prune_with_reach(
        &clusters.centres,
        &crad,
        &reach,
        &cgroup,
        &max_loops,
        &graph,
        &PruneParams { min_length: resolved.min_branch_length, ..params.prune },
    );
    // Renumber the clusters that stand for themselves.
    let mut new_id = vec![u32::MAX; target.len()];
    let mut kept = Vec::new();
    let mut kept_radius = Vec::new();
    for (c, &t) in target.iter().enumerate() {
        if t as usize == c {
            new_id[c] = kept.len() as u32;
            kept.push(clusters.centres[c]);
            kept_radius.push(crad[c]);
        }
    }
    let links = connect::ClusterGraph {
        links: pruned
            .links
            .iter()
            .map(|l| {
                let (a, b) = (new_id[l[0] as usize], new_id[l[1] as usize]);
                [a.min(b), a.max(b)]
            })
            .collect(),
        support: pruned.support.clone(),
    };
    // A limb's branch inside a body is the limb's axis continued (see
    // rbfskel_skeleton::centre): its clusters there go back to where the
    // field's ridge, which follows the limb, put them, before the
    // straightening takes the limb's direction from them. Left centred,
    // the 400k hand's thumb branch lay on the palm's balls, 1.2 of its
    // radius off its axis; reverted only after the straightening, the
    // 2.5k hand's thumb joined the palm's axis 0.06 from its base.
    let (kept, kept_radius) = if let Some(uncentred) = &uncentred {
        let adj = rbfskel_skeleton::neighbours(kept.len(), &links.links);
        let near = centre::leaf_branch_near_junction(&kept, &adj, &|p| cube_dist.distance(p), params.centre.leaf_hold);
        let (mut out, mut rad) = (kept, kept_radius);
        for (c, &t) in target.iter().enumerate() {
            let k = new_id[c] as usize;
            if t as usize == c && near[k] {
                out[k] = uncentred[c];
                rad[k] = cube_dist.distance(out[k]);
            }
        }
        (out, rad)
    } else {
        (kept, kept_radius)
    };
    // Limbs join the body where their axis, continued, meets it (see
    // straighten_attachments).
    let (links, straight) = if params.prune.enabled {
        let (moved_links, was) =
            connect::straighten_attachments(&kept, &kept_radius, &links, resolved.attach_reach, &params.straighten);
        keep_straight_links_inside(inside_test.as_ref(), &kept, moved_links, was, params.shrink.step)
    } else {
        let n = links.links.len();
        (links, vec![false; n])
    };
    // Leaves go on to where their limb's axis ends (see extend_leaves). Only
    // on a closed mesh, where the tip ahead stops the walk: through the
    // opening of an open one nothing would, and a leaf whose new place
    // turns out outside (never seen: a safeguard) stays where it was.
    let kept = if let (true, Some(test)) = (params.prune.enabled, &inside_test) {
        let ext = connect::extend_leaves(
            &kept,
            &links,
            resolved.attach_reach,
            resolved.extend_step,
            &|p| cube_dist.closest(p),
            &params.extend,
        );
        let moved: Vec<usize> = (0..kept.len()).filter(|&i| ext[i] != kept[i]).collect();
        let inside = test.flags(&moved.iter().map(|&i| ext[i]).collect::<Vec<_>>());
        let mut out = kept;
        for (&i, ok) in moved.iter().zip(inside) {
            if ok {
                out[i] = ext[i];
            }
        }
        out
    } else {
        kept
    };
    // The ray grids are the largest thing alive here; the surface index
    // below would otherwise be built beside them.
    drop(inside_test);
    let snake_params = SnakeParams { spacing: resolved.snake_spacing, ..params.snake };
    let (mut skel, on_straight) = connect::build_skeleton(field, &kept, &links, &straight, &snake_params);
    // The snakes' points centred too, across their curve.
    if let Some(samples) = &samples {
        skel.nodes =
            centre::centre(&skel.nodes, &skel.edges, &on_straight, samples, &|p| cube_dist.distance(p), &params.centre);
    }
    for p in &mut skel.nodes {
        *p = norm.from_cube(*p);
    }
    let dist = SurfaceDistance::new(mesh);
    skel.radius = skel.nodes.par_iter().map(|&p| dist.distance(p)).collect();
    skel.correspondence = clusters.of_point.iter().map(|c| c.map(|c| new_id[target[c as usize] as usize])).collect();
    Built {
        skeleton: skel,
        n_clusters: clusters.centres.len(),
        n_links_raw: raw.links.len(),
        n_links: links.links.len(),
        prune: prune_stats,
    }
}

/// Moved attachments are drawn straight (see `build_skeleton`); on a closed
/// mesh (`inside_test` given) one whose segment would leave the solid (a
/// limb entering a curved body) goes back to the link it replaced. Returns
/// the links and which are straight.
fn keep_straight_links_inside(
    inside_test: Option<&rbfskel_mesh::inside::InsideTest>,
    centres: &[DVec3],
    g: connect::ClusterGraph,
    was: Vec<Option<[u32; 2]>>,
    step: f64,
) -> (connect::ClusterGraph, Vec<bool>) {
    let moved: Vec<usize> = (0..g.links.len()).filter(|&k| was[k].is_some()).collect();
    let mut exits = vec![false; g.links.len()];
    if let (Some(test), false) = (inside_test, moved.is_empty()) {
        let sub = connect::ClusterGraph {
            links: moved.iter().map(|&k| g.links[k]).collect(),
            support: moved.iter().map(|&k| g.support[k]).collect(),
        };
        let (pts, ranges) = connect::link_samples(centres, &sub, step);
        let inside = test.flags(&pts);
        for (&k, r) in moved.iter().zip(ranges) {
            exits[k] = !inside[r].iter().all(|&b| b);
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
        connect::ClusterGraph { links: out.iter().map(|x| x.0).collect(), support: out.iter().map(|x| x.1).collect() },
        out.iter().map(|x| x.2).collect(),
    )
}
