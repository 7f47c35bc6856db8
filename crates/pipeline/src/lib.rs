//! rbfskel's method as one call. [`run`] is the one place that knows the
//! order of the stages; each stage is a call into the crate that owns it:
//!
//! 1. `rbfskel_mesh`: orient the mesh and map it into the 2×2×2 cube;
//! 2. `rbfskel_field`: sample the surface and fit the field;
//! 3. `rbfskel_skeleton::shrink`: every vertex climbs the field;
//! 4. the skeleton stage: clusters, links, pruning, snakes, centring;
//! 5. back into the input's coordinates.
//!
//! The CLI, the Python package and xtask all run the method through [`run`]
//! with [`Params`]; what a run used where the parameters left it open is
//! in [`Report::resolved`].

mod own_scale;
mod params;
mod progress;
mod skeleton_stage;
pub mod system;

pub use params::{default_cluster_range, ParamError, Params, Resolved};
pub use progress::{NoProgress, Progress};
pub use rbfskel_field::{default_rbf_radius, FitInfo, Solver, SolverInfo};

use glam::DVec3;
use rbfskel_field::sample::ThinSampling;
pub use rbfskel_field::FitParams;
use rbfskel_field::{FieldError, Fitted, MemoryBudget, SurfaceSample};
use rbfskel_mesh::bodies::Bodies;
use rbfskel_mesh::{Components, CubeMesh, TriMesh};
use rbfskel_skeleton::prune::PruneStats;
use rbfskel_skeleton::shrink::{self, ShrinkStats};
use rbfskel_skeleton::Skeleton;
use serde::Serialize;
use std::time::Instant;

/// Wall time of each stage, seconds, as in the paper's Table 1.
#[derive(Clone, Debug, Default, PartialEq, Serialize, serde::Deserialize)]
pub struct Timings {
    /// Orientation, normalisation and the surface sample.
    pub prepare: f64,
    /// Fitting the field.
    pub fit: f64,
    /// Shrinking every vertex.
    pub shrinking: f64,
    /// Clustering, connecting, pruning, snakes and centring.
    pub skeleton: f64,
    /// Everything.
    pub total: f64,
}

/// What a run did, for the report and the JSON output.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// Mesh vertices.
    pub n_vertices: usize,
    /// Vertices the method sampled the surface with: the input's, and
    /// those added by splitting edges longer than
    /// [`FitParams::max_edge`](rbfskel_field::FitParams::max_edge).
    pub n_sample_vertices: usize,
    /// The surface points added on parts thinner than the kernel.
    pub thin_sampling: ThinSampling,
    /// Mesh components.
    pub n_components: usize,
    /// Bodies: the connected parts of the solid (components that pass
    /// through or touch each other are one body).
    pub n_bodies: usize,
    /// Vertices inside another component of their body, so not on the
    /// solid's surface: they give no constraint and start no ascent, and
    /// map to their nearest neighbour's node.
    pub n_buried: usize,
    /// Bodies too small for the shared field, skeletonised again each in
    /// its own cube.
    pub n_bodies_on_own_scale: usize,
    /// Bodies smaller than the minimum for a skeleton of their own (a box
    /// diagonal under 1% of the mesh's), each given a single node at its
    /// centroid.
    pub n_bodies_below_minimum: usize,
    /// Bodies that needed a run of their own but are compact (a cube, a
    /// tetrahedron: isotropic, their centroid deep inside), each given a
    /// single node at its centroid instead.
    pub n_bodies_compact: usize,
    /// Faces reversed because their winding disagreed with their
    /// neighbours'.
    pub n_reoriented_faces: usize,
    /// Closed components flipped to face outward.
    pub n_flipped_components: usize,
    /// Input units per cube unit.
    pub scale: f64,
    /// How the field was fitted.
    pub fit: FitInfo,
    /// The values used where the parameters left them to the mesh.
    pub resolved: Resolved,
    /// Ascent outcomes.
    pub shrink: ShrinkStats,
    /// Clusters (local maxima) in the solid.
    pub n_clusters: usize,
    /// Clusters dropped because they lay outside the solid (past an
    /// opening, or beyond a part thinner than the field resolves).
    pub n_clusters_outside: usize,
    /// Clusters at a part's wall, far nearer the surface than the inscribed
    /// ball they sit in (a maximum a coarse or uneven sample left there),
    /// moved to that ball's centre.
    pub n_clusters_onto_axis: usize,
    /// Clusters of a plate or a flat bar, along its rims, moved to the
    /// middle of its width (`--no-centre-flat` leaves them).
    pub n_clusters_centred_flat: usize,
    /// Leaves traced on along a tube thinner than the field resolves, to
    /// its end, through the centres of its inscribed balls.
    pub n_leaves_traced: usize,
    /// Links from mesh edges before any was removed.
    pub n_links_raw: usize,
    /// Links kept.
    pub n_links: usize,
    /// Pieces of a body joined by a straight segment inside the solid,
    /// where no mesh edge linked them (parts crossing between vertices).
    pub n_pieces_joined: usize,
    /// Pieces of a body bridged along its surface through the medial
    /// points of vertices whose ascents failed (a tube thinner than the
    /// field resolves).
    pub n_pieces_bridged: usize,
    /// What the clean-up removed.
    pub prune: PruneStats,
    /// Vertices whose own ascent reached no cluster, given the node of
    /// their nearest vertex (in mesh edges) that has one.
    pub n_mapped_by_neighbour: usize,
    /// Vertices that map to no node: those on no triangle (also warned
    /// about); every body gets a node.
    pub n_unmapped: usize,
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

