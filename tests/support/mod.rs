//! Helpers of the robustness tests (`properties`, `hostile`, `fuzz_corpus`,
//! `determinism`, `cli`): shapes, runs, and distances between skeletons.
#![allow(dead_code)]

use glam::DVec3;
use rbfskel_mesh::TriMesh;
use rbfskel_pipeline::{run, NoProgress, Output, Params, PipelineError, Solver};
use rbfskel_skeleton::Skeleton;
use std::path::{Path, PathBuf};

/// The repository's root.
pub fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// A shipped shape's mesh file.
pub fn shape_path(name: &str) -> PathBuf {
    root().join("data/shapes").join(format!("{name}.off"))
}

/// A shipped shape's mesh.
pub fn shape(name: &str) -> TriMesh {
    rbfskel_mesh::read(&shape_path(name)).expect("shipped shape reads").0
}

/// Runs the pipeline with `solver` and default everything else.
pub fn run_solver(mesh: &TriMesh, solver: Solver) -> Result<Output, PipelineError> {
    run(mesh, &Params::with_solver(solver), &NoProgress)
}

/// Runs the scalable pipeline, which must succeed.
pub fn pou(mesh: &TriMesh) -> Output {
    run_solver(mesh, Solver::Pou).expect("pipeline runs")
}

/// Builds a mesh that must be valid.
pub fn mesh(positions: Vec<DVec3>, triangles: Vec<[u32; 3]>) -> TriMesh {
    TriMesh::new(positions, triangles.iter().map(|t| t.map(u64::from)).collect()).expect("valid mesh").0
}

/// `f` applied to every vertex (a similarity keeps the mesh valid).
pub fn moved(m: &TriMesh, f: impl Fn(DVec3) -> DVec3) -> TriMesh {
    m.map_positions(f)
}

/// `f` applied to every node of a skeleton.
pub fn moved_skeleton(s: &Skeleton, f: impl Fn(DVec3) -> DVec3) -> Skeleton {
    Skeleton { nodes: s.nodes.iter().map(|&p| f(p)).collect(), ..s.clone() }
}

/// The largest distance from a point of `a` to the nearest point of `b`.
fn directed(a: &[DVec3], b: &[DVec3]) -> f64 {
    a.iter().map(|p| b.iter().map(|q| p.distance_squared(*q)).fold(f64::INFINITY, f64::min)).fold(0.0, f64::max).sqrt()
}

/// Symmetric Hausdorff distance between two point sets (brute force: the
/// sets compared here have a few thousand points).
pub fn hausdorff(a: &[DVec3], b: &[DVec3]) -> f64 {
    if a.is_empty() || b.is_empty() {
        return if a.is_empty() && b.is_empty() { 0.0 } else { f64::INFINITY };
    }
    directed(a, b).max(directed(b, a))
}

/// Hausdorff distance between two skeletons as point sets: nodes and edge
/// samples `step` apart, so the node numbering and the number of snake
/// samples do not matter.
pub fn skeleton_distance(a: &Skeleton, b: &Skeleton, step: f64) -> f64 {
    hausdorff(&a.sample(step), &b.sample(step))
}

/// Asserts what every skeleton must be: finite coordinates and radii,
/// consistent edges and correspondence, and every node within the mesh's
/// bounding box grown by 5% of its diagonal.
pub fn assert_sane(what: &str, mesh: &TriMesh, s: &Skeleton) {
    let n = s.nodes.len();
    assert!(n > 0, "{what}: empty skeleton");
    assert!(s.nodes.iter().all(|p| p.is_finite()), "{what}: non-finite node");
    assert_eq!(s.radius.len(), n, "{what}: radius per node");
    assert!(s.radius.iter().all(|r| r.is_finite() && *r >= 0.0), "{what}: bad radius");
    assert!(s.edges.iter().all(|e| e[0] < e[1] && (e[1] as usize) < n), "{what}: bad edge");
    assert_eq!(s.correspondence.len(), mesh.n_vertices(), "{what}: correspondence per vertex");
    assert!(s.correspondence.iter().flatten().all(|&c| (c as usize) < n), "{what}: correspondence out of range");
    let (lo, hi) = mesh.bounds();
    let m = 0.05 * (hi - lo).length();
    for (i, p) in s.nodes.iter().enumerate() {
        assert!(p.cmpge(lo - m).all() && p.cmple(hi + m).all(), "{what}: node {i} at {p} is outside {lo}..{hi}");
    }
}

/// A fresh directory under the system's temporary directory, removed when
/// dropped.
pub struct TempDir(pub PathBuf);

impl TempDir {
    /// Creates `rbfskel-<tag>-<pid>-<n>`.
    pub fn new(tag: &str) -> Self {
        use std::sync::atomic::{AtomicUsize, Ordering};
        static N: AtomicUsize = AtomicUsize::new(0);
        let n = N.fetch_add(1, Ordering::Relaxed);
        let p = std::env::temp_dir().join(format!("rbfskel-{tag}-{}-{n}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).expect("temp dir");
        Self(p)
    }

    /// A path inside the directory.
    pub fn join(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }

    /// Names of the files in the directory, sorted.
    pub fn files(&self) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(&self.0)
            .expect("temp dir lists")
            .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}
