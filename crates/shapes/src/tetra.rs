//! Marching tetrahedra on the Freudenthal (Kuhn) triangulation of a cubic
//! grid.
//!
//! Written here rather than taken from a crate: the marching-cubes crates we
//! know either leave holes or non-manifold edges in ambiguous cells, or
//! return triangle soup without shared vertices. Marching tetrahedra has no
//! ambiguous cases: with every grid value classified strictly as inside
//! (`< 0`) or outside (`>= 0`), the output is the zero set of a piecewise
//! linear function over a triangulation of space, which is always a closed
//! 2-manifold separating inside from outside lattice points. Moving each
//! vertex along its edge (to the exact root) changes the geometry only, not
//! the connectivity.

use glam::DVec3;
use rayon::prelude::*;

/// Lattice offsets of the seven edge directions of the Freudenthal
/// triangulation: every edge joins a lattice point to one of these
/// neighbours, so `(lower point, direction)` names an edge uniquely.
const DIRS: [[usize; 3]; 7] = [[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 0], [1, 0, 1], [0, 1, 1], [1, 1, 1]];

/// The six permutations of the axes; each gives one tetrahedron of the cube
/// along its main diagonal.
const PERMS: [[usize; 3]; 6] = [[0, 1, 2], [0, 2, 1], [1, 0, 2], [1, 2, 0], [2, 0, 1], [2, 1, 0]];

/// One tetrahedron of the cube decomposition: its corners as cube-local
/// lattice offsets, a chain `c0 ≤ c1 ≤ c2 ≤ c3` componentwise so every edge
/// runs from a lower-index corner along a direction in [`DIRS`].
struct Tet {
    corners: [[usize; 3]; 4],
    /// For each sign pattern (bit `i` set when corner `i` is inside), the
    /// triangles as triples of corner pairs `(lower, upper)`, oriented so the
    /// normal points from inside to outside.
    cases: [Vec<[(usize, usize); 3]>; 16],
}

fn dir_index(off: [usize; 3]) -> usize {
    DIRS.iter().position(|&d| d == off).expect("Freudenthal edge direction")
}

fn build_tets() -> Vec<Tet> {
    PERMS
        .iter()
        .map(|perm| {
            let mut corners = [[0usize; 3]; 4];
            for k in 0..3 {
                corners[k + 1] = corners[k];
                corners[k + 1][perm[k]] = 1;
            }
            let c = corners.map(|c| DVec3::new(c[0] as f64, c[1] as f64, c[2] as f64));
            let cases = std::array::from_fn(|mask: usize| {
                let inside: Vec<usize> = (0..4).filter(|&i| mask & (1 << i) != 0).collect();
                let outside: Vec<usize> = (0..4).filter(|&i| mask & (1 << i) == 0).collect();
                let e = |a: usize, b: usize| (a.min(b), a.max(b));
                let raw: Vec<[(usize, usize); 3]> = match (inside.len(), outside.len()) {
                    (1, 3) => {
                        let p = inside[0];
                        vec![[e(p, outside[0]), e(p, outside[1]), e(p, outside[2])]]
                    }
                    (3, 1) => {
                        let p = outside[0];
                        vec![[e(p, inside[0]), e(p, inside[1]), e(p, inside[2])]]
                    }
                    (2, 2) => {
                        // The four crossing edges form a cycle p-r, p-s, q-s,
                        // q-r; any diagonal works since it stays inside the
                        // tetrahedron.
                        let (p, q, r, s) = (inside[0], inside[1], outside[0], outside[1]);
                        vec![[e(p, r), e(p, s), e(q, s)], [e(p, r), e(q, s), e(q, r)]]
                    }
                    _ => Vec::new(),
                };
                let centroid = |ix: &[usize]| ix.iter().map(|&i| c[i]).sum::<DVec3>() / ix.len().max(1) as f64;
                let out_dir = centroid(&outside) - centroid(&inside);
                raw.into_iter()
                    .map(|mut t| {
                        // Orientation decided on edge midpoints in lattice
                        // coordinates, where the triangle is never
                        // degenerate, whatever the final vertex positions.
                        let m = t.map(|(a, b)| 0.5 * (c[a] + c[b]));
                        if (m[1] - m[0]).cross(m[2] - m[0]).dot(out_dir) < 0.0 {
                            t.swap(1, 2);
                        }
                        t
                    })
                    .collect()
            });
            Tet { corners, cases }
        })
        .collect()
}

