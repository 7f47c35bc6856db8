//! `cargo xtask`: project automation (generating the test shapes, dataset
//! runs and comparing them; benchmark reports are to come).
//!
//! Arguments are parsed by hand with `std::env::args` to keep this crate's
//! dependencies few; each subcommand lives in its own module with a
//! `run(args)` entry point.

mod bench;
mod compare;
mod dataset;
mod quality;
mod shapes;
mod subdivide;

use std::path::PathBuf;

const USAGE: &str = "usage: cargo xtask <command> [options]

commands:
  shapes    write the test meshes and their ground-truth skeletons
            (run `cargo xtask shapes --help` for options)
  dataset   skeletonize, evaluate and draw every mesh of a folder:
            cargo xtask dataset DIR -o OUTDIR [--resume] [--shard I/N] [--jobs N]
  compare   compare two dataset runs: cargo xtask compare OUT_A OUT_B
  bench     the scale benchmark: the armadillo Loop-subdivided to 1.66M
            vertices, end to end [--levels 3] [--solver auto]
            [--csrbf-support S] [--no-shapes]; then the shapes, dense and pou
  quality   issue 6's figures, one table with a verdict per row: every
            test shape against its truth (the extra ones, such as the thin
            ear, on topology only), the real meshes' topology, the
            armadillo at 26k..1.66M vertices against the 26k skeleton:
            [--vertices 2500,40000,400000] [--solver auto|dense|pou|csrbf]
            [--csrbf-support S] [--no-depth] [--levels N] [--shapes-only]
  subdivide Loop-subdivide a mesh: cargo xtask subdivide IN OUT [--levels N]";

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some((command, rest)) = args.split_first() else {
        eprintln!("{USAGE}");
        std::process::exit(2);
    };
    match command.as_str() {
        "shapes" => shapes::run(rest),
        "bench" => bench::run(rest),
        "quality" => quality::run(rest),
        "subdivide" => subdivide::run(rest),
        "dataset" => {
            if !dataset::run(rest)? {
                std::process::exit(1);
            }
            Ok(())
        }
        // Internal: one mesh of `dataset`, in its own process.
        "dataset-one" => dataset::run_one(rest),
        "compare" => {
            if !compare::run(rest)? {
                std::process::exit(1);
            }
            Ok(())
        }
        "help" | "--help" | "-h" => {
            println!("{USAGE}");
            Ok(())
        }
        other => {
            eprintln!("unknown command `{other}`\n\n{USAGE}");
            std::process::exit(2);
        }
    }
}

/// The workspace root, so default output paths do not depend on the
/// directory `cargo xtask` was started from.
fn workspace_root() -> PathBuf {
    let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    manifest.parent().map(PathBuf::from).unwrap_or(manifest)
}
