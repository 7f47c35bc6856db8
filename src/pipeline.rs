//! The one place that knows the order of the stages: mesh → constraints →
//! field → shrinking → clustering → connecting and snakes → skeleton in the
//! input's coordinates.

use glam::DVec3;
use rayon::prelude::*;
use rbfskel_field::{ConstraintParams, Constraints, DenseField, DenseParams, Field, FieldError};
use rbfskel_mesh::spatial::SurfaceDistance;
use rbfskel_mesh::{Components, EdgeTopology, Normalization, TriMesh};
use rbfskel_skeleton::shrink::{ShrinkParams, ShrinkStats};
use rbfskel_skeleton::snake::SnakeParams;
use rbfskel_skeleton::{cluster, connect, shrink, Skeleton};
use serde::Serialize;
use std::time::Instant;

/// Which field construction to use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Solver {
    /// Dense where it is cheap, the scalable field above that.
    Auto,
    /// The paper's dense solve: the reference, O(n³).
    Dense,
}

/// Every parameter of the method. Lengths are in cube units (the mesh
/// scaled so its longest side is 2); `None` means "derive from the mesh".
#[derive(Clone, Debug, Serialize)]
pub struct Params {
    /// Field construction.
    pub solver: Solver,
    /// RBF radius c; default derived from the mesh spacing.
    pub rbf_radius: Option<f64>,
    /// λ for surface constraints.
    pub lambda_surf: f64,
    /// λ for normal constraints.
    pub lambda_ex: f64,
    /// Normal constraint offset and value.
    pub constraints: ConstraintParams,
    /// Ascent parameters.
    pub shrink: ShrinkParams,
    /// Cluster range; default derived from the mesh spacing.
    pub cluster_range: Option<f64>,
    /// Snake weights.
    pub snake: SnakeParams,
    /// Largest dense matrix allowed, bytes.
    pub max_dense_bytes: u64,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            solver: Solver::Auto,
            rbf_radius: None,
            lambda_surf: 0.1,
            lambda_ex: 0.1,
            constraints: ConstraintParams::default(),
            shrink: ShrinkParams::default(),
            cluster_range: None,
            snake: SnakeParams::default(),
            max_dense_bytes: 8 << 30,
        }
    }
}

/// Wall time of each stage, seconds, as in the paper's Table 1.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Timings {
    /// Orientation, normals, normalisation and constraints.
    pub constraints: f64,
    /// Deriving the RBF radius and cluster range.
    pub rbf_radius: f64,
    /// Fitting the field.
    pub construction: f64,
    /// Shrinking every vertex.
    pub shrinking: f64,
    /// Clustering, connecting and snakes.
    pub skeleton_construction: f64,
    /// Everything.
    pub total: f64,
}

/// What a run did, for the report and the JSON output.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// Mesh vertices.
    pub n_vertices: usize,
    /// Mesh components.
    pub n_components: usize,
    /// Closed components flipped to face outward.
    pub n_flipped_components: usize,
    /// RBF constraints.
    pub n_constraints: usize,
    /// Solver used.
    pub solver: &'static str,
    /// RBF radius used, cube units.
    pub rbf_radius: f64,
    /// Cluster range used, cube units.
    pub cluster_range: f64,
    /// Input units per cube unit.
    pub scale: f64,
    /// Largest |f − h| at the constraints.
    pub max_constraint_residual: f64,
    /// Ascent outcomes.
    pub shrink: ShrinkStats,
    /// Clusters (local maxima).
    pub n_clusters: usize,
    /// Links before and after removing triangle shortcuts.
    pub n_links_raw: usize,
    /// Links kept.
    pub n_links: usize,
    /// Stage times.
    pub timings: Timings,
    /// Things the user should know.
    pub warnings: Vec<String>,
}

/// A skeleton in the input's coordinates and the report of the run.
#[derive(Clone, Debug)]
pub struct Output {
    /// The skeleton.
    pub skeleton: Skeleton,
    /// The report.
    pub report: Report,
}

/// Progress reporting from the library: only the CLI draws bars.
pub trait Progress: Sync {
    /// A stage with `total` work items begins.
    fn start(&self, stage: &str, total: u64);
    /// `n` more items are done.
    fn advance(&self, n: u64);
    /// The current stage is over.
    fn finish(&self);
}

/// Progress that goes nowhere.
pub struct NoProgress;
impl Progress for NoProgress {
    fn start(&self, _: &str, _: u64) {}
    fn advance(&self, _: u64) {}
    fn finish(&self) {}
}

