//! Every parameter of the method, their checks, and the values a run
//! derives from the mesh where the caller left them open.

use rbfskel_field::FitParams;
use rbfskel_skeleton::centre::CentreParams;
use rbfskel_skeleton::connect::{ExtendParams, StraightenParams};
use rbfskel_skeleton::prune::PruneParams;
use rbfskel_skeleton::shrink::ShrinkParams;
use rbfskel_skeleton::snake::SnakeParams;
use rbfskel_skeleton::trace::TraceParams;
use serde::Serialize;

/// Every parameter of the method. Lengths are in cube units (the mesh
/// scaled so its longest side is 2); `None` means "derive from the mesh"
/// (the values used are in [`Resolved`]).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Params {
    /// The field: construction, RBF radius, λ, constraints.
    pub fit: FitParams,
    /// Ascent parameters.
    pub shrink: ShrinkParams,
    /// Cluster range; `None`: [`default_cluster_range`] of the spacing.
    pub cluster_range: Option<f64>,
    /// Snake weights.
    pub snake: SnakeParams,
    /// Clean-up of short cycles and spurs.
    pub prune: PruneParams,
    /// Limbs' attachments drawn along their axes (off with the clean-up).
    pub straighten: StraightenParams,
    /// Leaves carried on to their limb's end (off with the clean-up).
    pub extend: ExtendParams,
    /// Leaves traced on along thin tubes to their ends (`--no-extend`
    /// turns it off with the leaf walk).
    pub trace: TraceParams,
    /// Centring the skeleton on the inscribed balls.
    pub centre: CentreParams,
    /// Most memory a run may use, bytes: checked against an estimate before
    /// the field is fitted, so a run that cannot fit stops at once with a
    /// message instead of being killed by the system much later; `auto`
    /// avoids the dense solver when it would not fit. `None`: three
    /// quarters of the machine's memory.
    pub max_memory_bytes: Option<u64>,
    /// Most vertices the thin retry may resample a mesh to (a part thinner
    /// than the field, fitted again at its thickness: see [`crate::run`]);
    /// 0 turns the retry off. `None`: [`crate::THIN_RETRY_MAX_VERTICES`].
    pub thin_retry_max_vertices: Option<usize>,
}

/// The values a run used where [`Params`] left them to the mesh, or where
/// the method derives one from another: reported beside the parameters,
/// never written over them.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct Resolved {
    /// RBF radius c, cube units.
    pub rbf_radius: f64,
    /// Cluster range, cube units.
    pub cluster_range: f64,
    /// Spacing of the snakes' sample points: the cluster range, so a snake
    /// resolves what the clusters do.
    pub snake_spacing: f64,
    /// Shortest leaf branch kept: [`PruneParams::min_length`] raised to the
    /// RBF radius (the field does not resolve a part shorter than its
    /// kernel).
    pub min_branch_length: f64,
    /// How far a limb's direction is taken back from its end, at least,
    /// and how far a leaf may be carried on: [`ATTACH_REACH_RANGES`]
    /// cluster ranges, cube units.
    pub attach_reach: f64,
    /// Step of a leaf's walk to its limb's end: [`EXTEND_STEP_RANGES`]
    /// cluster ranges, cube units.
    pub extend_step: f64,
    /// The memory limit, bytes.
    pub max_memory_bytes: u64,
    /// Worker threads.
    pub threads: usize,
}

/// [`Resolved::attach_reach`] in cluster ranges: a limb's direction is
/// read over a few clusters' worth of its length, whatever the resolution.
pub const ATTACH_REACH_RANGES: f64 = 3.0;

/// [`Resolved::extend_step`] in cluster ranges: a leaf's walk resolves a
/// quarter of what the clusters do.
pub const EXTEND_STEP_RANGES: f64 = 0.25;

/// Cluster range from the spacing and the ascent step: converged points
/// scatter by a few of the ascent's final (halved) steps and by the vertex
/// spacing along the axis.
pub fn default_cluster_range(mean_edge_cube: f64, shrink: &ShrinkParams) -> f64 {
    let resolution = shrink.step / 2f64.powi(shrink.refinements as i32);
    (1.5 * mean_edge_cube).max(12.0 * resolution).min(0.1)
}

