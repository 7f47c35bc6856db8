//! Splitting long edges, so that a coarse or unevenly tessellated mesh
//! samples its surface as densely as the field needs.
//!
//! The method samples the surface at the vertices (the constraints and the
//! ascents' start points). A low-poly model (an 8-vertex box), a CAD export
//! with long slivers, or a dense patch beside coarse triangles leaves parts
//! of the surface with no sample within a kernel's radius, and the field
//! there says nothing. Splitting every edge longer than a limit at its
//! midpoint changes no point of the surface (each new triangle lies in its
//! parent), so the solid is the same, and afterwards no point of the
//! surface is farther than the limit from a vertex.
//!
//! [`taubin_smoothed`] is the other resampling a run may try: a scan so
//! noisy that the field cannot follow its surface.
//!
//! Written here rather than taken from a crate: what is needed is a
//! conforming, orientation-keeping, deterministic midpoint split that keeps
//! the input's vertices first and unchanged (so the vertex map of the input
//! is a prefix); the remeshing crates available do isotropic remeshing,
//! which moves vertices.

use crate::{EdgeTopology, TriMesh};
use glam::DVec3;
use rayon::prelude::*;
use std::collections::HashMap;

/// The longest edge of any triangle of `mesh`.
pub fn longest_edge(mesh: &TriMesh) -> f64 {
    longest_edge_of(mesh.positions(), mesh.triangles())
}

/// The median length of the triangles' edges (each interior edge counted
/// once per triangle): the mesh's typical sampling.
pub fn median_edge(mesh: &TriMesh) -> f64 {
    let pos = mesh.positions();
    let mut len: Vec<f64> = mesh
        .triangles()
        .par_iter()
        .flat_map_iter(|t| (0..3).map(move |k| pos[t[k] as usize].distance(pos[t[(k + 1) % 3] as usize])))
        .collect();
    if len.is_empty() {
        return 0.0;
    }
    let mid = len.len() / 2;
    *len.select_nth_unstable_by(mid, f64::total_cmp).1
}

/// The vertices of the components of `mesh` (labelled by `comps`) that
/// have more than `share` of their area in triangles with an edge longer
/// than `len`, which lie farther than about `len / 2` from every vertex;
/// `None` when no component has. Area, not a count of edges: a CAD export
/// or a shell built from primitives can have nearly all its vertices in
/// small fillets or caps and nearly all its surface in a few long slivers
/// between them. By component, since a part that is all slivers beside a
/// finely meshed one is unseen however small its share of the whole.
pub fn unseen_parts(mesh: &TriMesh, comps: &crate::Components, len: f64, share: f64) -> Option<Vec<bool>> {
    let pos = mesh.positions();
    let mut area = vec![(0.0f64, 0.0f64); comps.count];
    for (t, &c) in mesh.triangles().iter().zip(&comps.triangle_label) {
        let [a, b, p] = t.map(|v| pos[v as usize]);
        let at = 0.5 * (b - a).cross(p - a).length();
        let longest = a.distance(b).max(b.distance(p)).max(p.distance(a));
        let s = &mut area[c as usize];
        s.1 += at;
        if longest > len {
            s.0 += at;
        }
    }
    let unseen: Vec<bool> = area.iter().map(|&(l, a)| a > 0.0 && l > share * a).collect();
    unseen.iter().any(|&u| u).then(|| comps.vertex_label.iter().map(|&c| c != u32::MAX && unseen[c as usize]).collect())
}

/// `mesh` with every edge longer than `max_len` split at its midpoint,
/// pass after pass, until none is: the same surface, its triangles
/// subdivided, the input's vertices first with their indices unchanged and
/// the new ones after them, faces keeping their orientation. A mesh whose
/// edges are all short enough comes back as it is.
pub fn split_long_edges(mesh: &TriMesh, max_len: f64) -> TriMesh {
    split_to_limits(mesh, vec![max_len; mesh.triangles().len()])
}

