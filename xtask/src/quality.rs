//! `cargo xtask quality`: the figures of issue 6 with default parameters,
//! as one table with a verdict per row. Every test shape (and, held to the
//! topology bars only, the extra ones such as the thin ear) at several
//! resolutions measured against its truth (shapes are generated in memory,
//! so resolutions other than the shipped 2,500 vertices need no files);
//! the rough set (`rbfskel_shapes::rough`: holes, many bodies, noise,
//! uneven, stretched and sliver tessellations, low-poly solids), each
//! against what a user expects of it, with the members not yet met
//! reported apart; the closed meshes in `data/`, their skeletons' topology
//! against the mesh's; and the armadillo Loop-subdivided up to 1.66M vertices, its
//! skeletons compared with the 26k one.

use crate::dataset::args::solver_arg;
use anyhow::Context;
use rbfskel_eval::{evaluate, EvalParams, Truth};
use rbfskel_field::CsrbfParams;
use rbfskel_pipeline::{run as skeletonize, NoProgress, Params, Solver, SolverInfo};
use std::time::Instant;

/// `cargo xtask quality` options.
#[derive(Debug, clap::Args)]
pub struct QualityArgs {
    /// Shape resolutions, vertices, comma-separated
    #[arg(long, value_name = "N,N,...", value_delimiter = ',', default_value = "2500,40000,400000")]
    pub vertices: Vec<usize>,
    /// Solver: auto, dense, pou (alias sparse), csrbf or fmm
    #[arg(long, value_name = "S", value_parser = solver_arg, default_value = "auto")]
    pub solver: Solver,
    /// Support of the csrbf solver [default: the field's own]
    #[arg(long, value_name = "S")]
    pub csrbf_support: Option<f64>,
    /// For csrbf, the paper's constraints alone, without the depth ones
    /// (to show the shell trap)
    #[arg(long)]
    pub no_depth: bool,
    /// Armadillo subdivision levels (0 keeps the 26k mesh only)
    #[arg(long, value_name = "N", default_value_t = 3)]
    pub levels: usize,
    /// Only the test shapes (clean and, unless --no-rough, rough), not the
    /// real meshes
    #[arg(long)]
    pub shapes_only: bool,
    /// Rough set resolutions, vertices, comma-separated (the low-poly solids
    /// have a row once, at their own few vertices)
    #[arg(long, value_name = "N,N,...", value_delimiter = ',', default_value = "4000,40000")]
    pub rough_vertices: Vec<usize>,
    /// Leave out the rough set's rows (and the creatures')
    #[arg(long)]
    pub no_rough: bool,
    /// Random creatures (`rbfskel_shapes::creature`, seeds from 0) at the
    /// rough set's resolutions, against their truth: shapes drawn from a
    /// family, not picked
    #[arg(long, value_name = "N", default_value_t = 12)]
    pub creatures: usize,
}