/// A parameter out of its range: which one (its path in [`Params`], as in
/// the JSON output), the value, and what it must be.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{param} must be {rule}, got {value}")]
pub struct ParamError {
    /// The parameter's path, e.g. `fit.lambda.surf`.
    pub param: &'static str,
    /// The rejected value, as text.
    pub value: String,
    /// What it must be, e.g. `a positive number`.
    pub rule: &'static str,
}

const POSITIVE: &str = "a positive number";
const NON_NEGATIVE: &str = "a finite number ≥ 0";

fn positive(param: &'static str, v: f64) -> Result<(), ParamError> {
    check(param, v, v > 0.0 && v.is_finite(), POSITIVE)
}

fn non_negative(param: &'static str, v: f64) -> Result<(), ParamError> {
    check(param, v, v >= 0.0 && v.is_finite(), NON_NEGATIVE)
}

fn check(param: &'static str, v: impl std::fmt::Display, ok: bool, rule: &'static str) -> Result<(), ParamError> {
    if ok {
        Ok(())
    } else {
        Err(ParamError { param, value: v.to_string(), rule })
    }
}

impl Params {
    /// The defaults with this field construction.
    pub fn with_solver(solver: rbfskel_field::Solver) -> Self {
        let mut p = Self::default();
        p.fit.solver = solver;
        p
    }

