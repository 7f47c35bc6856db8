//! The `rbfskel` command line: `skeleton`, `eval`, `render` and `slice`.

use anyhow::Context;
use clap::{Args, Parser, Subcommand};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rbfskel_pipeline::{self as pipeline, Params, Progress, Solver};
use rbfskel_pipeline::{Advice, PipelineError};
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
    /// Draw a mesh and its skeleton into a PNG.
    ///
    /// The mesh semi-transparent, skeleton edges green, local maxima red.
    Render(RenderArgs),
    /// Draw a cross-section of the RBF field into a PNG.
    ///
    /// The value in viridis (grey where undefined), the mesh outline black,
    /// the surface f = 0 dashed white. Coordinates are the cube's (the mesh
    /// turned into its principal axes, x the longest, centred and scaled so
    /// its longest side runs from -1 to 1).
    Slice(SliceArgs),
}

/// A view for `render`; `auto` shows the most skeleton length.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum ViewArg {
    Auto,
    Front,
    Side,
    Top,
    Iso,
}

/// The axis a slice is perpendicular to.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum AxisArg {
    X,
    Y,
    Z,
}

#[derive(Args)]
struct RenderArgs {
    /// The mesh (.obj .ply .off .stl).
    mesh: PathBuf,
    /// Its skeleton (.obj .json .ply .swc; only .json marks the maxima).
    skeleton: PathBuf,
    /// Output picture (.png).
    #[arg(short, long)]
    output: PathBuf,
    /// Direction to look from: front (+z), side (+x), top (+y), iso
    /// (1,1,1), or auto: the one with the longest projected skeleton.
    #[arg(long, value_enum, default_value_t = ViewArg::Auto)]
    view: ViewArg,
    /// Width and height in pixels.
    #[arg(long, default_value_t = 800)]
    size: u32,
}

#[derive(Args)]
struct SliceArgs {
    /// The mesh (.obj .ply .off .stl).
    mesh: PathBuf,
    /// Output picture (.png).
    #[arg(short, long)]
    output: PathBuf,
    /// The axis the plane is perpendicular to.
    #[arg(long, value_enum, default_value_t = AxisArg::Z)]
    axis: AxisArg,
    /// The plane's coordinate on that axis, cube units (-1 to 1).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    at: f64,
    /// Width and height in pixels (one field sample per pixel).
    #[arg(long, default_value_t = 800)]
    size: u32,
    /// Field construction.
    #[arg(long, default_value_t = defaults().fit.solver, value_parser = solver_parser())]
    solver: Solver,
    /// RBF radius c in cube units; default as for `skeleton`.
    #[arg(long, allow_negative_numbers = true)]
    rbf_radius: Option<f64>,
}

