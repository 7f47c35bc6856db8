//! `rbfskel._rbfskel`, the native half of the `rbfskel` Python package: the
//! library crates (pipeline, mesh, skeleton, eval, render) bound with PyO3.
//! The Python half (`python/rbfskel/`) turns meshes of every kind into a
//! [`PyMesh`] and wraps [`PySkeleton`] with numpy properties and the
//! networkx, navis and trimesh conversions.
//!
//! Every call that does work releases the GIL, and none lets a panic cross
//! into Python: the pipeline runs under `catch_unwind`, and a panic
//! becomes a `RuntimeError`.

mod params;
mod progress;

use glam::DVec3;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};
use rbfskel_mesh::TriMesh;
use rbfskel_pipeline::{self as pipeline, Advice, PipelineError, Solver};
use rbfskel_skeleton::io::SkeletonIoErrorKind;
use rbfskel_skeleton::Skeleton;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;
use std::sync::Arc;

/// A validated triangle mesh (`rbfskel_mesh::TriMesh`): finite
/// coordinates, indices in range, degenerate triangles dropped.
#[pyclass(name = "Mesh", module = "rbfskel._rbfskel", frozen)]
pub struct PyMesh {
    mesh: Arc<TriMesh>,
    /// For a mesh read from a file, each file vertex's vertex in `mesh`
    /// (see `rbfskel_mesh::read_mapped`), so the vertex map follows the
    /// file's own numbering.
    input_vertex: Option<Arc<Vec<u32>>>,
}

#[pymethods]
impl PyMesh {
    /// A mesh from a `(V, 3)` float64 array and an `(F, 3)` int64 array,
    /// checked and repaired as a file is (`rbfskel_mesh::from_arrays`:
    /// duplicate vertices welded, degenerate and repeated faces dropped);
    /// returns the mesh and the warnings. The vertex map stays in the
    /// arrays' own numbering.
    #[staticmethod]
    fn from_arrays(
        vertices: PyReadonlyArray2<'_, f64>,
        faces: PyReadonlyArray2<'_, i64>,
    ) -> PyResult<(Self, Vec<String>)> {
        let (v, f) = (vertices.as_array(), faces.as_array());
        if v.ncols() != 3 {
            return Err(PyValueError::new_err(format!("vertices must have shape (V, 3), got {:?}", vertices.shape())));
        }
        if f.ncols() != 3 {
            return Err(PyValueError::new_err(format!("faces must have shape (F, 3), got {:?}", faces.shape())));
        }
        let positions: Vec<DVec3> = v.rows().into_iter().map(|r| DVec3::new(r[0], r[1], r[2])).collect();
        let triangles: Vec<[i64; 3]> = f.rows().into_iter().map(|r| [r[0], r[1], r[2]]).collect();
        if let Some((i, bad)) =
            triangles.iter().enumerate().find_map(|(i, t)| t.iter().find(|&&x| x < 0).map(|&x| (i, x)))
        {
            return Err(PyValueError::new_err(format!("face {i} refers to vertex {bad}, a negative index")));
        }
        let read = guard(|| rbfskel_mesh::from_arrays(positions, &triangles))?
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        let warnings = read.warnings.into_iter().map(|w| w.0).collect();
        Ok((Self { mesh: Arc::new(read.mesh), input_vertex: read.input_vertex.map(Arc::new) }, warnings))
    }

    /// Reads a mesh file (.obj .ply .off .stl) as the CLI does, welding
    /// duplicate vertices; returns the mesh and the reader's warnings. Any
    /// failure is a `ValueError` with the reader's message.
    #[staticmethod]
    fn read(py: Python<'_>, path: PathBuf) -> PyResult<(Self, Vec<String>)> {
        // Every reader error, a missing file too, is bad input: the reader's
        // one-line message naming the file.
        let read = py
            .detach(|| guard(|| rbfskel_mesh::read_mapped(&path)))?
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        let warnings = read.warnings.into_iter().map(|w| w.0).collect();
        Ok((Self { mesh: Arc::new(read.mesh), input_vertex: read.input_vertex.map(Arc::new) }, warnings))
    }

    /// Vertex positions, `(V, 3)` float64.
    fn vertices<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        points(py, self.mesh.positions())
    }

    /// Triangles, `(F, 3)` int64.
    fn faces<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<i64>> {
        let flat: Vec<i64> = self.mesh.triangles().iter().flatten().map(|&i| i64::from(i)).collect();
        reshape(PyArray1::from_vec(py, flat), 3)
    }

    /// Number of vertices.
    #[getter]
    fn n_vertices(&self) -> usize {
        self.mesh.n_vertices()
    }
}

/// A skeleton (`rbfskel_skeleton::Skeleton`), the mesh it came from when
/// known, and the JSON `meta` the CLI writes beside it.
#[pyclass(name = "Skeleton", module = "rbfskel._rbfskel", frozen)]
pub struct PySkeleton {
    skeleton: Skeleton,
    mesh: Option<Arc<TriMesh>>,
    meta: serde_json::Value,
}