/// Errors of a run.
#[derive(Debug, thiserror::Error)]
pub enum PipelineError {
    /// The field could not be fitted.
    #[error(transparent)]
    Field(#[from] FieldError),
    /// No vertex reached the interior.
    #[error("no vertex converged to an interior maximum ({escaped} ended on or outside the surface, {stalled} stalled); try a larger --rbf-radius or --lambda")]
    NothingConverged {
        /// Escaped count.
        escaped: usize,
        /// Stalled count.
        stalled: usize,
    },
}

/// RBF radius from the spacing: a few edge lengths, so the kernel spans
/// several constraints, clamped to the 0.05–0.2 range in which the paper's
/// method keeps its maxima on the axis (FIELD-NOTES).
pub fn default_rbf_radius(mean_edge_cube: f64) -> f64 {
    (3.0 * mean_edge_cube).clamp(0.05, 0.2)
}

/// Cluster range from the spacing and the ascent step: converged points
/// scatter by about a step and by the vertex spacing along the axis.
pub fn default_cluster_range(mean_edge_cube: f64, step: f64) -> f64 {
    (1.5 * mean_edge_cube).max(3.0 * step).min(0.1)
}

/// Runs the whole method on a mesh.
pub fn run(input: &TriMesh, params: &Params, progress: &dyn Progress) -> Result<Output, PipelineError> {
    let t_all = Instant::now();
    let mut timings = Timings::default();
    let mut warnings = Vec::new();

    let t = Instant::now();
    let mut mesh = input.clone();
    let n_flipped = mesh.orient_outward();
    let norm = Normalization::of(&mesh);
    let cube = mesh.map_positions(|p| norm.to_cube(p));
    let normals = cube.vertex_normals();
    let constraints = Constraints::from_vertices(cube.positions(), &normals, &params.constraints);
    let comps = Components::of(&cube);
    timings.constraints = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let h = cube.mean_edge_length();
    let rbf_radius = params.rbf_radius.unwrap_or_else(|| default_rbf_radius(h));
    let cluster_range = params.cluster_range.unwrap_or_else(|| default_cluster_range(h, params.shrink.step));
    timings.rbf_radius = t.elapsed().as_secs_f64();

    let t = Instant::now();
    progress.start("fitting the field", 1);
    let dense = DenseField::fit(
        &constraints,
        &DenseParams {
            rbf_radius,
            lambda_surf: params.lambda_surf,
            lambda_ex: params.lambda_ex,
            max_matrix_bytes: params.max_dense_bytes,
        },
    )?;
    progress.finish();
    let field: &dyn Field = &dense;
    timings.construction = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let active: Vec<bool> = normals.iter().map(|n| *n != DVec3::ZERO).collect();
    progress.start("shrinking", cube.n_vertices() as u64);
    let shrunk = shrink::shrink(field, cube.positions(), &active, &params.shrink, &|n| progress.advance(n as u64));
    progress.finish();
    let stats = shrunk.stats();
    timings.shrinking = t.elapsed().as_secs_f64();
    if stats.converged == 0 {
        return Err(PipelineError::NothingConverged { escaped: stats.escaped, stalled: stats.stalled });
    }
    let bad = stats.escaped + stats.stalled;
    if bad * 20 > stats.converged + bad {
        warnings.push(format!(
            "{} of {} ascents did not converge inside ({} escaped, {} stalled); the field may be too rough",
            bad,
            stats.converged + bad,
            stats.escaped,
            stats.stalled
        ));
    }

    let t = Instant::now();
    progress.start("building the skeleton", 1);
    let keep: Vec<bool> = shrunk.outcome.iter().map(|o| *o == shrink::Outcome::Converged).collect();
    let clusters = cluster::cluster(&shrunk.positions, &shrunk.values, &keep, &comps.vertex_label, cluster_range);
    let edges = EdgeTopology::of(&cube).edges;
    let raw = connect::cluster_graph(&edges, &clusters.of_point);
    let graph = connect::remove_shortcuts(&clusters.centres, &raw);
    let snake_params = SnakeParams { spacing: cluster_range, ..params.snake };
    let mut skel = connect::build_skeleton(field, &clusters.centres, &graph, &snake_params);
    for p in &mut skel.nodes {
        *p = norm.from_cube(*p);
    }
    let dist = SurfaceDistance::new(&mesh);
    skel.radius = skel.nodes.par_iter().map(|&p| dist.distance(p)).collect();
    skel.correspondence = clusters.of_point.clone();
    progress.finish();
    timings.skeleton_construction = t.elapsed().as_secs_f64();
    timings.total = t_all.elapsed().as_secs_f64();

    let report = Report {
        n_vertices: mesh.n_vertices(),
        n_components: comps.count,
        n_flipped_components: n_flipped,
        n_constraints: constraints.len(),
        solver: "dense",
        rbf_radius,
        cluster_range,
        scale: norm.scale,
        max_constraint_residual: dense.max_residual,
        shrink: stats,
        n_clusters: clusters.centres.len(),
        n_links_raw: raw.links.len(),
        n_links: graph.links.len(),
        timings,
        warnings,
    };
    Ok(Output { skeleton: skel, report })
}
