//! Capping the holes of a surface that bounds a solid, so the field and
//! every later stage see that solid closed.
//!
//! A scan misses spots, a model is cut open where it was sliced from a
//! larger one. Across a hole the field has no constraint, and its linear
//! part carries it up and out through the opening: the ascents near the
//! hole leave the shape (an open cup's rise straight out of its mouth), and
//! links and centring see a surface with a gap. A cap over each hole gives
//! them the solid the winding number already describes
//! ([`crate::inside`]), the surface with its holes closed.
//!
//! A surface that is mostly opening (a mask, a one-sided scan, a shallow
//! bowl) bounds no solid a user would call one: capped it would be a lens
//! of empty space. A component counts as a sheet, and is left open, when
//! its caps would make up more than [`SHEET_SHARE`] of its capped surface:
//! a hemispherical bowl's cap is exactly a third of its closed surface,
//! and a bowl opener than that has nothing left of a solid.
//!
//! A hole that other surface already closes is no hole of the solid: an
//! unwelded seam (two open halves whose rims lie on each other) or an open
//! part whose mouth lies inside another. Across a true hole the winding
//! number is about ½, across those about 1; they are left as they are.
//!
//! Written here: the hole-filling of mesh libraries (minimal-area or
//! fairing fills) comes with whole geometry-processing stacks, and the
//! field needs only a cap that closes the surface with triangles about the
//! size of the hole's edges; the fill's exact shape changes little, since
//! the solid near the cap is decided by the rest of the surface.

use crate::{Components, EdgeTopology, TriMesh};
use glam::DVec3;

/// Above this share of a component's capped surface the caps would make,
/// the component is a sheet and stays open.
pub const SHEET_SHARE: f64 = 1.0 / 3.0;

/// A mesh with its holes capped, and what was capped.
#[derive(Clone, Debug)]
pub struct Capped {
    /// The input's vertices and triangles first, unchanged, then the
    /// caps' vertices and triangles; `None` when no hole was capped (the
    /// input is the answer, and a large mesh is not copied).
    pub mesh: Option<TriMesh>,
    /// Holes capped.
    pub holes: usize,
    /// Area of the caps.
    pub cap_area: f64,
    /// Components left open as sheets.
    pub sheets: usize,
}

/// `mesh` (consistently oriented) with the holes of each component that is
/// not a sheet capped; see the module documentation. A hole is a closed
/// walk along boundary edges; the cap is a set of rings shrinking to the
/// hole's centre, each about one boundary edge inside the last, so its
/// triangles are about the size of the hole's edges.
pub fn cap_holes(mesh: &TriMesh) -> Capped {
    let loops = boundary_loops(mesh);
    if loops.is_empty() {
        return Capped { mesh: None, holes: 0, cap_area: 0.0, sheets: 0 };
    }
    let comps = Components::of(mesh);
    let mut area = vec![0.0f64; comps.count];
    let pos = mesh.positions();
    for (t, &c) in mesh.triangles().iter().zip(&comps.triangle_label) {
        let [a, b, d] = t.map(|v| pos[v as usize]);
        area[c as usize] += 0.5 * (b - a).cross(d - a).length();
    }
    let centres: Vec<DVec3> = loops.iter().map(|l| loop_centre(pos, l)).collect();
    let covered = covered_holes(mesh, &loops, &centres);
    let mut caps = vec![0.0f64; comps.count];
    for ((l, c), _) in loops.iter().zip(&centres).zip(&covered).filter(|(_, &cov)| !cov) {
        caps[comps.vertex_label[l[0] as usize] as usize] += fan_area(pos, l, *c);
    }
    let is_sheet: Vec<bool> = (0..comps.count).map(|c| caps[c] > SHEET_SHARE * (caps[c] + area[c])).collect();
    let mut positions = pos.to_vec();
    let mut triangles: Vec<[u64; 3]> = mesh.triangles().iter().map(|t| t.map(u64::from)).collect();
    let (mut holes, mut cap_area) = (0, 0.0);
    for ((l, c), &cov) in loops.iter().zip(&centres).zip(&covered) {
        let comp = comps.vertex_label[l[0] as usize] as usize;
        if is_sheet[comp] || cov {
            continue;
        }
        holes += 1;
        cap_area += fan_area(pos, l, *c);
        cap_loop(l, *c, &mut positions, &mut triangles);
    }
    let sheets = (0..comps.count).filter(|&c| is_sheet[c] && caps[c] > 0.0).count();
    if holes == 0 {
        return Capped { mesh: None, holes, cap_area, sheets };
    }
    // Rings of a twisted hole can fold onto themselves; a cap triangle with
    // no area is dropped, which leaves the surface as closed as before.
    let mesh = TriMesh::new(positions, triangles).expect("caps keep the mesh finite and in range").0;
    Capped { mesh: Some(mesh), holes, cap_area, sheets }
}

