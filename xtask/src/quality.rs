//! `cargo xtask quality`: the figures of issue 6 with default parameters.
//! Every test shape at several resolutions measured against its truth
//! (shapes are generated in memory, so resolutions other than the shipped
//! 2,500 vertices need no files); the armadillo in `data/` Loop-subdivided
//! up to 1.66M vertices, its skeletons compared with each other; and the
//! closed meshes in `data/`, their skeletons' topology against the mesh's.

use anyhow::Context;
use rbfskel::eval::{evaluate, EvalParams, Truth};
use rbfskel::field::CsrbfParams;
use rbfskel::pipeline::{run as skeletonize, NoProgress, Params, Solver};
use std::time::Instant;

/// Prints the quality tables. Options: `--vertices 2500,40000,400000`
/// (the default), `--solver auto|dense|pou|csrbf`, for csrbf
/// `--csrbf-support S` and `--no-depth` (the paper's constraints alone, to
/// show the shell trap), `--levels N` (armadillo subdivision levels,
/// default 3; 0 skips it), `--shapes-only`.
pub fn run(args: &[String]) -> anyhow::Result<()> {
    let opt = |name: &str| args.iter().position(|a| a == name).and_then(|i| args.get(i + 1)).cloned();
    let sizes: Vec<usize> = opt("--vertices")
        .unwrap_or_else(|| "2500,40000,400000".into())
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
    if args.iter().any(|a| a == "--shapes-only") {
        return Ok(());
    }
    let levels: usize = opt("--levels").map_or(Ok(3), |s| s.parse().context("--levels takes a number"))?;
    let root = crate::workspace_root();
    real_meshes(&root, solver)?;
    if levels > 0 {
        armadillo_invariance(&root, solver, levels)?;
    }
    Ok(())
}

/// Topology of the closed meshes shipped in `data/` (item 3 of issue 6).
fn real_meshes(root: &std::path::Path, solver: Solver) -> anyhow::Result<()> {
    println!();
    println!("| mesh | vertices | solver | comps (mesh) | loops (genus) | leaves | junctions | inside | deviation | time s |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for name in ["armadillo.off", "elephant.off"] {
        let path = root.join("data").join(name);
        let (mesh, _) = rbfskel_mesh::read(&path)?;
        let t = Instant::now();
        let out = skeletonize(&mesh, &Params { solver, ..Default::default() }, &NoProgress)?;
        let secs = t.elapsed().as_secs_f64();
        let rep = evaluate(&mesh, &out.skeleton, EvalParams::default(), None);
        let topo = &rep.topology;
        let s = topo.skeleton;
        let mark = |ok: bool| if ok { "" } else { " ✗" };
        println!(
            "| {} | {} | {} | {} ({}){} | {} ({}){} | {} | {} | {:.1}% | {:.3} | {:.2} |",
            name,
            mesh.n_vertices(),
            out.report.solver,
            s.components,
            topo.mesh_components,
            mark(topo.components_match),
            s.loops,
            topo.mesh_genus,
            mark(topo.loops_match),
            s.leaves,
            s.junctions,
            100.0 * rep.inside.as_ref().map_or(0.0, |i| i.fraction),
            rep.appendix_b.as_ref().map_or(f64::NAN, |a| a.deviation),
            secs,
        );
    }
    Ok(())
}

/// The armadillo Loop-subdivided `levels` times, every skeleton against the
/// coarsest (item 2 of issue 6): symmetric Hausdorff distance over the
/// bounding-box diagonal, and leaf counts.
fn armadillo_invariance(root: &std::path::Path, solver: Solver, levels: usize) -> anyhow::Result<()> {
    let (mut mesh, _) = rbfskel_mesh::read(&root.join("data/armadillo.off"))?;
    let diag = mesh.diagonal();
    println!();
    println!("| armadillo | solver | leaves | junctions | loops | length / diagonal | Hausdorff to 26k / diagonal | time s |");
    println!("|---|---|---|---|---|---|---|---|");
    let mut base: Option<Vec<glam::DVec3>> = None;
    for level in 0..=levels {
        if level > 0 {
            mesh = crate::subdivide::loop_once(&mesh);
        }
        let t = Instant::now();
        let out = skeletonize(&mesh, &Params { solver, ..Default::default() }, &NoProgress)?;
        let secs = t.elapsed().as_secs_f64();
        let s = out.skeleton.stats();
        let pts = out.skeleton.sample(0.002 * diag);
        let h = base.as_ref().map_or(0.0, |b| crate::bench::hausdorff(b, &pts));
        println!(
            "| {} | {} | {} | {} | {} | {:.3} | {:.2}% | {:.2} |",
            mesh.n_vertices(),
            out.report.solver,
            s.leaves,
            s.junctions,
            s.loops,
            out.skeleton.length() / diag,
            100.0 * h / diag,
            secs
        );
        base.get_or_insert(pts);
    }
    Ok(())
}
