//! The skeleton stage of a run: from the converged ascents to the
//! finished skeleton in the input's coordinates (clusters, links, pruning,
//! attachments, snakes, centring).

use crate::{Params, Resolved};
use glam::DVec3;
use rayon::prelude::*;
use rbfskel_field::Field;
use rbfskel_mesh::bodies::Bodies;
use rbfskel_mesh::spatial::SurfaceDistance;
use rbfskel_mesh::{Components, CubeMesh, EdgeTopology};
use rbfskel_skeleton::centre::{self, SurfaceSamples};
use rbfskel_skeleton::cluster;
use rbfskel_skeleton::prune::{PruneParams, PruneStats};
use rbfskel_skeleton::snake::SnakeParams;
use rbfskel_skeleton::{connect, prune, shrink, Skeleton};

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
    /// Vertices whose ascent reached no cluster, mapped to their nearest
    /// neighbour's node.
    pub n_mapped_by_neighbour: usize,
    /// Clusters dropped because they lay outside the solid.
    pub n_clusters_outside: usize,
    /// The loops each body's skeleton may keep ([`loops_of_bodies`]).
    pub max_loops: Vec<Option<usize>>,
}

/// Builds the skeleton from the ascents `shrunk` of the vertices of
/// `prepared.cube`: each step a call into `rbfskel_skeleton`.
pub(crate) fn build(
    field: &dyn Field,
    prepared: &CubeMesh,
    comps: &Components,
    bodies: &Bodies,
    shrunk: &shrink::Shrunk,
    params: &Params,
    resolved: &Resolved,
) -> Built {
    let cube = &prepared.cube;
    let et = EdgeTopology::of(cube);
    // Distances are to the solid's surface: without the faces buried in
    // another part of a body, which are inside it.
    let boundary = bodies.solid_surface(cube);
    let surface = boundary.as_ref().unwrap_or(cube);
    let dist = SurfaceDistance::new(surface);
    let distance = |p: DVec3| dist.distance(p);
    let converged: Vec<bool> = shrunk.outcome.iter().map(|o| *o == shrink::Outcome::Converged).collect();
    let mut clusters =
        cluster::cluster(&shrunk.positions, &shrunk.values, &converged, &bodies.vertex_body, resolved.cluster_range);
    let samples = params.centre.enabled.then(|| {
        let on_surface: Vec<DVec3> = match &boundary {
            None => cube.positions().to_vec(),
            Some(_) => (0..cube.n_vertices()).filter(|&v| !bodies.buried[v]).map(|v| cube.positions()[v]).collect(),
        };
        SurfaceSamples::new(&on_surface, params.centre.sample_spacing)
    });
    // The clusters climb to the inscribed balls' centres before they are
    // linked and pruned, so cycles, depth and spurs are judged on the
    // shape's own ridge, not where a thick part's plateau scattered them.
    let mut field_places = samples.as_ref().filter(|_| params.centre.clusters).map(|samples| {
        let moved = centre::centre(&clusters.centres, &[], &[], samples, &distance, &params.centre);
        std::mem::replace(&mut clusters.centres, moved)
    });
    // The solid by winding number, indexed once for every inside test
    // below: it holds for open surfaces and overlapping bodies too.
    // A wall inside the solid would split it: the winding number is ½
    // just beside it on one side.
    let inside = rbfskel_mesh::inside::InsideTest::new(if bodies.wall.is_empty() { cube } else { surface });
    let n_outside = keep_clusters_inside(&mut clusters, &mut field_places, &inside);
    let min_value = 0.5 * params.fit.constraints.inner_value;
    let (raw, graph) = connect::link_clusters(
        field,
        &clusters.centres,
        &clusters.of_point,
        &et.edges,
        &inside,
        params.shrink.step,
        min_value,
    );
    let radius: Vec<f64> = clusters.centres.par_iter().map(|&c| distance(c)).collect();
    // The genus is the solid's: a shell buried inside another or a wall
    // inside one is no part of its boundary.
    let max_loops = match boundary.as_ref() {
        None => loops_of_bodies(bodies, comps, cube.triangles(), &et),
        Some(solid) => loops_of_bodies(bodies, &Components::of(solid), solid.triangles(), &EdgeTopology::of(solid)),
    };
    let (kept, prune_stats) = prune_clusters(&clusters, &radius, &graph, bodies, &max_loops, &dist, params, resolved);
    let prune::Kept { centres: mut kept_centres, radius: mut kept_radius, links, cluster, node_of_cluster } = kept;
    if let Some(field_places) = &field_places {
        let places: Vec<DVec3> = cluster.iter().map(|&c| field_places[c]).collect();
        let hold = params.centre.leaf_hold;
        centre::restore_near_junctions(&mut kept_centres, &mut kept_radius, &links.links, &places, &distance, hold);
    }
    // Limbs join the body where their axis, continued, meets it.
    let (links, straight) = if params.straighten.enabled {
        let (moved, was) = connect::straighten_attachments(
            &kept_centres,
            &kept_radius,
            &links,
            resolved.attach_reach,
            &params.straighten,
        );
        connect::keep_straight_links_inside(&inside, &kept_centres, moved, was, params.shrink.step)
    } else {
        let n = links.links.len();
        (links, vec![false; n])
    };
    if params.extend.enabled {
        let closest = |p| dist.closest(p);
        let (reach, step) = (resolved.attach_reach, resolved.extend_step);
        kept_centres =
            connect::extend_leaves_inside(&kept_centres, &links, reach, step, &closest, &inside, &params.extend);
    }
    let snake_params = SnakeParams { spacing: resolved.snake_spacing, ..params.snake };
    let (mut skel, on_straight) =
        connect::build_skeleton(field, &kept_centres, &links, &straight, &snake_params, &inside);
    if let Some(samples) = &samples {
        let moved = centre::centre(&skel.nodes, &skel.edges, &on_straight, samples, &distance, &params.centre);
        // Centring climbs the unsigned distance to the surface, which
        // outside a thin part rises away from it: a node it takes out of
        // the solid stays where it was.
        let ok = inside.flags(&moved);
        for ((node, m), ok) in skel.nodes.iter_mut().zip(moved).zip(ok) {
            if ok {
                *node = m;
            }
        }
    }
    drop(inside);
    // The normalisation is a similarity: cube distances scale to the
    // input's, and the cube's surface index is already built.
    skel.radius = skel.nodes.par_iter().map(|&p| dist.distance(p) * prepared.normalization.scale).collect();
    for p in &mut skel.nodes {
        *p = prepared.normalization.from_cube(*p);
    }
    skel.correspondence = clusters.of_point.iter().map(|c| c.map(|c| node_of_cluster[c as usize])).collect();
    let n_mapped_by_neighbour = connect::map_every_vertex(&et.edges, &mut skel.correspondence);
    Built {
        skeleton: skel,
        n_clusters: clusters.centres.len(),
        n_links_raw: raw.links.len(),
        n_links: links.links.len(),
        prune: prune_stats,
        n_mapped_by_neighbour,
        n_clusters_outside: n_outside,
        max_loops,
    }
}

