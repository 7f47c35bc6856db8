//! One way to fit a field: [`fit`] takes the surface sample and the fit
//! parameters, chooses the construction (`auto`), checks its memory, and
//! returns the field with a [`FitInfo`].
//!
//! Adding a construction is one module with its `fit` and its memory
//! estimate, one [`Solver`] variant, and one arm in [`fit`] and in
//! [`SolverInfo`].

use crate::{
    ConstraintParams, Constraints, CsrbfField, CsrbfInfo, CsrbfParams, DenseField, DenseParams, Field, FieldError,
    FmmField, FmmInfo, FmmParams, Lambda, PouField, PouInfo, PouParams, SurfaceSample,
};
use serde::Serialize;

/// Which field construction to use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Solver {
    /// The paper's global field (`fmm`, the dense system solved without
    /// factoring it) in the dense range where the shape has no part too
    /// thin for its one kernel, the scalable field otherwise.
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
    /// The paper's global system, like `dense`, solved by projected
    /// conjugate gradients with an overlapping block preconditioner, its
    /// products from the matrix kept in memory where it is small, else
    /// summed directly or by a treecode: memory O(n) above the dense range.
    /// Fitted to every vertex in the dense range (the same field as dense,
    /// in half its time: `auto` picks it there), to a sample spaced a
    /// third of the RBF radius above it (docs/TUNING.md).
    Fmm,
}

impl Solver {
    /// Every solver, in the order the CLI lists them.
    pub const ALL: [Solver; 5] = [Solver::Auto, Solver::Dense, Solver::Pou, Solver::Csrbf, Solver::Fmm];

    /// The name the CLI, the JSON report and the Python package use.
    pub fn name(self) -> &'static str {
        match self {
            Solver::Auto => "auto",
            Solver::Dense => "dense",
            Solver::Pou => "pou",
            Solver::Csrbf => "csrbf",
            Solver::Fmm => "fmm",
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

/// The dense range: up to this many constraints the paper's field is
/// fitted to every vertex (by `dense`, or by `fmm`, which `auto` picks
/// there); above it `auto` takes the partition of unity. The dense
/// factorisation passes two seconds there on two cores (docs/TUNING.md).
pub const DENSE_AUTO_MAX_CONSTRAINTS: usize = 6000;

/// How to fit the field. Lengths in cube units.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct FitParams {
    /// Field construction.
    pub solver: Solver,
    /// RBF radius c of the kernel; `None`: [`default_rbf_radius`] of the
    /// sample's spacing.
    pub rbf_radius: Option<f64>,
    /// λ on the diagonal.
    pub lambda: Lambda,
    /// Offset and value of the normal constraints.
    pub constraints: ConstraintParams,
    /// Smallest spacing of the scalable fields' sample: finer meshes are
    /// thinned to it, so the field, and the skeleton, do not change with
    /// the scan's resolution.
    pub sample_spacing: f64,
    /// The compactly supported field's own parameters (`Solver::Csrbf`).
    pub csrbf: CsrbfParams,
    /// Coarsest sampling the field is fitted to, cube units: a mesh whose
    /// median edge is longer (a low-poly model) has every edge longer than
    /// this split first (see `rbfskel_mesh::refine`), so no part of its
    /// surface is farther than this from a sample. The smallest default
    /// RBF radius: a surface sampled more coarsely than the kernel's width
    /// gives the field nothing to follow between the samples. A mesh that
    /// is finer than this for the most part is left as it is (measurements
    /// in docs/TUNING.md).
    pub max_edge: f64,
    /// Most surface points the scalable fields' sample may add on sheets
    /// thinner than twice the normal offset
    /// ([`SurfaceSample::with_thin_parts`]); 0, the default, adds none:
    /// on a scan whose noise folds its surface the probes still find
    /// sheets, and the run took 33 s instead of 2 (docs/TUNING.md).
    /// [`THIN_SAMPLE_MAX_POINTS`] for a mesh with wings or fins.
    pub thin_sample_max_points: usize,
    /// Most triangles a mesh may have after its triangles longer than the
    /// part they lie on is thick are split, so its thin parts are sampled
    /// across their width (`rbfskel_mesh::refine::split_to_thickness`; the
    /// pipeline does it; beyond the bound every part is split less, evenly);
    /// 0 splits none. [`THIN_SPLIT_MAX_TRIANGLES`] by default; a body run
    /// again on its own scale is not split, and with the dense solver
    /// chosen the bound keeps the sample in its range.
    pub thin_split_max_triangles: usize,
}

/// The default of [`FitParams::thin_split_max_triangles`]: far above what
/// CAD-like solids need (a 60-vertex chair is split to 9,434 vertices, a
/// 54-vertex shelf of boards to 44,481), a bound on a mesh of thin parts
/// the size of the whole.
pub const THIN_SPLIT_MAX_TRIANGLES: usize = 1_000_000;

/// A bound for [`FitParams::thin_sample_max_points`] where it is wanted: a
/// wing or fin the size of the shape, sampled at its thickness, stays
/// within the memory and time of a mesh of a few hundred thousand vertices.
pub const THIN_SAMPLE_MAX_POINTS: usize = 200_000;

impl Default for FitParams {
    fn default() -> Self {
        Self {
            solver: Solver::Auto,
            rbf_radius: None,
            lambda: Lambda::default(),
            constraints: ConstraintParams::default(),
            sample_spacing: 0.012,
            csrbf: CsrbfParams::default(),
            max_edge: 0.1,
            thin_sample_max_points: 0,
            thin_split_max_triangles: THIN_SPLIT_MAX_TRIANGLES,
        }
    }
}

/// RBF radius from the spacing: a few edge lengths, so the kernel spans
/// several constraints, clamped to 0.1–0.2, inside the 0.05–0.2 range in
/// which the paper's method keeps its maxima on the axis.
///
/// The floor is 0.1, not 0.05: a kernel that kept narrowing with the
/// spacing made the field depend on the resolution, and passed scan noise
/// through to the interior (measurements in docs/TUNING.md).
pub fn default_rbf_radius(mean_edge_cube: f64) -> f64 {
    (3.0 * mean_edge_cube).clamp(0.1, 0.2)
}

/// A construction's own statistics.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(rename_all = "lowercase", tag = "kind")]
pub enum SolverInfo {
    /// The dense solve is direct: nothing beyond the residual.
    Dense,
    /// The partition of unity's patches.
    Pou(PouInfo),
    /// The compactly supported system and its conjugate-gradient solve.
    Csrbf(CsrbfInfo),
    /// The global system's iterative solve.
    Fmm(FmmInfo),
}

/// What a fit did, for the report.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct FitInfo {
    /// The construction used (never `Auto`).
    pub solver: Solver,
    /// The RBF radius used, cube units.
    pub rbf_radius: f64,
    /// Constraints fitted (for `pou`, summed over the patches).
    pub n_constraints: usize,
    /// Largest |f − h| at the constraints; `None` where the construction
    /// does not compute it.
    pub max_residual: Option<f64>,
    /// Whether the field was fitted to every vertex of the sample (`dense`,
    /// and `fmm` in the dense range), not to a thinned sample: each vertex
    /// then has its own constraints, and its own ascent.
    pub every_vertex: bool,
    /// The construction's own statistics.
    pub details: SolverInfo,
}

