//! Bodies at their own scale.
//!
//! All bodies of a mesh share one field, whose resolution (the RBF radius,
//! at least a tenth of a cube unit, and the sample spacing) follows the
//! whole mesh. A body much smaller than the mesh, a small bone beside a
//! femur, a screw beside a housing, is then thinner than the field can
//! resolve: its vertices find no maximum of their own and it gets no
//! skeleton, or one stray node. Such a body is skeletonised again on its
//! own, mapped into its own cube, where the field's resolution follows its
//! size; its skeleton replaces whatever the shared run gave it.
//!
//! A body below [`MIN_BODY_SHARE`] of the mesh's size (scanner debris, a
//! stray chip of a CAD export) is not worth a skeleton of its own and
//! would cost a whole run each: it gets one node at its centroid, and the
//! report counts it.
//!
//! A compact body (a cube, a ball) whose skeleton stays within its deepest
//! ball gets the same single node at any size, also when it is the mesh's
//! only body: the field's maxima scatter over a shell inside such a solid,
//! and their tangle is no shape a user can read.

use crate::{run, NoProgress, Params};
use glam::DVec3;
use rayon::prelude::*;
use rbfskel_mesh::bodies::Bodies;
use rbfskel_mesh::{Components, CubeMesh, TriMesh};
use rbfskel_skeleton::shrink::Outcome;
use rbfskel_skeleton::Skeleton;

/// Bodies with fewer nodes than this in the shared run are run again on
/// their own: none means the field missed the body, one that it saw only a
/// blob. A body that is truly a blob (a ball) gives one node again.
const FEW_NODES: usize = 2;

/// Bodies where more than this share of the ascents that started failed
/// (escaped or stalled) in the shared field are run again on their own,
/// whatever they got: the field was too coarse for them, and what it gave
/// them (a torus drawn as a segment) is not their shape.
pub(crate) const FAILED_SHARE: f64 = 0.25;

/// Bodies whose skeleton lacks loops are run again only below this share
/// of the whole mesh's bounding-box diagonal: a larger body's own cube is
/// nearly the shared one, and its run would cost a second whole run for
/// the same field.
const LOOPS_REDO_SHARE: f64 = 0.5;

/// Smallest body that gets a skeleton of its own, as a share of the
/// bounding-box diagonal of the whole mesh (dimensionless): a body whose
/// box diagonal is shorter gets a single node at its centroid.
pub const MIN_BODY_SHARE: f64 = 0.01;

/// What [`redo_small_bodies`] did.
#[derive(Clone, Debug, Default)]
pub(crate) struct Redone {
    /// Bodies skeletonised on their own.
    pub own_runs: usize,
    /// Of those, bodies whose own run found nothing either, given one
    /// node at their centroid.
    pub single_nodes: usize,
    /// Bodies below [`MIN_BODY_SHARE`], given one node at their centroid
    /// without a run of their own.
    pub below_minimum: usize,
    /// Compact bodies ([`is_compact`]), given one node at their centroid
    /// without a run of their own.
    pub compact: usize,
    /// The bodies whose skeleton is now their own run's, ascending: the
    /// shared field's failures there no longer say anything about the
    /// skeleton.
    pub replaced: Vec<usize>,
}

