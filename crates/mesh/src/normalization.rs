//! The similarity into the paper's 2×2×2 cube, chosen from the shape alone
//! so that a rotated, moved or scaled mesh lands on the same cube
//! coordinates (up to rounding).

use crate::TriMesh;
use glam::{DMat3, DVec3};

/// The similarity that maps a mesh into the paper's 2×2×2 cube: rotated
/// into the principal axes of its vertices, centred on its box in that
/// frame and scaled so the box's longest side is 2.
///
/// Every cube-unit parameter (RBF radius, thinning grid, cluster range)
/// then means the same on a mesh whatever its orientation, which an
/// axis-aligned box would not give: its longest side changes as the mesh
/// turns.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Normalization {
    /// The input point that maps to the cube's origin: the centre of the
    /// mesh's box in the principal frame.
    pub center: DVec3,
    /// Input units per cube unit (positive).
    pub scale: f64,
    /// Cube axis `k` in input coordinates is column `k`: the principal axes
    /// by decreasing variance. Always a rotation (orthonormal, determinant
    /// +1), so faces that point outward in the input still do in the cube.
    pub axes: DMat3,
}

/// Relative size below which a third moment counts as zero (a shape
/// symmetric along that axis), so that rounding cannot pick the sign.
const SYMMETRIC: f64 = 1e-9;

impl Normalization {
    /// The normalisation of this mesh, from the vertices that lie on a
    /// triangle: an isolated vertex is not part of the surface and must not
    /// move or shrink it.
    pub fn of(mesh: &TriMesh) -> Self {
        let mut used = vec![false; mesh.n_vertices()];
        for t in mesh.triangles() {
            for &v in t {
                used[v as usize] = true;
            }
        }
        let points: Vec<DVec3> = mesh.positions().iter().zip(&used).filter(|(_, &u)| u).map(|(&p, _)| p).collect();
        Self::of_points(&points).expect("a valid TriMesh has a triangle of non-zero area")
    }

    /// The normalisation of a point set, as [`Normalization::of`] computes it
    /// for a mesh's vertices; `None` for no points, a non-finite one, or
    /// points that are all equal.
    pub fn of_points(points: &[DVec3]) -> Option<Self> {
        if points.is_empty() || !points.iter().all(|p| p.is_finite()) {
            return None;
        }
        // First into [-1, 1]³ by the axis-aligned box, so the moments below
        // neither overflow nor underflow whatever the input's magnitude;
        // halving before subtracting keeps the box finite near ±f64::MAX.
        let (lo, hi) =
            points.iter().fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), &p| (lo.min(p), hi.max(p)));
        let c0 = 0.5 * lo + 0.5 * hi;
        let e0 = (0.5 * hi - 0.5 * lo).max_element();
        if e0 <= 0.0 {
            return None;
        }
        let q: Vec<DVec3> = points.iter().map(|&p| (p - c0) / e0).collect();
        let n = q.len() as f64;
        let mean = q.iter().fold(DVec3::ZERO, |s, &p| s + p) / n;
        let mut cov = DMat3::ZERO;
        for &p in &q {
            let d = p - mean;
            cov += DMat3::from_cols(d * d.x, d * d.y, d * d.z);
        }
        let axes = principal_frame(cov / n, &q, mean);
        let t: Vec<DVec3> = q.iter().map(|&p| axes.transpose() * p).collect();
        let (tlo, thi) = t.iter().fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), &p| (lo.min(p), hi.max(p)));
        let half = (0.5 * (thi - tlo)).max_element();
        // Points that are not all equal span some direction of any frame.
        debug_assert!(half > 0.0);
        Some(Self { center: c0 + e0 * (axes * (0.5 * (tlo + thi))), scale: e0 * half, axes })
    }

    /// Input coordinates → cube coordinates.
    pub fn to_cube(&self, p: DVec3) -> DVec3 {
        self.axes.transpose() * (p - self.center) / self.scale
    }

    /// Cube coordinates → input coordinates.
    pub fn from_cube(&self, p: DVec3) -> DVec3 {
        self.axes * (p * self.scale) + self.center
    }
}

/// The eigenvectors of the covariance `cov` of the points `q` (mean
/// `mean`) as the columns of a rotation, ordered by decreasing eigenvalue,
/// with signs fixed by the shape so that they do not depend on the
/// orientation it came in.
fn principal_frame(cov: DMat3, q: &[DVec3], mean: DVec3) -> DMat3 {
    let (values, vectors) = symmetric_eigen(cov);
    let mut order = [0usize, 1, 2];
    // Stable: equal eigenvalues keep the solver's order, which is
    // deterministic for a given input.
    order.sort_by(|&a, &b| values[b].total_cmp(&values[a]));
    let e1 = vectors.col(order[0]).normalize_or(DVec3::X);
    let e2 = vectors.col(order[1]);
    let e2 = (e2 - e2.dot(e1) * e1).try_normalize().unwrap_or_else(|| e1.any_orthonormal_vector());
    let (e1, e2) = (e1 * axis_sign(e1, q, mean), e2 * axis_sign(e2, q, mean));
    // The third axis by handedness, not by its own moment: a reflection
    // would turn every outward face inward.
    DMat3::from_cols(e1, e2, e1.cross(e2))
}

