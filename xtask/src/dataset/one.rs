//! The hidden `dataset-one` command: one mesh, inside the child process.
//! It writes the mesh's skeleton, metadata and picture, and prints one
//! [`ChildOutput`] JSON line for the parent.

use super::args::OneArgs;
use anyhow::Context;
use rbfskel_pipeline::{self as pipeline, NoProgress, Params, Solver};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::path::Path;

/// What the child prints on its standard output, one JSON line.
#[derive(Debug, Serialize, Deserialize)]
pub enum ChildOutput {
    /// The mesh went through.
    Ok(Box<ChildResult>),
    /// It did not: the error.
    Error(String),
}

/// The child's figures of one successful mesh.
#[derive(Debug, Serialize, Deserialize)]
pub struct ChildResult {
    /// The pipeline's report, serialised as is.
    pub report: Value,
    /// The evaluation report, serialised as is.
    pub eval: Value,
    /// Peak resident memory of the child, KiB (Linux only).
    pub peak_rss_kib: Option<u64>,
    /// Warnings of reading, the pipeline and the truth.
    pub warnings: Vec<String>,
}

/// Runs one mesh and prints its [`ChildOutput`]; exits with code 1 on
/// failure (a panic included).
pub fn run_one(a: &OneArgs) -> anyhow::Result<()> {
    let result = std::panic::catch_unwind(|| one(&a.mesh, &a.out, &a.stem, a.solver, a.size));
    let output = match result {
        Ok(Ok(r)) => ChildOutput::Ok(Box::new(r)),
        Ok(Err(e)) => ChildOutput::Error(format!("{e:#}")),
        Err(p) => {
            let msg = p
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| p.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown".into());
            ChildOutput::Error(format!("panic: {msg}"))
        }
    };
    let failed = matches!(output, ChildOutput::Error(_));
    println!("{}", serde_json::to_string(&output)?);
    if failed {
        std::process::exit(1);
    }
    Ok(())
}

fn one(mesh_path: &Path, out: &Path, stem: &str, solver: Solver, size: u32) -> anyhow::Result<ChildResult> {
    let (mesh, read_warnings) = rbfskel_mesh::read(mesh_path)?;
    let mut warnings: Vec<String> = read_warnings.into_iter().map(|w| w.0).collect();
    let params = Params::with_solver(solver);
    let run = pipeline::run(&mesh, &params, &NoProgress)?;
    warnings.extend(run.report.warnings.iter().cloned());
    let truth_path = mesh_path.with_file_name(format!(
        "{}.truth.json",
        mesh_path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default()
    ));
    let truth = if truth_path.is_file() {
        match rbfskel_eval::Truth::load(&truth_path) {
            Ok(t) => Some(t),
            Err(e) => {
                warnings.push(format!("truth not used: {e}"));
                None
            }
        }
    } else {
        None
    };
    let skel = &run.skeleton;
    let eval = rbfskel_eval::evaluate(&mesh, skel, rbfskel_eval::EvalParams::default(), truth.as_ref());
    let (report, eval) = (serde_json::to_value(&run.report)?, serde_json::to_value(&eval)?);
    let [obj, json, png] = super::discover::outputs(out, stem);
    rbfskel_skeleton::io::write(skel, &Value::Null, &obj)?;
    let meta = serde_json::json!({
        "input": mesh_path.display().to_string(),
        "params": params,
        "report": report,
        "stats": skel.stats(),
        "eval": eval,
    });
    rbfskel_skeleton::io::write(skel, &meta, &json)?;
    let pic = rbfskel_render::render(
        &mesh,
        skel,
        &rbfskel_render::RenderOptions { width: size, height: size, ..Default::default() },
    );
    rbfskel_render::save_png(&png, &pic).with_context(|| format!("writing {}", png.display()))?;
    Ok(ChildResult {
        report,
        eval,
        peak_rss_kib: rbfskel_pipeline::system::peak_rss_bytes().map(|b| b / 1024),
        warnings,
    })
}
