//! The skeleton stage of a run: from the converged ascents to the
//! finished skeleton in the input's coordinates (clusters, links, pruning,
//! attachments, snakes, centring).

use crate::{Params, Resolved};
use glam::DVec3;
use rayon::prelude::*;
use rbfskel_field::Field;
use rbfskel_mesh::bodies::Bodies;
use rbfskel_mesh::spatial::SurfaceDistance;
use rbfskel_mesh::{Components, CubeMesh, EdgeTopology, TriMesh};
use rbfskel_skeleton::centre::{self, SurfaceSamples};
use rbfskel_skeleton::cluster;
use rbfskel_skeleton::prune::{PruneParams, PruneStats};
use rbfskel_skeleton::snake::SnakeParams;
use rbfskel_skeleton::{bridge, connect, prune, sheets, shrink, trace, Skeleton};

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
    /// Links added between the pieces of a body: straight segments
    /// (`connect::join_body_pieces`), and bridges along the surface
    /// (`bridge::bridge_body_pieces`).
    pub n_joins: (usize, usize),
    /// What the clean-up removed.
    pub prune: PruneStats,
    /// Vertices whose ascent reached no cluster, mapped to their nearest
    /// neighbour's node.
    pub n_mapped_by_neighbour: usize,
    /// Clusters dropped because they lay outside the solid.
    pub n_clusters_outside: usize,
    /// Clusters at a part's wall moved onto its axis ([`centre::onto_axis`]).
    pub n_clusters_onto_axis: usize,
    /// Clusters of flat parts moved to the middle of their width
    /// ([`sheets::centre_flat`]), before those that met were merged.
    pub n_clusters_centred_flat: usize,
    /// Leaves traced on along their tubes ([`trace::trace_leaves`]).
    pub n_leaves_traced: usize,
    /// The loops each body's skeleton may keep ([`loops_of_bodies`]).
    pub max_loops: Vec<Option<usize>>,
}

