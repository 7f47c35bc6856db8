//! Inside and outside by the generalized winding number (Jacobson, Kavan
//! and Sorkine-Hornung 2013), evaluated fast with a tree over the triangles
//! (Barill, Dickson, Schmidt, Levin and Jacobson 2018).
//!
//! The winding number of a point is the signed solid angle the surface
//! subtends there, over 4π: 1 inside a closed outward-facing surface, 0
//! outside, and for a surface with holes, several overlapping bodies or
//! a triangle soup, a smooth value that is still near 1 where a user would
//! call the point inside and near 0 where not. Ray parity, which this
//! replaced, has no meaning for those: a ray through a hole or through the
//! overlap of two bodies counts wrong. A point is inside when its winding
//! number exceeds ½.
//!
//! No crate computes this without pulling in a whole mesh-processing or
//! CSG library, and the tree here reuses the mesh's own arrays; so it is
//! written here. The tree is a bounding-volume hierarchy over the triangles'
//! centroids (median splits along the longest side). Each node keeps the
//! first two moments of its triangles' area vectors about their
//! area-weighted centre; a node whose centre is farther from the query
//! than `BETA` times its radius contributes its order-2 expansion, every
//! other leaf its triangles' exact solid angles (van Oosterom and Strackee
//! 1983). Queries run in parallel; each sums in a fixed order, so results
//! do not depend on the thread count.

use crate::TriMesh;
use glam::{DMat3, DVec3};
use rayon::prelude::*;

/// How far, in units of a node's radius, a query must be from the node's
/// centre for the expansion to stand for its triangles. Barill et al. use 2;
/// measured here against direct summation (the tests), 2 leaves errors of
/// 0.026 of a whole winding, 3 leaves 0.005 and 4 under 0.002. The inside
/// test asks only whether the value exceeds ½, but the winding of a vertex
/// is read against thresholds too, so 3.
const BETA: f64 = 3.0;

/// Triangles per leaf at most: small enough that a query near the surface
/// sums few exact solid angles, large enough to keep the tree small (each
/// node is about a hundred bytes).
const LEAF: usize = 16;

/// Whether each point is inside the mesh (winding number above ½). Indexes
/// the mesh for this one call; [`InsideTest`] keeps the index for several.
pub fn inside_flags(mesh: &TriMesh, points: &[DVec3]) -> Vec<bool> {
    if points.is_empty() {
        return Vec::new();
    }
    InsideTest::new(mesh).flags(points)
}

/// The fraction of `points` inside the mesh, 0 for no points.
pub fn inside_fraction(mesh: &TriMesh, points: &[DVec3]) -> f64 {
    if points.is_empty() {
        return 0.0;
    }
    inside_flags(mesh, points).iter().filter(|&&b| b).count() as f64 / points.len() as f64
}

/// A mesh indexed for winding-number queries: indexing a multi-million
/// triangle mesh takes a good part of a second, so a caller with several
/// batches of points builds this once.
pub struct InsideTest<'a> {
    positions: &'a [DVec3],
    /// The triangles in tree order: a leaf's triangles are a range, and
    /// lie together in memory.
    tris: Vec<[u32; 3]>,
    nodes: Vec<Node>,
}

/// One node of the tree. Moments are about `centre`.
struct Node {
    centre: DVec3,
    /// Every vertex of the node's triangles is within this of `centre`.
    radius: f64,
    /// Σ of the triangles' area vectors (area × unit normal).
    normal: DVec3,
    /// Σ of area vector ⊗ (centroid − centre): the order-2 moment,
    /// `second[i][j]` for normal component i and offset component j. f32
    /// halves the tree for a term that is itself a correction.
    second: [[f32; 3]; 3],
    /// Leaf: `tris[first..first + count]`; inner node: children at `first`
    /// and `first + 1`, `count == 0`.
    first: u32,
    count: u32,
}

impl<'a> InsideTest<'a> {
    /// Builds the tree over the mesh's triangles.
    pub fn new(mesh: &'a TriMesh) -> Self {
        Self::of_triangles(mesh.positions(), mesh.triangles())
    }