/// [`split_long_edges`] for the edges between vertices with `part[v]`
/// only (a set of whole components, so the result stays conforming).
pub fn split_long_edges_of(mesh: &TriMesh, max_len: f64, part: &[bool]) -> TriMesh {
    let limits = mesh.triangles().iter().map(|t| if part[t[0] as usize] { max_len } else { f64::INFINITY }).collect();
    split_to_limits(mesh, limits)
}

/// `mesh` with its edges split, as [`split_long_edges`] does, until none on
/// a measured triangle is longer than `per_radius` times the thickness of
/// the part it lies on (at most `max_len`, at least `min_len`): a low-poly chair's
/// legs, a ladder's rungs or a wheel's spokes thinner than `max_len` get
/// vertices across their width, which the field needs to resolve them (a
/// bar sampled only at the four corners of its cross-section gets no
/// maximum of its own inside it). The thickness of a triangle is the
/// inscribed-ball radius at its centroid against the faces across
/// ([`SurfaceDistance::thickness_across`]), which the split does not change,
/// so each triangle's limit is read once and its pieces keep it.
///
/// Only triangles with an edge longer than `split.checked_above` are
/// measured (a finely tessellated scan's are already short enough, and
/// measuring millions would cost seconds); the others are left as they are.
/// At most about `split.max_triangles` result: where the thickness asks for
/// more, every limit is raised by the same factor, so the thinnest parts
/// stay the finest.
///
/// `None` where no triangle is split: the mesh as it is.
pub fn split_to_thickness(mesh: &TriMesh, split: &ThicknessSplit) -> Option<TriMesh> {
    split_to_thickness_marked(mesh, split).and_then(|s| s.mesh)
}

/// What [`split_to_thickness_marked`] made of a mesh.
#[derive(Clone, Debug)]
pub struct ThicknessSplitMesh {
    /// The split mesh (the input's vertices first); `None` where no
    /// triangle was split.
    pub mesh: Option<TriMesh>,
    /// Each vertex's inscribed radius (of the split mesh, or of the input
    /// where it was not split) where it lies on a tube thinner than
    /// `ThicknessSplit::min_thickness` whose triangles were measured,
    /// infinite elsewhere: what the sample's thinning must resolve there,
    /// since a sample as coarse as the mesh's keeps two or three points
    /// round such a tube's ring.
    pub thin_tube_radius: Vec<f64>,
}