/// Prints the quality table.
pub fn run(args: &QualityArgs) -> anyhow::Result<()> {
    let (sizes, solver) = (&args.vertices, args.solver);
    let mut csrbf = CsrbfParams { depth: !args.no_depth, ..Default::default() };
    if let Some(s) = args.csrbf_support {
        csrbf.support = s;
    }
    let iter_cols = solver == Solver::Csrbf;
    if iter_cols {
        println!("csrbf: support {}, depth constraints {}", csrbf.support, if csrbf.depth { "on" } else { "off" });
    }
    println!(
        "| mesh | vertices | solver | mean d/r | max d/r | coverage | inside | comps | loops | leaves | junctions | Hausdorff to 26k | deviation | clusters | time s | bars |{}",
        if iter_cols { " CG iters | CG residual | nnz/row |" } else { "" }
    );
    println!(
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|{}",
        if iter_cols { "---|---|---|" } else { "" }
    );
    let mut failed = 0usize;
    // Rows of the extra shapes that miss a bar: reported apart, since they
    // are not among the shapes the bars are set for.
    let mut extra_failed = 0usize;
    // The extra shapes (a thin ear) are held to the topology bars only: in a
    // sheet the local radius is half the thickness, so distances in radii
    // say little about where in the sheet the skeleton runs.
    let shapes = rbfskel_shapes::all().into_iter().map(|s| (s, false));
    for (shape, sheet) in shapes.chain(rbfskel_shapes::extra().into_iter().map(|s| (s, true))) {
        let st = shape.truth();
        let truth = Truth::from_json(&st.to_json()).map_err(|e| anyhow::anyhow!("{}: {}", shape.name, e.0))?;
        for &n in sizes {
            let mesh = shape.mesh(n);
            let t = Instant::now();
            let out = skeletonize(
                &mesh,
                &{
                    let mut p = Params::with_solver(solver);
                    p.fit.csrbf = csrbf;
                    p
                },
                &NoProgress,
            )?;
            let secs = t.elapsed().as_secs_f64();
            let rep = evaluate(&mesh, &out.skeleton, EvalParams::default(), Some(&truth));
            let tr = rep.truth.as_ref().context("truth report")?;
            let s = tr.skeleton_stats;
            let inside = rep.inside.as_ref().map_or(0.0, |i| i.fraction);
            // Issue 6, item 1 (item 4 for the noisy shape).
            let mut bars = Vec::new();
            let mut bar = |ok: bool, name: &'static str| {
                if !ok {
                    bars.push(name);
                }
            };
            if !sheet {
                bar(tr.mean_dist_r <= 0.08, "mean");
                bar(tr.max_dist_r <= 0.5, "max");
                bar(tr.coverage >= 0.99, "coverage");
            }
            bar(inside >= 1.0, "inside");
            bar(tr.components_match == Some(true), "comps");
            bar(tr.loops_match == Some(true), "loops");
            bar(tr.truth_leaves == Some(s.leaves), "leaves");
            bar(tr.truth_junctions == Some(s.junctions), "junctions");
            if sheet {
                extra_failed += !bars.is_empty() as usize;
            } else {
                failed += !bars.is_empty() as usize;
            }
            let extra = match &out.report.fit.details {
                SolverInfo::Csrbf(c) if iter_cols => {
                    format!(" {} | {:.1e} | {:.0} |", c.iterations, c.rel_residual, c.nnz_per_row)
                }
                _ => String::new(),
            };
            let of = |v: usize, t: Option<usize>| format!("{v}/{}", t.map_or("?".into(), |t| t.to_string()));
            println!(
                "| {} | {} | {} | {:.3} | {:.3} | {:.1}% | {:.1}% | {} | {} | {} | {} | – | {:.3} | {} | {:.2} | {} |{}",
                shape.name,
                mesh.n_vertices(),
                out.report.fit.solver,
                tr.mean_dist_r,
                tr.max_dist_r,
                100.0 * tr.coverage,
                100.0 * inside,
                of(s.components, tr.truth_components),
                of(s.loops, tr.truth_loops),
                of(s.leaves, tr.truth_leaves),
                of(s.junctions, tr.truth_junctions),
                rep.appendix_b.as_ref().map_or(f64::NAN, |a| a.deviation),
                out.report.n_clusters,
                secs,
                if sheet && bars.is_empty() { "✓ (topology)".to_string() } else { verdict(&bars) },
                extra,
            );
        }
    }
    let mut rough = if args.no_rough { RoughFailed::default() } else { rough_rows(&args.rough_vertices, solver)? };
    let creatures = if args.no_rough { 0 } else { args.creatures };
    for &n in &args.rough_vertices {
        for r in rbfskel_shapes::rough::creatures(0, creatures, n) {
            rough.expected += rough_row(&r, solver, false, rbfskel_shapes::creature::COVERAGE_BAR)? as usize;
        }
    }
    if !args.shapes_only {
        let root = crate::workspace_root();
        failed += real_meshes(&root, solver, args.levels)?;
    }
    summary(failed, extra_failed, rough);
    Ok(())
}

/// Rows of the rough set that miss a bar, apart for the members the
/// method meets and those it does not yet.
#[derive(Clone, Copy, Debug, Default)]
struct RoughFailed {
    /// Misses among the members the method is expected to meet: failures.
    expected: usize,
    /// Misses among the members known to be unmet (`rough::unmet`).
    known: usize,
}