    /// Builds the tree over some triangles of a mesh (one body of several,
    /// say), given by indices into `positions`.
    pub fn of_triangles(positions: &'a [DVec3], tris: &[[u32; 3]]) -> Self {
        let pos = positions;
        // Per triangle: centroid, area vector.
        let info: Vec<(DVec3, DVec3)> = tris
            .par_iter()
            .map(|t| {
                let [a, b, c] = t.map(|v| pos[v as usize]);
                ((a + b + c) / 3.0, 0.5 * (b - a).cross(c - a))
            })
            .collect();
        let mut order: Vec<u32> = (0..tris.len() as u32).collect();
        let centroids: Vec<DVec3> = info.iter().map(|i| i.0).collect();
        crate::tri_tree::partition(&mut order, &centroids, LEAF);
        drop(centroids);
        let nodes = crate::tri_tree::layout(tris.len(), LEAF)
            .into_iter()
            .map(|(first, count)| Node { first, count, ..placeholder() })
            .collect();
        let mut test = Self { positions, tris: order.iter().map(|&t| tris[t as usize]).collect(), nodes };
        if !test.nodes.is_empty() {
            let info: Vec<(DVec3, DVec3)> = order.iter().map(|&t| info[t as usize]).collect();
            test.moments(&info);
        }
        test
    }

    /// Fills in every node's moments: the leaves' from their triangles, in
    /// parallel (`info` is per triangle in tree order), then each inner
    /// node's from its children's, from the last node back (children come
    /// after their parent).
    fn moments(&mut self, info: &[(DVec3, DVec3)]) {
        let pos = self.positions;
        let tris = &self.tris;
        let mut area = vec![0.0f64; self.nodes.len()];
        self.nodes.par_iter_mut().zip(area.par_iter_mut()).filter(|(node, _)| node.count > 0).for_each(|(node, a)| {
            let ids = node.first as usize..(node.first + node.count) as usize;
            let (mut sum, mut normal, mut weighted) = (0.0, DVec3::ZERO, DVec3::ZERO);
            for t in ids.clone() {
                let (c, n) = info[t];
                let a = n.length();
                sum += a;
                normal += n;
                weighted += a * c;
            }
            let centre = if sum > 0.0 { weighted / sum } else { info[ids.start].0 };
            let mut second = DMat3::ZERO;
            let mut radius = 0.0f64;
            for t in ids {
                let (c, n) = info[t];
                second += outer(n, c - centre);
                for v in tris[t] {
                    radius = radius.max(pos[v as usize].distance(centre));
                }
            }
            (node.centre, node.radius, node.normal, node.second) = (centre, radius, normal, to_f32(second));
            *a = sum;
        });
        for i in (0..self.nodes.len()).rev() {
            if self.nodes[i].count > 0 {
                continue;
            }
            let (l, r) = (self.nodes[i].first as usize, self.nodes[i].first as usize + 1);
            let (nl, nr) = (&self.nodes[l], &self.nodes[r]);
            let (al, ar) = (area[l], area[r]);
            let sum = al + ar;
            let centre = if sum > 0.0 { (al * nl.centre + ar * nr.centre) / sum } else { nl.centre };
            // Shifting a moment to a new centre adds normal ⊗ (old − new).
            let second = to_f64(nl.second)
                + outer(nl.normal, nl.centre - centre)
                + to_f64(nr.second)
                + outer(nr.normal, nr.centre - centre);
            let radius = (nl.centre.distance(centre) + nl.radius).max(nr.centre.distance(centre) + nr.radius);
            let normal = nl.normal + nr.normal;
            let node = &mut self.nodes[i];
            (node.centre, node.radius, node.normal, node.second) = (centre, radius, normal, to_f32(second));
            area[i] = sum;
        }
    }

    /// The generalized winding number at `p`: about 1 inside, 0 outside,
    /// ½ on the surface.
    pub fn winding(&self, p: DVec3) -> f64 {
        if self.nodes.is_empty() {
            return 0.0;
        }
        let pos = self.positions;
        let mut sum = 0.0;
        let mut stack = vec![0usize];
        while let Some(i) = stack.pop() {
            let node = &self.nodes[i];
            let r = node.centre - p;
            let d2 = r.length_squared();
            if d2 > (BETA * node.radius).powi(2) {
                // Order 1: the area vector seen from p; order 2: its first
                // moment against the gradient of (x − p)/|x − p|³.
                let d = d2.sqrt();
                let inv3 = 1.0 / (d2 * d);
                let m = to_f64(node.second);
                let trace = m.x_axis.x + m.y_axis.y + m.z_axis.z;
                // m's columns are the offset components, so m·r sums over
                // the offset index and r·(m·r) over both.
                let rmr = r.dot(m * r);
                sum += r.dot(node.normal) * inv3 + trace * inv3 - 3.0 * rmr * inv3 / d2;
            } else if node.count > 0 {
                let (first, count) = (node.first as usize, node.count as usize);
                for t in &self.tris[first..first + count] {
                    let [a, b, c] = t.map(|v| pos[v as usize] - p);
                    sum += solid_angle(a, b, c);
                }
            } else {
                stack.push(node.first as usize + 1);
                stack.push(node.first as usize);
            }
        }
        sum / (4.0 * std::f64::consts::PI)
    }