/// Runs each body that got fewer than [`FEW_NODES`] nodes, whose ascents
/// largely failed ([`FAILED_SHARE`]; `outcome` per vertex of
/// `prepared.cube`), or whose skeleton has fewer loops than its surface's
/// capped genus, again in its own cube and puts its skeleton in place
/// of the old one, so that every body ends with at least one node; a body
/// below [`MIN_BODY_SHARE`] gets one node at its centroid instead, whatever
/// the shared run gave it. `skel` is in the input's coordinates with its
/// vertex map over `prepared.cube`'s vertices; `max_loops` is each body's
/// capped genus, as the skeleton stage pruned to it.
pub(crate) fn redo_small_bodies(
    skel: &mut Skeleton,
    prepared: &CubeMesh,
    comps: &Components,
    bodies: &Bodies,
    outcome: &[Outcome],
    max_loops: &[Option<usize>],
    params: &Params,
) -> Redone {
    let mut done = Redone::default();
    // One body has no smaller body to redo; it may still be compact.
    let alone = bodies.count < 2;
    let mut nodes_of: Vec<Vec<u32>> = vec![Vec::new(); bodies.count];
    for (&b, c) in bodies.vertex_body.iter().zip(&skel.correspondence) {
        if let (true, Some(c)) = (b != u32::MAX, c) {
            nodes_of[b as usize].push(*c);
        }
    }
    for n in &mut nodes_of {
        n.sort_unstable();
        n.dedup();
    }
    // Ascents started and failed, per body.
    let mut tried = vec![(0usize, 0usize); bodies.count];
    for (&b, o) in bodies.vertex_body.iter().zip(outcome) {
        if let (Some(t), false) = (tried.get_mut(b as usize), *o == Outcome::Skipped) {
            t.0 += 1;
            t.1 += usize::from(*o != Outcome::Converged);
        }
    }
    let failed = |b: usize| tried[b].1 as f64 > FAILED_SHARE * tried[b].0 as f64;
    let cube = &prepared.cube;
    let share = size_shares(cube, bodies);
    let tiny: Vec<bool> = share.iter().map(|&s| s < MIN_BODY_SHARE).collect();
    let (label, n_labels) = skel.component_labels();
    let missing_loops = fewer_loops_than_genus(skel, &label, n_labels, &nodes_of, max_loops);
    let ball = round_bodies(skel, cube, bodies, &nodes_of, prepared);
    let within = within_deepest_ball(skel, &label, n_labels, &nodes_of);
    let small_redo = |b: usize| {
        !alone
            && (tiny[b]
                || (nodes_of[b].len() < FEW_NODES && !ball[b])
                || failed(b)
                || (missing_loops[b] && share[b] < LOOPS_REDO_SHARE))
    };
    // A body whose skeleton lies within its deepest ball is looked at only
    // to be given a point if it is compact.
    let redo = |b: usize| !bodies.sheet[b] && (small_redo(b) || within[b]);
    // Each body's triangles, gathered in one pass: scanning the whole mesh
    // per small body would make a scene of many small parts quadratic.
    let mut tris_of: Vec<Vec<[u32; 3]>> = vec![Vec::new(); bodies.count];
    for (t, &c) in cube.triangles().iter().zip(&comps.triangle_label) {
        let b = bodies.of_component[c as usize] as usize;
        if redo(b) {
            tris_of[b].push(*t);
        }
    }
    // A body's skeleton is every node of the components its vertices map
    // to: the snake points between its clusters are mapped to by none.
    let mut members: Vec<Vec<u32>> = vec![Vec::new(); n_labels];
    for (n, &l) in label.iter().enumerate() {
        members[l as usize].push(n as u32);
    }
    // The bodies' own runs are independent: in parallel, each body's result
    // kept in its place, so the order they finish in does not matter.
    let redone: Vec<(usize, Skeleton, Vec<u32>, Kind)> = (0..bodies.count)
        .into_par_iter()
        .filter(|&b| redo(b))
        .filter_map(|b| {
            let (sub, vertices) = cube.part(&tris_of[b]);
            let sub = sub?;
            let (own, kind) = if tiny[b] {
                (single_node(&sub), Kind::BelowMinimum)
            } else if is_compact(&sub) {
                (single_node(&sub), Kind::Compact)
            } else if !small_redo(b) {
                return None;
            } else {
                // Not split across thin parts: scaled to fill its own
                // cube, what is thin in it is the rim of a coarse flat
                // polyhedron (a bone of 16 vertices), whose split grew a
                // spur to every corner of its outline (docs/TUNING.md).
                let mut own = params.clone();
                own.fit.thin_split_max_triangles = 0;
                match run(&sub, &own, &NoProgress) {
                    Ok(out) if !out.skeleton.nodes.is_empty() => (out.skeleton, Kind::OwnRun),
                    _ => (single_node(&sub), Kind::OwnRunFoundNothing),
                }
            };
            Some((b, own, vertices, kind))
        })
        .collect();
    // Removed at the end, in one renumbering: removing them body by body
    // would shift the node numbers the later bodies' lists hold.
    let mut gone = Vec::new();
    for (b, own, vertices, kind) in redone {
        match kind {
            Kind::BelowMinimum => done.below_minimum += 1,
            Kind::OwnRun => {
                done.own_runs += 1;
                done.replaced.push(b);
            }
            Kind::OwnRunFoundNothing => {
                done.own_runs += 1;
                done.single_nodes += 1;
            }
            Kind::Compact => {
                done.compact += 1;
                done.replaced.push(b);
            }
        }
        gone.extend(components_of(&nodes_of[b], &label).into_iter().flat_map(|l| members[l as usize].iter().copied()));
        append(skel, own, &vertices, prepared);
    }
    gone.sort_unstable();
    remove_nodes(skel, &gone);
    done.replaced.sort_unstable();
    done
}

