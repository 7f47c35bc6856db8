//! Loop subdivision, to make the scale benchmark's 104k, 416k and 1.66M
//! vertex versions of a mesh. Written here because no small, maintained
//! crate does Loop subdivision on an indexed mesh; it is forty lines.

use anyhow::Context;
use rbfskel_mesh::{EdgeTopology, TriMesh};
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

/// One step of Loop subdivision: every triangle into four, new edge points
/// 3/8·(a + b) + 1/8·(c + d) (midpoints on the boundary), old vertices moved
/// by Loop's β weights (kept on the boundary).
pub fn loop_once(mesh: &TriMesh) -> TriMesh {
    let et = EdgeTopology::of(mesh);
    let pos = mesh.positions();
    let n = pos.len();
    // Opposite vertices of each edge, found by binary search in the sorted
    // edge list.
    let edge_id = |a: u32, b: u32| et.edges.binary_search(&[a.min(b), a.max(b)]).expect("edge of a triangle");
    let mut opposite = vec![glam::DVec3::ZERO; et.edges.len()];
    let mut neighbours: Vec<Vec<u32>> = vec![Vec::new(); n];
    for e in &et.edges {
        neighbours[e[0] as usize].push(e[1]);
        neighbours[e[1] as usize].push(e[0]);
    }
    for t in mesh.triangles() {
        for k in 0..3 {
            let (a, b, c) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
            opposite[edge_id(a, b)] += pos[c as usize];
        }
    }
    let boundary: Vec<bool> = {
        let mut b = vec![false; n];
        for (e, &c) in et.edges.iter().zip(&et.face_count) {
            if c != 2 {
                b[e[0] as usize] = true;
                b[e[1] as usize] = true;
            }
        }
        b
    };
    let mut out: Vec<glam::DVec3> = (0..n)
        .map(|v| {
            let nb = &neighbours[v];
            if boundary[v] || nb.is_empty() {
                return pos[v];
            }
            let k = nb.len() as f64;
            let beta = (5.0 / 8.0 - (3.0 / 8.0 + 0.25 * (2.0 * PI / k).cos()).powi(2)) / k;
            let sum: glam::DVec3 = nb.iter().map(|&u| pos[u as usize]).sum();
            pos[v] * (1.0 - k * beta) + sum * beta
        })
        .collect();
    for (i, e) in et.edges.iter().enumerate() {
        let (a, b) = (pos[e[0] as usize], pos[e[1] as usize]);
        out.push(if et.face_count[i] == 2 { (a + b) * 0.375 + opposite[i] * 0.125 } else { (a + b) * 0.5 });
    }
    let mut tris: Vec<[u64; 3]> = Vec::with_capacity(mesh.triangles().len() * 4);
    for t in mesh.triangles() {
        let m = |k: usize| (n + edge_id(t[k], t[(k + 1) % 3])) as u64;
        let (a, b, c) = (t[0] as u64, t[1] as u64, t[2] as u64);
        let (ab, bc, ca) = (m(0), m(1), m(2));
        tris.extend([[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
    }
    TriMesh::new(out, tris).expect("subdivision of a valid mesh is valid").0
}

/// `cargo xtask subdivide IN OUT [--levels N]`.
#[derive(Debug, clap::Args)]
pub struct SubdivideArgs {
    /// The mesh to subdivide
    #[arg(value_name = "IN")]
    pub input: PathBuf,
    /// Where to write it, in the format its extension names
    #[arg(value_name = "OUT")]
    pub output: PathBuf,
    /// Subdivision steps
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub levels: usize,
}

/// Runs the `subdivide` command.
pub fn run(args: &SubdivideArgs) -> anyhow::Result<()> {
    let (input, output, levels) = (&args.input, &args.output, args.levels);
    let (mut mesh, _) = rbfskel_mesh::read(input)?;
    for _ in 0..levels {
        mesh = loop_once(&mesh);
    }
    write_by_extension(&mesh, output)?;
    println!("{}: {} vertices, {} triangles", output.display(), mesh.n_vertices(), mesh.triangles().len());
    Ok(())
}

/// Writes a mesh in the format its extension names.
pub fn write_by_extension(mesh: &TriMesh, path: &Path) -> anyhow::Result<()> {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    match ext.as_str() {
        "ply" => rbfskel_mesh::write_ply(mesh, path),
        "off" => rbfskel_mesh::write_off(mesh, path),
        "obj" => rbfskel_mesh::write_obj(mesh, path),
        "stl" => rbfskel_mesh::write_stl(mesh, path),
        _ => anyhow::bail!("{}: unknown mesh extension", path.display()),
    }
    .with_context(|| format!("writing {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quadruples_the_faces_and_keeps_a_closed_surface_closed() {
        let m = rbfskel_shapes::torus().mesh(400);
        let s = loop_once(&m);
        assert_eq!(s.triangles().len(), 4 * m.triangles().len());
        let t = s.topology();
        assert!(t.closed);
        assert_eq!(t.genus, 1);
        // Loop's limit surface shrinks slightly inside a convex hull: the
        // new vertices stay near the old surface.
        assert!((s.area() - m.area()).abs() < 0.05 * m.area());
    }
}