/// Builds the skeleton from the ascents `shrunk` of the vertices of
/// `prepared.cube` (its components `comps`, edges `et` and bodies):
/// each step a call into `rbfskel_skeleton`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn build(
    field: &dyn Field,
    prepared: &CubeMesh,
    comps: &Components,
    et: &EdgeTopology,
    bodies: &Bodies,
    shrunk: &shrink::Shrunk,
    normals: &[DVec3],
    params: &Params,
    resolved: &Resolved,
) -> Built {
    let cube = &prepared.cube;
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
    // Over the unsplit triangles where the mesh was split: the same
    // solid, and a tree whose near field holds fewer triangles.
    let solid_mesh = if bodies.wall.is_empty() { cube } else { surface };
    let solid_triangles = match &prepared.coarse {
        Some(coarse) if bodies.wall.is_empty() => coarse.as_slice(),
        _ => solid_mesh.triangles(),
    };
    let inside = rbfskel_mesh::inside::InsideTest::of_triangles(cube.positions(), solid_triangles);
    let n_outside = keep_clusters_inside(&mut clusters, &mut field_places, &inside);
    // The centre of the inscribed ball at surface point `q` with outward
    // normal `n`, and its radius (at most `max_r`), where that centre is
    // inside.
    let ball_within = |q: DVec3, n: DVec3, max_r: f64| {
        let r = dist.inscribed_radius_exact(q, n, max_r);
        let c = q - r * n;
        (n.is_finite() && n != DVec3::ZERO && inside.winding(c) > 0.5).then_some((c, r))
    };
    let ball = |q: DVec3, n: DVec3| ball_within(q, n, 1.0);
    let ball_centre = |q: DVec3, n: DVec3| ball(q, n).map(|(c, _)| c);
    // A sheet's reach across and the traces' steps on exact distances: read
    // round the nearest vertices, a step among long triangles can cross the
    // wall.
    let closest = |p| dist.closest_exact(p);
    let across = |p| prune::sheet_reach(p, &closest, &params.prune.reach);
    // A maximum at a part's wall is no medial point: it goes to the centre
    // of the ball it sits in.
    let n_onto_axis = {
        let to = centre::onto_axis(
            &clusters.centres,
            &closest,
            &ball_within,
            &|p| inside.winding(p) > 0.5,
            centre::WALL_SHARE,
        );
        let mut moved = 0;
        for (c, m) in to.into_iter().enumerate() {
            if let Some(m) = m {
                clusters.centres[c] = m;
                if let Some(places) = field_places.as_mut() {
                    places[c] = m;
                }
                moved += 1;
            }
        }
        moved
    };
    // A flat part's maxima lie along its medial sheet's rims: each goes to
    // the middle of the part's width, and those that meet there merge, so
    // the links run along the midline.
    let n_centred_flat = if params.centre.clusters && params.centre.flat {
        let near = |c: DVec3, reach: f64| -> Vec<DVec3> {
            dist.vertices_within(c, reach).iter().map(|&(v, _)| surface.positions()[v]).collect()
        };
        let to = sheets::centre_flat(
            &clusters.centres,
            &near,
            &closest,
            &distance,
            &|p| inside.winding(p) > 0.5,
            params.prune.reach.cap,
        );
        let mut moved = 0;
        for (c, to) in to.iter().enumerate() {
            if let Some(to) = to {
                if let Some(places) = field_places.as_mut() {
                    places[c] += *to - clusters.centres[c];
                }
                clusters.centres[c] = *to;
                moved += 1;
            }
        }
        if moved > 0 {
            let group = clusters.groups(&bodies.vertex_body);
            let sizes = clusters.size.clone();
            let moved: Vec<bool> = to.iter().map(Option::is_some).collect();
            let new = clusters.merge_within(&group, &moved, sheets::MERGE_RANGES * resolved.cluster_range);
            if let Some(places) = field_places.as_mut() {
                *places = cluster::merged_means(places, &sizes, &new, clusters.centres.len());
            }
        }
        moved
    } else {
        0
    };
    let min_value = 0.5 * params.fit.constraints.inner_value;
    // Clusters are linked where their vertices are neighbours on the
    // solid's surface: along mesh edges, and across the seams where one
    // part enters another. A seam's ends are the vertices nearest the
    // crossing, whose climbs fail most often, so each end stands for the
    // nearest vertex along its part's edges that reached a cluster; the
    // pairs enter the graph as extra vertices joined by an edge.
    let (edges, cluster_of): Linked = if bodies.seams.is_empty() {
        ((&et.edges[..]).into(), (&clusters.of_point[..]).into())
    } else {
        let mut nearest = clusters.of_point.clone();
        connect::map_every_vertex(&et.edges, &mut nearest);
        let n = nearest.len() as u32;
        let mut of = clusters.of_point.clone();
        let mut edges = et.edges.clone();
        for (k, &[u, w]) in bodies.seams.iter().enumerate() {
            of.extend([nearest[u as usize], nearest[w as usize]]);
            edges.push([n + 2 * k as u32, n + 2 * k as u32 + 1]);
        }
        (edges.into(), of.into())
    };
    let (raw, graph) =
        connect::link_clusters(field, &clusters.centres, &cluster_of, &edges, &inside, params.shrink.step, min_value);
    // A body is one solid: the pieces the links left apart are joined.
    let mut group = clusters.groups(&bodies.vertex_body);
    let (graph, n_straight) = connect::join_body_pieces(&clusters.centres, &graph, &group, &inside, params.shrink.step);
    // A limb's end whose straight segment to the part it meets cuts the
    // crease goes on along its own axis first.
    let (graph, n_along) = bridge::bridge_along_ends(
        &mut clusters,
        &graph,
        cube.positions(),
        &bodies.vertex_body,
        &|pts| inside.flags(pts),
        params.shrink.step,
    );
    let n_joined = n_straight + n_along;
    // What straight segments could not join is bridged along the surface,
    // through the medial points of the vertices between the pieces.
    let surface_edges: std::borrow::Cow<[[u32; 2]]> = if bodies.seams.is_empty() {
        (&et.edges[..]).into()
    } else {
        et.edges.iter().chain(&bodies.seams).copied().collect::<Vec<_>>().into()
    };
    let lift = |v: u32| ball_centre(cube.positions()[v as usize], normals[v as usize]);
    let on = bridge::Surface { positions: cube.positions(), edges: &surface_edges, vertex_body: &bodies.vertex_body };
    let (graph, n_bridges) = bridge::bridge_body_pieces(
        &mut clusters,
        &graph,
        &on,
        &lift,
        &|pts| inside.flags(pts),
        params.shrink.step,
        resolved.cluster_range,
    );
    if let Some(places) = field_places.as_mut() {
        places.extend_from_slice(&clusters.centres[places.len()..]);
    }
    if n_along + n_bridges > 0 {
        group = clusters.groups(&bodies.vertex_body);
    }
    let radius: Vec<f64> = clusters.centres.par_iter().map(|&c| distance(c)).collect();
    // The genus is the solid's: a shell buried inside another or a wall
    // inside one is no part of its boundary.
    let mut max_loops = match boundary.as_ref() {
        None => loops_of_bodies(cube, bodies, comps, comps, cube.triangles(), et, et),
        Some(solid) => loops_of_bodies(
            cube,
            bodies,
            comps,
            &Components::of(solid),
            solid.triangles(),
            &EdgeTopology::of(solid),
            et,
        ),
    };
    let floor = params.fit.constraints.offset;
    loops_from_grid(&mut max_loops, solid_triangles, &inside, cube, bodies, &radius, &group, floor);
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
    // The centre of the inscribed ball under a point, inside or out.
    let medial = |m: DVec3| {
        let (q, d) = dist.closest_exact(m)?;
        let into = if inside.winding(m) > 0.5 { q - m } else { m - q };
        ball_centre(q, (into / d).try_normalize()?)
    };
    let snake_params = SnakeParams { spacing: resolved.snake_spacing, ..params.snake };
    let (mut skel, on_straight) = connect::build_skeleton(
        field,
        &kept_centres,
        &links,
        &straight,
        &snake_params,
        &connect::Solid { inside: &inside, distance: &distance, medial: &medial },
    );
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
        // Bends drawn by chords coarser than they are thick get more
        // nodes, centred like the rest (the old ones held).
        for _ in 0..BEND_PASSES {
            let old = skel.nodes.len();
            let added = centre::split_coarse_bends(
                &mut skel.nodes,
                &mut skel.edges,
                &distance,
                &across,
                BEND_SAGITTA,
                BEND_TUBE_REACH,
            );
            if added == 0 {
                break;
            }
            skel.is_maximum.resize(skel.nodes.len(), false);
            let held: Vec<bool> = (0..skel.nodes.len()).map(|i| i < old).collect();
            let moved = centre::centre(&skel.nodes, &skel.edges, &held, samples, &distance, &params.centre);
            // A new node left on a chord that cuts out of the solid, which
            // centring did not take back in, goes to the centre of the
            // inscribed ball under it, if that is inside: no node of the
            // skeleton is outside the solid.
            let is_inside = |p: DVec3| inside.winding(p) > 0.5;
            let ok = inside.flags(&moved[old..]);
            for (i, ok) in (old..skel.nodes.len()).zip(ok) {
                if ok {
                    skel.nodes[i] = moved[i];
                } else if !is_inside(skel.nodes[i]) {
                    if let Some(m) = medial(skel.nodes[i]).filter(|&m| is_inside(m)) {
                        skel.nodes[i] = m;
                    }
                }
            }
        }
    }
    // A leaf in a tube thinner than the field resolves goes on to the
    // tube's end, along the centres of its inscribed balls.
    let n_traced = {
        let traced = trace::trace_leaves(
            &skel.nodes,
            &skel.edges,
            resolved.attach_reach,
            resolved.snake_spacing,
            &trace::Medial { closest: &closest, ball: &ball, across: &across },
            &params.trace,
        );
        trace::attach(&mut skel.nodes, &mut skel.edges, &traced);
        skel.is_maximum.resize(skel.nodes.len(), false);
        traced.len()
    };
    // A chord that still leaves the solid (across a fork of tubes thinner
    // than the snake spacing) is split onto the axis at its middle.
    for _ in 0..EXIT_PASSES {
        let added = centre::split_exits(
            &mut skel.nodes,
            &mut skel.edges,
            &distance,
            &|pts| inside.flags(pts),
            &medial,
            params.shrink.step,
        );
        if added == 0 {
            break;
        }
        skel.is_maximum.resize(skel.nodes.len(), false);
    }
    // A chord still leaving the solid where split_exits could not take it
    // in (a limb's end to a body's centre, across the crease) is drawn
    // along the limb's axis into the body.
    if connect::bend_exiting_edges(
        &mut skel.nodes,
        &mut skel.edges,
        resolved.snake_spacing,
        &|pts| inside.flags(pts),
        &distance,
    ) > 0
    {
        skel.is_maximum.resize(skel.nodes.len(), false);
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
        n_joins: (n_joined, n_bridges),
        prune: prune_stats,
        n_mapped_by_neighbour,
        n_clusters_outside: n_outside,
        n_clusters_onto_axis: n_onto_axis,
        n_clusters_centred_flat: n_centred_flat,
        n_leaves_traced: n_traced,
        max_loops,
    }
}

