//! `cargo xtask bench`: the scale benchmark of issue 3. The armadillo in
//! `data/` Loop-subdivided 0–3 times (26k, 104k, 416k, 1.66M vertices), each
//! run end to end by the release binary in its own process (read, fit,
//! shrink, cluster, snakes, write), with the wall time, the per-stage times,
//! the peak memory the binary reports, and for the iterative solvers
//! (`--solver fmm`; `--solver csrbf`, support `--csrbf-support S`) their
//! iterations and final relative residual (and csrbf's nonzeros per row).

use crate::dataset::args::solver_name;
use crate::quality::QualityArgs;
use anyhow::Context;
use rbfskel_pipeline::Solver;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// `cargo xtask bench` options.
#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    /// Subdivision levels of the armadillo beyond the 26k mesh
    #[arg(long, value_name = "N", default_value_t = 3)]
    pub levels: usize,
    /// Solver, passed to `rbfskel skeleton --solver`
    #[arg(long, value_name = "S", default_value = "auto")]
    pub solver: String,
    /// Support of `--solver csrbf`, passed through
    #[arg(long, value_name = "S")]
    pub csrbf_support: Option<f64>,
    /// Skip the shapes' tables (with --peers, the shapes)
    #[arg(long)]
    pub no_shapes: bool,
    /// Instead, run CGAL's mean-curvature-flow skeleton beside rbfskel on
    /// the shipped shapes and the armadillo levels (needs libcgal-dev and
    /// libeigen3-dev; without them rbfskel runs alone)
    #[arg(long)]
    pub peers: bool,
    /// With --peers: runs per tool and mesh, alternating; medians reported
    #[arg(long, value_name = "N", default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..))]
    pub repeat: u32,
    /// With --peers: seconds before a run is stopped and reported as timed out
    #[arg(long, value_name = "SECS", default_value_t = 900.0)]
    pub peer_timeout: f64,
    /// Further `rbfskel skeleton` flags for the armadillo runs, after `--`
    /// (`cargo xtask bench -- --no-centre-flat`): a rule's A/B on the
    /// series without a second build
    #[arg(last = true, value_name = "FLAGS")]
    pub rbfskel_args: Vec<String>,
}

/// Runs the benchmark and prints a Markdown table (also written to
/// `target/bench/bench.md`), then, unless `--no-shapes`, the shipped shapes'
/// figures against their truth with the dense reference and with the
/// scalable field, one table each (what `cargo xtask quality --solver S
/// --vertices 2500 --shapes-only` prints).
pub fn run(args: &BenchArgs) -> anyhow::Result<()> {
    if args.peers {
        return crate::peers::run(args);
    }
    let root = crate::workspace_root();
    let levels = args.levels;
    let dir = root.join("target/bench");
    let bin = rbfskel_binary(&root)?;
    let mut rows = Vec::new();
    for (level, input) in armadillo_inputs(&root, levels)?.iter().enumerate() {
        let output = dir.join(format!("armadillo-{level}.json"));
        let t = Instant::now();
        let status = Command::new(&bin)
            .args(["skeleton", input.to_str().context("utf-8 path")?, "-o", output.to_str().context("utf-8 path")?])
            .args(rbfskel_flags(args))
            .status()?;
        let wall = t.elapsed().as_secs_f64();
        anyhow::ensure!(status.success(), "rbfskel failed on {}", input.display());
        let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&output)?)?;
        let meta = &json["meta"];
        let r = &meta["report"];
        let t = &r["timings"];
        let f = |v: &serde_json::Value| v.as_f64().unwrap_or(f64::NAN);
        // Iterative solvers only; "–" for the direct ones.
        let fit = &r["fit"];
        let details = &fit["details"];
        let or_dash = |v: &serde_json::Value, s: String| if v.is_null() { "–".to_string() } else { s };
        let iters = or_dash(&details["iterations"], details["iterations"].to_string());
        let resid = or_dash(&details["rel_residual"], format!("{:.1e}", f(&details["rel_residual"])));
        let nnz = or_dash(&details["nnz_per_row"], format!("{:.0}", f(&details["nnz_per_row"])));
        rows.push(format!(
            "| {} | {} | {} | {} | {} | {} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.0} | {} | {} | {}/{} |",
            r["n_vertices"],
            fit["solver"].as_str().unwrap_or("?"),
            fit["n_constraints"],
            iters,
            resid,
            nnz,
            wall,
            f(&t["prepare"]),
            f(&t["fit"]),
            f(&t["shrinking"]),
            f(&t["skeleton"]),
            f(&meta["peak_rss_bytes"]) / (1u64 << 20) as f64,
            r["n_clusters"],
            meta["stats"]["nodes"],
            meta["stats"]["leaves"],
            meta["stats"]["loops"],
        ));
        eprintln!("{}", rows.last().expect("pushed"));
    }
    let table = format!(
        "| vertices | solver | constraints | solver iters | solver residual | nnz/row | wall s | prepare s | fit s | shrink s | skeleton s | peak MiB | clusters | nodes | leaves/loops |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n{}\n",
        rows.join("\n")
    );
    // Resolution invariance: every skeleton against the coarsest one.
    let diag = {
        let (m, _) = rbfskel_mesh::read(&root.join("data/armadillo.off"))?;
        m.diagonal()
    };
    let skel = |l: usize| rbfskel_skeleton::io::read(&dir.join(format!("armadillo-{l}.json")));
    let base = skel(0)?;
    let mut inv = String::from("\n| vertices vs 26k | Hausdorff / diagonal | leaves |\n|---|---|---|\n");
    for level in 1..=levels {
        let s = skel(level)?;
        let h = hausdorff(&base.sample(0.002 * diag), &s.sample(0.002 * diag));
        inv += &format!(
            "| level {level} | {:.2}% | {} vs {} |\n",
            100.0 * h / diag,
            s.stats().leaves,
            base.stats().leaves
        );
    }
    let table = table + &inv;
    println!("{table}");
    std::fs::write(dir.join("bench.md"), &table)?;
    if !args.no_shapes {
        for solver in [Solver::Dense, Solver::Fmm, Solver::Pou] {
            println!("\nShapes at 2,500 vertices, --solver {}:\n", solver_name(solver));
            crate::quality::run(&QualityArgs {
                vertices: vec![2500],
                solver,
                csrbf_support: None,
                no_depth: false,
                levels: 0,
                shapes_only: true,
                // The clean shapes per solver; the rough set is quality's.
                rough_vertices: Vec::new(),
                no_rough: true,
                creatures: 0,
            })?;
        }
    }
    Ok(())
}