/// Errors of a run. They carry data; [`PipelineError::advice`] says what
/// to change, and the caller names it in its own terms (a flag, a keyword).
#[derive(Debug, thiserror::Error)]
pub enum PipelineError {
    /// A parameter is out of its range.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// The field could not be fitted.
    #[error(transparent)]
    Field(#[from] FieldError),
    /// The surface is open and the field found no interior in it: an open
    /// sheet (a mask, a one-sided scan) encloses no volume, and a curve
    /// skeleton of it would be lines through empty space.
    #[error(
        "the surface is open ({boundary_edges} boundary edges) and encloses no volume the field can find: it \
         bounds no solid by its winding number, or no vertex climbed to an interior maximum inside the solid \
         it bounds. An open sheet, such as a mask or a one-sided scan, has no curve skeleton; close the \
         surface or give the solid"
    )]
    NoVolume {
        /// Edges on one triangle.
        boundary_edges: usize,
        /// Clusters of maxima found, all outside the solid.
        clusters: usize,
    },
    /// No vertex reached the interior.
    #[error(
        "no vertex converged to an interior maximum ({escaped} ended on or outside the surface, {stalled} stalled)"
    )]
    NothingConverged {
        /// Escaped count.
        escaped: usize,
        /// Stalled count.
        stalled: usize,
    },
}

/// What to change after an error, as data.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Advice {
    /// Fix the parameter named in the error.
    FixParam,
    /// Use this construction instead.
    UseSolver(Solver),
    /// Allow more memory, or give a smaller mesh.
    MoreMemory,
    /// Raise λ.
    LargerLambda,
    /// Widen the field: a larger RBF radius or λ.
    WiderField,
    /// Narrow the compactly supported kernel.
    SmallerSupport,
    /// The input has no surface to fit; nothing to change but the input.
    None,
}

impl PipelineError {
    /// What the caller should suggest.
    pub fn advice(&self) -> Advice {
        match self {
            PipelineError::Param(_) => Advice::FixParam,
            PipelineError::NothingConverged { .. } => Advice::WiderField,
            PipelineError::NoVolume { .. } => Advice::None,
            PipelineError::Field(f) => match f {
                FieldError::NoNormals => Advice::None,
                FieldError::MemoryLimit { solver: Solver::Dense, .. } | FieldError::TooLarge { .. } => {
                    Advice::UseSolver(Solver::Pou)
                }
                FieldError::MemoryLimit { .. } => Advice::MoreMemory,
                FieldError::Singular { .. } => Advice::LargerLambda,
                FieldError::NoConvergence { .. } => Advice::UseSolver(Solver::Pou),
                FieldError::SparseTooLarge { .. } => Advice::SmallerSupport,
            },
        }
    }
}

/// What every stage but the field fit holds per mesh vertex, bytes: the
/// mesh copies, normals, ascents, clusters and search trees. About two and
/// a half times the measured growth of the peak resident size of pou runs
/// (docs/TUNING.md), so the estimate errs on the side of stopping.
pub const MEMORY_PER_VERTEX: u64 = 2048;

/// What a run needs whatever the mesh: the program, its threads' stacks
/// and the allocator's arenas.
pub const MEMORY_BASE: u64 = 16 << 20;

/// Estimated peak memory of a run's stages other than the field fit.
pub fn other_stages_memory_bytes(n_vertices: usize) -> u64 {
    MEMORY_PER_VERTEX.saturating_mul(n_vertices as u64).saturating_add(MEMORY_BASE)
}

/// The field [`run`] fits to a mesh, with what it was fitted to.
pub struct FittedField {
    /// The field and how it was fitted.
    pub fitted: Fitted,
    /// The mesh oriented and in the cube: the field's coordinates.
    pub prepared: CubeMesh,
    /// What a run would report as resolved so far.
    pub resolved: Resolved,
    /// Things the user should know.
    pub warnings: Vec<String>,
    /// The unit vertex normals of `prepared.cube`, as the fit used them
    /// (zero where a vertex gave no constraint).
    pub normals: Vec<DVec3>,
    /// The connected components of `prepared.cube`.
    pub components: Components,
    /// Its edges, shared by the bodies and the skeleton stage.
    pub edges: rbfskel_mesh::EdgeTopology,
    /// Its bodies.
    pub bodies: Bodies,
    /// Seconds spent orienting, normalising and sampling, and fitting.
    pub seconds: (f64, f64),
    /// Whether the mesh's long edges were split for the fit
    /// (`FitParams::max_edge`).
    pub refined: bool,
    /// The surface points added on parts thinner than the kernel.
    pub thin_sampling: ThinSampling,
}

