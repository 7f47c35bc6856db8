//! rbfskel's method as one call: the one place that knows the order of the
//! stages: mesh → constraints → field → shrinking → clustering → connecting
//! and snakes → skeleton in the input's coordinates. The CLI, the Python
//! package and xtask all run the method through [`run`].

use glam::DVec3;
use rayon::prelude::*;
use rbfskel_field::{
    ConstraintParams, Constraints, CsrbfField, CsrbfInfo, CsrbfParams, DenseField, DenseParams, Field, FieldError,
    PouField, PouParams,
};
use rbfskel_mesh::spatial::{grid_groups, SurfaceDistance};
use rbfskel_mesh::{Components, EdgeTopology, Normalization, TriMesh};
use rbfskel_skeleton::centre::{self, CentreParams, SurfaceSamples};
use rbfskel_skeleton::prune::{PruneParams, PruneStats};
use rbfskel_skeleton::shrink::{ShrinkParams, ShrinkStats};
use rbfskel_skeleton::snake::SnakeParams;
use rbfskel_skeleton::{cluster, connect, prune, shrink, Skeleton};
use serde::Serialize;
use std::time::Instant;

/// Which field construction to use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Solver {
    /// Dense where it is cheap, the scalable field above that.
    Auto,
    /// The paper's dense solve: the reference, O(n³).
    Dense,
    /// Partition of unity of small dense fits on medial patches: O(n).
    /// Also read from the name `sparse`.
    Pou,
    /// One global compactly supported (Wendland) system with calibrated
    /// depth constraints, solved by preconditioned conjugate gradients: the
    /// measured alternative to `pou`, never picked by `auto`.
    Csrbf,
}

impl Solver {
    /// Every solver, in the order the CLI lists them.
    pub const ALL: [Solver; 4] = [Solver::Auto, Solver::Dense, Solver::Pou, Solver::Csrbf];

    /// The name the CLI, the JSON report and the Python package use.
    pub fn name(self) -> &'static str {
        match self {
            Solver::Auto => "auto",
            Solver::Dense => "dense",
            Solver::Pou => "pou",
            Solver::Csrbf => "csrbf",
        }
    }
}

impl std::str::FromStr for Solver {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "sparse" => Ok(Solver::Pou),
            _ => Solver::ALL.into_iter().find(|v| v.name() == s).ok_or_else(|| {
                let names: Vec<_> = Solver::ALL.iter().map(|v| v.name()).collect();
                format!("unknown solver {s:?}; use one of {}", names.join(", "))
            }),
        }
    }
}

impl std::fmt::Display for Solver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Above this many constraints `auto` leaves the dense solver: its O(n³)
/// factorisation passes about ten seconds there on two cores.
pub const DENSE_AUTO_MAX_CONSTRAINTS: usize = 6000;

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
    /// Clean-up of short cycles and spurs.
    pub prune: PruneParams,
    /// Centring the finished skeleton on the inscribed balls.
    pub centre: CentreParams,
    /// Most memory a run may use, bytes: checked against an estimate before
    /// the field is fitted, so a run that cannot fit stops at once with a
    /// message instead of being killed by the system much later. `auto`
    /// avoids the dense solver when it would not fit.
    pub max_memory_bytes: u64,
    /// Smallest spacing of the scalable field's constraints: finer meshes
    /// are thinned to it, so the field, and the skeleton, do not change with
    /// the scan's resolution.
    pub pou_spacing: f64,
    /// The compactly supported field's parameters (`--solver csrbf`); its
    /// λ and memory limit are taken from the fields above.
    pub csrbf: CsrbfParams,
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
            prune: PruneParams::default(),
            centre: CentreParams::default(),
            max_memory_bytes: default_max_memory_bytes(),
            pou_spacing: 0.012,
            csrbf: CsrbfParams::default(),
        }
    }
}