#[derive(Args)]
struct SkeletonArgs {
    /// Input mesh.
    input: PathBuf,
    /// Treat every warning (a repaired mesh, a fallback, a body with no
    /// skeleton) as a failure: exit 1 and write nothing.
    #[arg(long)]
    strict: bool,
    /// Output skeleton.
    #[arg(short, long)]
    output: PathBuf,
    /// Field construction.
    #[arg(long, default_value_t = defaults().fit.solver, value_parser = solver_parser())]
    solver: Solver,
    /// RBF radius c in cube units (the mesh scaled into 2×2×2); default:
    /// three mean edge lengths, clamped to 0.1–0.2.
    #[arg(long, allow_negative_numbers = true)]
    rbf_radius: Option<f64>,
    /// λ on the diagonal for surface constraints (must be > 0).
    #[arg(long, default_value_t = defaults().fit.lambda.surf, allow_negative_numbers = true)]
    lambda_surf: f64,
    /// λ on the diagonal for normal constraints (must be > 0).
    #[arg(long, default_value_t = defaults().fit.lambda.ex, allow_negative_numbers = true)]
    lambda_ex: f64,
    /// Inward offset k of the normal constraints, cube units.
    #[arg(long, default_value_t = defaults().fit.constraints.offset, allow_negative_numbers = true)]
    offset: f64,
    /// Ascent step, cube units; halved up to --refinements times when f stops
    /// rising (the final resolution is step / 2^refinements).
    #[arg(long, default_value_t = defaults().shrink.step, allow_negative_numbers = true)]
    step: f64,
    /// Step halvings after the first non-increasing step.
    #[arg(long, default_value_t = defaults().shrink.refinements)]
    refinements: u32,
    /// Ascent iteration cap.
    #[arg(long, default_value_t = defaults().shrink.max_steps)]
    max_steps: usize,
    /// An ascent stops when its direction turns more than this many degrees
    /// from the way it came (it has reached the ridge and would only drift
    /// along it); 180 never stops on a turn.
    #[arg(long, default_value_t = defaults().shrink.max_turn, allow_negative_numbers = true)]
    max_turn: f64,
    /// Cluster range, cube units; default from the mesh spacing.
    #[arg(long, allow_negative_numbers = true)]
    cluster_range: Option<f64>,
    /// Snake stretch weight α.
    #[arg(long, default_value_t = defaults().snake.alpha, allow_negative_numbers = true)]
    snake_alpha: f64,
    /// Snake bending weight β.
    #[arg(long, default_value_t = defaults().snake.beta, allow_negative_numbers = true)]
    snake_beta: f64,
    /// Snake field weight γ.
    #[arg(long, default_value_t = defaults().snake.gamma, allow_negative_numbers = true)]
    snake_gamma: f64,
    /// Most memory the run may use: bytes or a size like 16GiB, 512MiB,
    /// 2G (K, M, G, T and KiB… are powers of 1024; KB, MB, GB, TB of 1000).
    /// Checked against an estimate before fitting; default: 75% of the
    /// machine's memory.
    #[arg(long, value_name = "SIZE", value_parser = parse_size)]
    max_memory: Option<u64>,
    /// Keep the cluster graph as linked: no spur, cycle or fork clean-up
    /// (see `rbfskel_skeleton::prune`).
    #[arg(long)]
    no_prune: bool,
    /// Leave limbs attached where their climbs met the body, instead of
    /// where their axis, continued, meets it.
    #[arg(long)]
    no_straighten: bool,
    /// Leave leaves where the clusters ended, instead of carrying them on
    /// to their limb's end.
    #[arg(long)]
    no_extend: bool,
    /// Leave the skeleton where the field's ridge put it: do not centre it
    /// on the inscribed balls (see `rbfskel_skeleton::centre`).
    #[arg(long)]
    no_centre: bool,
    /// Centre only the finished skeleton, not the clusters before they are
    /// linked and pruned: the field's own cluster places, which on a coarse
    /// mesh whose parts touch can keep more branches.
    #[arg(long)]
    no_centre_clusters: bool,
    /// Leave a plate's or a flat bar's clusters where the field put them,
    /// along its rims, instead of moving them to the middle of its width.
    #[arg(long)]
    no_centre_flat: bool,
    /// Spurs shorter than this many junction radii are removed.
    #[arg(long, default_value_t = defaults().prune.spur_factor, allow_negative_numbers = true)]
    spur_factor: f64,
    /// Smallest constraint spacing of the scalable field, cube units.
    #[arg(long, default_value_t = defaults().fit.sample_spacing, allow_negative_numbers = true)]
    pou_spacing: f64,
    /// Coarsest sampling, cube units: a mesh whose median edge is longer (a
    /// low-poly model) has its longer edges split at their midpoints first
    /// (the same surface), so it is sampled finely enough for the field.
    #[arg(long, default_value_t = defaults().fit.max_edge, allow_negative_numbers = true)]
    max_edge: f64,
    /// Most points sampled on the faces of sheets thinner than twice the offset (wings, fins) at their thickness, for the scalable field; 0 samples none (the default: a noisy scan's folds cost it tens of seconds); 200000 suits meshes with such sheets
    #[arg(long, value_name = "N", default_value_t = defaults().fit.thin_sample_max_points)]
    sheet_points: usize,
    /// Do not split the triangles of parts thinner than the field's kernel to their thickness before the fit (a low-poly chair's legs, a ladder's rungs)
    #[arg(long)]
    no_thin_split: bool,
    /// Support of the Wendland kernel of `--solver csrbf`, cube units.
    #[arg(long, default_value_t = defaults().fit.csrbf.support, allow_negative_numbers = true)]
    csrbf_support: f64,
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

/// The solvers by the names the library gives them (`sparse` is `pou`'s
/// older name): one enum, so a new solver needs no second list here.
fn solver_parser() -> impl clap::builder::TypedValueParser<Value = Solver> {
    use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
    let values = Solver::ALL.map(|s| {
        let v = PossibleValue::new(s.name());
        if s == Solver::Pou {
            v.alias("sparse")
        } else {
            v
        }
    });
    PossibleValuesParser::new(values).map(|s| s.parse::<Solver>().expect("a listed solver name"))
}

/// The library's defaults, which every flag's default is read from, so
/// the help cannot disagree with what a run without the flag does.
fn defaults() -> &'static Params {
    static DEFAULTS: std::sync::OnceLock<Params> = std::sync::OnceLock::new();
    DEFAULTS.get_or_init(Params::default)
}