/// +1 or −1: the sign that makes the points' third moment along `e`
/// positive (their long tail points along +e). When the shape is symmetric
/// along `e` that moment is rounding noise, and the first point clearly off
/// the mid-plane decides instead, so vertex order (which moves with the
/// mesh) breaks the tie rather than rounding.
fn axis_sign(e: DVec3, q: &[DVec3], mean: DVec3) -> f64 {
    let (mut m3, mut abs3, mut far) = (0.0, 0.0, 0.0f64);
    for &p in q {
        let t = (p - mean).dot(e);
        m3 += t * t * t;
        abs3 += (t * t * t).abs();
        far = far.max(t.abs());
    }
    if m3.abs() > SYMMETRIC * abs3 {
        return m3.signum();
    }
    q.iter().map(|&p| (p - mean).dot(e)).find(|t| t.abs() > 1e-6 * far).map_or(1.0, f64::signum)
}

/// Eigenvalues and eigenvectors (columns) of a symmetric 3×3 matrix by
/// cyclic Jacobi rotations: a few sweeps reach rounding level, and every
/// step is a rotation, so the vectors stay orthonormal even when
/// eigenvalues coincide (a sphere, a flat sheet), where any orthonormal
/// basis of the eigenspace is a right answer.
pub fn symmetric_eigen(m: DMat3) -> ([f64; 3], DMat3) {
    // Row-major or column-major is the same for a symmetric matrix; the
    // updates below treat a[i][j] as row i, column j.
    let mut a = m.to_cols_array_2d();
    let mut v = DMat3::IDENTITY.to_cols_array_2d();
    let scale = a.iter().flatten().fold(0.0f64, |s, x| s.max(x.abs()));
    for _sweep in 0..64 {
        let off = a[0][1].abs() + a[0][2].abs() + a[1][2].abs();
        if off <= f64::EPSILON * 1e-3 * scale || off == 0.0 {
            break;
        }
        for (p, r) in [(0, 1), (0, 2), (1, 2)] {
            let apr = a[p][r];
            if apr == 0.0 {
                continue;
            }
            // Rotation angle that zeroes a[p][r]; the smaller root keeps
            // the rotation below 45° (Numerical Recipes §11.1).
            let theta = (a[r][r] - a[p][p]) / (2.0 * apr);
            let t = theta.signum() / (theta.abs() + theta.hypot(1.0));
            let c = 1.0 / t.hypot(1.0);
            let s = t * c;
            // A ← Pᵀ·A·P, P the rotation in the (p, r) plane.
            for row in &mut a {
                let (akp, akr) = (row[p], row[r]);
                row[p] = c * akp - s * akr;
                row[r] = s * akp + c * akr;
            }
            let (ap, ar) = (a[p], a[r]);
            for k in 0..3 {
                a[p][k] = c * ap[k] - s * ar[k];
                a[r][k] = s * ap[k] + c * ar[k];
            }
            a[p][r] = 0.0;
            a[r][p] = 0.0;
            // `v` holds columns, so v[p] is column p of V: V ← V·P.
            let (vp, vr) = (v[p], v[r]);
            for k in 0..3 {
                v[p][k] = c * vp[k] - s * vr[k];
                v[r][k] = s * vp[k] + c * vr[k];
            }
        }
    }
    ([a[0][0], a[1][1], a[2][2]], DMat3::from_cols_array_2d(&v))
}

/// A mesh made ready for the method: its faces oriented consistently and
/// outward, and mapped into the cube, where every later stage works.
#[derive(Clone, Debug)]
pub struct CubeMesh {
    /// The input, oriented (input coordinates).
    pub mesh: TriMesh,
    /// The same mesh in cube coordinates.
    pub cube: TriMesh,
    /// Input ↔ cube coordinates.
    pub normalization: Normalization,
    /// Faces reversed because their winding disagreed with their
    /// neighbours'.
    pub n_reoriented: usize,
    /// Closed components turned to face outward.
    pub n_flipped: usize,
    /// Where `cube`'s edges were split for the fit: its triangles before,
    /// over the first of its vertices (a split appends the vertices it
    /// adds). The same surface in fewer triangles, for winding-number
    /// trees, whose exact near field costs per triangle: the split of a
    /// CAD soup's 60 triangles into 120,000 made its bodies take 4 s.
    pub coarse: Option<Vec<[u32; 3]>>,
}

impl CubeMesh {
    /// Orients `input` (see [`TriMesh::orient_consistently`] and
    /// [`TriMesh::orient_outward`]) and maps it into the cube.
    pub fn of(input: &TriMesh) -> Self {
        let mut mesh = input.clone();
        let n_reoriented = mesh.orient_consistently();
        let n_flipped = mesh.orient_outward();
        let normalization = Normalization::of(&mesh);
        let cube = mesh.map_positions(|p| normalization.to_cube(p));
        Self { mesh, cube, normalization, n_reoriented, n_flipped, coarse: None }
    }
}