/// Wall time of each stage, seconds, as in the paper's Table 1.
#[derive(Clone, Debug, Default, PartialEq, Serialize, serde::Deserialize)]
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
    /// Iterations of the iterative solver; `None` for the direct solvers
    /// (dense, and pou's small dense fits).
    pub solver_iterations: Option<usize>,
    /// Final relative residual ‖b − Ax‖/‖b‖ of the iterative solver; `None`
    /// for the direct solvers.
    pub solver_residual: Option<f64>,
    /// The compactly supported fit's statistics (support, nonzeros per row,
    /// depth constraints); `None` for the other solvers.
    pub csrbf: Option<CsrbfInfo>,
    /// Ascent outcomes.
    pub shrink: ShrinkStats,
    /// Clusters (local maxima).
    pub n_clusters: usize,
    /// Links before and after removing triangle shortcuts.
    pub n_links_raw: usize,
    /// Links kept.
    pub n_links: usize,
    /// What the clean-up removed.
    pub prune: PruneStats,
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
    /// No vertex has a normal, so there is nothing to fit the field to.
    #[error("no vertex has a surface normal (the faces have no area or cancel against reversed copies of themselves); there is no surface to fit the field to")]
    NoNormals,
    /// The estimated memory of the run exceeds [`Params::max_memory_bytes`].
    #[error("the {solver} solver needs {} for {count} {what}, more than --max-memory {}; {hint}", human_bytes(*needed), human_bytes(*limit))]
    MemoryLimit {
        /// `"dense"`, `"pou"` or `"csrbf"`.
        solver: &'static str,
        /// Estimated bytes.
        needed: u64,
        /// The limit, bytes.
        limit: u64,
        /// Constraints (dense) or vertices (pou) the estimate is for.
        count: usize,
        /// What `count` counts.
        what: &'static str,
        /// How to proceed.
        hint: &'static str,
    },
}

/// [`Params::max_memory_bytes`] by default: three quarters of the machine's
/// memory (`MemTotal` in `/proc/meminfo`), leaving room for the system and
/// other programs; 8 GiB where that cannot be read.
pub fn default_max_memory_bytes() -> u64 {
    // Read once: `Params::default()` is called per run, and per input by the
    // fuzzer.
    static BYTES: std::sync::OnceLock<u64> = std::sync::OnceLock::new();
    *BYTES.get_or_init(|| {
        let total_kib = std::fs::read_to_string("/proc/meminfo").ok().and_then(|s| {
            let line = s.lines().find(|l| l.starts_with("MemTotal:"))?;
            line.split_whitespace().nth(1)?.parse::<u64>().ok()
        });
        match total_kib {
            Some(k) if k > 0 => k.saturating_mul(1024) / 4 * 3,
            _ => 8 << 30,
        }
    })
}

/// What every stage but the field fit holds per mesh vertex, bytes: the
/// mesh copies, normals, constraints, edges, ascents, clusters and search
/// trees. About two and a half times the measured growth of the peak
/// resident size of pou runs (0.7–0.8 KiB per vertex from 10 000 to 160 000
/// vertices), so the estimate errs on the side of stopping.
pub const MEMORY_PER_VERTEX: u64 = 2048;

/// What a run needs whatever the mesh: the program, its threads' stacks
/// and the allocator's arenas.
pub const MEMORY_BASE: u64 = 16 << 20;

/// Estimated peak memory of a run with the dense solver: the n × n matrix,
/// factorised in place, with 10% slack for the allocator, plus
/// [`MEMORY_PER_VERTEX`] and [`MEMORY_BASE`].
pub fn dense_memory_bytes(n_vertices: usize, n_constraints: usize) -> u64 {
    let matrix = (n_constraints as f64).powi(2) * 8.0 * 1.1;
    (matrix.min(u64::MAX as f64) as u64).saturating_add(per_vertex_bytes(n_vertices))
}

/// Estimated peak memory of a run with the scalable solver: each worker
/// thread fits one patch's dense system at a time (at most twice
/// [`PouParams::max_patch_vertices`] constraints), plus
/// [`MEMORY_PER_VERTEX`] and [`MEMORY_BASE`].
pub fn pou_memory_bytes(n_vertices: usize, threads: usize) -> u64 {
    let k = 2 * PouParams::default().max_patch_vertices as u64;
    let per_fit = k * k * 8 * 11 / 10;
    per_fit.saturating_mul(threads.max(1) as u64).saturating_add(per_vertex_bytes(n_vertices))
}

fn per_vertex_bytes(n_vertices: usize) -> u64 {
    MEMORY_PER_VERTEX.saturating_mul(n_vertices as u64).saturating_add(MEMORY_BASE)
}

/// A byte count for messages: `37.2 GiB`, `512.0 MiB`, `1000 B`.
pub fn human_bytes(b: u64) -> String {
    const UNITS: [(&str, u64); 3] = [("GiB", 1 << 30), ("MiB", 1 << 20), ("KiB", 1 << 10)];
    for (unit, size) in UNITS {
        if b >= size {
            return format!("{:.1} {unit}", b as f64 / size as f64);
        }
    }
    format!("{b} B")
}

