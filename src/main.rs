//! The `rbfskel` command line: `skeleton` and `eval`.

use anyhow::Context;
use clap::{Args, Parser, Subcommand};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rbfskel::pipeline::{self, Params, Progress, Solver};
use rbfskel::skeleton::shrink::ShrinkParams;
use rbfskel::skeleton::snake::SnakeParams;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Mutex;

#[derive(Parser)]
#[command(name = "rbfskel", version, about = "Curve skeletons of triangle meshes from an RBF field")]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// Worker threads (default: all cores). The output does not depend on it.
    #[arg(long, global = true)]
    threads: Option<usize>,
    /// No progress bars and no timing table.
    #[arg(long, short, global = true)]
    quiet: bool,
}

#[derive(Subcommand)]
enum Command {
    /// Extract the skeleton of a mesh (.obj .ply .off .stl); the output format
    /// follows OUTPUT's extension (.obj .json .ply .swc).
    Skeleton(SkeletonArgs),
    /// Measure a skeleton against its mesh (the paper's Appendix B) and,
    /// with --truth, against a known skeleton.
    Eval(EvalArgs),
}

#[derive(Args)]
struct SkeletonArgs {
    /// Input mesh.
    input: PathBuf,
    /// Output skeleton.
    #[arg(short, long)]
    output: PathBuf,
    /// Field construction.
    #[arg(long, value_enum, default_value_t = Solver::Auto)]
    solver: Solver,
    /// RBF radius c in cube units (the mesh scaled into 2×2×2); default:
    /// three mean edge lengths, clamped to 0.05–0.2.
    #[arg(long)]
    rbf_radius: Option<f64>,
    /// λ on the diagonal for surface constraints (must be > 0).
    #[arg(long, default_value_t = 0.1)]
    lambda_surf: f64,
    /// λ on the diagonal for normal constraints (must be > 0).
    #[arg(long, default_value_t = 0.1)]
    lambda_ex: f64,
    /// Inward offset k of the normal constraints, cube units.
    #[arg(long, default_value_t = 0.01)]
    offset: f64,
    /// Ascent step, cube units.
    #[arg(long, default_value_t = 0.01)]
    step: f64,
    /// Ascent iteration cap.
    #[arg(long, default_value_t = 2000)]
    max_steps: usize,
    /// Cluster range, cube units; default from the mesh spacing.
    #[arg(long)]
    cluster_range: Option<f64>,
    /// Snake stretch weight α.
    #[arg(long, default_value_t = 1.0)]
    snake_alpha: f64,
    /// Snake bending weight β.
    #[arg(long, default_value_t = 1.0)]
    snake_beta: f64,
    /// Snake field weight γ.
    #[arg(long, default_value_t = 10.0)]
    snake_gamma: f64,
    /// Largest dense matrix, GiB.
    #[arg(long, default_value_t = 8.0)]
    max_dense_gib: f64,
    /// Smallest constraint spacing of the scalable field, cube units.
    #[arg(long, default_value_t = 0.012)]
    pou_spacing: f64,
}

#[derive(Args)]
struct EvalArgs {
    /// The mesh.
    mesh: PathBuf,
    /// The skeleton (.obj .json .ply .swc).
    skeleton: PathBuf,
    /// Ground truth JSON (from `cargo xtask shapes`).
    #[arg(long)]
    truth: Option<PathBuf>,
    /// Surface samples for the Appendix B error.
    #[arg(long, default_value_t = 20_000)]
    samples: usize,
    /// Sampling seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Print the report as JSON.
    #[arg(long)]
    json: bool,
}

/// Exit codes: 0 ok, 1 runtime failure, 2 bad input or usage.
enum Failure {
    BadInput(anyhow::Error),
    Runtime(anyhow::Error),
}

struct Bars {
    bar: Mutex<Option<ProgressBar>>,
    quiet: bool,
}

impl Progress for Bars {
    fn start(&self, stage: &str, total: u64) {
        let target = if self.quiet { ProgressDrawTarget::hidden() } else { ProgressDrawTarget::stderr() };
        let bar = ProgressBar::with_draw_target(Some(total), target);
        bar.set_style(
            ProgressStyle::with_template("{msg:24} [{bar:40}] {pos}/{len} {elapsed_precise} eta {eta}")
                .expect("static template")
                .progress_chars("=> "),
        );
        bar.set_message(stage.to_string());
        *self.bar.lock().expect("not poisoned") = Some(bar);
    }
    fn advance(&self, n: u64) {
        if let Some(b) = &*self.bar.lock().expect("not poisoned") {
            b.inc(n);
        }
    }
    fn finish(&self) {
        if let Some(b) = self.bar.lock().expect("not poisoned").take() {
            b.finish_and_clear();
        }
    }
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() { ExitCode::from(2) } else { ExitCode::SUCCESS };
        }
    };
    if let Some(n) = cli.threads {
        if let Err(e) = rayon::ThreadPoolBuilder::new().num_threads(n.max(1)).build_global() {
            eprintln!("rbfskel: cannot set up {n} threads: {e}");
            return ExitCode::from(1);
        }
    }
    let result = match &cli.command {
        Command::Skeleton(a) => skeleton(a, cli.quiet),
        Command::Eval(a) => eval(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::BadInput(e)) => {
            eprintln!("rbfskel: error: {e:#}");
            ExitCode::from(2)
        }
        Err(Failure::Runtime(e)) => {
            eprintln!("rbfskel: error: {e:#}");
            ExitCode::from(1)
        }
    }
}

