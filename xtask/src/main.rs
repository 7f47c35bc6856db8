//! `cargo xtask`: project automation (generating the test shapes, dataset
//! runs and comparing them, the scale benchmark and the quality table).
//!
//! Arguments are parsed with clap; each subcommand lives in its own module
//! with an arguments struct and a `run(&args)` entry point.

mod bench;
mod compare;
mod dataset;
mod invariance;
mod peers;
mod quality;
mod shapes;
mod subdivide;

use clap::{Parser, Subcommand};
use std::path::PathBuf;

/// Project automation for rbfskel.
#[derive(Parser)]
#[command(name = "cargo xtask", bin_name = "cargo xtask", arg_required_else_help = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Write the test meshes and their ground-truth skeletons
    Shapes(shapes::ShapesArgs),
    /// Skeletonize, evaluate and draw every mesh of a folder
    ///
    /// Skeletonizes every mesh under DIR (.obj .ply .off .stl, recursively,
    /// in sorted order) with the default parameters, evaluates it (against
    /// <name>.truth.json beside it when there is one) and writes into OUTDIR:
    /// <stem>.obj, <stem>.json (skeleton + params, report, eval), <stem>.png,
    /// <stem>.done.json (the record, written last), summary.csv, summary.md
    /// and report.html.
    #[command(after_help = "Exit code: 0 when every mesh of this run succeeded, 1 when some failed, \
                            2 for bad arguments.")]
    Dataset(dataset::DatasetArgs),
    /// Internal: one mesh of `dataset`, in its own process
    #[command(hide = true)]
    DatasetOne(dataset::OneArgs),
    /// Compare two dataset runs, mesh by mesh
    ///
    /// Compares the records of two `cargo xtask dataset` runs (B against A).
    #[command(after_help = "A mesh is also worse when it failed in B and not in A. Times are shown, \
                            never judged: they vary with the machine's load.")]
    Compare(compare::CompareArgs),
    /// The scale benchmark: the armadillo at 26k..1.66M vertices, end to end
    ///
    /// The armadillo Loop-subdivided up to 1.66M vertices, each run end to end
    /// by the release `rbfskel` binary, then the shapes with the dense and pou
    /// solvers (what `cargo xtask quality --shapes-only --no-rough --vertices 2500`
    /// prints).
    /// With --peers, instead, the shapes and the armadillo levels run by
    /// rbfskel and by CGAL's mean-curvature-flow skeleton, alternating:
    /// wall, CPU and peak memory of both, and both skeletons against the
    /// truth (target/bench/peers.md).
    Bench(bench::BenchArgs),
    /// Issue 6's figures, one table with a verdict per row
    ///
    /// Every test shape against its truth (the extra ones, such as the thin
    /// ear, on topology only), the real meshes' topology, the armadillo at
    /// 26k..1.66M vertices against the 26k skeleton.
    Quality(quality::QualityArgs),
    /// The same solid at other tessellations, against its evenly meshed skeleton
    ///
    /// Every test shape evenly meshed at --vertices, then at four times and
    /// half the vertices, with one half 16 times as dense, and stretched
    /// 10:1: each skeleton's Hausdorff distance to the first (bar: 2% of
    /// the diagonal) and its leaves (bar: within one).
    #[command(after_help = "Exit code: 0 when every row meets its bars, 1 otherwise.")]
    Invariance(invariance::InvarianceArgs),
    /// Internal: one measured run of `bench --peers`, from a fresh process
    #[command(hide = true)]
    PeerRun(peers::RunArgs),
    /// Loop-subdivide a mesh
    Subdivide(subdivide::SubdivideArgs),
}

fn main() -> anyhow::Result<()> {
    match Cli::parse().command {
        Command::Shapes(a) => shapes::run(&a),
        Command::Dataset(a) => exit_1_unless(dataset::run(&a)?),
        Command::DatasetOne(a) => dataset::run_one(&a),
        Command::Compare(a) => exit_1_unless(compare::run(&a)?),
        Command::Bench(a) => bench::run(&a),
        Command::Invariance(a) => exit_1_unless(invariance::run(&a)?),
        Command::Quality(a) => quality::run(&a),
        Command::PeerRun(a) => peers::run_one(&a),
        Command::Subdivide(a) => subdivide::run(&a),
    }
}

/// Exits with code 1 unless the command succeeded.
fn exit_1_unless(ok: bool) -> anyhow::Result<()> {
    if !ok {
        std::process::exit(1);
    }
    Ok(())
}

/// The workspace root, so default output paths do not depend on the
/// directory `cargo xtask` was started from.
fn workspace_root() -> PathBuf {
    let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    manifest.parent().map(PathBuf::from).unwrap_or(manifest)
}