    /// Checks every parameter against its range; the first one out of it
    /// is the error. Every caller (the CLI, the Python package, xtask) gets
    /// the same checks, before any work starts.
    pub fn validate(&self) -> Result<(), ParamError> {
        let f = &self.fit;
        // λ = 0 makes the system nearly singular (see rbfskel_field::Lambda).
        positive("fit.lambda.surf", f.lambda.surf)?;
        positive("fit.lambda.ex", f.lambda.ex)?;
        positive("fit.constraints.offset", f.constraints.offset)?;
        positive("fit.constraints.inner_value", f.constraints.inner_value)?;
        if let Some(c) = f.rbf_radius {
            positive("fit.rbf_radius", c)?;
        }
        positive("fit.sample_spacing", f.sample_spacing)?;
        positive("fit.max_edge", f.max_edge)?;
        positive("fit.csrbf.support", f.csrbf.support)?;
        positive("fit.csrbf.depth_spacing", f.csrbf.depth_spacing)?;
        positive("fit.csrbf.max_ball", f.csrbf.max_ball)?;
        positive("fit.csrbf.tolerance", f.csrbf.tolerance)?;
        check("fit.csrbf.max_iterations", f.csrbf.max_iterations, f.csrbf.max_iterations >= 1, "at least 1")?;
        let s = &self.shrink;
        positive("shrink.step", s.step)?;
        check("shrink.max_steps", s.max_steps, s.max_steps >= 1, "at least 1")?;
        // 2^30 halvings already take the step below any coordinate's ulp.
        check("shrink.refinements", s.refinements, s.refinements <= 30, "at most 30")?;
        check("shrink.max_turn", s.max_turn, (0.0..=180.0).contains(&s.max_turn), "an angle from 0 to 180 degrees")?;
        check("shrink.min_value", s.min_value, s.min_value.is_finite(), "a finite number")?;
        if let Some(r) = self.cluster_range {
            positive("cluster_range", r)?;
        }
        non_negative("snake.alpha", self.snake.alpha)?;
        non_negative("snake.beta", self.snake.beta)?;
        non_negative("snake.gamma", self.snake.gamma)?;
        let p = &self.prune;
        non_negative("prune.cycle_factor", p.cycle_factor)?;
        non_negative("prune.spur_factor", p.spur_factor)?;
        non_negative("prune.limb_aspect", p.limb_aspect)?;
        non_negative("prune.cover_factor", p.cover_factor)?;
        non_negative("prune.min_length", p.min_length)?;
        let c = &self.centre;
        positive("centre.band", c.band)?;
        check("centre.step", c.step, c.step > 0.0 && c.step <= 1.0, "a fraction in (0, 1]")?;
        non_negative("centre.max_move", c.max_move)?;
        non_negative("centre.leaf_hold", c.leaf_hold)?;
        positive("centre.sample_spacing", c.sample_spacing)?;
        if let Some(m) = self.max_memory_bytes {
            check("max_memory_bytes", m, m >= 1, "at least 1 byte")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The defaults pass, and `change` makes `param` fail.
    fn refused(param: &str, change: impl FnOnce(&mut Params)) {
        let mut p = Params::default();
        assert_eq!(p.validate(), Ok(()));
        change(&mut p);
        let e = p.validate().expect_err(param);
        assert_eq!(e.param, param, "{e}");
        assert!(e.to_string().starts_with(param), "{e}");
    }

    #[test]
    fn lambdas_must_be_positive_and_finite() {
        refused("fit.lambda.surf", |p| p.fit.lambda.surf = 0.0);
        refused("fit.lambda.ex", |p| p.fit.lambda.ex = f64::NAN);
        refused("fit.lambda.ex", |p| p.fit.lambda.ex = f64::INFINITY);
    }

    #[test]
    fn lengths_must_be_positive() {
        refused("fit.constraints.offset", |p| p.fit.constraints.offset = -0.01);
        refused("fit.constraints.inner_value", |p| p.fit.constraints.inner_value = 0.0);
        refused("fit.rbf_radius", |p| p.fit.rbf_radius = Some(0.0));
        refused("fit.sample_spacing", |p| p.fit.sample_spacing = f64::NAN);
        refused("fit.max_edge", |p| p.fit.max_edge = 0.0);
        refused("fit.csrbf.support", |p| p.fit.csrbf.support = -1.0);
        refused("fit.csrbf.depth_spacing", |p| p.fit.csrbf.depth_spacing = 0.0);
        refused("fit.csrbf.max_ball", |p| p.fit.csrbf.max_ball = 0.0);
        refused("fit.csrbf.tolerance", |p| p.fit.csrbf.tolerance = 0.0);
        refused("shrink.step", |p| p.shrink.step = -0.02);
        refused("cluster_range", |p| p.cluster_range = Some(f64::INFINITY));
        refused("centre.band", |p| p.centre.band = 0.0);
    }

    #[test]
    fn counts_and_angles_stay_in_range() {
        refused("fit.csrbf.max_iterations", |p| p.fit.csrbf.max_iterations = 0);
        refused("shrink.max_steps", |p| p.shrink.max_steps = 0);
        refused("shrink.refinements", |p| p.shrink.refinements = 31);
        refused("shrink.max_turn", |p| p.shrink.max_turn = 181.0);
        refused("shrink.max_turn", |p| p.shrink.max_turn = f64::NAN);
        refused("shrink.min_value", |p| p.shrink.min_value = f64::NEG_INFINITY);
        refused("centre.step", |p| p.centre.step = 1.5);
        refused("max_memory_bytes", |p| p.max_memory_bytes = Some(0));
    }

    #[test]
    fn weights_and_factors_must_be_finite_and_not_negative() {
        refused("snake.alpha", |p| p.snake.alpha = -5.0);
        refused("snake.beta", |p| p.snake.beta = f64::INFINITY);
        refused("snake.gamma", |p| p.snake.gamma = f64::NAN);
        refused("prune.cycle_factor", |p| p.prune.cycle_factor = -1.0);
        refused("prune.spur_factor", |p| p.prune.spur_factor = -3.0);
        refused("prune.limb_aspect", |p| p.prune.limb_aspect = -1.0);
        refused("prune.cover_factor", |p| p.prune.cover_factor = f64::NAN);
        refused("prune.min_length", |p| p.prune.min_length = -0.1);
        refused("centre.max_move", |p| p.centre.max_move = -0.5);
        refused("centre.leaf_hold", |p| p.centre.leaf_hold = f64::INFINITY);
    }

    #[test]
    fn zero_weights_and_open_values_are_allowed() {
        let mut p = Params::default();
        p.snake.alpha = 0.0;
        p.prune.spur_factor = 0.0;
        p.fit.rbf_radius = None;
        p.cluster_range = None;
        assert_eq!(p.validate(), Ok(()));
    }
}