#[pymethods]
impl PySkeleton {
    /// Node positions, `(N, 3)` float64.
    fn nodes<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        points(py, &self.skeleton.nodes)
    }

    /// Edges `(a, b)` with `a < b`, `(E, 2)` int64.
    fn edges<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<i64>> {
        let flat: Vec<i64> = self.skeleton.edges.iter().flatten().map(|&i| i64::from(i)).collect();
        reshape(PyArray1::from_vec(py, flat), 2)
    }

    /// Local radius per node, `(N,)` float64 (empty when unknown).
    fn radius<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.skeleton.radius)
    }

    /// Whether each node is a cluster of local maxima, `(N,)` bool.
    fn is_maximum<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        PyArray1::from_slice(py, &self.skeleton.is_maximum)
    }

    /// The node each input vertex shrank to, -1 for none: one entry per
    /// vertex of the file (welded duplicates share their twin's node), or
    /// of the arrays given.
    fn vertex_map<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        let map = self.skeleton.correspondence.iter().map(|c| c.map_or(-1, i64::from)).collect();
        PyArray1::from_vec(py, map)
    }

    /// The JSON `meta` (input, params, report, stats), as text.
    fn meta_json(&self) -> String {
        self.meta.to_string()
    }

    /// The mesh the skeleton was extracted from, if kept.
    fn mesh(&self) -> Option<PyMesh> {
        self.mesh.clone().map(|mesh| PyMesh { mesh, input_vertex: None })
    }

    /// Writes the skeleton in the format of the path's extension (.obj
    /// .json .ply .swc), with the CLI's meta in .json.
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        py.detach(|| guard(|| rbfskel_skeleton::io::write(&self.skeleton, &self.meta, &path)))?.map_err(|e| {
            let message = e.to_string();
            match e.kind {
                SkeletonIoErrorKind::Io(io) => PyOSError::new_err((io.raw_os_error().unwrap_or(0), message)),
                _ => PyValueError::new_err(message),
            }
        })
    }

    /// Reads a skeleton file (.obj .json .ply .swc); no mesh is attached.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let (skeleton, meta) = py.detach(|| guard(|| rbfskel_skeleton::io::read_with_meta(&path)))?.map_err(|e| {
            let message = e.to_string();
            match e.kind {
                SkeletonIoErrorKind::Io(io) => PyOSError::new_err((io.raw_os_error().unwrap_or(0), message)),
                _ => PyValueError::new_err(message),
            }
        })?;
        Ok(Self { skeleton, mesh: None, meta })
    }

    /// A PNG of the mesh and the skeleton (rbfskel_render): `size` pixels
    /// square, `view` one of front, side, top, iso or None for the best.
    #[pyo3(signature = (size = 800, view = None))]
    fn render_png<'py>(&self, py: Python<'py>, size: u32, view: Option<&str>) -> PyResult<Bound<'py, PyBytes>> {
        use rbfskel_render::{View, MAX_SIZE};
        let Some(mesh) = &self.mesh else {
            return Err(PyValueError::new_err("this skeleton has no mesh to draw it with (it was read from a file)"));
        };
        if !(16..=MAX_SIZE).contains(&size) {
            return Err(PyValueError::new_err(format!("size must be between 16 and {MAX_SIZE} pixels, got {size}")));
        }
        let view = match view {
            None => None,
            Some(name) => Some(View::ALL.into_iter().find(|v| v.name() == name).ok_or_else(|| {
                let names: Vec<&str> = View::ALL.iter().map(|v| v.name()).collect();
                PyValueError::new_err(format!("unknown view {name:?}; use one of {} or None", names.join(", ")))
            })?),
        };
        let opts = rbfskel_render::RenderOptions { view, width: size, height: size, ..Default::default() };
        let png = py.detach(|| guard(|| rbfskel_render::render(mesh, &self.skeleton, &opts).encode_png()))?;
        let png = png.map_err(|e| PyRuntimeError::new_err(format!("encoding the PNG: {e}")))?;
        Ok(PyBytes::new(py, &png))
    }
}

/// Runs `f`, turning a panic into a `RuntimeError` so it never unwinds
/// into Python.
fn guard<T>(f: impl FnOnce() -> T) -> PyResult<T> {
    catch_unwind(AssertUnwindSafe(f)).map_err(|payload| {
        let what = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".into());
        PyRuntimeError::new_err(format!("rbfskel failed internally (a bug, please report it): {what}"))
    })
}

fn points<'py>(py: Python<'py>, p: &[DVec3]) -> Bound<'py, PyArray2<f64>> {
    let flat: Vec<f64> = p.iter().flat_map(|v| v.to_array()).collect();
    reshape(PyArray1::from_vec(py, flat), 3)
}

fn reshape<'py, T: numpy::Element>(a: Bound<'py, PyArray1<T>>, cols: usize) -> Bound<'py, PyArray2<T>> {
    let rows = a.len() / cols;
    a.reshape([rows, cols]).expect("a flat array of rows × cols elements")
}