/// Each parameter's flag, for messages: the library names parameters by
/// their path in `Params`.
const FLAGS: &[(&str, &str)] = &[
    ("fit.lambda.surf", "--lambda-surf"),
    ("fit.lambda.ex", "--lambda-ex"),
    ("fit.constraints.offset", "--offset"),
    ("fit.rbf_radius", "--rbf-radius"),
    ("fit.sample_spacing", "--pou-spacing"),
    ("fit.max_edge", "--max-edge"),
    ("fit.thin_sample_max_points", "--sheet-points"),
    ("fit.csrbf.support", "--csrbf-support"),
    ("shrink.step", "--step"),
    ("shrink.max_steps", "--max-steps"),
    ("shrink.refinements", "--refinements"),
    ("shrink.max_turn", "--max-turn"),
    ("cluster_range", "--cluster-range"),
    ("snake.alpha", "--snake-alpha"),
    ("snake.beta", "--snake-beta"),
    ("snake.gamma", "--snake-gamma"),
    ("prune.spur_factor", "--spur-factor"),
    ("max_memory_bytes", "--max-memory"),
];

/// A parameter error in the CLI's terms: the flag instead of the path.
fn param_message(e: &pipeline::ParamError) -> String {
    let name = FLAGS.iter().find(|(p, _)| *p == e.param).map_or(e.param, |(_, f)| f);
    format!("{name} must be {}, got {}", e.rule, e.value)
}

/// A failed run: the input's name, the library's message, and the advice
/// in flags. Bad parameters are bad input (exit 2); the rest runtime
/// failures (exit 1).
fn pipeline_failure(input: &std::path::Path, e: PipelineError) -> Failure {
    if let PipelineError::Param(p) = &e {
        return Failure::BadInput(anyhow::anyhow!("{}: {}", input.display(), param_message(p)));
    }
    // Nothing to change but the input: it is a sheet, not a solid.
    if let PipelineError::NoVolume { .. } = &e {
        return Failure::BadInput(anyhow::anyhow!("{}: {e}", input.display()));
    }
    let advice = match e.advice() {
        Advice::UseSolver(s) => format!("; use --solver {s} (or raise --max-memory)"),
        Advice::MoreMemory => "; raise --max-memory or decimate the mesh".into(),
        Advice::LargerLambda => "; increase --lambda-surf/--lambda-ex".into(),
        Advice::WiderField => "; try a larger --rbf-radius or --lambda-surf/--lambda-ex".into(),
        Advice::SmallerSupport => "; use a smaller --csrbf-support or --solver pou".into(),
        Advice::FixParam | Advice::None => String::new(),
    };
    Failure::Runtime(anyhow::anyhow!("{}: {e}{advice}", input.display()))
}