/// RBF radius from the spacing: a few edge lengths, so the kernel spans
/// several constraints, clamped to 0.1–0.2, inside the 0.05–0.2 range in
/// which the paper's method keeps its maxima on the axis (FIELD-NOTES).
///
/// The floor is 0.1, not 0.05: below about 30k vertices 3 edges are more
/// than 0.1 anyway, and above it a kernel that kept narrowing with the
/// spacing made the field depend on the resolution. A narrow kernel also
/// passes scan noise through to the interior: on the noisy quadruped at 40k
/// vertices c = 0.05 left the legs' axis 0.084 r off on average, c = 0.1
/// 0.061 r (the whole skeleton 0.093 and 0.076 r, `cargo xtask quality`),
/// while the clean shapes stayed within their bars.
pub fn default_rbf_radius(mean_edge_cube: f64) -> f64 {
    (3.0 * mean_edge_cube).clamp(0.1, 0.2)
}

/// Cluster range from the spacing and the ascent step: converged points
/// scatter by about a step and by the vertex spacing along the axis.
pub fn default_cluster_range(mean_edge_cube: f64, shrink: &ShrinkParams) -> f64 {
    // Converged points scatter by a few of the ascent's final (halved) steps.
    let resolution = shrink.step / 2f64.powi(shrink.refinements as i32);
    (1.5 * mean_edge_cube).max(12.0 * resolution).min(0.1)
}

