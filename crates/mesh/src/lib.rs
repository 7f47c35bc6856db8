//! Triangle meshes for rbfskel: reading (OBJ, PLY, OFF, STL), welding,
//! orientation, normals, connected components and the normalisation into the
//! paper's 2×2×2 cube.
//!
//! A [`TriMesh`] is always valid once built by [`TriMesh::new`] or [`read`]:
//! finite coordinates, indices in range, no degenerate triangles. Later stages
//! rely on that and do not re-check.

pub mod bodies;
pub mod cap;
pub mod inside;
mod io;
mod normalization;
pub mod refine;
pub mod spatial;
mod topology;
mod tri_tree;
pub mod union_find;
pub mod voxel;

pub use io::{
    check_output, from_arrays, read, read_bytes, read_mapped, write_atomic, write_obj, write_off, write_ply, write_stl,
    MeshError, MeshErrorKind, ReadMesh, Warning, MAX_COORDINATE,
};
pub use normalization::{symmetric_eigen, CubeMesh, Normalization};
pub use topology::{ComponentEuler, Components, EdgeTopology, TopologyReport};

use glam::DVec3;
use rayon::prelude::*;

/// Whether a triangle has non-zero area for its size: [`TriMesh`] keeps
/// exactly the triangles for which this holds.
///
/// The edges are scaled by a power of two (exact) to near unit size first:
/// an unscaled cross product overflows to inf or NaN from coordinates of
/// about 1e154 (its squared length from 1e77) and underflows to zero below
/// 1e-154, which would keep degenerate triangles or drop the tiny but real
/// triangles of a finely tessellated scan. At unit size, the squared length
/// of the cross product is zero only for a sliver whose area is below about
/// 1e-154 of its edges' square: degenerate for every later computation
/// (its unit normal does not exist in f64), so it goes too.
pub fn triangle_has_area([a, b, c]: [DVec3; 3]) -> bool {
    let (mut u, mut v) = (b - a, c - a);
    if !(u.is_finite() && v.is_finite()) {
        // Finite coordinates beyond ±f64::MAX / 2 can differ by more than
        // f64::MAX; halving first is exact at that magnitude.
        (u, v) = (0.5 * b - 0.5 * a, 0.5 * c - 0.5 * a);
    }
    let m = u.abs().max(v.abs()).max_element();
    if m == 0.0 {
        return false;
    }
    let k = unit_scale(m);
    (u * k).cross(v * k).length_squared() > 0.0
}

/// A power of two `k` with `m · k` near 1, for rescaling geometry of any
/// magnitude exactly. Clamped to 2^±1000, a normal number, so that `k` and
/// `1 / k` are exact; that still brings subnormal and near-overflow values
/// into a safe range.
pub(crate) fn unit_scale(m: f64) -> f64 {
    let e = -m.log2().floor();
    2f64.powi(if e.is_nan() { 0.0 } else { e.clamp(-1000.0, 1000.0) } as i32)
}

/// A validated triangle mesh in f64.
///
/// Invariants: at least one triangle; every coordinate finite; every index
/// `< positions.len()`; no triangle repeats a vertex or has zero area.
#[derive(Clone, Debug, PartialEq)]
pub struct TriMesh {
    positions: Vec<DVec3>,
    triangles: Vec<[u32; 3]>,
}

/// Why [`TriMesh::new`] refused its input.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum InvalidMesh {
    /// A coordinate is NaN or infinite.
    #[error("vertex {0} has a non-finite coordinate")]
    NonFinite(usize),
    /// A triangle refers to a vertex that does not exist.
    #[error("face {face} refers to vertex {index}, but there are only {n_vertices} vertices")]
    IndexOutOfRange {
        /// Face index.
        face: usize,
        /// Offending vertex index.
        index: u64,
        /// Number of vertices.
        n_vertices: usize,
    },
    /// There are no faces at all.
    #[error("the mesh has no faces")]
    NoFaces,
    /// Every face is degenerate (repeated vertex or zero area).
    #[error("all {0} faces are degenerate (zero area)")]
    AllDegenerate(usize),
    /// More vertices than a `u32` index can address.
    #[error("too many vertices ({0}); at most 4294967295 are supported")]
    TooManyVertices(usize),
}

