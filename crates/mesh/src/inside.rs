//! Point-in-mesh by ray parity.
//!
//! Each query casts three rays in fixed, generic directions; a ray crossing
//! the surface an odd number of times says "inside", and the majority of
//! the three decides. For a closed (watertight) mesh each ray is already
//! right except for rounding right at an edge or vertex, which the vote
//! absorbs; for an open mesh parity has no exact meaning and the vote is an
//! approximation that is good when the holes are small.
//!
//! Ray hits are found through a uniform grid over the triangles projected on
//! the plane perpendicular to the ray, so a query looks only at the
//! triangles in one cell: a 3M-triangle mesh takes a few linear passes to
//! index and each query costs next to nothing.
//!
//! A ray through an edge or vertex is decided by symbolic perturbation: the
//! query is treated as moved by `(ε, ε²)` in the projection plane, and each
//! edge's orientation test is computed in a canonical vertex order so the
//! two triangles sharing an edge always disagree about which side the query
//! is on. The ray then hits exactly one of them.

use crate::TriMesh;
use glam::{DMat3, DVec3, EulerRot};
use rayon::prelude::*;

/// Whether each point is inside the mesh (majority of three ray parities).
/// Indexes the mesh for this one call; [`InsideTest`] keeps the index for
/// several.
pub fn inside_flags(mesh: &TriMesh, points: &[DVec3]) -> Vec<bool> {
    if points.is_empty() {
        return Vec::new();
    }
    InsideTest::new(mesh).flags(points)
}

/// A mesh indexed for point-in-mesh queries: indexing a multi-million
/// triangle mesh takes a good part of a second, so a caller with several
/// batches of points builds this once.
pub struct InsideTest<'a> {
    casters: [RayCaster<'a>; 3],
}

impl<'a> InsideTest<'a> {
    /// Indexes the mesh along the three ray directions.
    pub fn new(mesh: &'a TriMesh) -> Self {
        // A fixed rotation of the coordinate axes: generic enough that the
        // rays are not parallel to the faces of axis-aligned models (boxes,
        // extruded shapes), deterministic, and mutually orthogonal for
        // independence.
        let rot = DMat3::from_euler(EulerRot::XYZ, 0.5417, 0.7171, 1.1197);
        let axes = [rot.x_axis, rot.y_axis, rot.z_axis];
        let caster = |i: usize| RayCaster::new(mesh, axes[i], axes[(i + 1) % 3], axes[(i + 2) % 3]);
        Self { casters: [caster(0), caster(1), caster(2)] }
    }

    /// Whether each point is inside (majority of three ray parities).
    pub fn flags(&self, points: &[DVec3]) -> Vec<bool> {
        points.par_iter().map(|&p| self.casters.iter().filter(|c| c.crossings(p) % 2 == 1).count() >= 2).collect()
    }
}

/// The fraction of `points` inside the mesh, 0 for no points. Exact (up to
/// rounding) for a closed mesh; approximate for an open one (see the
/// module notes).
pub fn inside_fraction(mesh: &TriMesh, points: &[DVec3]) -> f64 {
    if points.is_empty() {
        return 0.0;
    }
    inside_flags(mesh, points).iter().filter(|&&b| b).count() as f64 / points.len() as f64
}

/// The triangles projected on the plane spanned by `u`, `w`, bucketed in a
/// grid, for rays cast along `+d`.
struct RayCaster<'a> {
    tris: &'a [[u32; 3]],
    /// Projected 2D coordinates of each vertex.
    uv: Vec<[f64; 2]>,
    /// Each vertex's coordinate along the ray.
    depth: Vec<f64>,
    d: DVec3,
    u: DVec3,
    w: DVec3,
    lo: [f64; 2],
    inv_cell: [f64; 2],
    dims: [usize; 2],
    /// Cell `c`'s triangles are `items[start[c]..start[c + 1]]`.
    start: Vec<u32>,
    items: Vec<u32>,
}