/// Above this mean winding number over a hole's would-be cap, the hole is
/// already closed by other surface and is not capped.
const COVERED_WINDING: f64 = 0.75;

/// Which holes other surface already closes: an unwelded seam (two
/// open halves whose rims lie on each other) or an open part whose mouth
/// lies inside another part. Across a true hole the rest of the surface
/// is on one side only, and the winding number there is about ½; across
/// a seam both halves count, and it is about 1. A cap there would be a
/// wall inside the solid.
fn covered_holes(mesh: &TriMesh, loops: &[Vec<u32>], centres: &[DVec3]) -> Vec<bool> {
    if loops.is_empty() {
        return Vec::new();
    }
    let pos = mesh.positions();
    // The cap's centre and four points halfway out to its rim.
    let probes: Vec<DVec3> = loops
        .iter()
        .zip(centres)
        .flat_map(|(l, &c)| {
            let n = l.len();
            std::iter::once(c).chain((0..4).map(move |k| 0.5 * (c + pos[l[k * n / 4] as usize])))
        })
        .collect();
    let w = crate::inside::InsideTest::new(mesh).windings(&probes);
    w.chunks(5).map(|c| c.iter().sum::<f64>() / 5.0 > COVERED_WINDING).collect()
}

/// The holes of `mesh`: closed walks along its boundary edges, each in the
/// direction of its triangles' half-edges, so a cap that runs each edge the
/// other way is oriented as the mesh (`topology::boundary_walks`, which
/// keeps two holes touching at a vertex apart).
pub fn boundary_loops(mesh: &TriMesh) -> Vec<Vec<u32>> {
    if crate::topology::every_edge_even(mesh) {
        return Vec::new();
    }
    let edges = EdgeTopology::of(mesh);
    if edges.n_boundary() == 0 {
        return Vec::new();
    }
    let (walks, _) = crate::topology::boundary_walks(mesh.triangles(), &edges);
    walks.into_iter().filter(|(walk, closed)| *closed && walk.len() >= 3).map(|(walk, _)| walk).collect()
}

/// The centre of a hole: its edges' midpoints weighted by their lengths, so
/// a stretch of short edges does not pull it aside.
fn loop_centre(pos: &[DVec3], l: &[u32]) -> DVec3 {
    let (mut sum, mut len) = (DVec3::ZERO, 0.0);
    for (k, &a) in l.iter().enumerate() {
        let (p, q) = (pos[a as usize], pos[l[(k + 1) % l.len()] as usize]);
        let d = p.distance(q);
        sum += 0.5 * (p + q) * d;
        len += d;
    }
    if len > 0.0 {
        sum / len
    } else {
        pos[l[0] as usize]
    }
}

/// The area of the fan from `centre` over the hole: the cap's area, near
/// enough to judge a sheet by.
fn fan_area(pos: &[DVec3], l: &[u32], centre: DVec3) -> f64 {
    (0..l.len())
        .map(|k| {
            let (p, q) = (pos[l[k] as usize], pos[l[(k + 1) % l.len()] as usize]);
            0.5 * (p - centre).cross(q - centre).length()
        })
        .sum()
}