/// [`split_to_thickness`], and the inscribed radius at the vertices of the
/// thin tubes it measured ([`ThicknessSplitMesh::thin_tube_radius`]);
/// `None` where it neither split nor found such a tube.
pub fn split_to_thickness_marked(mesh: &TriMesh, split: &ThicknessSplit) -> Option<ThicknessSplitMesh> {
    let ThicknessSplit {
        max_len,
        min_len,
        per_radius,
        min_thickness,
        max_thickness,
        checked_above,
        sliver_radii,
        max_triangles,
    } = *split;
    let pos = mesh.positions();
    let longest_of = |t: &[u32; 3]| {
        let [a, b, c] = t.map(|v| pos[v as usize]);
        a.distance(b).max(b.distance(c)).max(c.distance(a))
    };
    // Indexing the surface costs more than this pass: not for a mesh with
    // nothing to measure (a fine scan).
    if !mesh.triangles().par_iter().any(|t| longest_of(t) > checked_above.max(min_len)) {
        return None;
    }
    let surface = crate::spatial::SurfaceDistance::new(mesh);
    let measured: Vec<(f64, f64)> = mesh
        .triangles()
        .par_iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| pos[v as usize]);
            let longest = longest_of(t);
            let m = (b - a).cross(c - a);
            let n = m.normalize_or_zero();
            if longest <= checked_above.max(min_len) || n == DVec3::ZERO {
                return (f64::INFINITY, f64::INFINITY);
            }
            // A ball larger than the longest edge asks for no split, nor
            // one thicker than `max_thickness`.
            let max_r = (longest.min(max_len) / per_radius).min(max_thickness);
            let centroid = (a + b + c) / 3.0;
            let r = surface.thickness_across(centroid, n, max_r, ACROSS);
            if r >= max_r || longest <= sliver_radii * r {
                return (f64::INFINITY, f64::INFINITY);
            }
            // A part thinner than `min_thickness` is left to the sheet
            // rules if it is a sheet, and so is the rim of a thicker one
            // (a strip narrower than that); a tube that thin is split
            // however narrow its sides (a 16-sided vessel's strips are a
            // fifth of its radius wide): the partition of unity fits it at
            // its own scale once it has vertices along it, and it has none
            // from joint to joint.
            if r < min_thickness {
                let along = [b - a, c - b, a - c].into_iter().fold(DVec3::ZERO, |m, e| {
                    if e.length_squared() > m.length_squared() {
                        e
                    } else {
                        m
                    }
                });
                if !round_across(&surface, centroid, n, along, r) {
                    return (f64::INFINITY, f64::INFINITY);
                }
                // Split only where the sliver's middle is beyond the
                // kernel's reach of its ends (two kernels, `max_thickness`
                // being the kernel): a shorter one is seen from its ends'
                // vertices, which its radius marks for a sample fine
                // enough round the ring; split too, the midpoint split of
                // its slivers multiplied the vertices (a vessel tree's
                // 17k to 351k) and its ascents failed more (docs/TUNING.md).
                let limit = if longest <= 2.0 * max_thickness {
                    f64::INFINITY
                } else {
                    (per_radius * r).clamp(min_len, max_len)
                };
                return (limit, r);
            } else if m.length() < longest * min_thickness {
                return (f64::INFINITY, f64::INFINITY);
            }
            ((per_radius * r).clamp(min_len, max_len), f64::INFINITY)
        })
        .collect();
    let (mut limits, tube): (Vec<f64>, Vec<f64>) = measured.into_iter().unzip();
    // A triangle of area A split to edges of about L makes about
    // 4 A / (√3 L²) equilateral pieces; midpoint splits leave them between
    // L / 2 and L, so count them at L / √2.
    let pieces: f64 = mesh
        .triangles()
        .iter()
        .zip(&limits)
        .map(|(t, &l)| {
            let [a, b, c] = t.map(|v| pos[v as usize]);
            if l.is_finite() {
                (0.5 * (b - a).cross(c - a).length() * 8.0 / (3f64.sqrt() * l * l)).max(1.0)
            } else {
                1.0
            }
        })
        .sum();
    if pieces > max_triangles as f64 {
        let k = (pieces / max_triangles as f64).sqrt();
        limits.iter_mut().for_each(|l| *l *= k);
    }
    if !limits.iter().any(|l| l.is_finite()) {
        return tube
            .iter()
            .any(|r| r.is_finite())
            .then(|| ThicknessSplitMesh { thin_tube_radius: vertex_minima(mesh, &tube), mesh: None });
    }
    let (mesh, tube) = split_to_limits_carrying(mesh, limits, tube);
    Some(ThicknessSplitMesh { thin_tube_radius: vertex_minima(&mesh, &tube), mesh: Some(mesh) })
}

/// Each vertex's least value of `per_triangle` over its triangles
/// (infinite on none).
fn vertex_minima(mesh: &TriMesh, per_triangle: &[f64]) -> Vec<f64> {
    let mut out = vec![f64::INFINITY; mesh.n_vertices()];
    for (t, &x) in mesh.triangles().iter().zip(per_triangle) {
        for &v in t {
            out[v as usize] = out[v as usize].min(x);
        }
    }
    out
}