/// The first two stages of [`run`]: the mesh into the cube, and the field
/// fitted to it. Also on its own, for looking at the field (`rbfskel
/// slice`).
pub fn fit_field(input: &TriMesh, params: &Params) -> Result<FittedField, PipelineError> {
    fit_field_sampled(input, params, Resample::IfCoarse)
}

/// When the mesh's long edges are split before the fit.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Resample {
    /// Where the median edge is longer than `FitParams::max_edge`: a
    /// low-poly model. A mesh that is fine for the most part is used as it
    /// is (docs/TUNING.md).
    IfCoarse,
    /// Whenever any edge is: the retry of a mesh on which the field
    /// failed as given ([`run`]).
    Always,
    /// The mesh is the input smoothed, after the input failed as given
    /// ([`run`]): resampled if coarse, and not retried again.
    Smoothed,
    /// As `Always`, for the thin retry ([`run`]), whose `max_edge` and
    /// kernel already follow the thin part's thickness: not split further
    /// across thin parts.
    AtThickness,
}

/// A component of the mesh with more than this share of its area in
/// triangles with an edge longer than twice the RBF radius (whose middles
/// no constraint reaches within a kernel's width) has its long edges split
/// before the fit, even when most of the mesh's edges are short: slivers
/// between fine caps or fillets. Not lower: a hand whose palm is 7% such
/// triangles gives its five fingers as it is and loses one refined
/// (docs/TUNING.md).
pub const UNSEEN_AREA_SHARE: f64 = 0.25;

/// Edges split across a thin part at most this many times its thickness
/// (the inscribed-ball radius) long: two or three vertices across each
/// face of a bar, which the field needs to see its cross-section
/// (docs/TUNING.md).
pub const THICKNESS_SPACING: f64 = 1.0;

/// Of a mesh not resampled, the triangles with an edge longer than this
/// many mean edges are measured for the split across thin parts.
pub const LONG_EDGE_SHARE: f64 = 2.0;

/// Of a mesh not resampled, only triangles longer than this many times
/// the part's thickness are split across it: slivers along a bar. A tube
/// tessellated a few edges around, as scans are, is resolved as it is, and
/// splitting it changed the skeleton (docs/TUNING.md).
pub const SLIVER_RADII: f64 = 4.0;

/// Taubin passes of the smoothed retry ([`run`]): enough to damp noise of
/// a couple of edge lengths, few enough to keep a finger (measured in
/// docs/TUNING.md).
const SMOOTHING_PASSES: usize = 10;

/// Replaces `prepared.cube` by `split`, a split of it, keeping its first
/// triangles (the unsplit mesh's) as [`CubeMesh::coarse`].
fn keep_coarse(prepared: &mut CubeMesh, split: TriMesh) {
    if prepared.coarse.is_none() {
        prepared.coarse = Some(prepared.cube.triangles().to_vec());
    }
    prepared.cube = split;
}