/// The vertex pairs clusters are linked through, and the cluster of each
/// vertex: the mesh's own, or with the seams' pairs added as extra
/// vertices.
type Linked<'a> = (std::borrow::Cow<'a, [[u32; 2]]>, std::borrow::Cow<'a, [Option<u32>]>);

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
    let group = clusters.groups(&bodies.vertex_body);
    let reach: Vec<f64> = if params.prune.enabled {
        // Sphere-traced: with the distance read round the nearest vertices,
        // a ray among long triangles stepped through the wall and the reach
        // ran to its cap (data/hard/vessel_tree.ply).
        let closest = |p| dist.closest_exact(p);
        clusters.centres.par_iter().map(|&c| prune::sheet_reach_along(c, &closest, &params.prune.reach)).collect()
    } else {
        radius.to_vec()
    };
    let prune_params = PruneParams { min_length: resolved.min_branch_length, ..params.prune };
    let (pruned, target, stats) =
        prune::prune_with_reach(&clusters.centres, radius, &reach, &group, max_loops, graph, &prune_params);
    (prune::keep(&clusters.centres, radius, &pruned, &target), stats)
}

/// How far inside a bend's axis its chords may cut, as a share of the
/// distance to the surface (`centre::split_coarse_bends`). See
/// docs/TUNING.md, "Bends drawn finer than the snake spacing".
pub const BEND_SAGITTA: f64 = 0.1;