/// A body with one node whose inscribed ball reaches this share of its
/// farthest vertex is a ball (dimensionless): its node is its skeleton,
/// and a run on its own scale would find the same node again, at the cost
/// of a whole run (a scene of thirty balls spent 35 s on them). A ball
/// reads about 1, a cube 0.58, a 2:1 box 0.41, so anything less round is
/// still run again.
const ROUND_SHARE: f64 = 0.8;

/// Whether each body got a single node that is the centre of a ball
/// filling it ([`ROUND_SHARE`]).
fn round_bodies(
    skel: &Skeleton,
    cube: &TriMesh,
    bodies: &Bodies,
    nodes_of: &[Vec<u32>],
    prepared: &CubeMesh,
) -> Vec<bool> {
    let centre: Vec<Option<(DVec3, f64)>> = nodes_of
        .iter()
        .map(|n| match n.as_slice() {
            [k] if !skel.radius.is_empty() => {
                let k = *k as usize;
                let scale = prepared.normalization.scale;
                Some((prepared.normalization.to_cube(skel.nodes[k]), skel.radius[k] / scale))
            }
            _ => None,
        })
        .collect();
    let mut farthest = vec![0.0f64; bodies.count];
    for (v, &b) in bodies.vertex_body.iter().enumerate() {
        if let Some(Some((c, _))) = centre.get(b as usize) {
            farthest[b as usize] = farthest[b as usize].max(cube.positions()[v].distance(*c));
        }
    }
    centre.iter().zip(&farthest).map(|(c, &f)| c.is_some_and(|(_, r)| f > 0.0 && r >= ROUND_SHARE * f)).collect()
}

/// How far a body's skeleton may reach for [`within_deepest_ball`], as a
/// scale of its deepest node's ball (dimensionless). The scale axis's
/// measure of a branch's significance: a branch whose balls all lie
/// within the main ball scaled by it adds nothing a user can see. A cube's
/// or a squat cylinder's tangle (the field's maxima on a shell inside the
/// faces) reads 1.29-1.37, a 2:1:1 box's segment 2.0, a capsule's more
/// (docs/TUNING.md).
const WITHIN_SCALE: f64 = 1.5;

/// Whether each body's skeleton is one tree of two or more nodes whose
/// every ball lies within [`WITHIN_SCALE`] of the ball of its deepest node
/// (`|n - k| + r_n <= WITHIN_SCALE r_k`): nothing of it reaches out of
/// the body's middle. Such a body, if also compact ([`is_compact`]), is a
/// point.
fn within_deepest_ball(skel: &Skeleton, label: &[u32], n_labels: usize, nodes_of: &[Vec<u32>]) -> Vec<bool> {
    if skel.radius.len() != skel.nodes.len() {
        return vec![false; nodes_of.len()];
    }
    let mut size = vec![0usize; n_labels];
    for &l in label {
        size[l as usize] += 1;
    }
    let mut edges = vec![0usize; n_labels];
    for &[a, _] in &skel.edges {
        edges[label[a as usize] as usize] += 1;
    }
    let mut deepest: Vec<Option<usize>> = vec![None; n_labels];
    for (n, &l) in label.iter().enumerate() {
        let d = &mut deepest[l as usize];
        if d.is_none_or(|k| skel.radius[n] > skel.radius[k]) {
            *d = Some(n);
        }
    }
    let mut reach = vec![0.0f64; n_labels];
    for (n, &l) in label.iter().enumerate() {
        if let Some(k) = deepest[l as usize] {
            reach[l as usize] = reach[l as usize].max(skel.nodes[n].distance(skel.nodes[k]) + skel.radius[n]);
        }
    }
    nodes_of
        .iter()
        .map(|nodes| match components_of(nodes, label).as_slice() {
            [l] => {
                let l = *l as usize;
                let k = deepest[l].expect("a component has a node");
                size[l] >= 2 && edges[l] + 1 == size[l] && reach[l] <= WITHIN_SCALE * skel.radius[k]
            }
            _ => false,
        })
        .collect()
}

/// How a body redone got its new skeleton.
enum Kind {
    /// One node: the body is below [`MIN_BODY_SHARE`].
    BelowMinimum,
    /// Its own run.
    OwnRun,
    /// One node: its own run found nothing either.
    OwnRunFoundNothing,
    /// One node: the body is compact ([`is_compact`]).
    Compact,
}