fn fit_field_sampled(input: &TriMesh, params: &Params, resample: Resample) -> Result<FittedField, PipelineError> {
    params.validate()?;
    let t = Instant::now();
    let mut prepared = CubeMesh::of(input);
    // Holes closed first, so the caps are sampled like the rest below: the
    // field and every later stage then see the solid the surface bounds
    // (a sheet stays open; `rbfskel_mesh::cap`). The caps' vertices come
    // after the input's.
    let capped = rbfskel_mesh::cap::cap_holes(&prepared.cube);
    let caps = (capped.holes, capped.cap_area / (prepared.cube.area() + capped.cap_area));
    if let Some(closed) = capped.mesh {
        prepared.cube = closed;
    }
    // A mesh too coarse for the field is resampled: the same surface, its
    // long edges split (the input's vertices keep their indices, the new
    // ones come after them).
    // The longest edge first: it costs no allocation, and where it is
    // short enough the median is too.
    // So is one with much of its area beyond the field's reach of any
    // vertex, however fine the rest ([`UNSEEN_AREA_SHARE`]).
    let max_edge = params.fit.max_edge;
    let longest = rbfskel_mesh::refine::longest_edge(&prepared.cube);
    let reach = 2.0 * params.fit.rbf_radius.unwrap_or_else(|| default_rbf_radius(prepared.cube.mean_edge_length()));
    let mut refine = longest > max_edge
        && (matches!(resample, Resample::Always | Resample::AtThickness)
            || rbfskel_mesh::refine::median_edge(&prepared.cube) > max_edge);
    if refine {
        let split = rbfskel_mesh::refine::split_long_edges(&prepared.cube, params.fit.max_edge);
        keep_coarse(&mut prepared, split);
    } else if longest > reach {
        let comps = Components::of(&prepared.cube);
        if let Some(part) = rbfskel_mesh::refine::unseen_parts(&prepared.cube, &comps, reach, UNSEEN_AREA_SHARE) {
            let split = rbfskel_mesh::refine::split_long_edges_of(&prepared.cube, max_edge, &part);
            keep_coarse(&mut prepared, split);
            refine = true;
        }
    }
    // Then split across its thin parts, where its triangles are longer
    // than the part is thick: a chair's legs, a ladder's rungs, a wheel's
    // spokes, sampled only along their edges, get no maximum inside. All of
    // a resampled mesh's triangles are measured (they are as long as
    // `max_edge` wherever the input's were longer); of a fine mesh only
    // those much longer than its mean edge, slivers (the mean: the median
    // of a 1.66M-vertex scan's 10M edges held 80 MB).
    // The inscribed radius at the vertices of the thin tubes the split
    // below measures, for the sample's thinning cells there (infinite
    // elsewhere; empty where it measured none).
    let mut thin_tube_radius = Vec::new();
    if params.fit.thin_split_max_triangles > 0 && resample != Resample::AtThickness {
        let checked_above = if refine { 0.0 } else { LONG_EDGE_SHARE * prepared.cube.mean_edge_length() };
        let split = rbfskel_mesh::refine::split_to_thickness_marked(
            &prepared.cube,
            &rbfskel_mesh::refine::ThicknessSplit {
                max_len: max_edge,
                min_len: params.fit.sample_spacing,
                per_radius: THICKNESS_SPACING,
                // A sheet thinner than twice the offset is no cross-section the
                // shared field can resolve, however sampled: the thin retry and
                // the sheet sampling fit it at its own scale.
                min_thickness: 2.0 * params.fit.constraints.offset,
                // Thicker than the kernel (the smallest default one where
                // the user set none), a part is resolved from a sample
                // `max_edge` apart, as the low-poly rule has it.
                max_thickness: params.fit.rbf_radius.unwrap_or(rbfskel_field::fit::default_rbf_radius(0.0)),
                checked_above,
                sliver_radii: if refine { 0.0 } else { SLIVER_RADII },
                // The dense solve fits every vertex: kept in its range.
                max_triangles: if params.fit.solver == Solver::Dense {
                    params.fit.thin_split_max_triangles.min(rbfskel_field::fit::DENSE_AUTO_MAX_CONSTRAINTS)
                } else {
                    params.fit.thin_split_max_triangles
                },
            },
        );
        if let Some(split) = split {
            if let Some(mesh) = split.mesh {
                keep_coarse(&mut prepared, mesh);
            }
            thin_tube_radius = split.thin_tube_radius;
        }
    }
    let components = Components::of(&prepared.cube);
    let edges = rbfskel_mesh::EdgeTopology::of(&prepared.cube);
    let bodies = Bodies::of_with_edges(&prepared.cube, &components, &edges, prepared.coarse.as_deref());
    // A wall inside the solid is no part of its boundary: the normals of
    // the vertices where it meets the boundary come from the boundary's
    // faces alone (the solid's surface keeps the vertices' indices).
    let solid = (!bodies.wall.is_empty()).then(|| bodies.solid_surface(&prepared.cube)).flatten();
    let mut sample = SurfaceSample::of_mesh(solid.as_ref().unwrap_or(&prepared.cube));
    if !bodies.sheet.is_empty() && bodies.sheet.iter().all(|&s| s) {
        return Err(PipelineError::NoVolume { boundary_edges: edges.n_boundary(), clusters: 0 });
    }
    // Surface buried in another part of the solid is not its boundary, and
    // a sheet that bounds no solid is no boundary at all: neither is fitted
    // nor climbs.
    for (v, &b) in bodies.buried.iter().enumerate() {
        if b || bodies.on_sheet(v) {
            (sample.normals[v], sample.area_vectors[v]) = (DVec3::ZERO, DVec3::ZERO);
        }
    }
    // Tubes thinner than the offset sampled at their thickness, and sheets
    // too when asked for (a noisy scan's folds cost them tens of seconds),
    // only where the choice (made on the mesh's own sample) is the
    // partition of unity: the global fields have one kernel and fit every
    // vertex in the dense range.
    let mut thin_sampling = ThinSampling::default();
    let resolved = resolve(params, &sample);
    let budget = MemoryBudget {
        limit: resolved.max_memory_bytes,
        other: other_stages_memory_bytes(prepared.cube.n_vertices()),
        threads: resolved.threads,
    };
    if rbfskel_field::fit::choose_solver(&sample, &params.fit, &budget) == Solver::Pou {
        let surface = solid.as_ref().unwrap_or(&prepared.cube);
        let floor = 2.0 * params.fit.constraints.offset;
        let (kinds, budget) = if params.fit.thin_sample_max_points > 0 {
            (rbfskel_field::sample::ThinKinds::Both, params.fit.thin_sample_max_points)
        } else {
            (rbfskel_field::sample::ThinKinds::Tubes, rbfskel_field::fit::THIN_SAMPLE_MAX_POINTS)
        };
        sample = sample.with_tube_cells(&thin_tube_radius);
        (sample, thin_sampling) = sample.with_thin(surface, resolved.rbf_radius, floor, budget, kinds);
    }
    let prepare_seconds = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let fitted = rbfskel_field::fit(&sample, &params.fit, &budget)?;
    let fit_seconds = t.elapsed().as_secs_f64();
    let mut warnings = Vec::new();
    if caps.0 > 0 {
        warnings.push(format!(
            "capped {} hole(s), {:.1}% of the closed surface: the skeleton is the closed solid's",
            caps.0,
            100.0 * caps.1
        ));
    }
    if prepared.n_reoriented > 0 {
        warnings
            .push(format!("reversed {} faces whose winding disagreed with their neighbours'", prepared.n_reoriented));
    }
    let n_dense = 2 * sample.n_oriented();
    if params.fit.solver == Solver::Auto
        && fitted.info.solver == Solver::Pou
        && n_dense <= rbfskel_field::fit::DENSE_AUTO_MAX_CONSTRAINTS
        && rbfskel_field::fit::fmm_memory_bytes(n_dense) > budget.left()
    {
        warnings.push(format!(
            "the paper's field for {n_dense} constraints would not fit the memory limit of {}: using {} instead",
            rbfskel_field::human_bytes(budget.limit),
            fitted.info.solver
        ));
    }
    if let SolverInfo::Pou(info) = &fitted.info.details {
        if info.uncovered_vertices > 0 {
            warnings.push(format!("{} vertices are outside every field patch", info.uncovered_vertices));
        }
    }
    // The vertices' normals: the points added on thin parts follow them.
    let mut normals = sample.normals;
    normals.truncate(prepared.cube.n_vertices());
    let seconds = (prepare_seconds, fit_seconds);
    Ok(FittedField {
        fitted,
        prepared,
        resolved,
        warnings,
        normals,
        components,
        edges,
        bodies,
        seconds,
        refined: refine,
        thin_sampling,
    })
}

