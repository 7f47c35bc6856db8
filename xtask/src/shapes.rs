//! `cargo xtask shapes [--vertices N] [--out DIR] [--only NAME]...`: meshes
//! every test shape and writes `<name>.off` and `<name>.truth.json`.

use anyhow::{bail, Context};
use rbfskel_shapes as shapes;
use std::path::PathBuf;

/// `cargo xtask shapes` options.
#[derive(Debug, clap::Args)]
pub struct ShapesArgs {
    /// Target vertex count per mesh
    #[arg(long, value_name = "N", default_value_t = shapes::DEFAULT_VERTICES)]
    pub vertices: usize,
    /// Output directory [default: <workspace>/data/shapes]
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Only this mesh of the set being written (a clean shape, also the
    /// extra `eared`; with `--rough` or `--creatures`, one of theirs);
    /// repeatable
    #[arg(long, value_name = "NAME")]
    pub only: Vec<String>,
    /// Write the rough set instead (holes, openings, many bodies, soups,
    /// noise, stretched and sliver tessellations, low-poly solids, and the
    /// cases not yet met: `rbfskel_shapes::rough`), with each mesh's
    /// expected topology in `<name>.expect.json` and, where the solid is
    /// the clean shape's, its truth in `<name>.truth.json`
    #[arg(long)]
    pub rough: bool,
    /// Write this many random creatures instead (`creature_<seed>`, seeds
    /// from 0: `rbfskel_shapes::creature`), each with its truth
    #[arg(long, value_name = "N")]
    pub creatures: Option<usize>,
}

/// Runs the `shapes` command.
pub fn run(args: &ShapesArgs) -> anyhow::Result<()> {
    let (vertices, only) = (args.vertices, &args.only);
    let out = args.out.clone().unwrap_or_else(|| super::workspace_root().join("data").join("shapes"));
    // `--only` names members of the set being written: the rough set's,
    // the creatures', or the clean shapes'.
    if args.rough || args.creatures.is_some() {
        let set: Vec<shapes::rough::Rough> = match args.creatures {
            Some(n) => shapes::rough::creatures(0, n, vertices),
            None => shapes::rough::all(vertices)
                .into_iter()
                .chain(shapes::rough::unmet(vertices))
                .chain(shapes::rough::low_poly())
                .collect(),
        };
        let set = select(set, only, |r| r.name.as_str())?;
        std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
        return write_rough(set, &out);
    }
    let selected = if only.is_empty() {
        shapes::all()
    } else {
        select(shapes::all().into_iter().chain(shapes::extra()).collect(), only, |s| s.name)?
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

/// The members of `set` that `only` names (all of it when `only` is
/// empty), in the set's order; an error naming what is not in it.
fn select<T>(set: Vec<T>, only: &[String], name: impl Fn(&T) -> &str) -> anyhow::Result<Vec<T>> {
    if only.is_empty() {
        return Ok(set);
    }
    if let Some(missing) = only.iter().find(|n| !set.iter().any(|m| name(m) == n.as_str())) {
        let names: Vec<&str> = set.iter().map(&name).collect();
        bail!("no mesh named `{missing}` in this set (it has: {})", names.join(", "));
    }
    Ok(set.into_iter().filter(|m| only.iter().any(|n| n == name(m))).collect())
}

/// Writes a rough set: each mesh, its clean shape's truth and what a user
/// expects of the skeleton.
fn write_rough(set: Vec<shapes::rough::Rough>, out: &std::path::Path) -> anyhow::Result<()> {
    for r in &set {
        let off = out.join(format!("{}.off", r.name));
        shapes::write_off(&r.mesh, &off).with_context(|| format!("writing {}", off.display()))?;
        // The low-poly solids have no exact skeleton: no truth file.
        if let Some(shape) = &r.shape {
            let json = out.join(format!("{}.truth.json", r.name));
            shapes::write_atomic(&json, shape.truth().to_json().as_bytes())
                .with_context(|| format!("writing {}", json.display()))?;
        }
        let expect = serde_json::json!({
            "what": r.what, "components": r.components, "loops": r.loops, "leaves": r.leaves,
            "same_solid": r.same_solid,
        });
        let json = out.join(format!("{}.expect.json", r.name));
        shapes::write_atomic(&json, expect.to_string().as_bytes())
            .with_context(|| format!("writing {}", json.display()))?;
        let topo = r.mesh.topology();
        println!(
            "{:<20} vertices {:>6}  components {}  closed {}  ({})",
            r.name,
            r.mesh.n_vertices(),
            topo.components,
            topo.closed,
            r.what
        );
    }
    println!("wrote {} rough meshes to {}", set.len(), out.display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_picks_members_of_the_set_in_its_order_and_names_what_is_missing() {
        let set = vec!["a", "b", "c"];
        let only = |names: &[&str]| names.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        assert_eq!(select(set.clone(), &only(&[]), |s| s).unwrap(), set);
        assert_eq!(select(set.clone(), &only(&["c", "a"]), |s| s).unwrap(), vec!["a", "c"]);
        let e = select(set, &only(&["a", "z"]), |s| s).unwrap_err().to_string();
        assert!(e.contains("`z`") && e.contains("a, b, c"), "{e}");
    }
}