/// Whether the part round the inscribed ball of radius `r` at `p` (on a
/// triangle with normal `n` whose longest edge runs along `along`) is
/// round across, a tube, rather than flat, a sheet: beside the ball's
/// centre, across both `n` and `along`, a tube's wall is within a fraction
/// of the radius, a sheet's faces a whole radius away.
fn round_across(surface: &crate::spatial::SurfaceDistance, p: DVec3, n: DVec3, along: DVec3, r: f64) -> bool {
    let Some(side) = n.cross(along).try_normalize() else { return false };
    let centre = p - r * n;
    [side, -side]
        .iter()
        .all(|&s| surface.closest_exact(centre + TUBE_PROBE * r * s).is_some_and(|(_, d)| d < TUBE_WALL * r))
}

/// How far beside an inscribed ball's centre [`round_across`] looks, in
/// radii, and how near the wall must be there, in radii: a circle's wall
/// is 0.1 r from a point 0.9 r off its centre, a sheet's faces r.
const TUBE_PROBE: f64 = 0.9;
const TUBE_WALL: f64 = 0.4;

/// The faces that bound a part's thickness are turned back against the
/// measuring face's normal by more than this cosine (53°): the far side of
/// a bar, a plate or a tube, not a box's, a wedge's or a triangular
/// prism's faces beside it (90°, 70.5°, 60° from opposite), which would
/// make every triangle near a convex edge "thin".
const ACROSS: f64 = 0.6;

/// What [`split_to_thickness`] splits, and how far.
#[derive(Clone, Copy, Debug)]
pub struct ThicknessSplit {
    /// No edge longer than this stays.
    pub max_len: f64,
    /// No edge is split for thinness below this length.
    pub min_len: f64,
    /// Edge limit per unit of thickness (inscribed-ball radius).
    pub per_radius: f64,
    /// Parts thinner than this are not split for their thickness (a sheet
    /// the field resolves only at its own scale, by other means).
    pub min_thickness: f64,
    /// Nor parts thicker than this (which the field resolves from a
    /// sample `max_len` apart).
    pub max_thickness: f64,
    /// Triangles whose edges are all at most this long are not measured.
    pub checked_above: f64,
    /// Nor split unless their longest edge is more than this many times
    /// the thickness (0: whenever it is longer than the limit).
    pub sliver_radii: f64,
    /// About the most triangles the result may have.
    pub max_triangles: usize,
}

/// Splits every edge longer than the limit of a triangle it borders, pass
/// after pass; the pieces of a triangle keep its limit.
fn split_to_limits(mesh: &TriMesh, limits: Vec<f64>) -> TriMesh {
    split_to_limits_carrying(mesh, limits, Vec::new()).0
}

/// [`split_to_limits`], each piece of a triangle also keeping its value
/// of `carried` (one per triangle, or empty for none).
fn split_to_limits_carrying(mesh: &TriMesh, mut limits: Vec<f64>, mut carried: Vec<f64>) -> (TriMesh, Vec<f64>) {
    let mut positions = mesh.positions().to_vec();
    let mut triangles: Vec<[u32; 3]> = mesh.triangles().to_vec();
    // Each pass halves the long edges; the cap only guards against a
    // limit so small that the halvings would never reach it.
    for _ in 0..64 {
        let mut long: Vec<[u32; 2]> = triangles
            .par_iter()
            .zip(&limits)
            .flat_map_iter(|(t, &limit)| {
                let positions = &positions;
                (0..3).filter_map(move |k| {
                    let (a, b) = (t[k], t[(k + 1) % 3]);
                    // NaN or vanishing limits split nothing.
                    (limit > 0.0 && positions[a as usize].distance(positions[b as usize]) > limit)
                        .then(|| [a.min(b), a.max(b)])
                })
            })
            .collect();
        // New vertices numbered in edge order, whatever the thread count.
        long.par_sort_unstable();
        long.dedup();
        let mut midpoint: HashMap<[u32; 2], u32> = HashMap::with_capacity(long.len());
        for e in long {
            midpoint.insert(e, positions.len() as u32);
            positions.push(0.5 * (positions[e[0] as usize] + positions[e[1] as usize]));
        }
        if midpoint.is_empty() {
            break;
        }
        let mid = |a: u32, b: u32| midpoint.get(&[a.min(b), a.max(b)]).copied();
        let mut next = Vec::with_capacity(triangles.len() * 2);
        let mut next_limits = Vec::with_capacity(triangles.len() * 2);
        let mut next_carried = Vec::with_capacity(if carried.is_empty() { 0 } else { triangles.len() * 2 });
        for (i, (&t, &limit)) in triangles.iter().zip(&limits).enumerate() {
            split_triangle(t, &positions, &mid, &mut next);
            next_limits.resize(next.len(), limit);
            if let Some(&c) = carried.get(i) {
                next_carried.resize(next.len(), c);
            }
        }
        (triangles, limits, carried) = (next, next_limits, next_carried);
    }
    let tris: Vec<[u64; 3]> = triangles.iter().map(|t| t.map(u64::from)).collect();
    (TriMesh::new(positions, tris).expect("midpoint splits of a valid mesh are valid").0, carried)
}