/// `target/bench/armadillo-{0..=levels}.ply`: the armadillo in `data/`
/// Loop-subdivided 0..=levels times, each written only if missing so that
/// every benchmark run reads the same files.
pub fn armadillo_inputs(root: &Path, levels: usize) -> anyhow::Result<Vec<PathBuf>> {
    let dir = root.join("target/bench");
    std::fs::create_dir_all(&dir)?;
    let paths: Vec<PathBuf> = (0..=levels).map(|l| dir.join(format!("armadillo-{l}.ply"))).collect();
    if paths.iter().all(|p| p.exists()) {
        return Ok(paths);
    }
    let (mut mesh, _) = rbfskel_mesh::read(&root.join("data/armadillo.off"))?;
    for (level, path) in paths.iter().enumerate() {
        if level > 0 {
            mesh = crate::subdivide::loop_once(&mesh);
        }
        if !path.exists() {
            crate::subdivide::write_by_extension(&mesh, path)?;
        }
    }
    Ok(paths)
}

/// The `rbfskel skeleton` flags after the input and output: quiet, the
/// solver and, for csrbf, its support.
pub fn rbfskel_flags(args: &BenchArgs) -> Vec<String> {
    let mut flags = vec!["--quiet".to_string(), "--solver".to_string(), args.solver.clone()];
    if let Some(s) = args.csrbf_support {
        flags.extend(["--csrbf-support".to_string(), s.to_string()]);
    }
    flags.extend(args.rbfskel_args.iter().cloned());
    flags
}

/// Symmetric Hausdorff distance between two point sets, through kd-trees.
pub fn hausdorff(a: &[glam::DVec3], b: &[glam::DVec3]) -> f64 {
    use rbfskel_mesh::spatial::PointIndex;
    let one_way = |from: &[glam::DVec3], to: &[glam::DVec3]| {
        let ix = PointIndex::new(to);
        from.iter().filter_map(|&p| ix.nearest(p)).map(|(_, d2)| d2.sqrt()).fold(0.0, f64::max)
    };
    one_way(a, b).max(one_way(b, a))
}

/// The release `rbfskel` binary beside this xtask binary, built if missing.
pub fn rbfskel_binary(root: &Path) -> anyhow::Result<PathBuf> {
    let status = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
        .args(["build", "--release", "--quiet", "-p", "rbfskel"])
        .current_dir(root)
        .status()?;
    anyhow::ensure!(status.success(), "building rbfskel failed");
    Ok(root.join("target/release/rbfskel"))
}
