//! `cargo xtask quality`: every test shape at several resolutions,
//! skeletonized with default parameters and measured against its truth, as
//! one table (issue 6). Shapes are generated in memory, so resolutions other
//! than the shipped 2,500 vertices need no files.

use anyhow::Context;
use rbfskel::eval::{evaluate, EvalParams, Truth};
use rbfskel::field::CsrbfParams;
use rbfskel::pipeline::{run as skeletonize, NoProgress, Params, Solver};
use std::time::Instant;

/// Prints the quality table. Options: `--vertices 2500,40000`,
/// `--solver auto|dense|pou|csrbf`, and for csrbf `--csrbf-support S` and
/// `--no-depth` (the paper's constraints alone, to show the shell trap).
pub fn run(args: &[String]) -> anyhow::Result<()> {
    let opt = |name: &str| args.iter().position(|a| a == name).and_then(|i| args.get(i + 1)).cloned();
    let sizes: Vec<usize> = opt("--vertices")
        .unwrap_or_else(|| "2500".into())
        .split(',')
        .map(|s| s.trim().parse().context("--vertices takes numbers"))
        .collect::<anyhow::Result<_>>()?;
    let solver = match opt("--solver") {
        None => Solver::Auto,
        Some(s) => crate::dataset::parse_solver(&s).with_context(|| format!("unknown solver {s}"))?,
    };
    let mut csrbf = CsrbfParams { depth: !args.iter().any(|a| a == "--no-depth"), ..Default::default() };
    if let Some(s) = opt("--csrbf-support") {
        csrbf.support = s.parse().context("--csrbf-support takes a number")?;
    }
    let iter_cols = solver == Solver::Csrbf;
    if iter_cols {
        println!("csrbf: support {}, depth constraints {}", csrbf.support, if csrbf.depth { "on" } else { "off" });
    }
    println!("| shape | vertices | solver | mean d/r | max d/r | coverage | comps | loops | leaves | junctions | inside | deviation | clusters | time s |{}", if iter_cols { " CG iters | CG residual | nnz/row |" } else { "" });
    println!(
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|{}",
        if iter_cols { "---|---|---|" } else { "" }
    );
    for shape in rbfskel_shapes::all() {
        let st = shape.truth();
        let truth = Truth::from_json(&st.to_json()).map_err(|e| anyhow::anyhow!("{}: {}", shape.name, e.0))?;
        for &n in &sizes {
            let mesh = shape.mesh(n);
            let t = Instant::now();
            let out = skeletonize(&mesh, &Params { solver, csrbf, ..Default::default() }, &NoProgress)?;
            let secs = t.elapsed().as_secs_f64();
            let rep = evaluate(&mesh, &out.skeleton, EvalParams::default(), Some(&truth));
            let tr = rep.truth.as_ref().context("truth report")?;
            let s = tr.skeleton_stats;
            let mark = |ok: bool| if ok { "" } else { " ✗" };
            let extra = match &out.report.csrbf {
                Some(c) if iter_cols => format!(" {} | {:.1e} | {:.0} |", c.iterations, c.rel_residual, c.nnz_per_row),
                _ => String::new(),
            };
            println!(
                "| {} | {} | {} | {:.3} | {:.3} | {:.1}% | {}{} | {}{} | {}/{} | {}/{} | {:.1}% | {:.3} | {} | {:.2} |{}",
                shape.name,
                mesh.n_vertices(),
                out.report.solver,
                tr.mean_dist_r,
                tr.max_dist_r,
                100.0 * tr.coverage,
                s.components,
                mark(tr.components_match == Some(true)),
                s.loops,
                mark(tr.loops_match == Some(true)),
                s.leaves,
                tr.truth_leaves.map_or("?".into(), |v| v.to_string()),
                s.junctions,
                tr.truth_junctions.map_or("?".into(), |v| v.to_string()),
                100.0 * rep.inside.as_ref().map_or(0.0, |i| i.fraction),
                rep.appendix_b.as_ref().map_or(f64::NAN, |a| a.deviation),
                out.report.n_clusters,
                secs,
                extra,
            );
        }
    }
    Ok(())
}