fn longest_edge_of(pos: &[DVec3], tris: &[[u32; 3]]) -> f64 {
    tris.par_iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| pos[v as usize]);
            a.distance(b).max(b.distance(c)).max(c.distance(a))
        })
        .reduce(|| 0.0, f64::max)
}

/// Splits one triangle `(a, b, c)` at the midpoints `mid` gives for its
/// edges, by the templates for one, two or three split edges, keeping its
/// winding.
fn split_triangle(t: [u32; 3], pos: &[DVec3], mid: &dyn Fn(u32, u32) -> Option<u32>, out: &mut Vec<[u32; 3]>) {
    // Rotate so the split edges come first: edge k runs from t[k] to t[k+1].
    let m: Vec<Option<u32>> = (0..3).map(|k| mid(t[k], t[(k + 1) % 3])).collect();
    let n_split = m.iter().flatten().count();
    let rot = match n_split {
        0 => {
            out.push(t);
            return;
        }
        // One split: the split edge first.
        1 => (0..3).find(|&k| m[k].is_some()).expect("one split"),
        // Two splits: the unsplit edge last.
        2 => (0..3).find(|&k| m[(k + 2) % 3].is_none()).expect("one unsplit"),
        _ => 0,
    };
    let [a, b, c] = [t[rot], t[(rot + 1) % 3], t[(rot + 2) % 3]];
    let [mab, mbc, mca] = [m[rot], m[(rot + 1) % 3], m[(rot + 2) % 3]];
    match (mab, mbc, mca) {
        (Some(x), None, None) => out.extend([[a, x, c], [x, b, c]]),
        (Some(x), Some(y), None) => {
            out.push([x, b, y]);
            // The quad a-x-y-c, cut along its shorter diagonal.
            if pos[a as usize].distance(pos[y as usize]) <= pos[x as usize].distance(pos[c as usize]) {
                out.extend([[a, x, y], [a, y, c]]);
            } else {
                out.extend([[a, x, c], [x, y, c]]);
            }
        }
        (Some(x), Some(y), Some(z)) => out.extend([[a, x, z], [x, b, y], [z, y, c], [x, y, z]]),
        _ => unreachable!("rotated so the split edges come first"),
    }
}

