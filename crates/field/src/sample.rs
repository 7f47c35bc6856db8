//! The oriented surface sample every field is fitted to.
//!
//! The dense reference fits the paper's constraints at every vertex; the
//! scalable fields fit a thinned sample of fixed spacing, so that the field,
//! and the skeleton, do not change with the scan's resolution. Both start
//! from [`SurfaceSample::of_mesh`].

use glam::DVec3;
use rbfskel_mesh::spatial::grid_groups;
use rbfskel_mesh::TriMesh;

/// Points on the surface with outward unit normals, in cube coordinates,
/// and each point's share of the surface's area vector.
///
/// A point with a zero normal (a vertex on no triangle, or whose triangles
/// cancel) says nothing about the inside: it gets no constraint.
#[derive(Clone, Debug, Default)]
pub struct SurfaceSample {
    /// Positions.
    pub points: Vec<DVec3>,
    /// Outward unit normals (zero where there is none).
    pub normals: Vec<DVec3>,
    /// Each point's share of its triangles' area vectors (a third of each),
    /// unnormalised: what thinning sums, since the area vectors of a patch
    /// of surface sum to a vector fixed by the patch's boundary, and a
    /// scan's jitter, which tilts every unit normal, cancels out of the sum.
    pub area_vectors: Vec<DVec3>,
    /// Mean edge length of the mesh the sample came from: the spacing the
    /// default RBF radius and cluster range follow.
    pub mean_edge: f64,
}

impl SurfaceSample {
    /// Every vertex of a mesh in cube coordinates, with its area-weighted
    /// normal.
    pub fn of_mesh(cube: &TriMesh) -> Self {
        Self {
            points: cube.positions().to_vec(),
            normals: cube.vertex_normals(),
            area_vectors: area_vectors(cube),
            mean_edge: cube.mean_edge_length(),
        }
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Points that have a normal, and so give constraints.
    pub fn n_oriented(&self) -> usize {
        self.normals.iter().filter(|n| **n != DVec3::ZERO).count()
    }

    /// The sample thinned to cells of `spacing`: one stand-in per cell and
    /// side of the surface (so the two sides of a thin sheet stay apart),
    /// at the mean of its members, with the normal of their summed area
    /// vectors. Points without a normal are left out.
    ///
    /// The mean, not one member: on a scan whose vertices jitter by more
    /// than the normal offset k, a single vertex and its offset point put
    /// bumps, and false maxima, into the field just under the surface; the
    /// mean averages the jitter out, and on a clean mesh it lies within
    /// spacing²/(8·radius) of the surface, far below k.
    pub fn thinned(&self, spacing: f64) -> SurfaceSample {
        let side = self.surface_sides(spacing);
        let (group, reps) = grid_groups(&self.points, |i| side[i], spacing);
        let mut nsum = vec![DVec3::ZERO; reps.len()];
        let mut psum = vec![(DVec3::ZERO, 0u32); reps.len()];
        for (i, &g) in group.iter().enumerate() {
            nsum[g as usize] += self.area_vectors[i];
            psum[g as usize].0 += self.points[i];
            psum[g as usize].1 += 1;
        }
        let (points, normals): (Vec<DVec3>, Vec<DVec3>) = psum
            .iter()
            .zip(&nsum)
            .filter(|(_, n)| **n != DVec3::ZERO)
            .map(|(&(p, c), n)| (p / f64::from(c), n.normalize_or_zero()))
            .unzip();
        let area_vectors = nsum.into_iter().filter(|n| *n != DVec3::ZERO).collect();
        SurfaceSample { points, normals, area_vectors, mean_edge: self.mean_edge }
    }

    /// Which side of the surface each point is on within its grid cell
    /// (cell size `cell`): 0 or 1, and 2 for a point without a normal.
    ///
    /// The sides are told apart by the sign of each point's area vector
    /// against the cell's summed area vector, not by the octant of its unit
    /// normal: on a noisy scan the unit normals of one cell point into
    /// several octants, which would split the cell into groups with
    /// contradictory normals a few thousandths apart, while the two sides
    /// of a thin sheet, whose normals are opposite, still part.
    fn surface_sides(&self, cell: f64) -> Vec<u32> {
        let no_normal = |i: usize| self.normals[i] == DVec3::ZERO;
        let (cell_of, cells) = grid_groups(&self.points, |i| u32::from(no_normal(i)), cell);
        let mut cell_sum = vec![DVec3::ZERO; cells.len()];
        for (i, &c) in cell_of.iter().enumerate() {
            cell_sum[c as usize] += self.area_vectors[i];
        }
        (0..self.len())
            .map(|i| {
                if no_normal(i) {
                    2
                } else {
                    u32::from(self.area_vectors[i].dot(cell_sum[cell_of[i] as usize]) < 0.0)
                }
            })
            .collect()
    }
}

/// Each vertex's share of its triangles' area vectors (a third of each),
/// unnormalised.
fn area_vectors(mesh: &TriMesh) -> Vec<DVec3> {
    let pos = mesh.positions();
    let mut out = vec![DVec3::ZERO; pos.len()];
    for t in mesh.triangles() {
        let [a, b, c] = t.map(|v| pos[v as usize]);
        let n = (b - a).cross(c - a) / 6.0;
        for &v in t {
            out[v as usize] += n;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube_mesh() -> TriMesh {
        TriMesh::cuboid(DVec3::splat(0.5))
    }

    #[test]
    fn area_vectors_of_a_closed_surface_sum_to_zero_and_point_out() {
        let s = SurfaceSample::of_mesh(&cube_mesh());
        let sum: DVec3 = s.area_vectors.iter().sum();
        assert!(sum.length() < 1e-12, "{sum}");
        for (p, a) in s.points.iter().zip(&s.area_vectors) {
            assert!(a.dot(*p) > 0.0, "area vector {a} at {p} points inward");
        }
    }

    #[test]
    fn thinning_one_cell_per_side_keeps_opposite_sides_apart() {
        // Two parallel squares 0.01 apart facing away from each other: a
        // thin sheet. Cells of 10 hold both, but the sides must not merge.
        let mut p = Vec::new();
        let mut t = Vec::new();
        for (z, flip) in [(0.0, true), (0.01, false)] {
            let o = p.len() as u64;
            p.extend([
                DVec3::new(0.0, 0.0, z),
                DVec3::new(1.0, 0.0, z),
                DVec3::new(0.0, 1.0, z),
                DVec3::new(1.0, 1.0, z),
            ]);
            if flip {
                t.extend([[o, o + 2, o + 1], [o + 1, o + 2, o + 3]]);
            } else {
                t.extend([[o, o + 1, o + 2], [o + 1, o + 3, o + 2]]);
            }
        }
        let mesh = TriMesh::new(p, t).expect("valid").0;
        let thin = SurfaceSample::of_mesh(&mesh).thinned(10.0);
        assert_eq!(thin.len(), 2);
        assert!(thin.normals[0].dot(thin.normals[1]) < -0.99, "{:?}", thin.normals);
    }
}