impl SkeletonArgs {
    /// The library's parameters these flags ask for.
    fn params(&self) -> Params {
        let mut p = Params::default();
        p.fit.solver = self.solver;
        p.fit.rbf_radius = self.rbf_radius;
        p.fit.lambda.surf = self.lambda_surf;
        p.fit.lambda.ex = self.lambda_ex;
        p.fit.constraints.offset = self.offset;
        p.fit.sample_spacing = self.pou_spacing;
        p.fit.csrbf.support = self.csrbf_support;
        p.fit.max_edge = self.max_edge;
        p.fit.thin_sample_max_points = self.sheet_points;
        if self.no_thin_split {
            p.fit.thin_split_max_triangles = 0;
        }
        p.shrink.step = self.step;
        p.shrink.max_steps = self.max_steps;
        p.shrink.refinements = self.refinements;
        p.shrink.max_turn = self.max_turn;
        p.cluster_range = self.cluster_range;
        p.snake.alpha = self.snake_alpha;
        p.snake.beta = self.snake_beta;
        p.snake.gamma = self.snake_gamma;
        p.max_memory_bytes = self.max_memory;
        p.prune.enabled = !self.no_prune;
        p.prune.spur_factor = self.spur_factor;
        p.straighten.enabled = !self.no_straighten;
        p.extend.enabled = !self.no_extend;
        p.trace.enabled = !self.no_extend;
        p.centre.enabled = !self.no_centre;
        p.centre.clusters = !self.no_centre_clusters;
        p.centre.flat = !self.no_centre_flat;
        p
    }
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
        // One item is a stage that cannot count its progress (the dense
        // factorisation): a spinner with the time it has taken. Both fit
        // in 80 columns.
        let (bar, template) = if total <= 1 {
            let bar = ProgressBar::with_draw_target(None, target);
            bar.enable_steady_tick(std::time::Duration::from_millis(200));
            (bar, "{spinner} {msg} {elapsed}")
        } else {
            (
                ProgressBar::with_draw_target(Some(total), target),
                "{msg:20} [{bar:25}] {human_pos}/{human_len} {elapsed} eta {eta}",
            )
        };
        bar.set_style(ProgressStyle::with_template(template).expect("static template").progress_chars("=> "));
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

/// `--threads` is capped at this many per core.
const MAX_THREADS_PER_CORE: usize = 4;

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() { ExitCode::from(2) } else { ExitCode::SUCCESS };
        }
    };
    if let Some(asked) = cli.threads {
        // More threads than cores only contend: the work is compute-bound,
        // and a thousand threads ran a hundred times slower than two.
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        let n = asked.clamp(1, MAX_THREADS_PER_CORE * cores);
        if n != asked {
            eprintln!(
                "rbfskel: warning: --threads {asked}: using {n} ({MAX_THREADS_PER_CORE} per core at most, at least 1)"
            );
        }
        if let Err(e) = rayon::ThreadPoolBuilder::new().num_threads(n).build_global() {
            eprintln!("rbfskel: cannot set up {n} threads: {e}");
            return ExitCode::from(1);
        }
    }
    let result = match &cli.command {
        Command::Skeleton(a) => skeleton(a, cli.quiet),
        Command::Eval(a) => eval(a),
        Command::Render(a) => render(a),
        Command::Slice(a) => slice(a, cli.quiet),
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

/// Parses a `--max-memory` size: a positive number with an optional unit.
fn parse_size(s: &str) -> Result<u64, String> {
    let t = s.trim();
    let split = t.find(|c: char| !(c.is_ascii_digit() || c == '.')).unwrap_or(t.len());
    let (num, unit) = t.split_at(split);
    let value: f64 = num.parse().map_err(|_| format!("{s:?} is not a size such as 16GiB, 512MB or 1000000"))?;
    let mult: f64 = match unit.trim().to_ascii_lowercase().as_str() {
        "" | "b" => 1.0,
        "k" | "kib" => 1024.0,
        "m" | "mib" => 1024f64.powi(2),
        "g" | "gib" => 1024f64.powi(3),
        "t" | "tib" => 1024f64.powi(4),
        "kb" => 1e3,
        "mb" => 1e6,
        "gb" => 1e9,
        "tb" => 1e12,
        u => return Err(format!("unknown size unit {u:?}; use B, KiB, MiB, GiB, TiB, KB, MB, GB or TB")),
    };
    let bytes = value * mult;
    if bytes.is_nan() || bytes < 1.0 {
        return Err(format!("{s:?} must be at least 1 byte"));
    }
    if bytes >= u64::MAX as f64 {
        return Err(format!("{s:?} is more than any machine has (the most is 16 EiB)"));
    }
    Ok(bytes as u64)
}

/// Reads a mesh, printing the reader's warnings (whatever `--quiet`
/// says: they are about the result) and returning them.
fn read_mesh_warned(path: &std::path::Path) -> Result<(rbfskel_mesh::ReadMesh, Vec<String>), Failure> {
    let read = rbfskel_mesh::read_mapped(path).map_err(|e| Failure::BadInput(e.into()))?;
    let warnings: Vec<String> = read.warnings.iter().map(|w| w.0.clone()).collect();
    for w in &warnings {
        eprintln!("rbfskel: warning: {}: {w}", path.display());
    }
    Ok((read, warnings))
}

fn read_mesh(path: &std::path::Path) -> Result<rbfskel_mesh::TriMesh, Failure> {
    read_mesh_warned(path).map(|(read, _)| read.mesh)
}

fn skeleton(a: &SkeletonArgs, quiet: bool) -> Result<(), Failure> {
    let bad = |m: String| Failure::BadInput(anyhow::anyhow!(m));
    if rbfskel_skeleton::io::Format::from_path(&a.output).is_none() {
        return Err(bad(format!("{}: unknown output extension; use .obj, .json, .ply or .swc", a.output.display())));
    }
    let params = a.params();
    params.validate().map_err(|e| bad(param_message(&e)))?;
    rbfskel_mesh::check_output(&a.output, &[&a.input]).map_err(bad)?;
    let t_read = std::time::Instant::now();
    let (read, mut warnings) = read_mesh_warned(&a.input)?;
    let read_seconds = t_read.elapsed().as_secs_f64();
    let mesh = read.mesh;
    let bars = Bars { bar: Mutex::new(None), quiet };
    let mut out = pipeline::run(&mesh, &params, &bars).map_err(|e| pipeline_failure(&a.input, e))?;
    // The vertex → node map for the file's own vertices: a welded
    // duplicate shares its twin's node.
    if let Some(of_input) = &read.input_vertex {
        let per_mesh_vertex = std::mem::take(&mut out.skeleton.correspondence);
        out.skeleton.correspondence = of_input.iter().map(|&v| per_mesh_vertex[v as usize]).collect();
    }
    for w in &out.report.warnings {
        eprintln!("rbfskel: warning: {}: {w}", a.input.display());
    }
    warnings.extend(out.report.warnings.iter().cloned());
    let cut = rbfskel_skeleton::io::swc::loops_cut(&out.skeleton);
    if rbfskel_skeleton::io::Format::from_path(&a.output) == Some(rbfskel_skeleton::io::Format::Swc) && cut > 0 {
        let w = format!("SWC holds a tree: {cut} loop edge(s) cut, listed in the file's `# cut:` line");
        eprintln!("rbfskel: warning: {}: {w}", a.output.display());
        warnings.push(w);
    }
    if a.strict && !warnings.is_empty() {
        return Err(Failure::Runtime(anyhow::anyhow!(
            "{}: {} warning(s) and --strict: nothing written to {}",
            a.input.display(),
            warnings.len(),
            a.output.display()
        )));
    }
    let meta = serde_json::json!({
        "input": a.input.display().to_string(),
        "params": params,
        "report": out.report,
        "warnings": warnings,
        "stats": out.skeleton.stats(),
        "peak_rss_bytes": pipeline::system::peak_rss_bytes(),
    });
    let t_write = std::time::Instant::now();
    rbfskel_skeleton::io::write(&out.skeleton, &meta, &a.output)
        .with_context(|| format!("writing {}", a.output.display()))
        .map_err(Failure::Runtime)?;
    let write_seconds = t_write.elapsed().as_secs_f64();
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
        // Within 80 columns: the paper's Table 1 with reading and writing,
        // which the pipeline's timings leave out (a 144 MB OBJ takes
        // seconds to read).
        eprintln!(
            "{:>8} {:>6} {:>7} {:>9} {:>7} {:>7} {:>7} {:>7} {:>6}",
            "constr.", "radius", "read", "construct", "shrink", "skel.", "write", "total", "solver"
        );
        eprintln!(
            "{:>8} {:>6.3} {:>6.2}s {:>8.2}s {:>6.2}s {:>6.2}s {:>6.2}s {:>6.2}s {:>6}",
            r.fit.n_constraints,
            r.fit.rbf_radius,
            read_seconds,
            t.prepare + t.fit,
            t.shrinking,
            t.skeleton,
            write_seconds,
            read_seconds + t.total + write_seconds,
            r.fit.solver
        );
    }
    Ok(())
}

