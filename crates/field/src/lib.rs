//! Scalar fields whose interior local maxima lie on a shape's axis.
//!
//! The stages after the field (shrinking, snakes) see only the [`Field`]
//! trait, so a dense reference fit, a scalable fit, or an analytic field in a
//! test are interchangeable.

pub mod constraints;
pub mod csrbf;
pub mod dense;
pub mod fit;
pub mod fmm;
pub mod hmatrix;
pub mod kernel;
mod linalg;
pub mod pou;
pub mod sample;
pub mod treecode;

pub use constraints::{ConstraintParams, Constraints, Lambda};
pub use csrbf::{CsrbfField, CsrbfInfo, CsrbfParams};
pub use dense::{DenseField, DenseParams};
pub use fit::{default_rbf_radius, fit, FitInfo, FitParams, Fitted, MemoryBudget, Solver, SolverInfo};
pub use fmm::{FmmField, FmmInfo, FmmParams};
pub use pou::{PouField, PouInfo, PouParams};
pub use sample::SurfaceSample;

use glam::DVec3;

/// A smooth scalar field, larger inside the shape, in cube coordinates.
pub trait Field: Sync {
    /// Value at `p`.
    fn value(&self, p: DVec3) -> f64;

    /// Value and gradient at `p`, computed together because every caller that
    /// needs the gradient needs the value too and they share kernel work.
    fn value_gradient(&self, p: DVec3) -> (f64, DVec3);

    /// Gradient at `p`.
    fn gradient(&self, p: DVec3) -> DVec3 {
        self.value_gradient(p).1
    }

    /// The finest kernel width the field has near `p`, cube units: where a
    /// part is fitted at its own thickness (a thin tube's patch of the
    /// partition of unity), what an ascent's step must stay under to see
    /// its cross-section's maximum. Infinite for a field of one kernel,
    /// whose step the caller already chose against it.
    fn resolution(&self, _p: DVec3) -> f64 {
        f64::INFINITY
    }

    /// Values at many points, in parallel.
    fn values(&self, points: &[DVec3]) -> Vec<f64> {
        use rayon::prelude::*;
        points.par_iter().map(|&p| self.value(p)).collect()
    }
}

/// Errors while fitting a field. They carry the figures; advice that names
/// a command-line flag is the caller's to add.
#[derive(Debug, thiserror::Error)]
pub enum FieldError {
    /// No sample point has a normal, so there is nothing to fit.
    #[error("no vertex has a surface normal (the faces have no area or cancel against reversed copies of themselves); there is no surface to fit the field to")]
    NoNormals,
    /// The estimated memory of the fit, beside what the rest of the run
    /// holds, exceeds the limit.
    #[error("the {solver} solver needs {} for {count} {}, beside {} for the rest of the run, more than the limit of {}", human_bytes(*needed), if matches!(*solver, Solver::Dense | Solver::Fmm) { "constraints" } else { "samples" }, human_bytes(*other), human_bytes(*limit))]
    MemoryLimit {
        /// The construction.
        solver: Solver,
        /// Estimated bytes of the fit.
        needed: u64,
        /// Estimated bytes of the rest of the run.
        other: u64,
        /// The limit, bytes.
        limit: u64,
        /// Constraints (dense, fmm) or sample points the estimate is for.
        count: usize,
    },
    /// The dense system would not fit in memory.
    #[error(
        "the dense RBF system for {n_constraints} constraints needs {needed_gib:.1} GiB, more than the {limit_gib:.1} GiB allowed"
    )]
    TooLarge {
        /// Number of constraints.
        n_constraints: usize,
        /// Memory the matrix would need.
        needed_gib: f64,
        /// Memory allowed.
        limit_gib: f64,
    },
    /// The factorisation failed (matrix not positive definite).
    #[error("the RBF system is singular or indefinite at pivot {pivot}")]
    Singular {
        /// Index of the failing pivot.
        pivot: usize,
    },
    /// A conjugate-gradient solve (the compactly supported system,
    /// [`csrbf`], or the global one, [`fmm`]) hit its iteration cap before
    /// reaching its tolerance.
    #[error("the {system} RBF system did not converge: relative residual {rel_residual:.2e} after {iterations} iterations (tolerance {tolerance:.1e})")]
    NoConvergence {
        /// Which system: "compactly supported" or "global".
        system: &'static str,
        /// Residual norm over right-hand-side norm when it stopped.
        rel_residual: f64,
        /// Iterations done.
        iterations: usize,
        /// The target.
        tolerance: f64,
    },
    /// The sparse matrix of the compactly supported fit would not fit in
    /// memory: the support is too wide for the mesh.
    #[error("the compactly supported RBF system ({n_constraints} constraints, about {nnz_per_row:.0} nonzeros a row at support {support}) needs {needed_gib:.1} GiB, more than the {limit_gib:.1} GiB allowed")]
    SparseTooLarge {
        /// Number of constraints.
        n_constraints: usize,
        /// Estimated mean nonzeros per row.
        nnz_per_row: f64,
        /// Kernel support, cube units.
        support: f64,
        /// Memory the matrix would need.
        needed_gib: f64,
        /// Memory allowed.
        limit_gib: f64,
    },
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

/// A Fibonacci sphere of `n` points and radius `radius` with its outward
/// normals: a near-uniform surface sample for the fields' tests, no mesh
/// needed.
#[cfg(test)]
pub(crate) fn fibonacci_sphere(n: usize, radius: f64) -> (Vec<DVec3>, Vec<DVec3>) {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let normals: Vec<DVec3> = (0..n)
        .map(|i| {
            let y = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let r = (1.0 - y * y).sqrt();
            let t = golden * i as f64;
            DVec3::new(r * t.cos(), y, r * t.sin())
        })
        .collect();
    (normals.iter().map(|n| radius * *n).collect(), normals)
}

/// The paper's constraints on [`fibonacci_sphere`]`(n, 0.8)`: the fields'
/// tests' shared problem.
#[cfg(test)]
pub(crate) fn sphere_constraints(n: usize) -> Constraints {
    let (pos, normals) = fibonacci_sphere(n, 0.8);
    Constraints::from_vertices(&pos, &normals, &Default::default())
}

/// The gradient of `f` at `p` by central differences (step 1e-6): what the
/// fields' tests compare their analytic gradients with.
#[cfg(test)]
pub(crate) fn central_difference_gradient(f: &dyn Field, p: DVec3) -> DVec3 {
    let e = 1e-6;
    DVec3::new(
        f.value(p + DVec3::X * e) - f.value(p - DVec3::X * e),
        f.value(p + DVec3::Y * e) - f.value(p - DVec3::Y * e),
        f.value(p + DVec3::Z * e) - f.value(p - DVec3::Z * e),
    ) / (2.0 * e)
}
