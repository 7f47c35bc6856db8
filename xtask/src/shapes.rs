//! `cargo xtask shapes [--vertices N] [--out DIR] [--only NAME]...`: meshes
//! every test shape and writes `<name>.off` and `<name>.truth.json`.

use anyhow::{bail, Context};
use rbfskel_shapes as shapes;
use std::path::PathBuf;

const USAGE: &str = "usage: cargo xtask shapes [--vertices N] [--out DIR] [--only NAME]...

  --vertices N   target vertex count per mesh (default 2500)
  --out DIR      output directory (default <workspace>/data/shapes)
  --only NAME    only this shape (also one of the extra shapes: eared); repeatable";

/// Runs the `shapes` command with the arguments after its name.
pub fn run(args: &[String]) -> anyhow::Result<()> {
    let mut vertices = shapes::DEFAULT_VERTICES;
    let mut out = super::workspace_root().join("data").join("shapes");
    let mut only: Vec<String> = Vec::new();
    let mut it = args.iter();
    while let Some(arg) = it.next() {
        let mut value = || it.next().with_context(|| format!("{arg} needs a value\n\n{USAGE}"));
        match arg.as_str() {
            "--vertices" => {
                let v = value()?;
                vertices = v.parse().with_context(|| format!("--vertices: `{v}` is not a count"))?;
            }
            "--out" => out = PathBuf::from(value()?),
            "--only" => only.push(value()?.clone()),
            "-h" | "--help" => {
                println!("{USAGE}");
                return Ok(());
            }
            other => bail!("unknown option `{other}`\n\n{USAGE}"),
        }
    }
    let selected: Vec<shapes::Shape> = if only.is_empty() {
        shapes::all()
    } else {
        only.iter()
            .map(|n| shapes::by_name(n).with_context(|| format!("no shape named `{n}`")))
            .collect::<anyhow::Result<_>>()?
    };
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    for shape in &selected {
        let meshed = shape.mesh_with_info(vertices);
        let mesh = &meshed.mesh;
        let topo = mesh.topology();
        let truth = shape.truth();
        let off = out.join(format!("{}.off", shape.name));
        shapes::write_off(mesh, &off).with_context(|| format!("writing {}", off.display()))?;
        let json = out.join(format!("{}.truth.json", shape.name));
        shapes::write_atomic(&json, truth.to_json().as_bytes())
            .with_context(|| format!("writing {}", json.display()))?;
        println!(
            "{:<16} vertices {:>6}  faces {:>6}  genus {}  closed {}  components {}  grid {:.4}",
            shape.name,
            mesh.n_vertices(),
            mesh.triangles().len(),
            topo.genus,
            topo.closed,
            topo.components,
            meshed.grid_spacing
        );
        if !topo.closed || topo.components != 1 || topo.genus != truth.loops as i64 {
            bail!("{}: mesh topology {:?} does not match the truth ({} loops)", shape.name, topo, truth.loops);
        }
    }
    println!("wrote {} shapes to {}", selected.len(), out.display());
    Ok(())
}