/// A fitted field and how it was fitted.
pub struct Fitted {
    /// The field, in cube coordinates.
    pub field: Box<dyn Field>,
    /// How it was fitted.
    pub info: FitInfo,
}

/// Memory the fit may use: what the caller allows, and what the caller
/// itself holds beside the field, bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MemoryBudget {
    /// The limit for the whole run.
    pub limit: u64,
    /// What the rest of the run needs beside the fit.
    pub other: u64,
    /// Worker threads (each `pou` worker fits one patch at a time).
    pub threads: usize,
}

impl MemoryBudget {
    /// What the limit leaves for the field.
    pub fn left(&self) -> u64 {
        self.limit.saturating_sub(self.other)
    }
}

/// Estimated peak memory of the dense solve of `n_constraints`: the n × n
/// matrix, factorised in place, with 10% slack for the allocator.
pub fn dense_memory_bytes(n_constraints: usize) -> u64 {
    let matrix = (n_constraints as f64).powi(2) * 8.0 * 1.1;
    matrix.min(u64::MAX as f64) as u64
}

/// Estimated peak memory of the partition of unity's fits: each worker
/// thread fits one patch's dense system at a time (at most twice
/// [`PouParams::max_patch_vertices`] constraints).
pub fn pou_memory_bytes(threads: usize) -> u64 {
    let k = 2 * PouParams::default().max_patch_vertices as u64;
    let per_fit = k * k * 8 * 11 / 10;
    per_fit.saturating_mul(threads.max(1) as u64)
}

/// The paper's global field, by `fmm` or, where that did not converge and
/// `fallback` allows, by dense.
enum Global {
    Fmm(FmmField),
    Dense(DenseField),
}

/// Fits the global system iteratively; with `fallback` (auto in the dense
/// range), a solve that hits its iteration cap is redone by the Cholesky
/// where its matrix fits, so `auto` never fails where dense would not.
fn fit_global(
    constraints: &Constraints,
    params: &FmmParams,
    fallback: bool,
    budget: &MemoryBudget,
) -> Result<Global, FieldError> {
    match FmmField::fit(constraints, params) {
        Ok(f) => Ok(Global::Fmm(f)),
        Err(FieldError::NoConvergence { .. }) if fallback && dense_memory_bytes(constraints.len()) <= budget.left() => {
            let dense_params =
                DenseParams { rbf_radius: params.rbf_radius, lambda: params.lambda, max_matrix_bytes: budget.left() };
            Ok(Global::Dense(DenseField::fit(constraints, &dense_params)?))
        }
        Err(e) => Err(e),
    }
}