impl<'a> RayCaster<'a> {
    fn new(mesh: &'a TriMesh, d: DVec3, u: DVec3, w: DVec3) -> Self {
        let pos = mesh.positions();
        let tris = mesh.triangles();
        let uv: Vec<[f64; 2]> = pos.par_iter().map(|p| [p.dot(u), p.dot(w)]).collect();
        let depth: Vec<f64> = pos.par_iter().map(|p| p.dot(d)).collect();
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for t in tris {
            for &v in t {
                for k in 0..2 {
                    lo[k] = lo[k].min(uv[v as usize][k]);
                    hi[k] = hi[k].max(uv[v as usize][k]);
                }
            }
        }
        let ext = [(hi[0] - lo[0]).max(f64::MIN_POSITIVE), (hi[1] - lo[1]).max(f64::MIN_POSITIVE)];
        // About one cell per triangle, shaped like the projection; halved
        // until the buckets stay within a few entries per triangle, so that
        // a few huge triangles over a fine mesh cannot blow up memory.
        let nt = tris.len() as f64;
        let aspect = (ext[0] / ext[1]).clamp(1e-3, 1e3);
        let mut dims = [
            ((nt * aspect).sqrt().ceil() as usize).clamp(1, 4096),
            ((nt / aspect).sqrt().ceil() as usize).clamp(1, 4096),
        ];
        let budget = 8 * tris.len() + (1 << 20);
        let cell_range = |t: &[u32; 3], dims: [usize; 2]| -> [[usize; 2]; 2] {
            let mut r = [[usize::MAX, 0]; 2];
            for k in 0..2 {
                let inv = dims[k] as f64 / ext[k];
                for &v in t {
                    let c = cell_coord(uv[v as usize][k], lo[k], inv, dims[k]);
                    r[k][0] = r[k][0].min(c);
                    r[k][1] = r[k][1].max(c);
                }
            }
            r
        };
        loop {
            let total: usize = tris
                .par_iter()
                .map(|t| {
                    let r = cell_range(t, dims);
                    (r[0][1] - r[0][0] + 1) * (r[1][1] - r[1][0] + 1)
                })
                .sum();
            if total <= budget || (dims[0] == 1 && dims[1] == 1) {
                break;
            }
            dims = [dims[0].div_ceil(2), dims[1].div_ceil(2)];
        }
        let ncell = dims[0] * dims[1];
        let mut count = vec![0u32; ncell + 1];
        // Two passes (count, then fill) recomputing each triangle's cells:
        // storing them would cost more memory than the index itself.
        for t in tris {
            let r = cell_range(t, dims);
            for y in r[1][0]..=r[1][1] {
                for x in r[0][0]..=r[0][1] {
                    count[y * dims[0] + x + 1] += 1;
                }
            }
        }
        for c in 0..ncell {
            count[c + 1] += count[c];
        }
        let start = count;
        let mut fill = start.clone();
        let mut items = vec![0u32; start[ncell] as usize];
        for (ti, t) in tris.iter().enumerate() {
            let r = cell_range(t, dims);
            for y in r[1][0]..=r[1][1] {
                for x in r[0][0]..=r[0][1] {
                    let c = y * dims[0] + x;
                    items[fill[c] as usize] = ti as u32;
                    fill[c] += 1;
                }
            }
        }
        let inv_cell = [dims[0] as f64 / ext[0], dims[1] as f64 / ext[1]];
        Self { tris, uv, depth, d, u, w, lo, inv_cell, dims, start, items }
    }