    /// The winding number at each point.
    pub fn windings(&self, points: &[DVec3]) -> Vec<f64> {
        points.par_iter().map(|&p| self.winding(p)).collect()
    }

    /// Whether each point is inside (winding number above ½).
    pub fn flags(&self, points: &[DVec3]) -> Vec<bool> {
        points.par_iter().map(|&p| self.winding(p) > 0.5).collect()
    }
}

fn placeholder() -> Node {
    Node { centre: DVec3::ZERO, radius: 0.0, normal: DVec3::ZERO, second: [[0.0; 3]; 3], first: 0, count: 0 }
}

/// The signed solid angle of the triangle `(a, b, c)`, given relative to
/// the query point: positive when the query sees its vertices
/// counter-clockwise (from behind an outward face), 0 for a query in the
/// triangle's plane.
fn solid_angle(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let (la, lb, lc) = (a.length(), b.length(), c.length());
    let num = a.dot(b.cross(c));
    let den = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
    2.0 * num.atan2(den)
}

/// `u ⊗ v` as a matrix whose column j is `u · v[j]`, so that entry (i, j)
/// is `u[i] v[j]`.
fn outer(u: DVec3, v: DVec3) -> DMat3 {
    DMat3::from_cols(u * v.x, u * v.y, u * v.z)
}

fn to_f32(m: DMat3) -> [[f32; 3]; 3] {
    m.to_cols_array_2d().map(|c| c.map(|x| x as f32))
}