/// Extracts the zero set of `f` inside the box `lo..hi`, which must contain
/// the whole solid `{f < 0}`, on a grid of spacing `h`.
///
/// Returns shared vertices (on the exact zero set, found by safeguarded
/// regula falsi) and triangles counter-clockwise seen from outside. The
/// result is deterministic: slabs are processed in parallel but vertices are
/// numbered by sorted edge key.
pub(crate) fn extract<F>(f: &F, lo: DVec3, hi: DVec3, h: f64) -> (Vec<DVec3>, Vec<[u32; 3]>)
where
    F: Fn(DVec3) -> f64 + Sync,
{
    // An irrational-looking shift keeps lattice points off the shapes'
    // symmetry planes, where values can be exactly zero and roots would land
    // on lattice points, making coincident vertices.
    let origin = lo - DVec3::splat(2.0 * h) + DVec3::new(0.123_456_7, 0.234_567_8, 0.345_678_9) * h;
    let n = ((hi - origin) / h).ceil() + DVec3::splat(2.0);
    let (nx, ny, nz) = (n.x as usize, n.y as usize, n.z as usize);
    let point = |i: usize, j: usize, k: usize| origin + h * DVec3::new(i as f64, j as f64, k as f64);
    let lin = |i: usize, j: usize, k: usize| (k * ny + j) * nx + i;

    let mut values = vec![0.0f64; nx * ny * nz];
    values.par_chunks_mut(nx * ny).enumerate().for_each(|(k, slab)| {
        for j in 0..ny {
            for i in 0..nx {
                let onboundary = i == 0 || j == 0 || k == 0 || i == nx - 1 || j == ny - 1 || k == nz - 1;
                let v = f(point(i, j, k));
                // The boundary is outside by construction of the box; forcing
                // it keeps the surface closed even if a caller's box is tight.
                slab[j * nx + i] = if onboundary { v.max(0.0) } else { v };
            }
        }
    });

    let tets = build_tets();
    let tet_dirs: Vec<[[usize; 4]; 4]> = tets
        .iter()
        .map(|t| {
            std::array::from_fn(|a| {
                std::array::from_fn(|b| {
                    if b > a {
                        dir_index([0, 1, 2].map(|x| t.corners[b][x] - t.corners[a][x]))
                    } else {
                        usize::MAX
                    }
                })
            })
        })
        .collect();

    let key_tris: Vec<[u64; 3]> = (0..nz - 1)
        .into_par_iter()
        .flat_map_iter(|k| {
            let mut out = Vec::new();
            for j in 0..ny - 1 {
                for i in 0..nx - 1 {
                    for (t, dirs) in tets.iter().zip(&tet_dirs) {
                        let idx = t.corners.map(|c| lin(i + c[0], j + c[1], k + c[2]));
                        let mut mask = 0;
                        for (bit, &ix) in idx.iter().enumerate() {
                            if values[ix] < 0.0 {
                                mask |= 1 << bit;
                            }
                        }
                        for tri in &t.cases[mask] {
                            out.push(tri.map(|(a, b)| idx[a] as u64 * 8 + dirs[a][b] as u64));
                        }
                    }
                }
            }
            out
        })
        .collect();

    let mut keys: Vec<u64> = key_tris.iter().flatten().copied().collect();
    keys.par_sort_unstable();
    keys.dedup();

    let positions: Vec<DVec3> = keys
        .par_iter()
        .map(|&key| {
            let base = (key / 8) as usize;
            let d = DIRS[(key % 8) as usize];
            let (i, j, k) = (base % nx, (base / nx) % ny, base / (nx * ny));
            let (i2, j2, k2) = (i + d[0], j + d[1], k + d[2]);
            let (pa, va) = (point(i, j, k), values[base]);
            let (pb, vb) = (point(i2, j2, k2), values[lin(i2, j2, k2)]);
            if va < 0.0 {
                root(f, pa, va, pb, vb)
            } else {
                root(f, pb, vb, pa, va)
            }
        })
        .collect();

    let tris = key_tris.par_iter().map(|t| t.map(|k| keys.binary_search(&k).expect("key collected") as u32)).collect();
    (positions, tris)
}

/// Root of `f` on the segment from `a` (`fa < 0`) to `b` (`fb >= 0`) by the
/// Illinois variant of regula falsi, which converges superlinearly on the
/// smooth distance fields here yet never leaves the bracket.
fn root<F: Fn(DVec3) -> f64>(f: &F, a: DVec3, fa: f64, b: DVec3, fb: f64) -> DVec3 {
    let (mut t0, mut f0, mut t1, mut f1) = (0.0f64, fa, 1.0f64, fb);
    // The best point seen, by its true value: Illinois scales the stored end
    // values, so those no longer tell which end is closer.
    let (mut best_t, mut best_f) = if -fa < fb { (0.0, -fa) } else { (1.0, fb) };
    let mut last = 0i8;
    for _ in 0..100 {
        if best_f < 1e-15 {
            break;
        }
        let mut t = (t0 * f1 - t1 * f0) / (f1 - f0);
        if !(t > t0 && t < t1) {
            t = 0.5 * (t0 + t1);
        }
        if t <= t0 || t >= t1 {
            break;
        }
        let ft = f(a.lerp(b, t));
        if ft.abs() < best_f {
            (best_t, best_f) = (t, ft.abs());
        }
        if ft < 0.0 {
            t0 = t;
            f0 = ft;
            if last == -1 {
                f1 *= 0.5;
            }
            last = -1;
        } else {
            t1 = t;
            f1 = ft;
            if last == 1 {
                f0 *= 0.5;
            }
            last = 1;
        }
    }
    a.lerp(b, best_t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sphere_is_closed_and_oriented() {
        let f = |p: DVec3| p.length() - 0.5;
        let (pos, tris) = extract(&f, DVec3::splat(-0.5), DVec3::splat(0.5), 0.1);
        let (m, dropped) = rbfskel_mesh::TriMesh::new(pos, tris.iter().map(|t| t.map(u64::from)).collect()).unwrap();
        let _ = dropped;
        let topo = m.topology();
        assert!(topo.closed, "{topo:?}");
        assert_eq!(topo.genus, 0);
        assert_eq!(topo.components, 1);
        let v = m.signed_volume_of(0..m.triangles().len());
        assert!(v > 0.0);
    }
}