/// Appends the cap of one hole: rings scaled toward `centre`, each with
/// fewer points than the last in proportion to its size, zipped by arc
/// length, and a fan to the centre inside the last.
fn cap_loop(l: &[u32], centre: DVec3, positions: &mut Vec<DVec3>, triangles: &mut Vec<[u64; 3]>) {
    let n = l.len();
    let pts: Vec<DVec3> = l.iter().map(|&v| positions[v as usize]).collect();
    let mut arc = vec![0.0f64; n + 1];
    for k in 0..n {
        arc[k + 1] = arc[k] + pts[k].distance(pts[(k + 1) % n]);
    }
    let total = arc[n];
    if total.is_nan() || total <= 0.0 {
        return;
    }
    let at = |t: f64| {
        let s = t * total;
        let k = arc.partition_point(|&a| a <= s).clamp(1, n) - 1;
        let w = if arc[k + 1] > arc[k] { (s - arc[k]) / (arc[k + 1] - arc[k]) } else { 0.0 };
        pts[k].lerp(pts[(k + 1) % n], w)
    };
    let edge = total / n as f64;
    let radius = pts.iter().map(|p| p.distance(centre)).sum::<f64>() / n as f64;
    let rings = ((radius / edge).round() as usize).max(1);
    // The outer ring is the hole itself, at its vertices' arc lengths.
    let mut outer: Vec<(u64, f64)> = l.iter().zip(&arc).map(|(&v, &a)| (u64::from(v), a / total)).collect();
    for j in 1..rings {
        let s = 1.0 - j as f64 / rings as f64;
        let count = ((n as f64 * s).round() as usize).max(3);
        let inner: Vec<(u64, f64)> = (0..count)
            .map(|i| {
                let t = i as f64 / count as f64;
                positions.push(centre + (at(t) - centre) * s);
                ((positions.len() - 1) as u64, t)
            })
            .collect();
        zip_rings(&outer, &inner, triangles);
        outer = inner;
    }
    positions.push(centre);
    let c = (positions.len() - 1) as u64;
    for k in 0..outer.len() {
        triangles.push([outer[(k + 1) % outer.len()].0, outer[k].0, c]);
    }
}