fn eval(a: &EvalArgs) -> Result<(), Failure> {
    let mesh = read_mesh(&a.mesh)?;
    let skel = rbfskel_skeleton::io::read(&a.skeleton).map_err(|e| Failure::BadInput(e.into()))?;
    let truth = match &a.truth {
        Some(p) => Some(rbfskel_eval::Truth::load(p).map_err(|e| Failure::BadInput(e.into()))?),
        None => None,
    };
    if a.samples == 0 {
        return Err(Failure::BadInput(anyhow::anyhow!("--samples must be at least 1")));
    }
    let params = rbfskel_eval::EvalParams { n_samples: a.samples, seed: a.seed };
    let report = rbfskel_eval::evaluate(&mesh, &skel, params, truth.as_ref());
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report).map_err(|e| Failure::Runtime(e.into()))?);
    } else {
        print!("{}", report.to_text());
    }
    Ok(())
}

/// Checks what `render` and `slice` share: a .png output and a sane size.
fn check_picture_args(output: &std::path::Path, size: u32) -> Result<(), Failure> {
    let png = output.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if !png {
        return Err(Failure::BadInput(anyhow::anyhow!("{}: the picture must be a .png", output.display())));
    }
    if !(16..=rbfskel_render::MAX_SIZE).contains(&size) {
        return Err(Failure::BadInput(anyhow::anyhow!(
            "--size must be between 16 and {} pixels, got {size}",
            rbfskel_render::MAX_SIZE
        )));
    }
    Ok(())
}