/// Drops the clusters outside the solid: a maximum of the field past an
/// opening of the surface, or beyond a part thinner than the field
/// resolves, is not a point of the skeleton. A cluster that centring took
/// outside goes back to its place in the field first, if that is inside.
/// Their vertices map to their neighbours' nodes later. Returns how many
/// were dropped.
fn keep_clusters_inside(
    clusters: &mut cluster::Clusters,
    field_places: &mut Option<Vec<DVec3>>,
    inside: &rbfskel_mesh::inside::InsideTest,
) -> usize {
    let mut ok = inside.flags(&clusters.centres);
    if let Some(places) = field_places.as_ref() {
        let back: Vec<usize> = (0..ok.len()).filter(|&c| !ok[c]).collect();
        let back_ok = inside.flags(&back.iter().map(|&c| places[c]).collect::<Vec<_>>());
        for (&c, b) in back.iter().zip(back_ok) {
            if b {
                clusters.centres[c] = places[c];
                ok[c] = true;
            }
        }
    }
    let dropped = ok.iter().filter(|&&b| !b).count();
    if dropped > 0 {
        let old = clusters.retain(&ok);
        if let Some(places) = field_places.as_mut() {
            *places = old.iter().map(|&o| places[o as usize]).collect();
        }
    }
    dropped
}

/// Prunes the cluster graph: each cluster judged in its component, with
/// its radius and, for sheets, its reach across the sheet.
#[allow(clippy::too_many_arguments)]
fn prune_clusters(
    clusters: &cluster::Clusters,
    radius: &[f64],
    graph: &connect::ClusterGraph,
    bodies: &Bodies,
    max_loops: &[Option<usize>],
    dist: &SurfaceDistance,
    params: &Params,
    resolved: &Resolved,
) -> (prune::Kept, PruneStats) {
    let mut group = vec![0u32; clusters.centres.len()];
    for (v, c) in clusters.of_point.iter().enumerate() {
        if let Some(c) = c {
            group[*c as usize] = bodies.vertex_body[v];
        }
    }
    let reach: Vec<f64> = if params.prune.enabled {
        let closest = |p| dist.closest(p);
        clusters.centres.par_iter().map(|&c| prune::sheet_reach(c, &closest, &params.prune.reach)).collect()
    } else {
        radius.to_vec()
    };
    let prune_params = PruneParams { min_length: resolved.min_branch_length, ..params.prune };
    let (pruned, target, stats) =
        prune::prune_with_reach(&clusters.centres, radius, &reach, &group, max_loops, graph, &prune_params);
    (prune::keep(&clusters.centres, radius, &pruned, &target), stats)
}

/// The loops each body's skeleton may keep, from the solid's surface
/// (`surface`, its components `solid`: the mesh without the faces buried
/// in the solid, so a shell or a wall inside it does not hide its genus).
/// A body bounded by one component: its genus with its holes capped
/// (`Components::capped_genus`). A body bounded by several closed ones (a
/// hollow ball, a part with cavities): their genera summed, since a solid
/// has half as many independent loops as its boundary. None known
/// (`None`) for shells passing through each other, whose union's genus
/// their cut-open pieces do not give.
fn loops_of_bodies(bodies: &Bodies, solid: &Components, surface: &[[u32; 3]], et: &EdgeTopology) -> Vec<Option<usize>> {
    let genus = solid.capped_genus(surface, et);
    let closed: Vec<bool> = solid.euler(surface, et).iter().map(|e| e.closed).collect();
    // The body of each component of the solid's surface.
    let mut body_of = vec![u32::MAX; solid.count];
    for (v, &c) in solid.vertex_label.iter().enumerate() {
        if c != u32::MAX && body_of[c as usize] == u32::MAX {
            body_of[c as usize] = bodies.vertex_body[v];
        }
    }
    let mut parts = vec![Vec::new(); bodies.count];
    for (c, &b) in body_of.iter().enumerate() {
        parts[b as usize].push(c);
    }
    parts
        .iter()
        .map(|cs| match cs.as_slice() {
            [] => None,
            [c] => genus[*c],
            cs if cs.iter().all(|&c| closed[c]) => cs.iter().map(|&c| genus[c]).sum(),
            _ => None,
        })
        .collect()
}
