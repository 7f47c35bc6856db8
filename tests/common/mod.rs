//! Helpers shared by the end-to-end tests.
#![allow(dead_code)]

use rbfskel_eval::{evaluate, EvalParams, EvalReport, Truth};
use rbfskel_mesh::TriMesh;
use rbfskel_pipeline::{run, NoProgress, Output, Params, Solver};
use std::path::{Path, PathBuf};

/// The repository's `data/` folder.
pub fn data(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("data").join(rel)
}

/// A shipped shape and its truth.
pub fn shape(name: &str) -> (TriMesh, Truth) {
    let (mesh, _) = rbfskel_mesh::read(&data(&format!("shapes/{name}.off"))).expect("shipped shape reads");
    let truth = Truth::load(&data(&format!("shapes/{name}.truth.json"))).expect("shipped truth reads");
    (mesh, truth)
}

/// Runs the pipeline with the given solver and default everything else.
pub fn skeletonize(mesh: &TriMesh, solver: Solver) -> Output {
    run(mesh, &Params::with_solver(solver), &NoProgress).expect("pipeline runs")
}

/// Evaluates with a smaller sample count than the CLI's default to keep
/// tests quick; the figures asserted are not sensitive to it.
pub fn eval(mesh: &TriMesh, out: &Output, truth: &Truth) -> EvalReport {
    evaluate(mesh, &out.skeleton, EvalParams { n_samples: 5000, seed: 7 }, Some(truth))
}

/// Asserts issue 6's item-1 bars: mean distance and coverage as given, maximum
/// distance 0.5 r, components, loops, leaves and junctions as the truth's,
/// every point inside.
pub fn assert_meets_bars(name: &str, rep: &EvalReport, mean_bar: f64, coverage_bar: f64) {
    let t = rep.truth.as_ref().expect("truth given");
    assert!(t.mean_dist_r <= mean_bar, "{name}: mean distance {:.3} r > {mean_bar}", t.mean_dist_r);
    assert!(t.coverage >= coverage_bar, "{name}: coverage {:.3} < {coverage_bar}", t.coverage);
    assert!(t.max_dist_r <= 0.5, "{name}: maximum distance {:.3} r > 0.5", t.max_dist_r);
    assert_eq!(Some(t.skeleton_stats.leaves), t.truth_leaves, "{name}: leaves");
    assert_eq!(Some(t.skeleton_stats.junctions), t.truth_junctions, "{name}: junctions");
    assert_eq!(t.components_match, Some(true), "{name}: components {:?}", t.skeleton_stats);
    assert_eq!(t.loops_match, Some(true), "{name}: loops {} vs truth {:?}", t.skeleton_stats.loops, t.truth_loops);
    let inside = rep.inside.as_ref().expect("non-empty skeleton");
    assert_eq!(inside.fraction, 1.0, "{name}: {:.3} of the skeleton inside", inside.fraction);
}