impl TriMesh {
    /// Builds a mesh, dropping degenerate triangles (a repeated index or zero
    /// area) and reporting how many were dropped.
    ///
    /// Errors when a coordinate is not finite, an index is out of range, or no
    /// non-degenerate triangle remains.
    pub fn new(positions: Vec<DVec3>, triangles: Vec<[u64; 3]>) -> Result<(Self, usize), InvalidMesh> {
        if positions.len() > u32::MAX as usize {
            return Err(InvalidMesh::TooManyVertices(positions.len()));
        }
        if let Some(i) = positions.iter().position(|p| !p.is_finite()) {
            return Err(InvalidMesh::NonFinite(i));
        }
        if triangles.is_empty() {
            return Err(InvalidMesh::NoFaces);
        }
        let n = positions.len();
        if let Some(fi) = triangles.par_iter().position_first(|t| t.iter().any(|&i| i >= n as u64)) {
            let index = triangles[fi].into_iter().find(|&i| i >= n as u64).expect("found out of range");
            return Err(InvalidMesh::IndexOutOfRange { face: fi, index, n_vertices: n });
        }
        let narrow = |t: &[u64; 3]| [t[0] as u32, t[1] as u32, t[2] as u32];
        // The area test in parallel, into a mask: an unindexed parallel
        // filter would hold the triangles twice.
        let keep: Vec<bool> = triangles
            .par_iter()
            .map(|t| {
                let t = narrow(t);
                t[0] != t[1] && t[1] != t[2] && t[0] != t[2] && triangle_has_area(t.map(|i| positions[i as usize]))
            })
            .collect();
        let kept: Vec<[u32; 3]> = triangles.iter().zip(&keep).filter(|(_, &k)| k).map(|(t, _)| narrow(t)).collect();
        if kept.is_empty() {
            return Err(InvalidMesh::AllDegenerate(triangles.len()));
        }
        let dropped = triangles.len() - kept.len();
        Ok((Self { positions, triangles: kept }, dropped))
    }

    /// Vertex positions.
    pub fn positions(&self) -> &[DVec3] {
        &self.positions
    }

    /// Triangles as vertex indices, counter-clockwise seen from outside on an
    /// oriented closed mesh.
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// The axis-aligned box from `-half` to `half`: 8 vertices and 12
    /// triangles facing outward. The coarsest closed mesh there is, for tests
    /// and for low-poly inputs.
    pub fn cuboid(half: DVec3) -> Self {
        let positions: Vec<DVec3> = (0..8)
            .map(|i| {
                let s = |bit: u32| if i & bit == 0 { -1.0 } else { 1.0 };
                half * DVec3::new(s(1), s(2), s(4))
            })
            .collect();
        let triangles = vec![
            [0, 2, 1],
            [1, 2, 3],
            [4, 5, 6],
            [5, 7, 6],
            [0, 1, 4],
            [1, 5, 4],
            [2, 6, 3],
            [3, 6, 7],
            [0, 4, 2],
            [2, 4, 6],
            [1, 3, 5],
            [3, 7, 5],
        ];
        Self::new(positions, triangles).expect("a box with positive extents is valid").0
    }

    /// The axis-aligned box with corners exactly `lo` and `hi` (as a file
    /// writes them: no rounding through a centre and half-extents), faced
    /// like [`TriMesh::cuboid`]: a CAD part, a board of a shelf.
    pub fn box_between(lo: DVec3, hi: DVec3) -> Self {
        Self::cuboid(DVec3::ONE).map_positions(|p| DVec3::select(p.cmplt(DVec3::ZERO), lo, hi))
    }

    /// A torus about z: its tube of radius `minor` round the circle of
    /// radius `major`, `rings` quads along it and `around` across, split
    /// into triangles facing outward. For tests: a solid with one loop.
    pub fn torus(major: f64, minor: f64, rings: usize, around: usize) -> Self {
        let tau = std::f64::consts::TAU;
        let mut positions = Vec::with_capacity(rings * around);
        for i in 0..rings {
            let u = tau * i as f64 / rings as f64;
            for j in 0..around {
                let w = tau * j as f64 / around as f64;
                let r = major + minor * w.cos();
                positions.push(DVec3::new(r * u.cos(), r * u.sin(), minor * w.sin()));
            }
        }
        let id = |i: usize, j: usize| ((i % rings) * around + j % around) as u64;
        let mut triangles = Vec::with_capacity(2 * rings * around);
        for i in 0..rings {
            for j in 0..around {
                triangles.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                triangles.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
        Self::new(positions, triangles).expect("a torus with 0 < minor < major is valid").0
    }

    /// Number of vertices.
    pub fn n_vertices(&self) -> usize {
        self.positions.len()
    }

    /// Axis-aligned bounding box `(min, max)`.
    pub fn bounds(&self) -> (DVec3, DVec3) {
        self.positions.iter().fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), &p| (lo.min(p), hi.max(p)))
    }

    /// Length of the bounding-box diagonal.
    pub fn diagonal(&self) -> f64 {
        let (lo, hi) = self.bounds();
        (hi - lo).length()
    }