/// The values a run uses where `params` leaves them to the mesh.
fn resolve(params: &Params, sample: &SurfaceSample) -> Resolved {
    let h = sample.mean_edge;
    let rbf_radius = params.fit.rbf_radius.unwrap_or_else(|| default_rbf_radius(h));
    let cluster_range = params.cluster_range.unwrap_or_else(|| default_cluster_range(h, &params.shrink));
    Resolved {
        rbf_radius,
        cluster_range,
        snake_spacing: cluster_range,
        attach_reach: params::ATTACH_REACH_RANGES * cluster_range,
        extend_step: params::EXTEND_STEP_RANGES * cluster_range,
        min_branch_length: params.prune.min_length.max(rbf_radius),
        max_memory_bytes: params.max_memory_bytes.unwrap_or_else(system::default_memory_limit),
        threads: rayon::current_num_threads(),
    }
}

/// Runs the whole method on a mesh.
///
/// A mesh that is fine for the most part is fitted as it is; where more
/// than [`RESAMPLE_FAILED_SHARE`] of its ascents then fail and it has edges
/// longer than `FitParams::max_edge` (a long low-poly cylinder: fine caps,
/// sides of one sliver each), the run is done again with those edges
/// split, and the run whose ascents converged more is kept; one of short
/// edges whose ascents fail as much (a noisy scan) is run again smoothed
/// by Taubin's filter, and the same choice made.
pub fn run(input: &TriMesh, params: &Params, progress: &dyn Progress) -> Result<Output, PipelineError> {
    run_sampled(input, params, progress, Resample::IfCoarse)
}

/// Above this share of failed ascents (escaped or stalled) on a mesh used
/// as given, [`run`] tries it again with its long edges split: the share
/// at which a body is redone on its own scale, for the same reason (the
/// field did not resolve it).
pub const RESAMPLE_FAILED_SHARE: f64 = own_scale::FAILED_SHARE;