fn render(a: &RenderArgs) -> Result<(), Failure> {
    use rbfskel_render::View;
    check_picture_args(&a.output, a.size)?;
    rbfskel_mesh::check_output(&a.output, &[&a.mesh, &a.skeleton])
        .map_err(|m| Failure::BadInput(anyhow::anyhow!(m)))?;
    let mesh = read_mesh(&a.mesh)?;
    let skel = rbfskel_skeleton::io::read(&a.skeleton).map_err(|e| Failure::BadInput(e.into()))?;
    // A skeleton from another mesh (or in cube coordinates) would be drawn
    // off the body, or off the picture: say so rather than leave a puzzle.
    let (lo, hi) = mesh.bounds();
    let slack = 0.05 * (hi - lo).length();
    if skel.nodes.iter().any(|p| p.cmplt(lo - slack).any() || p.cmpgt(hi + slack).any()) {
        eprintln!(
            "rbfskel: warning: {}: some skeleton nodes lie outside the bounding box of {}; is it this mesh's skeleton?",
            a.skeleton.display(),
            a.mesh.display()
        );
    }
    let view = match a.view {
        ViewArg::Auto => None,
        ViewArg::Front => Some(View::Front),
        ViewArg::Side => Some(View::Side),
        ViewArg::Top => Some(View::Top),
        ViewArg::Iso => Some(View::Iso),
    };
    let opts = rbfskel_render::RenderOptions { view, width: a.size, height: a.size, ..Default::default() };
    let pic = rbfskel_render::render(&mesh, &skel, &opts);
    rbfskel_render::save_png(&a.output, &pic)
        .with_context(|| format!("writing {}", a.output.display()))
        .map_err(Failure::Runtime)
}