/// Above the dense range, `Solver::Fmm` fits the sample thinned to the RBF
/// radius over this.
pub const FMM_SPACING_SHARE: f64 = 3.0;

/// Estimated peak memory of the iterative global solve of `n`
/// constraints without its matrix: the tree, its proxy charges, the
/// preconditioner's blocks and the solver's vectors ([`fmm_stored_bytes`]
/// is the matrix, where it is kept).
pub fn fmm_memory_bytes(n: usize) -> u64 {
    let p = FmmParams::default();
    let tree = crate::treecode::ImqTreecode::estimate_bytes(n, &p.treecode);
    // Leaves of half to all of `block_size` constraints, each about twice
    // that with its overlap (measured on the shipped shapes): about
    // n · 3 · block_size entries.
    let blocks = (n as u64) * (p.block_size as u64) * 8 * 3;
    let vectors = (n as u64) * 8 * 12;
    (tree + blocks + vectors) * 11 / 10
}

/// Bytes `fmm` may keep of its matrix for the products over `n`
/// constraints (packed, or compressed): its own cap, within what `left`
/// leaves beside the rest of its memory, with a tenth to spare; zero where
/// it must sum them without it.
pub fn fmm_stored_bytes(n: usize, left: u64) -> u64 {
    let room = left.saturating_sub(fmm_memory_bytes(n));
    FmmParams::default().store_max_bytes.min(room / 11 * 10)
}

/// The construction `params.solver` names, `Auto` resolved: the paper's
/// field (`fmm`) up to [`DENSE_AUTO_MAX_CONSTRAINTS`] constraints where its
/// memory without the matrix fits the budget and the shape has no part too
/// thin for its one kernel ([`has_thin_parts`]), the partition of unity
/// otherwise.
pub fn choose_solver(sample: &SurfaceSample, params: &FitParams, budget: &MemoryBudget) -> Solver {
    let n_dense = 2 * sample.n_oriented();
    match params.solver {
        Solver::Auto
            if n_dense <= DENSE_AUTO_MAX_CONSTRAINTS
                && fmm_memory_bytes(n_dense) <= budget.left()
                && !has_thin_parts(sample, params) =>
        {
            Solver::Fmm
        }
        Solver::Auto => Solver::Pou,
        s => s,
    }
}

/// Share of the sample points on thin parts from which a shape counts as
/// having them (docs/TUNING.md): the clean shapes have at most 0.12% (a
/// stray point or two), a tail the dense kernel misses 1.2–1.5%.
pub const THIN_PARTS_SHARE: f64 = 0.005;

/// Whether the sample has parts too thin for one global kernel: tubes or
/// blobs the surface surrounds whose medial radius is under
/// 1/[`PouParams::thin_share`] of the RBF radius, on at least
/// [`THIN_PARTS_SHARE`] of the points. The dense field has one kernel for
/// the whole shape, and a tail a fifth of it thick gets no maximum of its
/// own there; the partition of unity fits such a part with a kernel that
/// follows its thickness.
pub fn has_thin_parts(sample: &SurfaceSample, params: &FitParams) -> bool {
    let rbf_radius = params.rbf_radius.unwrap_or_else(|| default_rbf_radius(sample.mean_edge));
    let pou = PouParams { rbf_radius, ..Default::default() };
    let thin = crate::pou::count_thin_points(&sample.points, &sample.normals, &params.constraints, &pou);
    thin > 0 && thin as f64 >= THIN_PARTS_SHARE * sample.n_oriented() as f64
}