    /// Number of triangles the ray from `p` along `+d` crosses.
    fn crossings(&self, p: DVec3) -> usize {
        let q = [p.dot(self.u), p.dot(self.w)];
        let qd = p.dot(self.d);
        let hi =
            [self.lo[0] + self.dims[0] as f64 / self.inv_cell[0], self.lo[1] + self.dims[1] as f64 / self.inv_cell[1]];
        if !(q[0] >= self.lo[0] && q[0] <= hi[0] && q[1] >= self.lo[1] && q[1] <= hi[1]) {
            return 0;
        }
        let cx = cell_coord(q[0], self.lo[0], self.inv_cell[0], self.dims[0]);
        let cy = cell_coord(q[1], self.lo[1], self.inv_cell[1], self.dims[1]);
        let c = cy * self.dims[0] + cx;
        let mut n = 0;
        for &ti in &self.items[self.start[c] as usize..self.start[c + 1] as usize] {
            let t = self.tris[ti as usize];
            let mut o = [0.0; 3];
            let mut side = [0i8; 3];
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                (o[k], side[k]) = self.edge_side(a, b, q);
            }
            if side[0] == 0 || side[0] != side[1] || side[1] != side[2] {
                continue;
            }
            // Barycentric weights are the sub-areas opposite each vertex.
            let total = o[0] + o[1] + o[2];
            if total == 0.0 {
                continue;
            }
            let [da, db, dc] = t.map(|v| self.depth[v as usize]);
            let hit = (o[1] * da + o[2] * db + o[0] * dc) / total;
            if hit > qd {
                n += 1;
            }
        }
        n
    }

    /// Signed area of `(a, b, q)` and the side of edge `a → b` the query is
    /// on, with zero broken by the perturbation `q + (ε, ε²)`. Computed from
    /// the lower-numbered vertex so both triangles on an edge see the same
    /// number, then flipped to `a → b`.
    fn edge_side(&self, a: u32, b: u32, q: [f64; 2]) -> (f64, i8) {
        let (lo, hi, flip) = if a < b { (a, b, 1.0) } else { (b, a, -1.0) };
        let (pl, ph) = (self.uv[lo as usize], self.uv[hi as usize]);
        let (ex, ey) = (ph[0] - pl[0], ph[1] - pl[1]);
        let o = ex * (q[1] - pl[1]) - ey * (q[0] - pl[0]);
        // d/dε of the perturbed area is -ey, then d/dε² is ex.
        let s = if o != 0.0 {
            o.signum()
        } else if ey != 0.0 {
            -ey.signum()
        } else if ex != 0.0 {
            ex.signum()
        } else {
            0.0
        };
        (o * flip, (s * flip) as i8)
    }
}

/// The grid cell of coordinate `x`, clamped so the upper boundary and
/// rounding stay in range; used for triangles and queries alike so a query
/// inside a triangle's bounds is always in one of its cells.
fn cell_coord(x: f64, lo: f64, inv: f64, n: usize) -> usize {
    (((x - lo) * inv) as usize).min(n - 1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    /// A welded cube `[0, n]³` with each face cut into unit squares, so
    /// that axis-aligned rays from integer and half-integer points pass
    /// exactly through vertices and edges.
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
                        // Alternate the diagonal so both directions occur.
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
        TriMesh::new(pos, tris).unwrap().0
    }

    #[test]
    fn every_single_ray_is_right_through_vertices_and_edges() {
        let n = 4;
        let mesh = lattice_cube(n);
        assert!(mesh.topology().closed);
        let (x, y, z) = (DVec3::X, DVec3::Y, DVec3::Z);
        let mut checked = 0;
        for (d, u, w) in [(x, y, z), (y, z, x), (z, x, y), (-x, z, y)] {
            let caster = RayCaster::new(&mesh, d, u, w);
            for i in -1..=2 * n + 1 {
                for j in -1..=2 * n + 1 {
                    for k in -1..=2 * n + 1 {
                        let p = DVec3::new(i as f64, j as f64, k as f64) * 0.5;
                        let inside = [p.x, p.y, p.z].iter().all(|&c| c > 0.0 && c < n as f64);
                        let outside = [p.x, p.y, p.z].iter().any(|&c| c < 0.0 || c > n as f64);
                        if inside || outside {
                            assert_eq!(caster.crossings(p) % 2 == 1, inside, "{p} along {d}");
                            checked += 1;
                        }
                    }
                }
            }
        }
        assert!(checked > 1000);
    }
}