/// `mesh` smoothed by Taubin's λ|μ filter (SIGGRAPH 1995): `passes` pairs
/// of a shrinking step toward the mean of each vertex's neighbours
/// (λ = 0.5) and an inflating one away from it (μ = −0.53), which damps the
/// surface's finest wiggles, a scanner's noise, without shrinking it as
/// plain Laplacian smoothing does. Connectivity and the vertex numbering
/// are kept, so a vertex map over the smoothed mesh is one over `mesh`.
///
/// Written here rather than taken from a crate: the mesh crates that offer
/// it bring their own mesh types and much more; on this one it is two
/// passes over the edges.
pub fn taubin_smoothed(mesh: &TriMesh, passes: usize) -> TriMesh {
    let edges = EdgeTopology::of(mesh).edges;
    let n = mesh.n_vertices();
    let mut degree = vec![0u32; n];
    for e in &edges {
        degree[e[0] as usize] += 1;
        degree[e[1] as usize] += 1;
    }
    let mut pos = mesh.positions().to_vec();
    let mut sum = vec![DVec3::ZERO; n];
    for _ in 0..passes {
        for k in [0.5, -0.53] {
            sum.fill(DVec3::ZERO);
            for e in &edges {
                let (a, b) = (e[0] as usize, e[1] as usize);
                sum[a] += pos[b];
                sum[b] += pos[a];
            }
            for ((p, s), &d) in pos.iter_mut().zip(&sum).zip(&degree) {
                if d > 0 {
                    *p += k * (*s / f64::from(d) - *p);
                }
            }
        }
    }
    TriMesh { positions: pos, triangles: mesh.triangles.clone() }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_box_splits_to_the_limit_and_keeps_its_surface() {
        let b = TriMesh::cuboid(DVec3::new(1.0, 0.5, 0.25));
        let fine = split_long_edges(&b, 0.1);
        assert!(longest_edge(&fine) <= 0.1);
        assert_eq!(&fine.positions()[..8], b.positions(), "the input's vertices first, unchanged");
        assert!((fine.area() - b.area()).abs() < 1e-9 * b.area());
        let t = fine.topology();
        assert_eq!((t.closed, t.components, t.genus), (true, 1, 0), "conforming: no cracks");
        // Every new vertex lies on the box's surface, and faces still face out.
        for p in fine.positions() {
            let on_face =
                (p.x.abs() - 1.0).abs() < 1e-12 || (p.y.abs() - 0.5).abs() < 1e-12 || (p.z.abs() - 0.25).abs() < 1e-12;
            assert!(on_face, "{p}");
        }
        assert!(fine.signed_volume_of(0..fine.triangles().len()) > 0.0);
    }

    #[test]
    fn only_a_part_mostly_of_slivers_is_unseen_and_split() {
        // A finely split cube beside a long prism whose sides are slivers
        // (a box of 12 triangles, 4 long): the prism alone is flagged, and
        // splitting the flagged part leaves the cube's triangles as they were.
        let cube = split_long_edges(&TriMesh::cuboid(DVec3::splat(0.5)), 0.1);
        let stick = TriMesh::cuboid(DVec3::new(2.0, 0.05, 0.05)).map_positions(|p| p + DVec3::new(0.0, 2.0, 0.0));
        let n = cube.n_vertices();
        let both = TriMesh::concat([&cube, &stick]);
        let comps = crate::Components::of(&both);
        let part = unseen_parts(&both, &comps, 0.4, 0.25).expect("the stick is unseen");
        assert!(part[..n].iter().all(|&p| !p) && part[n..].iter().all(|&p| p));
        let split = split_long_edges_of(&both, 0.1, &part);
        assert!(longest_edge(&split) <= 0.1 + 1e-12);
        assert_eq!(&split.triangles()[..cube.triangles().len()], cube.triangles(), "the cube untouched");
        assert!((split.area() - both.area()).abs() < 1e-9 * both.area());
        assert!(unseen_parts(&cube, &crate::Components::of(&cube), 0.4, 0.25).is_none());
    }

    /// The split's defaults for a kernel of 0.1 and an offset of 0.01,
    /// every triangle measured.
    fn test_split() -> ThicknessSplit {
        ThicknessSplit {
            max_len: 0.1,
            min_len: 0.012,
            per_radius: 1.0,
            min_thickness: 0.02,
            max_thickness: 0.1,
            checked_above: 0.0,
            sliver_radii: 0.0,
            max_triangles: 1_000_000,
        }
    }

    #[test]
    fn only_a_part_thinner_than_the_kernel_is_split_to_its_thickness() {
        let split = test_split();
        // A box thicker than the kernel, already at `max_len`: as it is.
        let thick = split_long_edges(&TriMesh::cuboid(DVec3::new(1.0, 0.5, 0.25)), 0.1);
        assert!(split_to_thickness(&thick, &split).is_none());
        // A bar of half-width 0.03 split to 0.1: its long faces get edges
        // of about its half-width, across it too; the surface is the same.
        let bar = split_long_edges(&TriMesh::cuboid(DVec3::new(1.0, 0.03, 0.03)), 0.1);
        let fine = split_to_thickness(&bar, &split).expect("the bar is thinner than the kernel");
        // The long faces' triangles; the end caps are thick across (the
        // bar's length) and keep their diagonal, and so do strips narrower
        // than `min_thickness` (left as a sheet's rim would be).
        let p = fine.positions();
        for t in fine.triangles() {
            let [a, b, c] = t.map(|v| p[v as usize]);
            let m = (b - a).cross(c - a);
            let wide = m.length() >= 0.02 * a.distance(b).max(b.distance(c)).max(c.distance(a));
            if m.normalize().x.abs() < 0.5 && wide {
                let longest = a.distance(b).max(b.distance(c)).max(c.distance(a));
                assert!(longest <= 0.03 * (1.0 + 1e-9), "{longest}");
            }
        }
        assert!(fine.n_vertices() > bar.n_vertices() * 3 / 2, "{} from {}", fine.n_vertices(), bar.n_vertices());
        assert_eq!(&fine.positions()[..bar.n_vertices()], bar.positions(), "the input's vertices first");
        assert!((fine.area() - bar.area()).abs() < 1e-9 * bar.area());
        let t = fine.topology();
        assert_eq!((t.closed, t.components, t.genus), (true, 1, 0), "conforming: no cracks");
        // A plate thinner than `min_thickness` is left to the sheet rules.
        let plate = split_long_edges(&TriMesh::cuboid(DVec3::new(1.0, 0.5, 0.005)), 0.1);
        assert!(split_to_thickness(&plate, &split).is_none());
        // The bound: every limit raised, fewer triangles.
        let bounded = split_to_thickness(&bar, &ThicknessSplit { max_triangles: bar.triangles().len(), ..split })
            .map_or(bar.triangles().len(), |m| m.triangles().len());
        assert!(bounded < fine.triangles().len(), "{bounded} of {}", fine.triangles().len());
    }

    /// A closed `n`-sided prism along x from -`h` to `h` of radius `r`:
    /// each side two slivers from end to end, each end a fan.
    fn prism(n: usize, r: f64, h: f64) -> TriMesh {
        let mut p = vec![DVec3::new(-h, 0.0, 0.0), DVec3::new(h, 0.0, 0.0)];
        for x in [-h, h] {
            for k in 0..n {
                let a = std::f64::consts::TAU * k as f64 / n as f64;
                p.push(DVec3::new(x, r * a.cos(), r * a.sin()));
            }
        }
        let (lo, hi) = (|k: usize| (2 + k % n) as u64, |k: usize| (2 + n + k % n) as u64);
        let mut t = Vec::new();
        for k in 0..n {
            t.push([lo(k), lo(k + 1), hi(k + 1)]);
            t.push([lo(k), hi(k + 1), hi(k)]);
            t.push([0, lo(k + 1), lo(k)]);
            t.push([1, hi(k), hi(k + 1)]);
        }
        TriMesh::new(p, t).expect("a valid prism").0
    }

    #[test]
    fn a_thin_tube_of_slivers_is_marked_with_its_radius_and_split_only_where_long() {
        let split = ThicknessSplit { checked_above: 0.05, sliver_radii: 4.0, ..test_split() };
        let flat = 0.005 * (std::f64::consts::PI / 16.0).cos();
        // Shorter than two kernels: marked, not split.
        let short = prism(16, 0.005, 0.08);
        let marked = split_to_thickness_marked(&short, &split).expect("a thin tube is measured");
        assert!(marked.mesh.is_none(), "a short tube is seen from its ends");
        for v in 2..short.n_vertices() {
            let r = marked.thin_tube_radius[v];
            assert!((r - flat).abs() < 0.1 * flat, "ring vertex {v}: radius {r}");
        }
        assert!(marked.thin_tube_radius[..2].iter().all(|r| r.is_infinite()), "the ends' centres are no ring");
        // Longer: split along it, every vertex of its sides marked.
        let long = prism(16, 0.005, 0.5);
        let marked = split_to_thickness_marked(&long, &split).expect("a thin tube is measured");
        let mesh = marked.mesh.expect("a long tube of slivers is split");
        assert!(mesh.n_vertices() > 4 * long.n_vertices(), "{} vertices", mesh.n_vertices());
        let sides = (2..mesh.n_vertices()).filter(|&v| marked.thin_tube_radius[v].is_finite()).count();
        assert_eq!(sides, mesh.n_vertices() - 2);
        // A sheet as thin is neither.
        let plate = split_long_edges(&TriMesh::cuboid(DVec3::new(1.0, 0.5, 0.005)), 0.1);
        assert!(split_to_thickness_marked(&plate, &test_split()).is_none());
    }

    #[test]
    fn a_fine_mesh_is_left_alone() {
        let b = TriMesh::cuboid(DVec3::splat(0.01));
        let same = split_long_edges(&b, 0.1);
        assert_eq!(same.positions(), b.positions());
        assert_eq!(same.triangles(), b.triangles());
    }

    #[test]
    fn splitting_adds_no_duplicate_vertex_and_every_vertex_keeps_a_normal() {
        let b = TriMesh::cuboid(DVec3::new(1.0, 0.5, 0.25));
        let fine = split_long_edges(&b, 0.1);
        let mut p: Vec<[u64; 3]> =
            fine.positions().iter().map(|p| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()]).collect();
        let n = p.len();
        p.sort();
        p.dedup();
        assert_eq!(p.len(), n);
        let normals = fine.vertex_normals();
        let zero = normals.iter().filter(|n| **n == DVec3::ZERO || !n.is_finite()).count();
        assert_eq!(zero, 0);
    }

    #[test]
    fn taubin_smoothing_damps_noise_without_shrinking_the_shape() {
        // A cube's faces, finely split, each vertex pushed along a fixed
        // pseudo-random direction: the smoothed mesh lies nearer the cube's
        // faces than the noisy one and keeps its size.
        let fine = split_long_edges(&TriMesh::cuboid(DVec3::splat(1.0)), 0.05);
        let mut noisy = fine.clone();
        for (k, p) in noisy.positions.iter_mut().enumerate() {
            let t = k as f64 * 2.399_963;
            *p += 0.01 * DVec3::new(t.cos(), t.sin(), (1.7 * t).cos());
        }
        let off_face = |m: &TriMesh| {
            let d: f64 = m.positions().iter().map(|p| (p.abs().max_element() - 1.0).abs()).sum();
            d / m.n_vertices() as f64
        };
        let smooth = taubin_smoothed(&noisy, 10);
        assert_eq!(smooth.triangles(), noisy.triangles());
        assert!(off_face(&smooth) < 0.5 * off_face(&noisy), "{} vs {}", off_face(&smooth), off_face(&noisy));
        let size = |m: &TriMesh| m.positions().iter().map(|p| p.length()).sum::<f64>() / m.n_vertices() as f64;
        assert!((size(&smooth) / size(&fine) - 1.0).abs() < 0.02, "{} vs {}", size(&smooth), size(&fine));
    }
}
