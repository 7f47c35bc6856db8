//! `cargo xtask invariance`: the same solid at other tessellations (issue
//! 14's done-means). Each clean test shape is skeletonised as evenly
//! meshed at the base resolution and then as four other meshes of the same
//! solid: evenly at four times the vertices, coarsely at half, with one
//! half sixteen times as dense as the other, and with triangles stretched
//! 10:1 along x. Each variant's skeleton is held to the base one: the
//! symmetric Hausdorff distance between them at most 2% of the diagonal,
//! and the leaves within one.

use crate::dataset::args::solver_arg;
use glam::DVec3;
use rbfskel_mesh::TriMesh;
use rbfskel_pipeline::{run as skeletonize, NoProgress, Params, Solver};
use rbfskel_shapes::{rough, Shape};

/// Largest Hausdorff distance to the base skeleton, share of the diagonal.
const MAX_HAUSDORFF: f64 = 0.02;

/// Largest difference in leaves from the base skeleton.
const MAX_LEAF_DIFFERENCE: usize = 1;

/// `cargo xtask invariance` options.
#[derive(Debug, clap::Args)]
pub struct InvarianceArgs {
    /// Base resolution, vertices
    #[arg(long, value_name = "N", default_value_t = 2500)]
    pub vertices: usize,
    /// Solver: auto, dense, pou (alias sparse), csrbf or fmm
    #[arg(long, value_name = "S", value_parser = solver_arg, default_value = "auto")]
    pub solver: Solver,
}

/// Prints the table; exits 1 (through the caller) when a row misses a bar.
pub fn run(args: &InvarianceArgs) -> anyhow::Result<bool> {
    let n = args.vertices;
    let mut params = Params::default();
    params.fit.solver = args.solver;
    println!("| shape | tessellation | vertices | leaves (base) | Hausdorff to base | bars |");
    println!("|---|---|---|---|---|---|");
    let mut missed = 0;
    for shape in rbfskel_shapes::all() {
        let base_mesh = shape.mesh(n);
        let diagonal = base_mesh.diagonal();
        let base = skeletonize(&base_mesh, &params, &NoProgress)?.skeleton;
        let base_leaves = base.stats().leaves;
        let base_points = base.sample(0.002 * diagonal);
        for (what, mesh) in variants(&shape, n) {
            let row = match skeletonize(&mesh, &params, &NoProgress) {
                Ok(out) => {
                    let leaves = out.skeleton.stats().leaves;
                    let h = crate::bench::hausdorff(&base_points, &out.skeleton.sample(0.002 * diagonal)) / diagonal;
                    let mut bars = Vec::new();
                    if h > MAX_HAUSDORFF {
                        bars.push("Hausdorff");
                    }
                    if leaves.abs_diff(base_leaves) > MAX_LEAF_DIFFERENCE {
                        bars.push("leaves");
                    }
                    missed += usize::from(!bars.is_empty());
                    let verdict = if bars.is_empty() { "✓".to_string() } else { format!("✗ {}", bars.join(", ")) };
                    format!("{leaves} ({base_leaves}) | {:.2}% | {verdict}", 100.0 * h)
                }
                Err(e) => {
                    missed += 1;
                    format!("– ({base_leaves}) | – | ✗ failed: {e}")
                }
            };
            println!("| {} | {what} | {} | {row} |", shape.name, mesh.n_vertices());
        }
    }
    if missed == 0 {
        println!("\nevery tessellation gives its shape's skeleton within the bars");
    } else {
        println!("\n{missed} row(s) miss a bar");
    }
    Ok(missed == 0)
}

/// The other meshes of `shape`'s solid, named.
fn variants(shape: &Shape, n: usize) -> Vec<(&'static str, TriMesh)> {
    vec![
        ("even, 4x the vertices", shape.mesh(4 * n)),
        ("even, half the vertices", shape.mesh(n / 2)),
        // From a quarter of the vertices, the x > 0 half split twice.
        ("half 16x as dense", rough::densified(shape, &shape.mesh(n / 4), |p| p.x > 0.0, 2)),
        ("stretched 10:1 along x", rough::stretched(shape, n, DVec3::new(10.0, 1.0, 1.0))),
    ]
}