fn read_mesh(path: &std::path::Path) -> Result<rbfskel::mesh::TriMesh, Failure> {
    let (mesh, warnings) = rbfskel::mesh::read(path).map_err(|e| Failure::BadInput(e.into()))?;
    for w in warnings {
        eprintln!("rbfskel: warning: {}: {}", path.display(), w.0);
    }
    Ok(mesh)
}

fn skeleton(a: &SkeletonArgs, quiet: bool) -> Result<(), Failure> {
    let bad = |m: String| Failure::BadInput(anyhow::anyhow!(m));
    for (name, v) in [("--lambda-surf", a.lambda_surf), ("--lambda-ex", a.lambda_ex)] {
        if !(v > 0.0 && v.is_finite()) {
            return Err(bad(format!("{name} must be a positive number (λ = 0 makes the system nearly singular), got {v}")));
        }
    }
    for (name, v) in [("--offset", a.offset), ("--step", a.step), ("--max-dense-gib", a.max_dense_gib), ("--pou-spacing", a.pou_spacing)] {
        if !(v > 0.0 && v.is_finite()) {
            return Err(bad(format!("{name} must be a positive number, got {v}")));
        }
    }
    for (name, v) in [("--rbf-radius", a.rbf_radius), ("--cluster-range", a.cluster_range)] {
        if let Some(v) = v {
            if !(v > 0.0 && v.is_finite()) {
                return Err(bad(format!("{name} must be a positive number, got {v}")));
            }
        }
    }
    rbfskel::skeleton::io::check_extension(&a.output).map_err(|e| Failure::BadInput(e.into()))?;
    let mesh = read_mesh(&a.input)?;
    let params = Params {
        solver: a.solver,
        rbf_radius: a.rbf_radius,
        lambda_surf: a.lambda_surf,
        lambda_ex: a.lambda_ex,
        constraints: rbfskel::field::ConstraintParams { offset: a.offset, ..Default::default() },
        shrink: ShrinkParams { step: a.step, max_steps: a.max_steps, ..Default::default() },
        cluster_range: a.cluster_range,
        snake: SnakeParams { alpha: a.snake_alpha, beta: a.snake_beta, gamma: a.snake_gamma, ..Default::default() },
        max_dense_bytes: (a.max_dense_gib * (1u64 << 30) as f64) as u64,
        pou_spacing: a.pou_spacing,
    };
    let bars = Bars { bar: Mutex::new(None), quiet };
    let out = pipeline::run(&mesh, &params, &bars)
        .with_context(|| format!("{}", a.input.display()))
        .map_err(Failure::Runtime)?;
    for w in &out.report.warnings {
        eprintln!("rbfskel: warning: {}: {w}", a.input.display());
    }
    let meta = serde_json::json!({
        "input": a.input.display().to_string(),
        "params": params,
        "report": out.report,
        "stats": out.skeleton.stats(),
    });
    rbfskel::skeleton::io::write(&out.skeleton, &meta, &a.output)
        .with_context(|| format!("writing {}", a.output.display()))
        .map_err(Failure::Runtime)?;
    if !quiet {
        let r = &out.report;
        let t = &r.timings;
        let s = out.skeleton.stats();
        eprintln!(
            "{}: {} vertices, {} components -> {} nodes, {} edges, {} components, {} loops",
            a.input.display(),
            r.n_vertices,
            r.n_components,
            s.nodes,
            s.edges,
            s.components,
            s.loops
        );
        eprintln!(
            "shrinking: {} converged, {} escaped, {} stalled, {} skipped; {} clusters, {} links",
            r.shrink.converged, r.shrink.escaped, r.shrink.stalled, r.shrink.skipped, r.n_clusters, r.n_links
        );
        eprintln!("{:>12} {:>10} {:>14} {:>10} {:>10} {:>10} {:>8}", "constraints", "RBF radius", "construction", "shrinking", "skeleton", "total", "");
        eprintln!(
            "{:>12} {:>10.4} {:>13.3}s {:>9.3}s {:>9.3}s {:>9.3}s {:>8}",
            r.n_constraints, r.rbf_radius, t.construction, t.shrinking, t.skeleton_construction, t.total, r.solver
        );
    }
    Ok(())
}

fn eval(a: &EvalArgs) -> Result<(), Failure> {
    let mesh = read_mesh(&a.mesh)?;
    let skel = rbfskel::skeleton::io::read(&a.skeleton).map_err(|e| Failure::BadInput(e.into()))?;
    let truth = match &a.truth {
        Some(p) => Some(rbfskel::eval::Truth::read(p).map_err(|e| Failure::BadInput(e.into()))?),
        None => None,
    };
    if a.samples == 0 {
        return Err(Failure::BadInput(anyhow::anyhow!("--samples must be at least 1")));
    }
    let params = rbfskel::eval::EvalParams { n_samples: a.samples, seed: a.seed };
    let report = rbfskel::eval::evaluate(&mesh, &skel, &params, truth.as_ref());
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report).map_err(|e| Failure::Runtime(e.into()))?);
    } else {
        print!("{}", report.to_text());
    }
    Ok(())
}