fn slice(a: &SliceArgs, quiet: bool) -> Result<(), Failure> {
    use rbfskel_render::Axis;
    check_picture_args(&a.output, a.size)?;
    rbfskel_mesh::check_output(&a.output, &[&a.mesh]).map_err(|m| Failure::BadInput(anyhow::anyhow!(m)))?;
    if !a.at.is_finite() {
        return Err(Failure::BadInput(anyhow::anyhow!("--at must be a number, got {}", a.at)));
    }
    let mut params = Params::default();
    params.fit.solver = a.solver;
    params.fit.rbf_radius = a.rbf_radius;
    params.validate().map_err(|e| Failure::BadInput(anyhow::anyhow!(param_message(&e))))?;
    let axis = match a.axis {
        AxisArg::X => Axis::X,
        AxisArg::Y => Axis::Y,
        AxisArg::Z => Axis::Z,
    };
    let mesh = read_mesh(&a.mesh)?;
    // Checked before the fit, which can take seconds: a plane beside the
    // mesh shows nothing.
    // The cube is turned into the mesh's principal axes, so the input's
    // box corners say nothing about it; isolated vertices are no part of
    // the surface that is sliced.
    let norm = rbfskel_mesh::Normalization::of(&mesh);
    let (lo, hi) = mesh
        .triangles()
        .iter()
        .flatten()
        .map(|&v| axis.of(norm.to_cube(mesh.positions()[v as usize])))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| (lo.min(x), hi.max(x)));
    if a.at < lo || a.at > hi {
        return Err(Failure::BadInput(anyhow::anyhow!(
            "--at {} misses the mesh: in cube units its {} runs from {lo:.3} to {hi:.3}",
            a.at,
            axis
        )));
    }
    let fitted = pipeline::fit_field(&mesh, &params).map_err(|e| pipeline_failure(&a.mesh, e))?;
    for w in &fitted.warnings {
        eprintln!("rbfskel: warning: {}: {w}", a.mesh.display());
    }
    let field = fitted.fitted.field.as_ref();
    let pic = rbfskel_render::slice(field, &fitted.prepared.cube, axis, a.at, a.size);
    rbfskel_render::save_png(&a.output, &pic)
        .with_context(|| format!("writing {}", a.output.display()))
        .map_err(Failure::Runtime)?;
    if !quiet {
        eprintln!(
            "{}: {} = {} through the {} field ({} constraints, RBF radius {:.4}) -> {}",
            a.mesh.display(),
            axis,
            a.at,
            fitted.fitted.info.solver,
            fitted.fitted.info.n_constraints,
            fitted.fitted.info.rbf_radius,
            a.output.display()
        );
    }
    Ok(())
}