    /// Applies `f` to every position. The caller keeps the transform
    /// non-degenerate (a similarity), so triangles stay valid.
    pub fn map_positions(&self, f: impl Fn(DVec3) -> DVec3) -> Self {
        Self { positions: self.positions.iter().map(|&p| f(p)).collect(), triangles: self.triangles.clone() }
    }

    /// Some of this mesh's triangles (`tris`, indices into its vertices)
    /// as a mesh of their own, with only the vertices they use, and each of
    /// its vertices' index here: one part of a scene, one body. `None`
    /// when they make no valid mesh (no triangle with area).
    pub fn part(&self, tris: &[[u32; 3]]) -> (Option<TriMesh>, Vec<u32>) {
        let mut index: rustc_hash::FxHashMap<u32, u32> = Default::default();
        let mut vertices = Vec::new();
        let tris: Vec<[u64; 3]> = tris
            .iter()
            .map(|t| {
                t.map(|v| {
                    u64::from(*index.entry(v).or_insert_with(|| {
                        vertices.push(v);
                        vertices.len() as u32 - 1
                    }))
                })
            })
            .collect();
        let pos = vertices.iter().map(|&v| self.positions[v as usize]).collect();
        (TriMesh::new(pos, tris).ok().map(|m| m.0), vertices)
    }

    /// The meshes side by side in one: their vertices one after another,
    /// each triangle renumbered, nothing welded (shells that pass through
    /// each other, as an exporter writes a model's parts).
    ///
    /// # Panics
    /// If they hold more than `u32::MAX` vertices in all.
    pub fn concat<'a>(parts: impl IntoIterator<Item = &'a TriMesh>) -> Self {
        let (mut positions, mut triangles) = (Vec::new(), Vec::new());
        for m in parts {
            let base = u32::try_from(positions.len()).expect("at most u32::MAX vertices");
            positions.extend_from_slice(&m.positions);
            triangles.extend(m.triangles.iter().map(|t| t.map(|v| v + base)));
        }
        u32::try_from(positions.len()).expect("at most u32::MAX vertices");
        Self { positions, triangles }
    }

    /// Reverses the orientation of the given triangles.
    pub fn flip_triangles(&mut self, which: impl Fn(usize) -> bool) {
        for (i, t) in self.triangles.iter_mut().enumerate() {
            if which(i) {
                t.swap(1, 2);
            }
        }
    }

    /// Signed volume enclosed by the given triangles (positive when the
    /// normals point outward on a closed surface).
    pub fn signed_volume_of(&self, tris: impl Iterator<Item = usize>) -> f64 {
        // Relative to the centre of the bounding box, to keep the sum
        // well-conditioned for meshes far from the origin, and scaled by a
        // power of two to unit size: the terms are cubes of coordinates and
        // would overflow (inf, then NaN sums, which never test negative)
        // from about 1e100. The result may still overflow, but keeps its
        // sign, which is what orientation needs.
        let (lo, hi) = self.bounds();
        let o = 0.5 * lo + 0.5 * hi;
        let k = unit_scale((0.5 * hi - 0.5 * lo).max_element());
        let v = tris
            .map(|i| {
                let [a, b, c] = self.triangles[i].map(|v| (self.positions[v as usize] - o) * k);
                a.dot(b.cross(c))
            })
            .sum::<f64>();
        v / 6.0 / k / k / k
    }

    /// Area-weighted vertex normals (unit length; zero for an isolated vertex).
    ///
    /// The cross product of two edges is twice the area times the face normal,
    /// so summing it weights each face by its area.
    pub fn vertex_normals(&self) -> Vec<DVec3> {
        let mut n = vec![DVec3::ZERO; self.positions.len()];
        for t in &self.triangles {
            let [a, b, c] = t.map(|v| self.positions[v as usize]);
            let fn_ = (b - a).cross(c - a);
            for &v in t {
                n[v as usize] += fn_;
            }
        }
        n.into_iter().map(|v| v.normalize_or_zero()).collect()
    }

    /// Total surface area.
    pub fn area(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|v| self.positions[v as usize]);
                0.5 * (b - a).cross(c - a).length()
            })
            .sum()
    }

    /// Mean edge length, the mesh's sampling spacing.
    pub fn mean_edge_length(&self) -> f64 {
        let mut s = 0.0;
        for t in &self.triangles {
            let [a, b, c] = t.map(|v| self.positions[v as usize]);
            s += (b - a).length() + (c - b).length() + (a - c).length();
        }
        s / (3 * self.triangles.len()) as f64
    }
}