/// A field fitted by [`fit_cube_field`].
pub struct CubeField {
    /// The field, in cube coordinates.
    pub field: Box<dyn Field>,
    /// `"dense"`, `"pou"` or `"csrbf"`.
    pub solver: &'static str,
    /// Constraints the field was fitted to.
    pub n_constraints: usize,
    /// Largest |f − h| at the constraints; NaN where the solver does not
    /// compute it.
    pub max_residual: f64,
    /// Whether the dense solver was used (the shrinking stage differs).
    pub dense: bool,
    /// Iterations of the iterative solver; `None` for direct solvers.
    pub solver_iterations: Option<usize>,
    /// Final relative residual of the iterative solver; `None` for direct
    /// solvers.
    pub solver_residual: Option<f64>,
    /// The compactly supported fit's statistics, for `csrbf`.
    pub csrbf: Option<CsrbfInfo>,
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

/// The field stage of [`run`]: fits the solver `params.solver` picks to the
/// cube mesh `cube` (its vertex `normals`, the `constraints` made from them,
/// its mean edge length `h`), pushing what the user should know onto
/// `warnings`.
pub fn fit_cube_field(
    cube: &TriMesh,
    normals: &[DVec3],
    constraints: &Constraints,
    h: f64,
    rbf_radius: f64,
    params: &Params,
    warnings: &mut Vec<String>,
) -> Result<CubeField, PipelineError> {
    // Neither solver can fit nothing (the dense one would not even start).
    if constraints.is_empty() {
        return Err(PipelineError::NoNormals);
    }
    let n_dense = constraints.len();
    let limit = params.max_memory_bytes;
    let dense_bytes = dense_memory_bytes(cube.n_vertices(), n_dense);
    let solver = match params.solver {
        Solver::Auto if n_dense <= DENSE_AUTO_MAX_CONSTRAINTS && dense_bytes <= limit => Solver::Dense,
        Solver::Auto => Solver::Pou,
        s => s,
    };
    let n = cube.n_vertices();
    let (needed, count, what, hint, name) = match solver {
        Solver::Dense => (dense_bytes, n_dense, "constraints", "use --solver pou", "dense"),
        // The csrbf matrix's own size is checked by the fit, against what
        // this leaves of the limit.
        Solver::Csrbf => (per_vertex_bytes(n), n, "vertices", "raise --max-memory or decimate the mesh", "csrbf"),
        _ => (
            pou_memory_bytes(n, rayon::current_num_threads()),
            n,
            "vertices",
            "raise --max-memory or decimate the mesh",
            "pou",
        ),
    };
    if needed > limit {
        return Err(PipelineError::MemoryLimit { solver: name, needed, limit, count, what, hint });
    }
    // The direct solvers have no iterations or solver residual to report.
    let direct = |field: Box<dyn Field>, n_constraints: usize, max_residual: f64| CubeField {
        field,
        solver: name,
        n_constraints,
        max_residual,
        dense: solver == Solver::Dense,
        solver_iterations: None,
        solver_residual: None,
        csrbf: None,
    };
    Ok(match solver {
        Solver::Dense => {
            let dense = DenseField::fit(
                constraints,
                &DenseParams {
                    rbf_radius,
                    lambda_surf: params.lambda_surf,
                    lambda_ex: params.lambda_ex,
                    max_matrix_bytes: params.max_memory_bytes,
                },
            )?;
            let r = dense.max_residual;
            direct(Box::new(dense), n_dense, r)
        }
        Solver::Csrbf => {
            let (pts, ns) = thinned_samples(cube, normals, h.max(params.pou_spacing));
            let csrbf = CsrbfField::fit(
                &pts,
                &ns,
                &params.constraints,
                &CsrbfParams {
                    lambda_surf: params.lambda_surf,
                    lambda_ex: params.lambda_ex,
                    max_matrix_bytes: limit - needed,
                    ..params.csrbf
                },
            )?;
            let info = csrbf.info;
            CubeField {
                field: Box::new(csrbf),
                solver: name,
                n_constraints: info.n_constraints,
                max_residual: info.max_residual,
                dense: false,
                solver_iterations: Some(info.iterations),
                solver_residual: Some(info.rel_residual),
                csrbf: Some(info),
            }
        }
        _ => {
            let (pts, ns) = thinned_samples(cube, normals, h.max(params.pou_spacing));
            let pou = PouField::fit(
                &pts,
                &ns,
                &params.constraints,
                &PouParams {
                    rbf_radius,
                    lambda_surf: params.lambda_surf,
                    lambda_ex: params.lambda_ex,
                    ..Default::default()
                },
            )?;
            if pou.info.uncovered_vertices > 0 {
                warnings.push(format!("{} vertices are outside every field patch", pou.info.uncovered_vertices));
            }
            let n = (pou.info.mean_patch_constraints * pou.info.n_patches as f64) as usize;
            direct(Box::new(pou), n, f64::NAN)
        }
    })
}

/// Normal octant: the shrinking keeps vertices of different octants apart,
/// so the two sides of a thin sheet do not share an ascent.
fn octant(n: DVec3) -> u32 {
    (n.x > 0.0) as u32 | ((n.y > 0.0) as u32) << 1 | ((n.z > 0.0) as u32) << 2
}

/// Which side of the surface each vertex is on within its grid cell (cell
/// size `cell`): 0 or 1, and 2 for a vertex on no triangle.
///
/// The two sides are told apart by the sign of each vertex's area vector
/// against the cell's summed area vector, not by the octant of its unit
/// normal: on a noisy scan the unit normals of one cell point into several
/// octants, which would split the cell into groups with contradictory
/// normals a few thousandths apart (a patchwork field, ascents that part
/// where they should agree), while the two sides of a thin sheet, whose
/// normals are opposite, still part.
fn surface_sides(cube: &TriMesh, normals: &[DVec3], area_vectors: &[DVec3], cell: f64) -> Vec<u32> {
    let (cell_of, cells) = grid_groups(cube.positions(), |i| u32::from(normals[i] == DVec3::ZERO), cell);
    let mut cell_sum = vec![DVec3::ZERO; cells.len()];
    for (i, &c) in cell_of.iter().enumerate() {
        cell_sum[c as usize] += area_vectors[i];
    }
    (0..normals.len())
        .map(|i| {
            if normals[i] == DVec3::ZERO {
                2
            } else {
                u32::from(area_vectors[i].dot(cell_sum[cell_of[i] as usize]) < 0.0)
            }
        })
        .collect()
}

/// The surface sample the scalable fields are fitted to: the vertices
/// thinned to a fixed spacing, so the field, and the skeleton, do not change
/// with the scan's resolution. One stand-in per cell and side of the surface
/// (so the two sides of a thin sheet stay apart). Shared by `pou` and
/// `csrbf`, so the two are compared on the same sample.
fn thinned_samples(cube: &TriMesh, normals: &[DVec3], spacing: f64) -> (Vec<DVec3>, Vec<DVec3>) {
    // Vertices on no triangle have no normal and say nothing about the
    // surface: a class of their own, left out below, so that they neither
    // stand in for a cell nor get a patch of their own.
    let area_vectors = area_vectors(cube);
    let side = surface_sides(cube, normals, &area_vectors, spacing);
    let class = |i: usize| side[i];
    let (group, reps) = grid_groups(cube.positions(), class, spacing);
    // Each cell stands in with its members' mean position, not one of them:
    // on a scan whose vertices jitter by more than k, a single vertex and its
    // offset at k put bumps, and false maxima, into the field just under the
    // surface; the mean of the cell's vertices averages the jitter out, and
    // on a clean mesh it lies within cell²/(8·radius) of the surface, far
    // below k.
    //
    // The cell's normal is the sum of its vertices' area vectors, not of
    // their unit normals: the area vectors of a patch of surface sum to a
    // vector fixed by the patch's boundary, so the jitter of a noisy scan,
    // which tilts every unit normal, cancels out of the sum.
    let mut nsum = vec![DVec3::ZERO; reps.len()];
    let mut psum = vec![(DVec3::ZERO, 0u32); reps.len()];
    for (i, &g) in group.iter().enumerate() {
        nsum[g as usize] += area_vectors[i];
        psum[g as usize].0 += cube.positions()[i];
        psum[g as usize].1 += 1;
    }
    psum.iter()
        .zip(&nsum)
        .filter(|(_, n)| **n != DVec3::ZERO)
        .map(|(&(p, c), n)| (p / f64::from(c), n.normalize_or_zero()))
        .unzip()
}

/// The field [`run`] would fit to `input`, with what it was fitted to.
pub struct FittedField {
    /// The field and how it was fitted.
    pub field: CubeField,
    /// `input` oriented outward and mapped into the cube: the field's
    /// coordinates.
    pub cube: TriMesh,
    /// Input ↔ cube coordinates.
    pub normalization: Normalization,
    /// RBF radius used, cube units.
    pub rbf_radius: f64,
    /// Things the user should know.
    pub warnings: Vec<String>,
}

/// Fits the field exactly as [`run`] does, without the later stages: for
/// looking at the field itself (`rbfskel slice`).
pub fn fit_field(input: &TriMesh, params: &Params) -> Result<FittedField, PipelineError> {
    let mut mesh = input.clone();
    mesh.orient_consistently();
    mesh.orient_outward();
    let norm = Normalization::of(&mesh);
    let cube = mesh.map_positions(|p| norm.to_cube(p));
    let normals = cube.vertex_normals();
    let constraints = Constraints::from_vertices(cube.positions(), &normals, &params.constraints);
    let h = cube.mean_edge_length();
    let rbf_radius = params.rbf_radius.unwrap_or_else(|| default_rbf_radius(h));
    let mut warnings = Vec::new();
    let field = fit_cube_field(&cube, &normals, &constraints, h, rbf_radius, params, &mut warnings)?;
    Ok(FittedField { field, cube, normalization: norm, rbf_radius, warnings })
}

/// The genus of each closed component, `None` for an open one (whose
/// Euler characteristic does not give a genus).
fn closed_genus_per_component(mesh: &TriMesh, comps: &Components) -> Vec<Option<usize>> {
    let et = EdgeTopology::of(mesh);
    let n = comps.count;
    let (mut v, mut e, mut f) = (vec![0i64; n], vec![0i64; n], vec![0i64; n]);
    let mut open = vec![false; n];
    for &l in &comps.vertex_label {
        if l != u32::MAX {
            v[l as usize] += 1;
        }
    }
    for (edge, &c) in et.edges.iter().zip(&et.face_count) {
        let l = comps.vertex_label[edge[0] as usize] as usize;
        e[l] += 1;
        open[l] |= c != 2;
    }
    for &l in &comps.triangle_label {
        f[l as usize] += 1;
    }
    (0..n).map(|c| (!open[c]).then(|| ((2 - (v[c] - e[c] + f[c])) / 2).max(0) as usize)).collect()
}

/// Moved attachments are drawn straight (see `build_skeleton`); on a closed
/// mesh (`inside_test` given) one whose segment would leave the solid (a
/// limb entering a curved body) goes back to the link it replaced. Returns
/// the links and which are straight.
fn keep_straight_links_inside(
    inside_test: Option<&rbfskel_mesh::inside::InsideTest>,
    centres: &[DVec3],
    g: connect::ClusterGraph,
    was: Vec<Option<[u32; 2]>>,
    step: f64,
) -> (connect::ClusterGraph, Vec<bool>) {
    let moved: Vec<usize> = (0..g.links.len()).filter(|&k| was[k].is_some()).collect();
    let mut exits = vec![false; g.links.len()];
    if let (Some(test), false) = (inside_test, moved.is_empty()) {
        let sub = connect::ClusterGraph {
            links: moved.iter().map(|&k| g.links[k]).collect(),
            support: moved.iter().map(|&k| g.support[k]).collect(),
        };
        let (pts, ranges) = connect::link_samples(centres, &sub, step);
        let inside = test.flags(&pts);
        for (&k, r) in moved.iter().zip(ranges) {
            exits[k] = !inside[r].iter().all(|&b| b);
        }
    }
    let present: std::collections::HashSet<[u32; 2]> = g.links.iter().copied().collect();
    let mut out: Vec<([u32; 2], u32, bool)> = g
        .links
        .iter()
        .zip(&g.support)
        .zip(&was)
        .enumerate()
        .map(|(k, ((&l, &s), w))| match w {
            Some(orig) if exits[k] && !present.contains(orig) => (*orig, s, false),
            Some(_) => (l, s, true),
            None => (l, s, false),
        })
        .collect();
    out.sort_unstable();
    (
        connect::ClusterGraph { links: out.iter().map(|x| x.0).collect(), support: out.iter().map(|x| x.1).collect() },
        out.iter().map(|x| x.2).collect(),
    )
}

/// Runs the whole method on a mesh.
pub fn run(input: &TriMesh, params: &Params, progress: &dyn Progress) -> Result<Output, PipelineError> {
    let t_all = Instant::now();
    let mut timings = Timings::default();
    let mut warnings = Vec::new();

    let t = Instant::now();
    let mut mesh = input.clone();
    let n_reoriented = mesh.orient_consistently();
    let n_flipped = mesh.orient_outward();
    let norm = Normalization::of(&mesh);
    let cube = mesh.map_positions(|p| norm.to_cube(p));
    let normals = cube.vertex_normals();
    let constraints = Constraints::from_vertices(cube.positions(), &normals, &params.constraints);
    let comps = Components::of(&cube);
    let closed = cube.topology().closed;
    if n_reoriented > 0 {
        warnings.push(format!("reversed {n_reoriented} faces whose winding disagreed with their neighbours'"));
    }
    timings.constraints = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let h = cube.mean_edge_length();
    let rbf_radius = params.rbf_radius.unwrap_or_else(|| default_rbf_radius(h));
    let cluster_range = params.cluster_range.unwrap_or_else(|| default_cluster_range(h, &params.shrink));
    timings.rbf_radius = t.elapsed().as_secs_f64();

    let t = Instant::now();
    progress.start("fitting the field", 1);
    let fitted = fit_cube_field(&cube, &normals, &constraints, h, rbf_radius, params, &mut warnings)?;
    let (solver, n_constraints, residual, use_dense) =
        (fitted.solver, fitted.n_constraints, fitted.max_residual, fitted.dense);
    let (solver_iterations, solver_residual, csrbf_info) =
        (fitted.solver_iterations, fitted.solver_residual, fitted.csrbf);
    let field = fitted.field;
    let field: &dyn Field = field.as_ref();
    progress.finish();
    timings.construction = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let active: Vec<bool> = normals.iter().map(|n| *n != DVec3::ZERO).collect();
    let mut shrunk = if use_dense {
        progress.start("shrinking", cube.n_vertices() as u64);
        shrink::shrink(field, cube.positions(), &active, &params.shrink, &|n| progress.advance(n as u64))
    } else {
        // The ascent resolves nothing finer than its step, and the field
        // nothing finer than its constraint spacing: vertices closer than
        // both (same component and normal octant) share one ascent. This
        // bounds the shrinking cost by the surface area, not the vertex count.
        let (group, reps) = grid_groups(
            cube.positions(),
            |i| comps.vertex_label[i].wrapping_mul(8) | octant(normals[i]),
            params.shrink.step.max(2.5 * params.pou_spacing),
        );
        let starts: Vec<DVec3> = reps.iter().map(|&i| cube.positions()[i]).collect();
        let act: Vec<bool> = reps.iter().map(|&i| active[i]).collect();
        progress.start("shrinking", starts.len() as u64);
        let s = shrink::shrink(field, &starts, &act, &params.shrink, &|n| progress.advance(n as u64));
        let mut out = shrink::Shrunk {
            positions: group.iter().map(|&g| s.positions[g as usize]).collect(),
            values: group.iter().map(|&g| s.values[g as usize]).collect(),
            outcome: group.iter().map(|&g| s.outcome[g as usize]).collect(),
        };
        for (i, a) in active.iter().enumerate() {
            if !a {
                out.outcome[i] = shrink::Outcome::Skipped;
            }
        }
        out
    };
    progress.finish();
    // A solid's skeleton lies inside its bounding box, and each component is
    // a solid of its own; an ascent that ends outside its component's box
    // followed a spurious rise (an open or flat mesh, or a part below the
    // field's resolution, has no interior to stop in), so it counts as
    // escaped.
    let mut boxes = vec![(DVec3::INFINITY, DVec3::NEG_INFINITY); comps.count];
    for (p, &c) in cube.positions().iter().zip(&comps.vertex_label) {
        if let Some(b) = boxes.get_mut(c as usize) {
            *b = (b.0.min(*p), b.1.max(*p));
        }
    }
    let slack = DVec3::splat(params.shrink.step);
    for ((o, p), &c) in shrunk.outcome.iter_mut().zip(&shrunk.positions).zip(&comps.vertex_label) {
        let inside =
            boxes.get(c as usize).is_some_and(|&(lo, hi)| p.cmpge(lo - slack).all() && p.cmple(hi + slack).all());
        if *o == shrink::Outcome::Converged && !inside {
            *o = shrink::Outcome::Escaped;
        }
    }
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
    let cube_dist = SurfaceDistance::new(&cube);
    let mut clusters = cluster::cluster(&shrunk.positions, &shrunk.values, &keep, &comps.vertex_label, cluster_range);
    // The surface samples of the centring (see rbfskel_skeleton::centre),
    // every 0.01 in the cube: finer than any part the field resolves, and a
    // bound on the cost at any vertex count.
    let samples = params.centre.enabled.then(|| SurfaceSamples::new(cube.positions(), 0.01));
    // The clusters climb to the inscribed balls' centres before they are
    // linked and pruned, so the cycles, the depth forest and the spurs are
    // judged where the shape's own ridge is, not where the field's plateau
    // in a thick part happened to scatter them (the armadillo's skeletons
    // at 104k, 416k and 1.66M vertices went from 2.7-3.2% to within 2% of
    // the 26k one's, with this and the guards below).
    let uncentred = samples.as_ref().filter(|_| params.centre.clusters).map(|samples| {
        let field_places = clusters.centres.clone();
        clusters.centres =
            centre::centre(&clusters.centres, &[], &[], samples, &|p| cube_dist.distance(p), &params.centre);
        field_places
    });
    let edges = EdgeTopology::of(&cube).edges;
    let raw = connect::cluster_graph(&edges, &clusters.of_point);
    // Exiting links go first: the shortcut rule below would otherwise
    // keep an exiting link and drop the good one of the same triangle.
    let graph = raw.clone();
    // Score each link by its lowest field value, −∞ where it leaves a closed
    // mesh (the field alone can bridge a narrow gap between two limbs).
    let (link_pts, ranges) = connect::link_samples(&clusters.centres, &graph, params.shrink.step);
    let link_f = field.values(&link_pts);
    // Indexed once: the links, the straightened links and the moved leaves
    // are tested against it.
    let inside_test = closed.then(|| rbfskel_mesh::inside::InsideTest::new(&cube));
    let link_in = match &inside_test {
        Some(t) => t.flags(&link_pts),
        None => vec![true; link_pts.len()],
    };
    let depth: Vec<f64> = ranges
        .iter()
        .map(|r| {
            r.clone().map(|i| if link_in[i] { link_f[i] } else { f64::NEG_INFINITY }).fold(f64::INFINITY, f64::min)
        })
        .collect();
    let graph =
        connect::remove_exiting_links(clusters.centres.len(), &graph, &depth, 0.5 * params.constraints.inner_value);
    let graph = connect::remove_shortcuts(&clusters.centres, &graph);
    let crad: Vec<f64> = clusters.centres.par_iter().map(|&c| cube_dist.distance(c)).collect();
    let mut cgroup = vec![0u32; clusters.centres.len()];
    for (v, c) in clusters.of_point.iter().enumerate() {
        if let Some(c) = c {
            cgroup[*c as usize] = comps.vertex_label[v];
        }
    }
    let max_loops = closed_genus_per_component(&cube, &comps);
    // How far each cluster's part reaches across its thickness (see
    // prune::sheet_reach): a sheet's clusters are judged by it. Traced at
    // most the cube's size, beyond any leaf branch it is compared with.
    let reach: Vec<f64> = if params.prune.enabled {
        clusters
            .centres
            .par_iter()
            .map(|&c| prune::sheet_reach(c, &|p| cube_dist.closest(p), &params.prune.reach))
            .collect()
    } else {
        crad.clone()
    };
    let (pruned, target, prune_stats) = prune::prune_with_reach(
        &clusters.centres,
        &crad,
        &reach,
        &cgroup,
        &max_loops,
        &graph,
        &PruneParams { min_length: params.prune.min_length.max(rbf_radius), ..params.prune },
    );
    // Renumber the clusters that stand for themselves.
    let mut new_id = vec![u32::MAX; target.len()];
    let mut kept = Vec::new();
    let mut kept_radius = Vec::new();
    for (c, &t) in target.iter().enumerate() {
        if t as usize == c {
            new_id[c] = kept.len() as u32;
            kept.push(clusters.centres[c]);
            kept_radius.push(crad[c]);
        }
    }
    let links = connect::ClusterGraph {
        links: pruned
            .links
            .iter()
            .map(|l| {
                let (a, b) = (new_id[l[0] as usize], new_id[l[1] as usize]);
                [a.min(b), a.max(b)]
            })
            .collect(),
        support: pruned.support.clone(),
    };
    // A limb's branch inside a body is the limb's axis continued (see
    // rbfskel_skeleton::centre): its clusters there go back to where the
    // field's ridge, which follows the limb, put them, before the
    // straightening takes the limb's direction from them. Left centred,
    // the 400k hand's thumb branch lay on the palm's balls, 1.2 of its
    // radius off its axis; reverted only after the straightening, the
    // 2.5k hand's thumb joined the palm's axis 0.06 from its base.
    let (kept, kept_radius) = if let Some(uncentred) = &uncentred {
        let adj = rbfskel_skeleton::neighbours(kept.len(), &links.links);
        let near = centre::leaf_branch_near_junction(&kept, &adj, &|p| cube_dist.distance(p), params.centre.leaf_hold);
        let (mut out, mut rad) = (kept, kept_radius);
        for (c, &t) in target.iter().enumerate() {
            let k = new_id[c] as usize;
            if t as usize == c && near[k] {
                out[k] = uncentred[c];
                rad[k] = cube_dist.distance(out[k]);
            }
        }
        (out, rad)
    } else {
        (kept, kept_radius)
    };
    // Limbs join the body where their axis, continued, meets it (see
    // straighten_attachments).
    let (links, straight) = if params.prune.enabled {
        let (moved_links, was) = connect::straighten_attachments(
            &kept,
            &kept_radius,
            &links,
            3.0 * cluster_range,
            &connect::StraightenParams::default(),
        );
        keep_straight_links_inside(inside_test.as_ref(), &kept, moved_links, was, params.shrink.step)
    } else {
        let n = links.links.len();
        (links, vec![false; n])
    };
    // Leaves go on to where their limb's axis ends (see extend_leaves). Only
    // on a closed mesh, where the tip ahead stops the walk: through the
    // opening of an open one nothing would, and a leaf whose new place
    // turns out outside (never seen: a safeguard) stays where it was.
    let kept = if let (true, Some(test)) = (params.prune.enabled, &inside_test) {
        let ext = connect::extend_leaves(
            &kept,
            &links,
            3.0 * cluster_range,
            0.25 * cluster_range,
            &|p| cube_dist.closest(p),
            &connect::ExtendParams::default(),
        );
        let moved: Vec<usize> = (0..kept.len()).filter(|&i| ext[i] != kept[i]).collect();
        let inside = test.flags(&moved.iter().map(|&i| ext[i]).collect::<Vec<_>>());
        let mut out = kept;
        for (&i, ok) in moved.iter().zip(inside) {
            if ok {
                out[i] = ext[i];
            }
        }
        out
    } else {
        kept
    };
    // The ray grids are the largest thing alive here; the surface index
    // below would otherwise be built beside them.
    drop(inside_test);
    let snake_params = SnakeParams { spacing: cluster_range, ..params.snake };
    let (mut skel, on_straight) = connect::build_skeleton(field, &kept, &links, &straight, &snake_params);
    // The snakes' points centred too, across their curve.
    if let Some(samples) = &samples {
        skel.nodes =
            centre::centre(&skel.nodes, &skel.edges, &on_straight, samples, &|p| cube_dist.distance(p), &params.centre);
    }
    for p in &mut skel.nodes {
        *p = norm.from_cube(*p);
    }
    let dist = SurfaceDistance::new(&mesh);
    skel.radius = skel.nodes.par_iter().map(|&p| dist.distance(p)).collect();
    skel.correspondence = clusters.of_point.iter().map(|c| c.map(|c| new_id[target[c as usize] as usize])).collect();
    progress.finish();
    timings.skeleton_construction = t.elapsed().as_secs_f64();
    timings.total = t_all.elapsed().as_secs_f64();

    let report = Report {
        n_vertices: mesh.n_vertices(),
        n_components: comps.count,
        n_flipped_components: n_flipped,
        n_constraints,
        solver,
        rbf_radius,
        cluster_range,
        scale: norm.scale,
        max_constraint_residual: residual,
        solver_iterations,
        solver_residual,
        csrbf: csrbf_info,
        shrink: stats,
        n_clusters: clusters.centres.len(),
        n_links_raw: raw.links.len(),
        n_links: links.links.len(),
        prune: prune_stats,
        timings,
        warnings,
    };
    Ok(Output { skeleton: skel, report })
}