/// Fits the field `params` asks for to the surface sample (every vertex of
/// the cube mesh, see [`SurfaceSample::of_mesh`]): the dense solve to all
/// of it, the scalable fields to it thinned to
/// `max(sample.mean_edge, params.sample_spacing)`.
pub fn fit(sample: &SurfaceSample, params: &FitParams, budget: &MemoryBudget) -> Result<Fitted, FieldError> {
    if sample.n_oriented() == 0 {
        return Err(FieldError::NoNormals);
    }
    let mut solver = choose_solver(sample, params, budget);
    let rbf_radius = params.rbf_radius.unwrap_or_else(|| default_rbf_radius(sample.mean_edge));
    // The dense solver's sample in its range, so the two fit the same
    // system there. Above it, the sample thinned to a third of the RBF
    // radius: the ratio of the default radius to the spacing in the dense
    // range, where the paper's field was validated. A finer sample adds
    // constraints the kernel, three spacings wide, cannot tell apart
    // (docs/TUNING.md). Made before the memory check, which needs its size.
    let fmm_every_vertex = 2 * sample.n_oriented() <= DENSE_AUTO_MAX_CONSTRAINTS;
    let mut fmm_constraints = (solver == Solver::Fmm).then(|| {
        if fmm_every_vertex {
            Constraints::from_vertices(&sample.points, &sample.normals, &params.constraints)
        } else {
            let spacing = sample.mean_edge.max(params.sample_spacing).max(rbf_radius / FMM_SPACING_SHARE);
            let s = sample.thinned(spacing);
            Constraints::from_vertices(&s.points, &s.normals, &params.constraints)
        }
    });
    let needed = match solver {
        Solver::Dense => dense_memory_bytes(2 * sample.n_oriented()),
        Solver::Pou => pou_memory_bytes(budget.threads),
        Solver::Fmm => fmm_memory_bytes(fmm_constraints.as_ref().map_or(0, |c| c.len())),
        // The sparse matrix's own size is checked by the fit, against what
        // the budget leaves.
        _ => 0,
    };
    if needed > budget.left() || budget.other > budget.limit {
        let count = match solver {
            Solver::Dense => 2 * sample.n_oriented(),
            Solver::Fmm => fmm_constraints.as_ref().map_or(0, |c| c.len()),
            _ => sample.len(),
        };
        return Err(FieldError::MemoryLimit { solver, needed, other: budget.other, limit: budget.limit, count });
    }
    let thin = || sample.thinned(sample.mean_edge.max(params.sample_spacing));
    let (field, n_constraints, max_residual, details): (Box<dyn Field>, _, _, _) = match solver {
        Solver::Dense => {
            let constraints = Constraints::from_vertices(&sample.points, &sample.normals, &params.constraints);
            let dense_params = DenseParams { rbf_radius, lambda: params.lambda, max_matrix_bytes: budget.left() };
            let dense = DenseField::fit(&constraints, &dense_params)?;
            let r = dense.max_residual;
            (Box::new(dense), constraints.len(), Some(r), SolverInfo::Dense)
        }
        Solver::Csrbf => {
            let s = thin();
            let csrbf = CsrbfField::fit(
                &s.points,
                &s.normals,
                &params.constraints,
                params.lambda,
                &params.csrbf,
                budget.left(),
            )?;
            let info = csrbf.info;
            (Box::new(csrbf), info.n_constraints, Some(info.max_residual), SolverInfo::Csrbf(info))
        }
        Solver::Fmm => {
            let constraints = fmm_constraints.take().expect("made for fmm");
            let fmm_params = FmmParams {
                rbf_radius,
                lambda: params.lambda,
                store_max_bytes: fmm_stored_bytes(constraints.len(), budget.left()),
                ..Default::default()
            };
            let fallback = params.solver == Solver::Auto && fmm_every_vertex;
            match fit_global(&constraints, &fmm_params, fallback, budget)? {
                Global::Fmm(fmm) => {
                    let info = fmm.info;
                    (Box::new(fmm), info.n_constraints, Some(info.max_residual), SolverInfo::Fmm(info))
                }
                Global::Dense(dense) => {
                    solver = Solver::Dense;
                    let r = dense.max_residual;
                    (Box::new(dense), constraints.len(), Some(r), SolverInfo::Dense)
                }
            }
        }
        Solver::Pou | Solver::Auto => {
            let s = thin();
            let pou_params = PouParams { rbf_radius, lambda: params.lambda, ..Default::default() };
            let pou = PouField::fit(&s.points, &s.normals, &params.constraints, &pou_params)?;
            let info = pou.info;
            let n = (info.mean_patch_constraints * info.n_patches as f64) as usize;
            (Box::new(pou), n, None, SolverInfo::Pou(info))
        }
    };
    let every_vertex = solver == Solver::Dense || (solver == Solver::Fmm && fmm_every_vertex);
    Ok(Fitted { field, info: FitInfo { solver, rbf_radius, n_constraints, max_residual, every_vertex, details } })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_global_solve_that_does_not_converge_falls_back_to_dense_only_when_allowed() {
        let c = crate::sphere_constraints(300);
        let budget = MemoryBudget { limit: 1 << 30, other: 0, threads: 1 };
        let capped = FmmParams { max_iterations: 1, ..Default::default() };
        assert!(matches!(fit_global(&c, &capped, true, &budget), Ok(Global::Dense(_))));
        assert!(matches!(fit_global(&c, &capped, false, &budget), Err(FieldError::NoConvergence { .. })));
        assert!(matches!(fit_global(&c, &FmmParams::default(), true, &budget), Ok(Global::Fmm(_))));
    }
}