fn run_sampled(
    input: &TriMesh,
    params: &Params,
    progress: &dyn Progress,
    resample: Resample,
) -> Result<Output, PipelineError> {
    let t_all = Instant::now();
    let mut timings = Timings::default();

    progress.start("fitting the field", 1);
    let FittedField {
        fitted,
        prepared,
        resolved,
        mut warnings,
        normals,
        components,
        edges,
        bodies,
        seconds,
        refined,
        thin_sampling,
    } = fit_field_sampled(input, params, resample)?;
    progress.finish();
    (timings.prepare, timings.fit) = seconds;

    let t = Instant::now();
    let cube = &prepared.cube;
    let shared_cell = (!fitted.info.every_vertex).then_some(shrink::SHARED_ASCENT_CELLS * params.fit.sample_spacing);
    let shrunk = shrink::shrink_vertices(
        fitted.field.as_ref(),
        cube.positions(),
        &normals,
        &bodies.vertex_body,
        shared_cell,
        &params.shrink,
        (&|n| progress.start("shrinking (ascents)", n as u64), &|n| progress.advance(n as u64)),
    );
    progress.finish();
    let stats = shrunk.stats();
    timings.shrinking = t.elapsed().as_secs_f64();
    let failed = |s: &ShrinkStats| {
        let started = s.converged + s.escaped + s.stalled;
        if started == 0 {
            0.0
        } else {
            (s.escaped + s.stalled) as f64 / started as f64
        }
    };
    // A mesh whose ascents largely failed is tried again: first with its
    // long edges split, where it has any (a long low-poly cylinder), then,
    // if that did not fix it, smoothed (the same vertices, Taubin's
    // filter): a noisy scan fails the same way, its field following the
    // noise and the ascents stopping on its bumps. The run that fails
    // least is kept, and says what was done.
    if resample == Resample::IfCoarse && failed(&stats) > RESAMPLE_FAILED_SHARE {
        let mut best: Option<(Output, String)> = None;
        let best_share =
            |best: &Option<(Output, String)>| best.as_ref().map_or(failed(&stats), |b| failed(&b.0.report.shrink));
        if !refined && rbfskel_mesh::refine::longest_edge(cube) > params.fit.max_edge {
            if let Ok(again) = run_sampled(input, params, progress, Resample::Always) {
                if failed(&again.report.shrink) < failed(&stats) {
                    let why = format!(
                        "{:.0}% of the ascents failed on the mesh as given: its edges longer than {} cube units were \
                         split and the field fitted again",
                        100.0 * failed(&stats),
                        params.fit.max_edge
                    );
                    best = Some((again, why));
                }
            }
        }
        if best_share(&best) > RESAMPLE_FAILED_SHARE {
            let smooth = rbfskel_mesh::refine::taubin_smoothed(input, SMOOTHING_PASSES);
            if let Ok(again) = run_sampled(&smooth, params, progress, Resample::Smoothed) {
                if failed(&again.report.shrink) < best_share(&best) {
                    let why = format!(
                        "{:.0}% of the ascents failed on the mesh as given, {:.0}% once smoothed ({SMOOTHING_PASSES} \
                         Taubin passes): the skeleton is the smoothed surface's (a noisy scan?)",
                        100.0 * failed(&stats),
                        100.0 * failed(&again.report.shrink),
                    );
                    best = Some((again, why));
                }
            }
        }
        // A part thinner than the kernel resolves (a plate, a sheet of
        // metal, a leaf) fails whatever its tessellation: its ascents
        // cross it and leave. It is fitted again with a kernel, constraint
        // offset and sampling that follow its thickness. Only a mesh of one
        // body: of several, each body whose ascents failed is run again on
        // its own (`own_scale`), and gets this retry there, without a
        // kernel fitted to a thin body narrowing the thick ones' field.
        // The scalable field only: a kernel this fine wants a sample too
        // large for the dense solve, and the other constructions were
        // chosen by the user.
        let scalable = matches!(params.fit.solver, Solver::Auto | Solver::Pou);
        if best_share(&best) > RESAMPLE_FAILED_SHARE && params.fit.rbf_radius.is_none() && bodies.count == 1 && scalable
        {
            if let Some((finer, r)) = thinner_params(params, cube, &normals, &shrunk.outcome, resolved.rbf_radius) {
                if let Ok(again) = run_sampled(input, &finer, progress, Resample::AtThickness) {
                    if failed(&again.report.shrink) < best_share(&best) {
                        let why = format!(
                            "{:.0}% of the ascents failed: the shape is thinner than the field resolved (inscribed \
                             radius {r:.4} cube units where they failed), so the field was fitted again with an RBF \
                             radius of {:.4}; {:.0}% failed then",
                            100.0 * failed(&stats),
                            again.report.resolved.rbf_radius,
                            100.0 * failed(&again.report.shrink),
                        );
                        best = Some((again, why));
                    }
                }
            }
        }
        if let Some((mut again, why)) = best {
            again.report.warnings.insert(0, why);
            // Every run: the first's time is the retries' cost.
            again.report.timings.total = t_all.elapsed().as_secs_f64();
            return Ok(again);
        }
    }
    if stats.converged == 0 {
        let open = boundary_edges(cube);
        if open > 0 {
            return Err(PipelineError::NoVolume { boundary_edges: open, clusters: 0 });
        }
        return Err(PipelineError::NothingConverged { escaped: stats.escaped, stalled: stats.stalled });
    }

    let t = Instant::now();
    progress.start("building the skeleton", 1);
    let built = skeleton_stage::build(
        fitted.field.as_ref(),
        &prepared,
        &components,
        &edges,
        &bodies,
        &shrunk,
        &normals,
        params,
        &resolved,
    );
    if built.skeleton.nodes.is_empty() {
        let open = boundary_edges(cube);
        if open > 0 {
            return Err(PipelineError::NoVolume { boundary_edges: open, clusters: built.n_clusters_outside });
        }
        return Err(PipelineError::NothingConverged { escaped: stats.escaped, stalled: stats.stalled });
    }
    let mut skeleton = built.skeleton;
    let redone = own_scale::redo_small_bodies(
        &mut skeleton,
        &prepared,
        &components,
        &bodies,
        &shrunk.outcome,
        &built.max_loops,
        params,
    );
    progress.finish();
    timings.skeleton = t.elapsed().as_secs_f64();
    warnings.extend(failed_ascents(&shrunk, &bodies, &redone.replaced, &prepared));
    if redone.single_nodes > 0 {
        warnings.push(format!(
            "{} bodies too small for any field got a single node at their centroid",
            redone.single_nodes
        ));
    }
    let sheets = bodies.sheet.iter().filter(|&&s| s).count();
    if sheets > 0 {
        let vertices = (0..input.n_vertices()).filter(|&v| bodies.on_sheet(v)).count();
        warnings.push(format!(
            "{sheets} open sheet(s) of {vertices} vertices bound no solid (a one-sided surface such as a mask, or a \
             seat modelled as a single quad) and have no skeleton"
        ));
    }
    // The vertex map of the input's own vertices: those a split added
    // come after them.
    skeleton.correspondence.truncate(input.n_vertices());
    timings.total = t_all.elapsed().as_secs_f64();

    let report = Report {
        n_vertices: input.n_vertices(),
        n_components: components.count,
        n_bodies: bodies.count,
        n_buried: bodies.n_buried(),
        n_bodies_on_own_scale: redone.own_runs,
        n_bodies_below_minimum: redone.below_minimum,
        n_bodies_compact: redone.compact,
        n_reoriented_faces: prepared.n_reoriented,
        n_flipped_components: prepared.n_flipped,
        scale: prepared.normalization.scale,
        fit: fitted.info,
        resolved,
        shrink: stats,
        n_clusters: built.n_clusters,
        n_clusters_outside: built.n_clusters_outside,
        n_clusters_onto_axis: built.n_clusters_onto_axis,
        n_clusters_centred_flat: built.n_clusters_centred_flat,
        n_leaves_traced: built.n_leaves_traced,
        n_links_raw: built.n_links_raw,
        n_links: built.n_links,
        n_pieces_joined: built.n_joins.0,
        n_pieces_bridged: built.n_joins.1,
        prune: built.prune,
        n_mapped_by_neighbour: built.n_mapped_by_neighbour,
        n_sample_vertices: prepared.cube.n_vertices(),
        thin_sampling,
        n_unmapped: skeleton.correspondence.iter().filter(|c| c.is_none()).count(),
        timings,
        warnings,
    };
    Ok(Output { skeleton, report })
}