/// The largest ratio of a compact body's largest to smallest second
/// moment of its surface about its centroid (area-weighted): 1 for a
/// cube, a ball or a regular tetrahedron, 2.5 for a 2:1:1 box.
const ISOTROPIC: f64 = 1.5;

/// A compact body's centroid is at least this share of its farthest
/// vertex from its surface: a cube's is 0.58 of it, a regular
/// tetrahedron's 0.33, a ball's 1; a jack of six arms, as isotropic, less
/// unless its arms are nearly as thick as they are long (arms of radius r
/// reaching L from the centre read r / (L + r)).
const COMPACT_SHARE: f64 = 0.3;

/// Whether a body (its own mesh) is compact: its surface's second moments
/// within [`ISOTROPIC`] of each other and its centroid inside it, at least
/// [`COMPACT_SHARE`] of its farthest vertex from its surface. Its skeleton
/// is the point at its centroid, as a tetrahedron's is on its own; run on
/// its own scale, an 8-vertex cube of a scene's debris got a tree of 5
/// leaves instead, and thirty such cubes took 11 s (docs/TUNING.md).
fn is_compact(mesh: &TriMesh) -> bool {
    let pos = mesh.positions();
    let (mut area, mut first, mut second) = (0.0f64, DVec3::ZERO, glam::DMat3::ZERO);
    for t in mesh.triangles() {
        let [p, q, r] = t.map(|v| pos[v as usize]);
        let (a, m) = (0.5 * (q - p).cross(r - p).length(), (p + q + r) / 3.0);
        area += a;
        first += a * m;
        second += glam::DMat3::from_cols(m * m.x, m * m.y, m * m.z) * a;
    }
    if area <= 0.0 {
        return false;
    }
    let mean = first / area;
    let cov = second * (1.0 / area) - glam::DMat3::from_cols(mean * mean.x, mean * mean.y, mean * mean.z);
    let (values, _) = rbfskel_mesh::symmetric_eigen(cov);
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(0.0, f64::max);
    if !(lo > 0.0 && hi <= ISOTROPIC * lo) {
        return false;
    }
    let farthest = pos.iter().map(|p| p.distance(mean)).fold(0.0, f64::max);
    let inside = rbfskel_mesh::inside::InsideTest::new(mesh).winding(mean) > 0.5;
    inside && rbfskel_mesh::spatial::SurfaceDistance::new(mesh).distance(mean) >= COMPACT_SHARE * farthest
}

/// The skeleton components (`label` per node) that the nodes `nodes` lie
/// in, sorted: a body's skeleton, given the nodes its vertices map to.
fn components_of(nodes: &[u32], label: &[u32]) -> Vec<u32> {
    let mut labels: Vec<u32> = nodes.iter().map(|&n| label[n as usize]).collect();
    labels.sort_unstable();
    labels.dedup();
    labels
}

/// Whether each body's skeleton (the components its vertices map to, `label`
/// per node) has fewer loops than its surface has handles, holes capped
/// (`max_loops`): a ring the shared field saw as a segment or a blob, too
/// thin or too small for its resolution. Only one-shell bodies have a genus
/// to compare with.
fn fewer_loops_than_genus(
    skel: &Skeleton,
    label: &[u32],
    n_labels: usize,
    nodes_of: &[Vec<u32>],
    max_loops: &[Option<usize>],
) -> Vec<bool> {
    // Loops of a connected graph: edges − nodes + 1.
    let mut size = vec![(0i64, 0i64); n_labels];
    for &l in label {
        size[l as usize].0 += 1;
    }
    for e in &skel.edges {
        size[label[e[0] as usize] as usize].1 += 1;
    }
    nodes_of
        .iter()
        .zip(max_loops)
        .map(|(nodes, genus)| {
            genus.is_some_and(|g| {
                let loops: i64 =
                    components_of(nodes, label).iter().map(|&l| size[l as usize].1 - size[l as usize].0 + 1).sum();
                loops < g as i64
            })
        })
        .collect()
}