/// A bend is split only in a tube: where the solid reaches across the
/// curve at most this many times the distance to the surface (a sheet
/// reaches to its rim).
pub const BEND_TUBE_REACH: f64 = 1.5;

/// Rounds of bend splitting, each halving the chords it splits.
pub const BEND_PASSES: usize = 3;

/// Rounds of [`centre::split_exits`], each halving the chords that leave
/// the solid.
pub const EXIT_PASSES: usize = 3;

/// A grid cell for [`loops_from_grid`], in skeleton radii: the thinnest
/// parts' radius ([`GRID_RADIUS_SHARE`] of the body's clusters are
/// thinner) times this, so such a part is two cells thick and keeps its
/// loops. See docs/TUNING.md, "Loops of a solid its surface does not
/// tell".
pub const GRID_CELL_RADII: f64 = 1.0;

/// The share of a body's clusters thinner than the radius that sets its
/// grid cell: the thin end of its parts, not one stray cluster by the
/// surface.
pub const GRID_RADIUS_SHARE: f64 = 0.05;

/// Fills in the loops of the bodies whose surface tells none (non-manifold
/// where parts were welded, parts meeting in a plane, open shells
/// touching) from a voxel grid of the solid ([`rbfskel_mesh::voxel`]),
/// whose Betti numbers are exact for the cells: without a bound, a sheet's
/// cluster graph keeps every cycle of its mesh. A body of several parts
/// keeps the larger of the two counts: the glued surface's misses handles
/// where parts end buried near another's far side (a wheel's spokes in its
/// rim), the grid's a part thinner than a cell; a bound too high only
/// leaves loops to the other pruning rules. `solid` are the triangles of
/// `inside` (over `cube`'s vertices); `radius` and `group` the clusters' radii and bodies; `floor`
/// the thinnest radius a cell follows (the normal offset: clusters by the
/// surface at a junction or a bar's end read radii of a thousandth, and
/// no thinner part is a cross-section the field resolves).
#[allow(clippy::too_many_arguments)]
fn loops_from_grid(
    max_loops: &mut [Option<usize>],
    solid: &[[u32; 3]],
    inside: &rbfskel_mesh::inside::InsideTest,
    cube: &TriMesh,
    bodies: &Bodies,
    radius: &[f64],
    group: &[u32],
    floor: f64,
) {
    let needed: Vec<bool> = max_loops.iter().zip(&bodies.n_components).map(|(l, &n)| l.is_none() || n > 1).collect();
    if !needed.contains(&true) {
        return;
    }
    // The radii and vertices of the bodies that need a grid, in one pass
    // each: a scene of many such bodies stays linear.
    let mut radii: Vec<Vec<f64>> = vec![Vec::new(); max_loops.len()];
    for (&r, &g) in radius.iter().zip(group) {
        if needed[g as usize] && r > 0.0 {
            radii[g as usize].push(r);
        }
    }
    let mut probes: Vec<Vec<DVec3>> = vec![Vec::new(); max_loops.len()];
    for (&b, &p) in bodies.vertex_body.iter().zip(cube.positions()) {
        if b != u32::MAX && needed[b as usize] {
            probes[b as usize].push(p);
        }
    }
    for (b, loops) in max_loops.iter_mut().enumerate() {
        let (radii, probes) = (&mut radii[b], &probes[b]);
        if !needed[b] || radii.is_empty() {
            continue;
        }
        radii.sort_by(f64::total_cmp);
        let thin = radii[((radii.len() - 1) as f64 * GRID_RADIUS_SHARE) as usize].max(floor);
        let (lo, hi) = probes.iter().fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(l, h), &p| (l.min(p), h.max(p)));
        let grid = rbfskel_mesh::voxel::SolidGrid::new(cube.positions(), solid, inside, lo, hi, GRID_CELL_RADII * thin);
        let counted: usize = grid.pieces(probes).iter().filter(|p| !p.probes.is_empty()).map(|p| p.loops).sum();
        *loops = Some(loops.map_or(counted, |l| l.max(counted)));
    }
}