/// Triangulates the band between two closed rings of `(vertex, arc
/// parameter)` running the same way, the outer ring's edges traversed
/// backwards (the cap's side of them).
fn zip_rings(outer: &[(u64, f64)], inner: &[(u64, f64)], triangles: &mut Vec<[u64; 3]>) {
    let (no, ni) = (outer.len(), inner.len());
    let next_t = |ring: &[(u64, f64)], k: usize| if k + 1 < ring.len() { ring[k + 1].1 } else { 1.0 };
    let (mut i, mut j) = (0, 0);
    while i < no || j < ni {
        let advance_outer = j == ni || (i < no && next_t(outer, i) <= next_t(inner, j));
        let (o, o1, p, p1) = (outer[i % no].0, outer[(i + 1) % no].0, inner[j % ni].0, inner[(j + 1) % ni].0);
        if advance_outer {
            triangles.push([o1, o, p]);
            i += 1;
        } else {
            triangles.push([o, p, p1]);
            j += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A closed UV sphere, `n` around and `m` bands, outward.
    fn sphere(n: usize, m: usize) -> TriMesh {
        let mut pos = vec![DVec3::new(0.0, 0.0, -1.0)];
        for j in 1..m {
            let phi = std::f64::consts::PI * (j as f64 / m as f64 - 0.5);
            for i in 0..n {
                let th = std::f64::consts::TAU * i as f64 / n as f64;
                pos.push(DVec3::new(phi.cos() * th.cos(), phi.cos() * th.sin(), phi.sin()));
            }
        }
        pos.push(DVec3::new(0.0, 0.0, 1.0));
        let top = (pos.len() - 1) as u64;
        let v = |j: usize, i: usize| (1 + (j - 1) * n + i % n) as u64;
        let mut tris = Vec::new();
        for i in 0..n {
            tris.push([0, v(1, i + 1), v(1, i)]);
            tris.push([top, v(m - 1, i), v(m - 1, i + 1)]);
        }
        for j in 1..m - 1 {
            for i in 0..n {
                tris.push([v(j, i), v(j, i + 1), v(j + 1, i + 1)]);
                tris.push([v(j, i), v(j + 1, i + 1), v(j + 1, i)]);
            }
        }
        TriMesh::new(pos, tris).unwrap().0
    }

    /// `mesh` without the triangles whose every vertex is above `z`.
    fn cut_above(mesh: &TriMesh, z: f64) -> TriMesh {
        let pos = mesh.positions();
        let tris: Vec<[u64; 3]> = mesh
            .triangles()
            .iter()
            .filter(|t| !t.iter().all(|&v| pos[v as usize].z > z))
            .map(|t| t.map(u64::from))
            .collect();
        TriMesh::new(pos.to_vec(), tris).unwrap().0
    }

    fn volume(mesh: &TriMesh) -> f64 {
        let pos = mesh.positions();
        mesh.triangles()
            .iter()
            .map(|t| pos[t[0] as usize].dot(pos[t[1] as usize].cross(pos[t[2] as usize])) / 6.0)
            .sum()
    }

    #[test]
    fn a_ball_cut_near_its_top_is_capped_closed_and_outward() {
        let ball = sphere(48, 24);
        let cut = cut_above(&ball, 0.6);
        assert_eq!(boundary_loops(&cut).len(), 1);
        let capped = cap_holes(&cut);
        assert_eq!((capped.holes, capped.sheets), (1, 0));
        let m = capped.mesh.as_ref().expect("capped");
        assert!(m.topology().closed, "{:?}", m.topology());
        assert_eq!(m.topology().genus, 0);
        // Input first and unchanged, so the vertex map is a prefix.
        assert_eq!(&m.positions()[..cut.n_vertices()], cut.positions());
        assert_eq!(&m.triangles()[..cut.triangles().len()], cut.triangles());
        // Oriented as the mesh: nothing to flip, and the volume is the
        // ball's less the cut-off cap (a cap of height 0.4 holds 0.4²π(3 − 0.4)/3).
        let mut again = m.clone();
        assert_eq!(again.orient_consistently(), 0);
        let expect = volume(&ball) - 0.16 * std::f64::consts::PI * 2.6 / 3.0;
        assert!((volume(m) - expect).abs() < 0.03 * expect, "{} vs {expect}", volume(m));
        // Triangles about the hole's edge size: no long spokes.
        let hole_edge = 2.0 * std::f64::consts::PI * 0.8 / 48.0;
        let longest = crate::refine::longest_edge(
            &TriMesh::new(
                m.positions().to_vec(),
                m.triangles()[cut.triangles().len()..].iter().map(|t| t.map(u64::from)).collect(),
            )
            .unwrap()
            .0,
        );
        assert!(longest < 2.5 * hole_edge, "{longest} vs {hole_edge}");
    }

    #[test]
    fn a_shallow_bowl_is_a_sheet_and_stays_open() {
        let ball = sphere(48, 24);
        // Keep only the cap below z = −0.6: a dome whose opening is 45% of
        // the closed surface.
        let pos = ball.positions();
        let tris: Vec<[u64; 3]> = ball
            .triangles()
            .iter()
            .filter(|t| t.iter().all(|&v| pos[v as usize].z < -0.6))
            .map(|t| t.map(u64::from))
            .collect();
        let bowl = TriMesh::new(pos.to_vec(), tris).unwrap().0;
        let capped = cap_holes(&bowl);
        assert_eq!((capped.holes, capped.sheets), (0, 1));
        assert!(capped.mesh.is_none());
    }

    #[test]
    fn an_unwelded_seam_is_not_capped() {
        // The ball's upper half on vertices of its own: two open halves
        // whose rims lie on each other, as an export that did not weld a
        // seam leaves them. Both rims are holes of the mesh, neither of
        // the solid.
        let ball = sphere(48, 24);
        let pos = ball.positions();
        let n = pos.len() as u64;
        let upper = |t: &[u32; 3]| t.iter().map(|&v| pos[v as usize].z).sum::<f64>() > 0.0;
        let tris: Vec<[u64; 3]> =
            ball.triangles().iter().map(|t| t.map(|v| u64::from(v) + if upper(t) { n } else { 0 })).collect();
        let doubled: Vec<DVec3> = pos.iter().chain(pos).copied().collect();
        let seamed = TriMesh::new(doubled, tris).unwrap().0;
        assert_eq!(boundary_loops(&seamed).len(), 2);
        let capped = cap_holes(&seamed);
        assert_eq!((capped.holes, capped.sheets), (0, 0));
        // One half alone is a solid with an opening, and is capped.
        let half = cut_above(&ball, 0.0);
        assert_eq!(cap_holes(&half).holes, 1);
    }

    #[test]
    fn a_closed_mesh_comes_back_as_it_is() {
        let ball = sphere(16, 8);
        let capped = cap_holes(&ball);
        assert_eq!((capped.holes, capped.sheets), (0, 0));
        assert!(capped.mesh.is_none());
    }
}