/// The thin retry is made only when it narrows the kernel to this share of
/// the one that failed, or less: a kernel nearly as wide fails alike.
const THIN_RETRY_NARROWING: f64 = 0.75;

/// Most vertices the thin retry's resampling may make, unless
/// `Params::thin_retry_max_vertices` says otherwise: a large part thin
/// everywhere, split to its kernel's width, would otherwise run to tens of
/// millions; past this the kernel is widened to the finest sampling this
/// allows.
pub const THIN_RETRY_MAX_VERTICES: usize = 200_000;

/// Smallest RBF radius of the thin retry, cube units: a part thinner than
/// a third of this (a thousandth of the mesh's size, or a degenerate solid
/// of no volume) is beyond what resampling can resolve within
/// [`THIN_RETRY_MAX_VERTICES`], and is not retried.
const THIN_RETRY_MIN_RADIUS: f64 = 0.005;

/// The parameters of the thin retry of a run whose ascents failed, and the
/// median inscribed radius they follow, in cube units; `None` when that
/// radius would not narrow the kernel [`THIN_RETRY_NARROWING`] times. The
/// radius is read where the ascents failed (at most 2,000 of those
/// vertices, evenly taken), from the faces
/// (`SurfaceDistance::inscribed_radius`), since a coarse mesh's vertices
/// lie far apart across a thin part. The constraint offset is at most half
/// of it, so the normal constraints stay inside; the sampling follows the
/// kernel, so the kernel has samples to follow.
fn thinner_params(
    params: &Params,
    cube: &TriMesh,
    normals: &[DVec3],
    outcome: &[shrink::Outcome],
    rbf_radius: f64,
) -> Option<(Params, f64)> {
    use rayon::prelude::*;
    let failed: Vec<usize> = (0..cube.n_vertices().min(outcome.len()))
        .filter(|&v| {
            matches!(outcome[v], shrink::Outcome::Escaped | shrink::Outcome::Stalled)
                && normals[v] != DVec3::ZERO
                && normals[v].is_finite()
        })
        .collect();
    if failed.is_empty() {
        return None;
    }
    let surface = rbfskel_mesh::spatial::SurfaceDistance::new(cube);
    let stride = failed.len().div_ceil(2000);
    let mut radii: Vec<f64> = failed
        .par_iter()
        .step_by(stride)
        .map(|&v| surface.inscribed_radius(cube.positions()[v], normals[v], 1.0))
        .collect();
    radii.sort_by(f64::total_cmp);
    let r = radii[radii.len() / 2];
    // Splitting a triangle whose longest edge is l to edges of at most e
    // makes about (l / e)² triangles: bounded by their sum, a sliver as
    // much as a wide part.
    let p = cube.positions();
    let spread: f64 = cube
        .triangles()
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| p[i as usize]);
            a.distance_squared(b).max(b.distance_squared(c)).max(c.distance_squared(a))
        })
        .sum();
    let budget = params.thin_retry_max_vertices.unwrap_or(THIN_RETRY_MAX_VERTICES);
    if budget == 0 {
        return None;
    }
    let finest_edge = 0.5 * (spread / budget as f64).sqrt();
    // The partition of unity's kernel for a thin patch, three
    // half-thicknesses wide, which keeps a maximum inside the cross-section.
    let c = (rbfskel_field::PouParams::default().thin_share * r).max(finest_edge);
    if c.is_nan() || c > THIN_RETRY_NARROWING * rbf_radius || c < THIN_RETRY_MIN_RADIUS {
        return None;
    }
    let mut finer = params.clone();
    finer.fit.rbf_radius = Some(c);
    finer.fit.max_edge = finer.fit.max_edge.min(2.0 * c);
    finer.fit.sample_spacing = finer.fit.sample_spacing.min(c / 1.5);
    finer.fit.constraints.offset = finer.fit.constraints.offset.min(0.5 * r);
    Some((finer, r))
}