/// Each body's bounding-box diagonal over the whole mesh's.
fn size_shares(cube: &TriMesh, bodies: &Bodies) -> Vec<f64> {
    let mut boxes = vec![(DVec3::INFINITY, DVec3::NEG_INFINITY); bodies.count];
    let (mut lo, mut hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
    for (&p, &b) in cube.positions().iter().zip(&bodies.vertex_body) {
        if let Some(bx) = boxes.get_mut(b as usize) {
            *bx = (bx.0.min(p), bx.1.max(p));
            (lo, hi) = (lo.min(p), hi.max(p));
        }
    }
    let whole = (hi - lo).length();
    boxes.iter().map(|&(l, h)| (h - l).length() / whole).collect()
}

/// One node at the area-weighted centroid of the surface, every vertex
/// mapped to it: what a body too small for any field gets.
fn single_node(mesh: &TriMesh) -> Skeleton {
    let pos = mesh.positions();
    let (mut sum, mut area) = (DVec3::ZERO, 0.0);
    for t in mesh.triangles() {
        let [a, b, c] = t.map(|v| pos[v as usize]);
        let w = 0.5 * (b - a).cross(c - a).length();
        sum += w * (a + b + c) / 3.0;
        area += w;
    }
    let centre = if area > 0.0 { sum / area } else { pos[0] };
    let radius = pos.iter().map(|p| p.distance(centre)).fold(f64::INFINITY, f64::min);
    Skeleton {
        nodes: vec![centre],
        edges: Vec::new(),
        radius: vec![radius],
        is_maximum: vec![true],
        correspondence: vec![Some(0); mesh.n_vertices()],
    }
}

/// Removes the nodes `gone` (sorted) and every edge at them, renumbering
/// the rest; vertices mapped to a removed node map to none.
fn remove_nodes(skel: &mut Skeleton, gone: &[u32]) {
    if gone.is_empty() {
        return;
    }
    let mut new = vec![u32::MAX; skel.nodes.len()];
    let mut next = 0u32;
    for (i, n) in new.iter_mut().enumerate() {
        if gone.binary_search(&(i as u32)).is_err() {
            *n = next;
            next += 1;
        }
    }
    let keep = |i: usize| new[i] != u32::MAX;
    skel.nodes = kept(&skel.nodes, &keep);
    skel.radius = kept(&skel.radius, &keep);
    skel.is_maximum = kept(&skel.is_maximum, &keep);
    skel.edges.retain(|e| keep(e[0] as usize) && keep(e[1] as usize));
    for e in &mut skel.edges {
        *e = e.map(|v| new[v as usize]);
    }
    for c in &mut skel.correspondence {
        *c = c.and_then(|n| (new[n as usize] != u32::MAX).then_some(new[n as usize]));
    }
}

/// The entries of `v` whose index `keep` accepts (an empty `v` stays
/// empty).
fn kept<T: Copy>(v: &[T], keep: &impl Fn(usize) -> bool) -> Vec<T> {
    v.iter().enumerate().filter(|(i, _)| keep(*i)).map(|(_, &x)| x).collect()
}

/// Adds `own` (a body's skeleton in the cube's coordinates, its vertex map
/// over the body's vertices, which are `vertices` of the cube mesh) to
/// `skel` in the input's coordinates.
fn append(skel: &mut Skeleton, own: Skeleton, vertices: &[u32], prepared: &CubeMesh) {
    let base = skel.nodes.len() as u32;
    let norm = &prepared.normalization;
    skel.nodes.extend(own.nodes.iter().map(|&p| norm.from_cube(p)));
    skel.radius.extend(own.radius.iter().map(|r| r * norm.scale));
    skel.is_maximum.extend(&own.is_maximum);
    skel.edges.extend(own.edges.iter().map(|e| e.map(|v| v + base)));
    for (&v, c) in vertices.iter().zip(&own.correspondence) {
        skel.correspondence[v as usize] = c.map(|c| c + base);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn removing_old_nodes_after_appending_keeps_every_reference_right() {
        let p = |x: f64| DVec3::new(x, 0.0, 0.0);
        // Nodes 0-2 one body's, 3 a stray node of a second, 4 of a third;
        // 5-6 the second body's own run, appended.
        let mut skel = Skeleton {
            nodes: (0..7).map(|i| p(i as f64)).collect(),
            edges: vec![[0, 1], [1, 2], [5, 6]],
            radius: (0..7).map(|i| i as f64).collect(),
            is_maximum: vec![true; 7],
            correspondence: vec![Some(0), Some(2), Some(5), Some(6), Some(4), None],
        };
        remove_nodes(&mut skel, &[3]);
        assert_eq!(skel.nodes, [p(0.0), p(1.0), p(2.0), p(4.0), p(5.0), p(6.0)]);
        assert_eq!(skel.radius, [0.0, 1.0, 2.0, 4.0, 5.0, 6.0]);
        assert_eq!(skel.edges, [[0, 1], [1, 2], [4, 5]]);
        assert_eq!(skel.correspondence, [Some(0), Some(2), Some(4), Some(5), Some(3), None]);
    }
}