/// A failed run in keyword terms: bad parameters and an open sheet (the
/// input, not the run, is at fault) are a `ValueError`, the rest
/// `RuntimeError`s with the advice worded as keywords.
fn pipeline_error(e: PipelineError) -> PyErr {
    if let PipelineError::Param(p) = &e {
        return PyValueError::new_err(params::param_message(p));
    }
    if let PipelineError::NoVolume { .. } = &e {
        return PyValueError::new_err(e.to_string());
    }
    let advice = match e.advice() {
        Advice::UseSolver(s) => format!("; use solver={:?} (or raise max_memory)", s.name()),
        Advice::MoreMemory => "; raise max_memory or decimate the mesh".into(),
        Advice::LargerLambda => "; increase lambda_surf/lambda_ex".into(),
        Advice::WiderField => "; try a larger rbf_radius or lambda_surf/lambda_ex".into(),
        Advice::SmallerSupport => "; use a smaller csrbf_support or solver=\"pou\"".into(),
        Advice::FixParam | Advice::None => String::new(),
    };
    PyRuntimeError::new_err(format!("{e}{advice}"))
}

/// Runs the pipeline on `mesh` with the GIL released, in a local pool of
/// `threads` workers when given. `params` are the keyword parameters;
/// `input` names the mesh in the meta; `progress` receives the stages.
/// Returns the skeleton and the pipeline's warnings.
#[pyfunction]
#[pyo3(signature = (mesh, solver = "auto", threads = None, progress = None, input = String::new(), params = None))]
fn skeletonize(
    py: Python<'_>,
    mesh: PyRef<'_, PyMesh>,
    solver: &str,
    threads: Option<usize>,
    progress: Option<Py<PyAny>>,
    input: String,
    params: Option<&Bound<'_, PyDict>>,
) -> PyResult<(PySkeleton, Vec<String>)> {
    let mut p = params::from_kwargs(params)?;
    p.fit.solver = solver.parse::<Solver>().map_err(|e| PyValueError::new_err(format!("solver: {e}")))?;
    p.validate().map_err(|e| PyValueError::new_err(params::param_message(&e)))?;
    if threads == Some(0) {
        return Err(PyValueError::new_err("threads must be at least 1, got 0"));
    }
    let input_vertex = mesh.input_vertex.clone();
    let mesh = Arc::clone(&mesh.mesh);
    let progress = progress.map(progress::PyProgress::new);
    let out = py.detach(|| {
        let sink: &dyn pipeline::Progress = match &progress {
            Some(p) => p,
            None => &pipeline::NoProgress,
        };
        let run = || pipeline::run(&mesh, &p, sink);
        match threads {
            None => guard(run),
            Some(n) => {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(n)
                    .build()
                    .map_err(|e| PyRuntimeError::new_err(format!("cannot set up {n} threads: {e}")))?;
                pool.install(|| guard(run))
            }
        }
    })?;
    let mut out = out.map_err(pipeline_error)?;
    if let Some(of_input) = &input_vertex {
        let per_mesh_vertex = std::mem::take(&mut out.skeleton.correspondence);
        out.skeleton.correspondence = of_input.iter().map(|&v| per_mesh_vertex[v as usize]).collect();
    }
    let meta = serde_json::json!({
        "input": input,
        "params": p,
        "report": out.report,
        "stats": out.skeleton.stats(),
        "warnings": out.report.warnings,
        "peak_rss_bytes": pipeline::system::peak_rss_bytes(),
    });
    let warnings = out.report.warnings.clone();
    Ok((PySkeleton { skeleton: out.skeleton, mesh: Some(mesh), meta }, warnings))
}

/// Measures `skeleton` against `mesh` as `rbfskel eval` does, and against
/// `truth` (the ground-truth JSON text) when given; the report as JSON
/// text.
#[pyfunction]
#[pyo3(signature = (mesh, skeleton, truth = None, samples = 20_000, seed = 1))]
fn evaluate(
    py: Python<'_>,
    mesh: PyRef<'_, PyMesh>,
    skeleton: PyRef<'_, PySkeleton>,
    truth: Option<&str>,
    samples: usize,
    seed: u64,
) -> PyResult<String> {
    if samples == 0 {
        return Err(PyValueError::new_err("samples must be at least 1, got 0"));
    }
    let truth = truth
        .map(rbfskel_eval::Truth::from_json)
        .transpose()
        .map_err(|e| PyValueError::new_err(format!("truth: {e}")))?;
    let params = rbfskel_eval::EvalParams { n_samples: samples, seed };
    let (mesh, skel) = (&mesh.mesh, &skeleton.skeleton);
    let report = py.detach(|| guard(|| rbfskel_eval::evaluate(mesh, skel, params, truth.as_ref())))?;
    serde_json::to_string(&report).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

/// The default of every keyword of `skeletonize`, `None` where the mesh
/// decides.
#[pyfunction]
fn defaults(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    params::defaults(py)
}

/// The native module.
#[pymodule]
fn _rbfskel(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyMesh>()?;
    m.add_class::<PySkeleton>()?;
    m.add_function(wrap_pyfunction!(skeletonize, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(defaults, m)?)?;
    let solvers: Vec<&str> = Solver::ALL.iter().map(|s| s.name()).collect();
    m.add("SOLVERS", solvers)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
