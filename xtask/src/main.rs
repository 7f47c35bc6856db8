//! `cargo xtask`: project automation (generating the test shapes; dataset
//! runs and benchmark reports are to come).
//!
//! Arguments are parsed by hand with `std::env::args` to keep this crate's
//! dependencies few; each subcommand lives in its own module with a
//! `run(args)` entry point.

mod shapes;

use std::path::PathBuf;

const USAGE: &str = "usage: cargo xtask <command> [options]

commands:
  shapes    write the test meshes and their ground-truth skeletons
            (run `cargo xtask shapes --help` for options)";

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some((command, rest)) = args.split_first() else {
        eprintln!("{USAGE}");
        std::process::exit(2);
    };
    match command.as_str() {
        "shapes" => shapes::run(rest),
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