/// Ascents that fail above this share of the vertices are warned about./// Ascents that fail above this share of the vertices are warned about.
pub const ESCAPE_WARNING_SHARE: f64 = 0.01;

/// A warning when more than [`ESCAPE_WARNING_SHARE`] of the ascents did
/// not converge inside, saying where: the body with the most, and the
/// place (a cell of a quarter cube unit, in the input's coordinates) where
/// they crowd, which is where the field is too coarse for the shape. The
/// bodies in `replaced` (ascending), whose skeleton came from a run of
/// their own, are left out: that run resolved them.
fn failed_ascents(shrunk: &shrink::Shrunk, bodies: &Bodies, replaced: &[usize], prepared: &CubeMesh) -> Option<String> {
    let failed = |o: &shrink::Outcome| matches!(o, shrink::Outcome::Escaped | shrink::Outcome::Stalled);
    let mut per_body = vec![(0usize, 0usize); bodies.count];
    let mut cells: std::collections::BTreeMap<[i64; 3], usize> = std::collections::BTreeMap::new();
    let (mut escaped, mut stalled, mut total) = (0usize, 0usize, 0usize);
    let pos = prepared.cube.positions();
    for (v, o) in shrunk.outcome.iter().enumerate() {
        let b = bodies.vertex_body[v];
        if b == u32::MAX || *o == shrink::Outcome::Skipped || replaced.binary_search(&(b as usize)).is_ok() {
            continue;
        }
        per_body[b as usize].1 += 1;
        total += 1;
        if failed(o) {
            per_body[b as usize].0 += 1;
            escaped += usize::from(*o == shrink::Outcome::Escaped);
            stalled += usize::from(*o == shrink::Outcome::Stalled);
            *cells.entry((pos[v] * 4.0).floor().as_i64vec3().to_array()).or_default() += 1;
        }
    }
    let bad = escaped + stalled;
    if (bad as f64) <= ESCAPE_WARNING_SHARE * total as f64 {
        return None;
    }
    let (body, &(n_bad, n_all)) = per_body.iter().enumerate().max_by_key(|(b, c)| (c.0, std::cmp::Reverse(*b)))?;
    let (cell, n_cell) = cells.iter().max_by_key(|(c, n)| (**n, std::cmp::Reverse(**c)))?;
    let at = prepared.normalization.from_cube((glam::DVec3::from_array(cell.map(|c| c as f64)) + 0.5) / 4.0);
    let which = if bodies.count > 1 {
        format!("most in body {body} of {} ({n_bad} of its {n_all} vertices), ", bodies.count)
    } else {
        String::new()
    };
    Some(format!(
        "{bad} of {total} ascents did not converge inside ({escaped} escaped, {stalled} stalled); {which}{n_cell} of \
         them within a quarter cube unit of ({:.4}, {:.4}, {:.4}): the field is too coarse for the shape there",
        at.x, at.y, at.z
    ))
}

/// Boundary edges of the mesh: a run that finds no interior on a surface
/// with any is refused as an open sheet ([`PipelineError::NoVolume`]).
fn boundary_edges(cube: &TriMesh) -> usize {
    rbfskel_mesh::EdgeTopology::of(cube).n_boundary()
}