fn to_f64(m: [[f32; 3]; 3]) -> DMat3 {
    DMat3::from_cols_array_2d(&m.map(|c| c.map(f64::from)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    /// A welded cube `[0, n]³` with each face cut into unit squares, so
    /// that queries on the lattice's planes line up with edges and vertices
    /// (where ray parity needed symbolic perturbation).
    fn lattice_cube(n: i64) -> TriMesh {
        let mut ids: HashMap<[i64; 3], u64> = HashMap::new();
        let mut pos = Vec::new();
        let mut id = |p: [i64; 3]| {
            *ids.entry(p).or_insert_with(|| {
                pos.push(DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64));
                pos.len() as u64 - 1
            })
        };
        let mut tris = Vec::new();
        for axis in 0..3 {
            for side in [0, n] {
                for i in 0..n {
                    for j in 0..n {
                        let at = |a: i64, b: i64| {
                            let mut p = [0; 3];
                            p[axis] = side;
                            p[(axis + 1) % 3] = a;
                            p[(axis + 2) % 3] = b;
                            p
                        };
                        let q = [at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)].map(&mut id);
                        if (i + j) % 2 == 0 {
                            tris.push([q[0], q[1], q[2]]);
                            tris.push([q[0], q[2], q[3]]);
                        } else {
                            tris.push([q[0], q[1], q[3]]);
                            tris.push([q[1], q[2], q[3]]);
                        }
                    }
                }
            }
        }
        let mut mesh = TriMesh::new(pos, tris).unwrap().0;
        mesh.orient_consistently();
        mesh.orient_outward();
        mesh
    }

    fn widen(t: Vec<[u32; 3]>) -> Vec<[u64; 3]> {
        t.into_iter().map(|t| t.map(u64::from)).collect()
    }

    /// Direct summation over every triangle: the reference.
    fn exact(mesh: &TriMesh, p: DVec3) -> f64 {
        let pos = mesh.positions();
        mesh.triangles()
            .iter()
            .map(|t| solid_angle(pos[t[0] as usize] - p, pos[t[1] as usize] - p, pos[t[2] as usize] - p))
            .sum::<f64>()
            / (4.0 * std::f64::consts::PI)
    }

    #[test]
    fn inside_and_outside_of_a_closed_cube_through_its_vertices_and_edges() {
        let n = 8;
        let mesh = lattice_cube(n);
        assert!(mesh.topology().closed);
        let test = InsideTest::new(&mesh);
        let mut checked = 0;
        for i in -1..=2 * n + 1 {
            for j in -1..=2 * n + 1 {
                for k in -1..=2 * n + 1 {
                    let p = DVec3::new(i as f64, j as f64, k as f64) * 0.5;
                    let inside = [p.x, p.y, p.z].iter().all(|&c| c > 0.0 && c < n as f64);
                    let outside = [p.x, p.y, p.z].iter().any(|&c| c < 0.0 || c > n as f64);
                    if inside || outside {
                        let w = test.winding(p);
                        let want = if inside { 1.0 } else { 0.0 };
                        assert!((w - want).abs() < 0.02, "{p}: {w}");
                        checked += 1;
                    }
                }
            }
        }
        assert!(checked > 4000);
    }

    #[test]
    fn the_tree_matches_direct_summation() {
        let mesh = lattice_cube(12);
        let test = InsideTest::new(&mesh);
        assert!(test.nodes.len() > 50, "the test must exercise far nodes");
        // A fixed pseudo-random cloud in and around the cube.
        let mut s = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut worst = 0.0f64;
        for _ in 0..2000 {
            let p = DVec3::new(next(), next(), next()) * 24.0 - DVec3::splat(6.0);
            worst = worst.max((test.winding(p) - exact(&mesh, p)).abs());
        }
        assert!(worst < 1e-2, "worst error {worst}");
    }

    #[test]
    fn a_hole_or_a_missing_face_still_leaves_the_inside_inside() {
        let mesh = lattice_cube(8);
        // Remove the faces of one 2×2 patch of the top (a hole an eighth of
        // the side across), and then a whole side.
        let top: Vec<usize> = (0..mesh.triangles().len())
            .filter(|&t| {
                let c = mesh.triangles()[t].map(|v| mesh.positions()[v as usize]);
                let m = (c[0] + c[1] + c[2]) / 3.0;
                m.z == 8.0 && m.x > 3.0 && m.x < 5.0 && m.y > 3.0 && m.y < 5.0
            })
            .collect();
        assert_eq!(top.len(), 8);
        let keep: Vec<[u32; 3]> =
            mesh.triangles().iter().enumerate().filter(|(i, _)| !top.contains(i)).map(|(_, t)| *t).collect();
        let holed = TriMesh::new(mesh.positions().to_vec(), widen(keep)).unwrap().0;
        assert!(!holed.topology().closed);
        let test = InsideTest::new(&holed);
        for p in [DVec3::splat(4.0), DVec3::new(4.0, 4.0, 7.0), DVec3::new(1.0, 1.0, 1.0)] {
            assert!(test.winding(p) > 0.75, "{p}: {}", test.winding(p));
        }
        for p in [DVec3::new(4.0, 4.0, 9.0), DVec3::new(-1.0, 4.0, 4.0), DVec3::splat(20.0)] {
            assert!(test.winding(p) < 0.25, "{p}: {}", test.winding(p));
        }
        let side: Vec<[u32; 3]> = mesh
            .triangles()
            .iter()
            .filter(|t| !t.iter().all(|&v| mesh.positions()[v as usize].x == 0.0))
            .copied()
            .collect();
        let open = TriMesh::new(mesh.positions().to_vec(), widen(side)).unwrap().0;
        // With a whole side missing the centre still sees five sixths of
        // the surface.
        assert!(InsideTest::new(&open).flags(&[DVec3::splat(4.0)])[0]);
    }

    #[test]
    fn overlapping_bodies_are_one_solid() {
        // Two boxes that pass through each other, as separate shells: ray
        // parity calls their overlap outside (two crossings).
        let a = TriMesh::cuboid(DVec3::new(2.0, 0.5, 0.5));
        let b = a.map_positions(|p| DVec3::new(p.y, p.x, p.z));
        let mut pos = a.positions().to_vec();
        pos.extend_from_slice(b.positions());
        let mut tris = a.triangles().to_vec();
        tris.extend(b.triangles().iter().map(|t| t.map(|v| v + 8)));
        let mut soup = TriMesh::new(pos, widen(tris)).unwrap().0;
        soup.orient_outward();
        let test = InsideTest::new(&soup);
        let w = test.windings(&[DVec3::ZERO, DVec3::new(1.5, 0.0, 0.0), DVec3::new(1.5, 1.5, 0.0)]);
        assert!((w[0] - 2.0).abs() < 1e-9 && (w[1] - 1.0).abs() < 1e-9 && w[2].abs() < 1e-9, "{w:?}");
        assert_eq!(
            test.flags(&[DVec3::ZERO, DVec3::new(0.0, 1.5, 0.0), DVec3::new(1.5, 1.5, 0.0)]),
            [true, true, false]
        );
    }

    #[test]
    fn the_answer_does_not_depend_on_the_thread_count() {
        let mesh = lattice_cube(10);
        let pts: Vec<DVec3> = (0..500).map(|i| DVec3::new(i as f64 * 0.031, (i * 7 % 13) as f64, 5.0)).collect();
        let test = InsideTest::new(&mesh);
        let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap().install(|| test.windings(&pts));
        let two = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap().install(|| test.windings(&pts));
        assert_eq!(
            one.iter().map(|w| w.to_bits()).collect::<Vec<_>>(),
            two.iter().map(|w| w.to_bits()).collect::<Vec<_>>()
        );
    }
}