/// Rows for the rough set (`rbfskel_shapes::rough`, issue 14): each member
/// at every size in `sizes` (the low-poly solids once), against what a user
/// expects of it (components, loops, leaves, every point inside) and,
/// where the damage leaves the solid as it was, against the clean shape's
/// axis with the bars of `tests/rough_meshes.rs` (mean distance ≤ 0.08 r,
/// coverage ≥ 95%). The unmet members are measured the same way and say
/// so; a run that fails is a row, not the end of the table.
fn rough_rows(sizes: &[usize], solver: Solver) -> anyhow::Result<RoughFailed> {
    use rbfskel_shapes::rough;
    let mut failed = RoughFailed::default();
    let mut sets: Vec<(Vec<rough::Rough>, bool)> = Vec::new();
    for (i, &n) in sizes.iter().enumerate() {
        sets.push((rough::all(n), false));
        sets.push((rough::unmet(n), true));
        if i == 0 {
            sets.push((rough::low_poly(), false));
        }
    }
    for (set, unmet) in sets {
        for r in set {
            let missed = rough_row(&r, solver, unmet, 0.95)?;
            match (missed, unmet) {
                (false, _) => {}
                (true, false) => failed.expected += 1,
                (true, true) => failed.known += 1,
            }
        }
    }
    Ok(failed)
}

/// Prints one rough member's row, `coverage` its coverage bar; returns
/// whether it misses a bar.
fn rough_row(r: &rbfskel_shapes::rough::Rough, solver: Solver, unmet: bool, coverage: f64) -> anyhow::Result<bool> {
    let name = if unmet { format!("{} (unmet)", r.name) } else { r.name.clone() };
    let truth = match (&r.shape, r.same_solid) {
        (Some(shape), true) => {
            Some(Truth::from_json(&shape.truth().to_json()).map_err(|e| anyhow::anyhow!("{}: {}", r.name, e.0))?)
        }
        _ => None,
    };
    let t = Instant::now();
    let out = match skeletonize(&r.mesh, &Params::with_solver(solver), &NoProgress) {
        Ok(out) => out,
        Err(e) => {
            let secs = t.elapsed().as_secs_f64();
            println!(
                "| {name} | {} | {} | – | – | – | – | – | – | – | – | – | – | – | {secs:.2} | ✗ run failed: {e} |",
                r.mesh.n_vertices(),
                solver.name(),
            );
            return Ok(true);
        }
    };
    let secs = t.elapsed().as_secs_f64();
    let rep = evaluate(&r.mesh, &out.skeleton, EvalParams::default(), truth.as_ref());
    let s = out.skeleton.stats();
    let inside = rep.inside.as_ref().map_or(0.0, |i| i.fraction);
    let mut bars = Vec::new();
    let mut bar = |ok: bool, name: &'static str| {
        if !ok {
            bars.push(name);
        }
    };
    bar(s.components == r.components, "comps");
    bar(s.loops == r.loops, "loops");
    bar(s.leaves == r.leaves, "leaves");
    bar(inside >= 1.0, "inside");
    let (mut mean, mut max, mut shown) = ("–".to_string(), "–".to_string(), "–".to_string());
    if let Some(tr) = &rep.truth {
        bar(tr.mean_dist_r <= 0.08, "mean");
        bar(tr.coverage >= coverage, "coverage");
        (mean, max, shown) =
            (format!("{:.3}", tr.mean_dist_r), format!("{:.3}", tr.max_dist_r), format!("{:.1}%", 100.0 * tr.coverage));
    }
    // Shown beside the clean shape's count, not a bar: a user's
    // expectation here is components, loops and leaves.
    let junctions = r.shape.as_ref().map(|shape| shape.truth().junctions);
    let missed = !bars.is_empty();
    let mut verdict = verdict(&bars);
    if unmet {
        verdict.push_str(" (unmet)");
    }
    println!(
        "| {name} | {} | {} | {mean} | {max} | {shown} | {:.1}% | {}/{} | {}/{} | {}/{} | {}/{} | – | {:.3} | {} | {secs:.2} | {verdict} |",
        r.mesh.n_vertices(),
        out.report.fit.solver,
        100.0 * inside,
        s.components,
        r.components,
        s.loops,
        r.loops,
        s.leaves,
        r.leaves,
        s.junctions,
        junctions.map_or("?".into(), |j| j.to_string()),
        rep.appendix_b.as_ref().map_or(f64::NAN, |a| a.deviation),
        out.report.n_clusters,
    );
    Ok(missed)
}