/// The loops each body's skeleton may keep, from the solid's surface
/// (`surface`, its components `solid`, its edges `et`: the mesh without
/// the faces buried in the solid, so a shell or a wall inside it does not
/// hide its genus; `whole` the edges of `mesh`, the mesh it was cut from,
/// whose components are `comps`).
///
/// A body bounded by one component: its genus with its holes capped
/// (`Components::capped_genus`). A body bounded by several closed ones (a
/// hollow ball, a part with cavities): their genera summed, since a solid
/// has half as many independent loops as its boundary. A body of parts
/// passing through each other: its surface is the parts' exposed pieces
/// glued along the curves where they cross, and a curve has χ = 0, so its
/// χ is the exposed pieces' summed, each with its own holes capped and
/// its cuts left open; its genus is (2 − χ)/2. A part that crosses
/// another between its vertices shows no cut of its own, only the other
/// part's cut loops around it: its buried regions are then found from
/// those loops (two loops whose centres are joined by a segment inside the
/// part bound one region: a leg through a plate), each a region of genus
/// 0 with b loops (χ = 2 − b) taken off its χ. Where χ comes out odd the
/// genus is rounded up: more loops allowed, never a real one opened.
/// `None` (no bound) where the pieces are non-manifold or show no cut at
/// all (open shells merely touching).
fn loops_of_bodies(
    mesh: &TriMesh,
    bodies: &Bodies,
    comps: &Components,
    solid: &Components,
    surface: &[[u32; 3]],
    et: &EdgeTopology,
    whole: &EdgeTopology,
) -> Vec<Option<usize>> {
    let genus = solid.capped_genus(surface, et);
    let euler = solid.euler(surface, et);
    // The cut loops of each piece: the part (component of `mesh`) holding
    // each, and its centre.
    let mut cuts: Vec<Vec<(u32, DVec3)>> = vec![Vec::new(); solid.count];
    if !bodies.holder.is_empty() {
        let pos = mesh.positions();
        for (piece, walk) in solid.cut_loops(surface, et, whole) {
            let h = bodies.holder[walk[0] as usize];
            if h != u32::MAX {
                let centre = walk.iter().map(|&v| pos[v as usize]).sum::<DVec3>() / walk.len() as f64;
                cuts[piece as usize].push((h, centre));
            }
        }
    }
    // The body and the part of each component of the solid's surface.
    let mut body_of = vec![u32::MAX; solid.count];
    let mut part_of = vec![u32::MAX; solid.count];
    for (v, &c) in solid.vertex_label.iter().enumerate() {
        if c != u32::MAX && body_of[c as usize] == u32::MAX {
            body_of[c as usize] = bodies.vertex_body[v];
            part_of[c as usize] = comps.vertex_label[v];
        }
    }
    let mut parts = vec![Vec::new(); bodies.count];
    for (c, &b) in body_of.iter().enumerate() {
        parts[b as usize].push(c);
    }
    let glued = |cs: &[usize]| -> Option<usize> {
        // The cut loops each part holds: the part cut, and the loop's centre.
        let mut held: std::collections::BTreeMap<u32, Vec<(u32, DVec3)>> = std::collections::BTreeMap::new();
        for &c in cs {
            for &(h, centre) in &cuts[c] {
                held.entry(h).or_default().push((part_of[c], centre));
            }
        }
        let part_triangles = |part: u32| {
            mesh.triangles().iter().zip(&comps.triangle_label).filter(move |&(_, &l)| l == part).map(|(t, _)| *t)
        };
        let solid_of = |part: u32| {
            let tris: Vec<[u32; 3]> = part_triangles(part).collect();
            rbfskel_mesh::inside::InsideTest::of_triangles(mesh.positions(), &tris)
        };
        if held.is_empty() {
            return None;
        }
        let cut_parts: std::collections::BTreeSet<u32> =
            cs.iter().filter(|&&c| !cuts[c].is_empty()).map(|&c| part_of[c]).collect();
        let (mut chi, mut shells_genus) = (0i64, 0usize);
        for &c in cs {
            let (e, g) = (&euler[c], genus[c]?);
            let holds = held.contains_key(&part_of[c]);
            if e.closed && !holds {
                // A shell of its own: a cavity's wall.
                shells_genus += g;
            } else if e.closed && cut_parts.contains(&part_of[c]) {
                // Seen cut elsewhere: its pieces are counted there.
                chi += e.chi;
            } else if e.closed {
                // Uncut: its buried regions from the loops around it. Two
                // loops on the same part bound one region when this part's
                // surface runs from one to the other inside that part: the
                // points of its surface nearest the segment between the
                // loops' centres are inside it, as a leg's are along the
                // plate it crosses; the bar a ring dips through, from the
                // ring's entry to its exit, is not.
                let loops = &held[&part_of[c]];
                let own = TriMesh::new(
                    mesh.positions().to_vec(),
                    part_triangles(part_of[c]).map(|t| t.map(u64::from)).collect(),
                )
                .ok()?
                .0;
                let own = SurfaceDistance::new(&own);
                let mut other = std::collections::BTreeMap::new();
                let mut region: Vec<u32> = (0..loops.len() as u32).collect();
                for i in 0..loops.len() {
                    for j in i + 1..loops.len() {
                        let ((a, p), (b, q)) = (loops[i], loops[j]);
                        if a != b {
                            continue;
                        }
                        let near: Option<Vec<DVec3>> =
                            (1..8).map(|k| own.closest(p.lerp(q, k as f64 / 8.0)).map(|(x, _)| x)).collect();
                        let cut = other.entry(a).or_insert_with(|| solid_of(a));
                        if near.is_some_and(|near| cut.flags(&near).iter().all(|&f| f)) {
                            rbfskel_skeleton::graph::paths::union(&mut region, i as u32, j as u32);
                        }
                    }
                }
                let mut sizes: std::collections::BTreeMap<u32, i64> = std::collections::BTreeMap::new();
                for i in 0..loops.len() as u32 {
                    *sizes.entry(rbfskel_mesh::union_find::find(&mut region, i)).or_default() += 1;
                }
                chi += e.chi - sizes.values().map(|b| 2 - b).sum::<i64>();
            } else if cuts[c].is_empty() {
                return None;
            } else {
                let own_holes = e.boundary_loops - cuts[c].len() as i64;
                chi += e.chi + own_holes;
            }
        }
        Some(usize::try_from((2 - chi + 1) / 2).unwrap_or(0) + shells_genus)
    };
    parts
        .iter()
        .map(|cs| match cs.as_slice() {
            [] => None,
            [c] => genus[*c],
            cs if cs.iter().all(|&c| euler[c].closed) && bodies.holder.is_empty() => cs.iter().map(|&c| genus[c]).sum(),
            cs => glued(cs),
        })
        .collect()
}