/// "✓", or the bars a row misses.
fn verdict(missed: &[&str]) -> String {
    if missed.is_empty() {
        "✓".into()
    } else {
        format!("✗ {}", missed.join(", "))
    }
}

fn summary(failed: usize, extra_failed: usize, rough: RoughFailed) {
    println!();
    if failed == 0 {
        println!("every row of the test shapes and real meshes meets its bars");
    } else {
        println!("{failed} row(s) of the test shapes and real meshes miss a bar");
    }
    if extra_failed > 0 {
        println!("{extra_failed} row(s) of the extra shapes miss a topology bar");
    }
    if rough.expected > 0 {
        println!("{} row(s) of the rough set miss a bar", rough.expected);
    }
    if rough.known > 0 {
        println!("{} row(s) of the rough members not yet met miss a bar, as they are known to", rough.known);
    }
}

/// Rows for the closed meshes shipped in `data/` (item 3 of issue 6): the
/// elephant, then the armadillo Loop-subdivided `levels` times, every
/// level's skeleton against the 26k one (item 2: symmetric Hausdorff
/// distance over the bounding-box diagonal, and leaf counts within ±2 of
/// each other). Returns the number of rows that miss a bar.
fn real_meshes(root: &std::path::Path, solver: Solver, levels: usize) -> anyhow::Result<usize> {
    let mut failed = 0;
    let mut base: Option<Vec<glam::DVec3>> = None;
    let mut leaves = Vec::new();
    // The previous armadillo level, subdivided for the next one.
    let mut previous: Option<rbfskel_mesh::TriMesh> = None;
    for name in std::iter::once("elephant.off").chain(std::iter::repeat_n("armadillo.off", levels + 1)) {
        let mesh = match previous.take() {
            Some(m) => crate::subdivide::loop_once(&m),
            None => rbfskel_mesh::read(&root.join("data").join(name))?.0,
        };
        let diag = mesh.diagonal();
        let t = Instant::now();
        let out = skeletonize(&mesh, &Params::with_solver(solver), &NoProgress)?;
        let secs = t.elapsed().as_secs_f64();
        let rep = evaluate(&mesh, &out.skeleton, EvalParams::default(), None);
        let topo = &rep.topology;
        let s = topo.skeleton;
        let inside = rep.inside.as_ref().map_or(0.0, |i| i.fraction);
        let mut bars = Vec::new();
        if !topo.components_match {
            bars.push("comps");
        }
        if !topo.loops_match {
            bars.push("loops");
        }
        if inside < 1.0 {
            bars.push("inside");
        }
        let mut hausdorff = "–".to_string();
        if name == "armadillo.off" {
            let pts = out.skeleton.sample(0.002 * diag);
            if let Some(b) = &base {
                let h = crate::bench::hausdorff(b, &pts) / diag;
                hausdorff = format!("{:.2}%", 100.0 * h);
                if h > 0.02 {
                    bars.push("Hausdorff");
                }
            }
            base.get_or_insert(pts);
            leaves.push(s.leaves);
            let (lo, hi) = (leaves.iter().min().copied().unwrap_or(0), leaves.iter().max().copied().unwrap_or(0));
            if hi - lo > 2 {
                bars.push("leaves ±2");
            }
        }
        failed += !bars.is_empty() as usize;
        println!(
            "| {} | {} | {} | – | – | – | {:.1}% | {} ({}) | {} (genus {}) | {} | {} | {} | {:.3} | {} | {:.2} | {} |",
            name,
            mesh.n_vertices(),
            out.report.fit.solver,
            100.0 * inside,
            s.components,
            topo.mesh_bodies,
            s.loops,
            topo.solid_genus,
            s.leaves,
            s.junctions,
            hausdorff,
            rep.appendix_b.as_ref().map_or(f64::NAN, |a| a.deviation),
            out.report.n_clusters,
            secs,
            verdict(&bars),
        );
        if name == "armadillo.off" {
            previous = Some(mesh);
        }
    }
    Ok(failed)
}
