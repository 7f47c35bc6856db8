//! Reading and writing every format, and every kind of bad input.

mod common;

use common::{cube, icosphere, torus, TempDir};
use glam::DVec3;
use rbfskel_mesh::{from_arrays, read, write_atomic, write_obj, write_off, write_ply, write_stl, TriMesh, Warning};
use std::io::Write;
use std::path::Path;
use std::time::{Duration, Instant};

fn read_ok(path: &Path) -> (TriMesh, Vec<Warning>) {
    match read(path) {
        Ok(r) => r,
        Err(e) => panic!("{e}"),
    }
}

/// Asserts that reading `content` saved as `name` fails with a one-line
/// message naming the file and containing every word (case-insensitive).
fn expect_err(name: &str, content: &[u8], words: &[&str]) -> String {
    let dir = TempDir::new("bad");
    let path = dir.write(name, content);
    expect_err_at(&path, words)
}

fn expect_err_at(path: &Path, words: &[&str]) -> String {
    let msg = match read(path) {
        Ok((m, w)) => {
            panic!("{}: expected an error, got {} triangles, warnings {w:?}", path.display(), m.triangles().len())
        }
        Err(e) => e.to_string(),
    };
    let name = path.file_name().unwrap().to_string_lossy();
    assert!(msg.contains(&*name), "message does not name the file: {msg}");
    assert!(msg.starts_with(&path.display().to_string()), "message does not start with the path: {msg}");
    assert!(!msg.contains('\n'), "message is not one line: {msg}");
    eprintln!("{msg}");
    let lower = msg.to_lowercase();
    for w in words {
        assert!(lower.contains(&w.to_lowercase()), "message lacks {w:?}: {msg}");
    }
    msg
}

fn has_warning(w: &[Warning], word: &str) -> bool {
    w.iter().any(|w| w.0.contains(word))
}

/// Maps every vertex of `got` to the nearest vertex of `want` and checks the
/// triangles agree under that map (for STL, whose numbering and precision
/// differ).
fn assert_same_up_to_numbering(got: &TriMesh, want: &TriMesh, tol: f64) {
    assert_eq!(got.n_vertices(), want.n_vertices());
    let map: Vec<u32> = got
        .positions()
        .iter()
        .map(|&p| {
            let (i, d) = want
                .positions()
                .iter()
                .enumerate()
                .map(|(i, &q)| (i, (p - q).length()))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap();
            assert!(d < tol, "vertex {p} is {d} from the nearest original");
            i as u32
        })
        .collect();
    let mut mapped: Vec<[u32; 3]> = got.triangles().iter().map(|t| t.map(|v| map[v as usize])).collect();
    let mut orig = want.triangles().to_vec();
    mapped.sort_unstable();
    orig.sort_unstable();
    assert_eq!(mapped, orig);
}

// ---------------------------------------------------------------- round trips

#[test]
fn round_trip_exact_formats() {
    let dir = TempDir::new("rt");
    let m = icosphere(2);
    type Writer = fn(&TriMesh, &Path) -> std::io::Result<()>;
    for (name, write) in
        [("s.obj", write_obj as Writer), ("s.off", write_off), ("s.ply", write_ply), ("S.PLY", write_ply)]
    {
        let p = dir.path(name);
        write(&m, &p).unwrap();
        let (r, w) = read_ok(&p);
        assert_eq!(r.positions(), m.positions(), "{name}");
        assert_eq!(r.triangles(), m.triangles(), "{name}");
        assert!(w.is_empty(), "{name}: {w:?}");
    }
}

#[test]
fn round_trip_exact_for_awkward_coordinates() {
    // Far from the origin and with digits that need all 17 significant figures.
    let dir = TempDir::new("rt2");
    let m = icosphere(1).map_positions(|p| p * 0.1 + DVec3::new(1e6 + 1.0 / 3.0, -2.0e-3, 7.0));
    for (name, write) in [("a.obj", write_obj as fn(&TriMesh, &Path) -> _), ("a.off", write_off), ("a.ply", write_ply)]
    {
        let p = dir.path(name);
        write(&m, &p).unwrap();
        let (r, _) = read_ok(&p);
        assert_eq!(r.positions(), m.positions(), "{name}");
        assert_eq!(r.triangles(), m.triangles(), "{name}");
    }
}

#[test]
fn round_trip_stl_welds_corners_back() {
    let dir = TempDir::new("stl");
    for m in [icosphere(2), cube(), torus(16, 8)] {
        let p = dir.path("m.stl");
        write_stl(&m, &p).unwrap();
        let len = std::fs::metadata(&p).unwrap().len();
        assert_eq!(len, 84 + 50 * m.triangles().len() as u64);
        let (r, w) = read_ok(&p);
        // Welding STL corners is expected, so it is not a warning.
        assert!(w.is_empty(), "{w:?}");
        assert_same_up_to_numbering(&r, &m, 1e-6);
        assert_eq!(r.topology(), m.topology());
    }
}

#[test]
fn arrays_are_welded_as_a_file_is() {
    // Every triangle on its own three corners, as an in-memory soup from an
    // exporter that never shared vertices: the same closed torus as its
    // welded self, with each array vertex mapped to its twin.
    let m = torus(16, 8);
    let positions: Vec<DVec3> = m.triangles().iter().flat_map(|t| t.map(|v| m.positions()[v as usize])).collect();
    let faces: Vec<[i64; 3]> = (0..m.triangles().len() as i64).map(|t| [3 * t, 3 * t + 1, 3 * t + 2]).collect();
    let read = from_arrays(positions.clone(), &faces).unwrap();
    assert_same_up_to_numbering(&read.mesh, &m, 1e-12);
    assert_eq!(read.mesh.topology(), m.topology());
    assert!(has_warning(&read.warnings, "welded"), "{:?}", read.warnings);
    let map = read.input_vertex.unwrap();
    assert_eq!(map.len(), positions.len());
    for (i, &v) in map.iter().enumerate() {
        assert_eq!(read.mesh.positions()[v as usize], positions[i]);
    }
    let bad = from_arrays(positions, &[[0, 1, 99_999]]).unwrap_err().to_string();
    assert!(bad.contains("face 0 refers to vertex 99999"), "{bad}");
}

#[test]
fn binary_stl_with_solid_header_is_binary() {
    let m = cube();
    let mut b = Vec::new();
    let mut header = b"solid this header lies, the file is binary".to_vec();
    header.resize(80, b' ');
    b.extend(header);
    b.extend((m.triangles().len() as u32).to_le_bytes());
    for t in m.triangles() {
        b.extend([0u8; 12]);
        for v in t {
            for c in m.positions()[*v as usize].to_array() {
                b.extend((c as f32).to_le_bytes());
            }
        }
        b.extend([0u8; 2]);
    }
    let dir = TempDir::new("stlsolid");
    let (r, w) = read_ok(&dir.write("cube.stl", &b));
    assert!(w.is_empty(), "{w:?}");
    assert_same_up_to_numbering(&r, &m, 1e-6);
}

#[test]
fn ascii_stl_parses() {
    // "solid" without a name, blank lines, odd indentation, two solids.
    let s = "solid\n\
        facet normal 0 0 -1\n outer loop\n  vertex 0 0 0\n  vertex 0 1 0\n  vertex 1 0 0\n endloop\nendfacet\n\
        facet normal 0 -1 0\n outer loop\n  vertex 0 0 0\n  vertex 1 0 0\n  vertex 0 0 1\n endloop\nendfacet\n\
        endsolid\n\n\
        solid second\n\
        facet normal -1 0 0\n outer loop\n  vertex 0 0 0\n  vertex 0 0 1\n  vertex 0 1 0\n endloop\nendfacet\n\
        facet normal 1 1 1\n\touter loop\n  vertex 1 0 0\n  vertex 0 1 0\n  vertex 0 0 1\n endloop\nendfacet\n\
        endsolid second\n";
    let dir = TempDir::new("astl");
    let (m, w) = read_ok(&dir.write("tet.stl", s.as_bytes()));
    assert!(w.is_empty(), "{w:?}");
    assert_eq!(m.n_vertices(), 4);
    assert_eq!(m.triangles().len(), 4);
    assert!(m.topology().closed);
    assert!(common::volume(&m) > 0.0);
}

// ---------------------------------------------------------------------- PLY

#[test]
fn big_endian_ply_with_extra_properties_and_elements() {
    let pos = [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let faces = [[0i32, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
    let mut b = b"ply\r\nformat binary_big_endian 1.0\r\ncomment a comment\r\n\
        element vertex 4\r\nproperty float32 x\r\nproperty uchar red\r\nproperty float y\r\n\
        property list uchar short junk\r\nproperty float z\r\n\
        element face 4\r\nproperty uint8 flags\r\nproperty list uchar int vertex_indices\r\n\
        element edge 2\r\nproperty int vertex1\r\nproperty int32 vertex2\r\nproperty list ushort double w\r\n\
        end_header\r\n"
        .to_vec();
    for (i, p) in pos.iter().enumerate() {
        b.extend(p[0].to_be_bytes());
        b.push(200);
        b.extend(p[1].to_be_bytes());
        b.push(i as u8); // list of i shorts
        for k in 0..i {
            b.extend((k as i16 - 5).to_be_bytes());
        }
        b.extend(p[2].to_be_bytes());
    }
    for f in faces {
        b.push(7);
        b.push(3);
        for v in f {
            b.extend(v.to_be_bytes());
        }
    }
    for e in 0..2i32 {
        b.extend(e.to_be_bytes());
        b.extend((e + 1).to_be_bytes());
        b.extend(1u16.to_be_bytes());
        b.extend(0.5f64.to_be_bytes());
    }
    let dir = TempDir::new("plybe");
    let (m, w) = read_ok(&dir.write("tet.ply", &b));
    assert!(w.is_empty(), "{w:?}");
    let want: Vec<DVec3> = pos.iter().map(|p| DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64)).collect();
    assert_eq!(m.positions(), &want[..]);
    assert_eq!(m.triangles(), &[[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]);
    assert!(common::volume(&m) > 0.0);

    // The same data truncated by one byte.
    expect_err("tet_cut.ply", &b[..b.len() - 1], &["truncated"]);
}

#[test]
fn ascii_ply_with_quads_and_aliases() {
    let s = "ply\nformat ascii 1.0\ncomment cube as quads\n\
        element vertex 8\nproperty double x\nproperty double y\nproperty double z\nproperty int8 tag\n\
        element face 6\nproperty list uint8 uint32 vertex_index\n\
        end_header\n\
        -1 -1 -1 0\n1 -1 -1 0\n-1 1 -1 0\n1 1 -1 0\n-1 -1 1 0\n1 -1 1 0\n-1 1 1 0\n1 1 1 1\n\
        4 0 2 3 1\n4 4 5 7 6\n4 0 1 5 4\n4 2 6 7 3\n4 0 4 6 2\n4 1 3 7 5\n";
    let dir = TempDir::new("plyascii");
    let (m, w) = read_ok(&dir.write("cube.ply", s.as_bytes()));
    assert!(w.is_empty(), "{w:?}");
    assert_eq!(m.positions(), cube().positions());
    assert_eq!(m.triangles().len(), 12);
    assert!(m.topology().closed);
    assert!((common::volume(&m) - 8.0).abs() < 1e-12);
}

#[test]
fn concave_polygons_are_triangulated_inside_their_outline() {
    // An L-shaped prism whose caps are single hexagons, each listed from a
    // vertex that does not see the whole outline: a fan from it covers the
    // notch and folds over itself. Ear clipping keeps every triangle
    // inside, so the area, the volume and the closed surface are the
    // prism's in every format that has polygons.
    let outline = [[2.0, 0.0], [2.0, 1.0], [1.0, 1.0], [1.0, 2.0], [0.0, 2.0], [0.0, 0.0]];
    let mut verts = String::new();
    for z in [0.0, 1.0] {
        for [x, y] in outline {
            verts += &format!("{x} {y} {z}\n");
        }
    }
    // 0-based: bottom 0..6 (facing -z, so reversed), top 6..12, sides as quads.
    let mut faces: Vec<Vec<usize>> = vec![(0..6).rev().collect(), (6..12).collect()];
    for i in 0..6 {
        let j = (i + 1) % 6;
        faces.push(vec![i, j, j + 6, i + 6]);
    }
    let list = |base: usize, prefix: bool| -> String {
        faces
            .iter()
            .map(|f| {
                let ids: Vec<String> = f.iter().map(|&v| (v + base).to_string()).collect();
                if prefix {
                    format!("{} {}\n", f.len(), ids.join(" "))
                } else {
                    format!("f {}\n", ids.join(" "))
                }
            })
            .collect()
    };
    let obj = verts.lines().map(|l| format!("v {l}\n")).collect::<String>() + &list(1, false);
    let off = format!("OFF\n12 {} 0\n{verts}{}", faces.len(), list(0, true));
    let ply = format!(
        "ply\nformat ascii 1.0\nelement vertex 12\nproperty double x\nproperty double y\nproperty double z\n\
         element face {}\nproperty list uint8 uint32 vertex_indices\nend_header\n{verts}{}",
        faces.len(),
        list(0, true)
    );
    let dir = TempDir::new("concave");
    for (name, text) in [("l.obj", obj), ("l.off", off), ("l.ply", ply)] {
        let (m, w) = read_ok(&dir.write(name, text.as_bytes()));
        assert!(has_warning(&w, "concave"), "{name}: {w:?}");
        let perimeter = 8.0;
        assert!((m.area() - (2.0 * 3.0 + perimeter)).abs() < 1e-12, "{name}: area {}", m.area());
        assert!((common::volume(&m) - 3.0).abs() < 1e-12, "{name}");
        let t = m.topology();
        assert!(t.closed && t.genus == 0 && t.nonmanifold_edges == 0, "{name}: {t:?}");
    }
}

#[test]
fn ply_with_a_second_vertex_element_or_one_without_coordinates_is_refused() {
    // Found by fuzzing: an empty first "vertex" element and a second one
    // with the coordinates left no positions for the faces' indices.
    let s = "ply\nformat ascii 1.0\nelement vertex 3\nelement vertex 3\nproperty float x\nproperty float y\n\
        property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n\
        0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    expect_err("two.ply", s.as_bytes(), &["two.ply", "more than one \"vertex\" element"]);
    let s = "ply\nformat ascii 1.0\nelement vertex 3\nelement face 1\nproperty list uchar int vertex_indices\n\
        end_header\n3 0 1 2\n";
    expect_err("bare.ply", s.as_bytes(), &["bare.ply", "no \"x\" property"]);
}

#[test]
fn ply_header_claiming_four_billion_vertices_fails_fast() {
    let t = Instant::now();
    let s = "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\n\
        property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n\0\0\0\0";
    expect_err("huge.ply", s.as_bytes(), &["truncated", "4000000000"]);
    let s = "ply\nformat ascii 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\n\
        property float z\nend_header\n0 0 0\n";
    expect_err("huge_ascii.ply", s.as_bytes(), &["truncated"]);
    let s = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
        property float z\nelement face 1\nproperty list uint uint vertex_indices\nend_header\n"
        .to_owned();
    let mut b = s.into_bytes();
    b.extend([0u8; 36]);
    b.extend(4_000_000_000u32.to_le_bytes());
    expect_err("huge_list.ply", &b, &["truncated"]);
    assert!(t.elapsed() < Duration::from_secs(2), "took {:?}", t.elapsed());
}

// ---------------------------------------------------------------------- OFF

#[test]
fn off_with_comments_counts_on_header_line_polygons_and_colours() {
    let s = "# leading comment\nOFF 8 6 12 # counts on the header line\n\
        -1 -1 -1\n1 -1 -1\n-1 1 -1\n1 1 -1 # a comment\n\n-1 -1 1\n1 -1 1\n-1 1 1\n1 1 1\n\
        4 0 2 3 1 255 0 0\n4 4 5 7 6 0.5 0.5 0.5 1\n4 0 1 5 4\n4 2 6 7 3\n4 0 4 6 2\n4 1 3 7 5\n";
    let dir = TempDir::new("off");
    let (m, w) = read_ok(&dir.write("cube.off", s.as_bytes()));
    assert!(w.is_empty(), "{w:?}");
    assert_eq!(m.positions(), cube().positions());
    assert_eq!(m.triangles().len(), 12);
    assert!((common::volume(&m) - 8.0).abs() < 1e-12);
    // COFF with per-vertex colours and counts on the next line.
    let s = "COFF\n3 1 0\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n0 1 0 0 0 255 255\n3 0 1 2\n";
    let (m, w) = read_ok(&dir.write("tri.off", s.as_bytes()));
    assert_eq!(m.triangles(), &[[0, 1, 2]]);
    assert!(has_warning(&w, "mesh is open (3 boundary edges)"), "{w:?}");
}

#[test]
fn off_lines_past_the_declared_faces_are_reported() {
    // The header counts 11 faces of the cube's 12 triangles: the twelfth is
    // not read, and the warning says so rather than leave a hole unseen.
    let s = "OFF\n8 11 0\n-1 -1 -1\n1 -1 -1\n-1 1 -1\n1 1 -1\n-1 -1 1\n1 -1 1\n-1 1 1\n1 1 1\n\
        3 0 2 3\n3 0 3 1\n3 4 5 7\n3 4 7 6\n3 0 1 5\n3 0 5 4\n3 2 6 7\n3 2 7 3\n3 0 4 6\n3 0 6 2\n3 1 3 7\n\
        3 1 7 5\n# a trailing comment is nothing\n";
    let dir = TempDir::new("offextra");
    let (m, w) = read_ok(&dir.write("cube.off", s.as_bytes()));
    assert_eq!(m.triangles().len(), 11);
    assert!(has_warning(&w, "ignored 1 line(s) after the 11 faces the header declares (from line 22)"), "{w:?}");
}

// ---------------------------------------------------------------------- OBJ

#[test]
fn obj_objects_sharing_vertices_become_one_mesh() {
    // Two objects sharing the vertex pool, quads, vt/vn references, negative
    // indices, a seam in the UVs, and vertices first used out of order.
    let s = "mtllib missing.mtl\n\
        v -1 -1 -1\nv 1 -1 -1\nv -1 1 -1\nv 1 1 -1\nv -1 -1 1\nv 1 -1 1\nv -1 1 1\nv 1 1 1\n\
        vt 0 0\nvt 1 0\nvt 1 1\nvn 0 0 1\n\
        o bottom_and_top\nusemtl nothing\n\
        f 1/1/1 3/2/1 4/3/1 2/1/1\nf 5//1 6//1 8//1 7//1\n\
        g sides\n\
        f 1/3 2/2 6/1 5/1\nf -6 -2 -1 -5\nf 1 5 7 3\nf 2 4 8 6\n";
    let dir = TempDir::new("obj");
    let (m, w) = read_ok(&dir.write("cube.obj", s.as_bytes()));
    assert!(w.is_empty(), "{w:?}");
    assert_eq!(m.positions(), cube().positions(), "file vertex numbering is kept");
    assert_eq!(m.triangles().len(), 12);
    assert!(m.topology().closed);
    assert_eq!(m.topology().components, 1);
    assert!((common::volume(&m) - 8.0).abs() < 1e-12);
}

#[test]
fn obj_short_faces_warn_and_lines_are_ignored() {
    let s = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\nf 1 2\nl 1 2 3\n";
    let dir = TempDir::new("objshort");
    let (m, w) = read_ok(&dir.write("tet.obj", s.as_bytes()));
    assert_eq!(m.triangles().len(), 4);
    assert!(has_warning(&w, "skipped 1 faces with fewer than 3 vertices"), "{w:?}");
    assert!(has_warning(&w, "skipped 1 polylines"), "{w:?}");
    // A polyline through points no face joins is not a triangle either, and
    // one with a texture index before any exists (which tobj 4.0.5's
    // arithmetic overflowed on: CI's fuzzing) is skipped, not parsed.
    let s = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nv 5 5 5\nvt 0 0\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n\
        l 1 2 5\nl 1/-5 2/1 5/1\nusemtl x\no part\n";
    let (m, w) = read_ok(&dir.write("poly.obj", s.as_bytes()));
    assert_eq!(m.triangles().len(), 4);
    assert!(has_warning(&w, "skipped 2 polylines"), "{w:?}");
}

// ------------------------------------------------------------------ repairs

#[test]
fn near_duplicate_vertices_weld_keeping_first_occurrence() {
    // Vertex 4 duplicates vertex 1 up to 1e-12 (well under 1e-7 x diagonal).
    let s = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nv 1.000000000001 0 0\n\
        f 1 3 2\nf 1 5 4\nf 1 4 3\nf 2 3 4\n";
    let dir = TempDir::new("weld");
    let (m, w) = read_ok(&dir.write("tet.obj", s.as_bytes()));
    assert_eq!(m.n_vertices(), 4);
    assert_eq!(m.positions()[1], DVec3::X);
    assert!(m.topology().closed);
    assert!(has_warning(&w, "welded 1 duplicate vertices"), "{w:?}");
    // 1e-4 apart is a real feature, not a duplicate.
    let s = s.replace("1.000000000001", "1.0001");
    let (m, _) = read_ok(&dir.write("tet2.obj", s.as_bytes()));
    assert_eq!(m.n_vertices(), 5);
}

#[test]
fn degenerate_duplicate_open_and_nonmanifold_warn() {
    let dir = TempDir::new("warn");
    // Tetrahedron plus a degenerate face, a repeated face (reversed) and a
    // fin making edge 0-1 non-manifold.
    let s = "OFF\n6 8 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n2 0 0\n0.5 -1 0\n\
        3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n3 0 1 4\n3 2 1 0\n3 0 1 5\n3 3 3 1\n";
    let (m, w) = read_ok(&dir.write("messy.off", s.as_bytes()));
    assert_eq!(m.triangles().len(), 5);
    assert!(has_warning(&w, "dropped 2 degenerate faces"), "{w:?}");
    assert!(has_warning(&w, "removed 1 duplicate faces"), "{w:?}");
    assert!(has_warning(&w, "mesh is open (2 boundary edges); the skeleton of open parts is less reliable"), "{w:?}");
    assert!(has_warning(&w, "1 non-manifold edges"), "{w:?}");
    assert!(has_warning(&w, "1 vertices are on no face"), "{w:?}");
}

// ------------------------------------------------------------- bad inputs

#[test]
fn missing_empty_and_extension_errors() {
    let dir = TempDir::new("ext");
    expect_err_at(&dir.path("nothing_here.obj"), &["not found"]);
    expect_err("empty.ply", b"", &["empty"]);
    expect_err("empty.stl", b"", &["empty"]);
    let m = expect_err("mesh.xyz", b"v 0 0 0\n", &["unknown", ".xyz", ".obj", ".ply", ".off", ".stl"]);
    assert!(m.contains("\".xyz\""), "{m}");
    expect_err("noext", b"v 0 0 0\n", &["extension", ".obj"]);
    // A directory is not a mesh file.
    let sub = dir.path("dir.obj");
    std::fs::create_dir(&sub).unwrap();
    expect_err_at(&sub, &["cannot read"]);
}

#[test]
fn extension_content_mismatch() {
    let dir = TempDir::new("mismatch");
    let cube = cube();
    let off = dir.path("cube.off");
    write_off(&cube, &off).unwrap();
    let off_bytes = std::fs::read(&off).unwrap();
    let ply = dir.path("cube.ply");
    write_ply(&cube, &ply).unwrap();
    let ply_bytes = std::fs::read(&ply).unwrap();
    let stl = dir.path("cube.stl");
    write_stl(&cube, &stl).unwrap();
    let stl_bytes = std::fs::read(&stl).unwrap();
    let obj = dir.path("cube.obj");
    write_obj(&cube, &obj).unwrap();
    let obj_bytes = std::fs::read(&obj).unwrap();

    expect_err("off_as.ply", &off_bytes, &["mismatch", "PLY", "looks like an OFF"]);
    expect_err("ply_as.off", &ply_bytes, &["mismatch", "OFF", "looks like a PLY"]);
    expect_err("obj_as.stl", &obj_bytes, &["mismatch", "STL", "looks like an OBJ"]);
    expect_err("stl_as.obj", &stl_bytes, &["mismatch", "OBJ", "binary STL"]);
    expect_err("ply_as.obj", &ply_bytes, &["mismatch", "OBJ"]);
    expect_err("text.stl", b"hello world, this is not a mesh\n", &["truncated", "binary STL"]);
    expect_err("plyx.ply", b"plyx\nformat ascii 1.0\n", &["mismatch"]);
    expect_err("eoff.off", b"NOT AN OFF\n", &["mismatch"]);
}

#[test]
fn truncated_files() {
    let dir = TempDir::new("trunc");
    let m = icosphere(1);
    let ply = dir.path("s.ply");
    write_ply(&m, &ply).unwrap();
    let b = std::fs::read(&ply).unwrap();
    expect_err("cut.ply", &b[..b.len() - 7], &["truncated", "face"]);
    let header_end = b.windows(11).position(|w| w == b"end_header\n").unwrap() + 11;
    expect_err("cut_vertices.ply", &b[..header_end + 100], &["truncated", "vertex"]);
    expect_err("no_end.ply", &b[..header_end - 5], &["truncated", "end_header"]);

    let stl = dir.path("s.stl");
    write_stl(&m, &stl).unwrap();
    let b = std::fs::read(&stl).unwrap();
    expect_err("cut.stl", &b[..b.len() - 50], &["truncated", "declares 80 triangles"]);
    expect_err("short.stl", &b[..60], &["truncated"]);

    expect_err("cut.off", b"OFF\n4 1 0\n0 0 0\n1 0 0\n0 1 0\n", &["truncated"]);
    expect_err("cut2.off", b"OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", &["truncated", "1 of 2 faces"]);
    expect_err("huge.off", b"OFF\n4000000000 1 0\n0 0 0\n", &["truncated", "4000000000"]);
    expect_err("nocounts.off", b"OFF\n", &["truncated"]);
    expect_err(
        "cut_ascii.ply",
        b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
          element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1\n",
        &["truncated", "face"],
    );
    expect_err(
        "facet.stl",
        b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n",
        &["truncated", "facet"],
    );
}

#[test]
fn malformed_numbers_give_line_numbers() {
    expect_err("bad.off", b"OFF\n3 1 0\n0 0 0\n1 0x 0\n0 1 0\n3 0 1 2\n", &["line 4", "malformed number", "0x"]);
    expect_err("bad.obj", b"# c\nv 0 0 0\nv 1 0 zero\nv 0 1 0\nf 1 2 3\n", &["line 3", "malformed number"]);
    expect_err(
        "bad.ply",
        b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
          element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 @\n3 0 1 2\n",
        &["line 12", "malformed number"],
    );
    expect_err(
        "bad.stl",
        b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 q\nendloop\nendfacet\nendsolid\n",
        &["line 6", "malformed number"],
    );
    expect_err("badface.off", b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 one 2\n", &["line 6", "malformed"]);
    expect_err("badface.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n", &["line 4", "malformed"]);
    expect_err("badhdr.ply", b"ply\nformat ascii 1.0\nelement vertex many\nend_header\n", &["line 3", "count"]);
    expect_err(
        "badtype.ply",
        b"ply\nformat ascii 1.0\nelement vertex 1\nproperty quad x\nend_header\n",
        &["line 4", "type"],
    );
    expect_err("badkw.stl", b"solid x\nfacet normal 0 0 1\nouter loop\nvertx 0 0 0\n", &["line 4", "keyword"]);
    expect_err("shortv.obj", b"v 0 0\nf 1 1 1\n", &["line 1", "3 coordinates"]);
}

#[test]
fn index_out_of_range() {
    expect_err(
        "idx.off",
        b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n",
        &["out of range", "face 0", "vertex 3", "line 6"],
    );
    expect_err("neg.off", b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n", &["out of range", "-1"]);
    expect_err(
        "idx.obj",
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 9\n",
        &["out of range", "face 1", "vertex 9", "line 5"],
    );
    expect_err("rel.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n", &["out of range"]);
    expect_err("zero.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", &["index 0"]);
    expect_err(
        "vt.obj",
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/2 3/1\n",
        &["texture coordinate", "out of range"],
    );
    expect_err(
        "huge_vt.obj",
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/4611686018427387905 2/1 3/1\n",
        &["out of range"],
    );
    expect_err(
        "idx.ply",
        b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
          element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n",
        &["out of range", "face 0", "vertex 7", "3 vertices"],
    );
    let mut b = b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
        property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
        .to_vec();
    b.extend([0u8; 36]);
    b.push(3);
    for i in [0i32, -5, 2] {
        b.extend(i.to_le_bytes());
    }
    expect_err("neg.ply", &b, &["out of range", "-5"]);
}

#[test]
fn non_finite_coordinates() {
    expect_err("nan.off", b"OFF\n3 1 0\n0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n", &["non-finite", "line 4"]);
    expect_err("inf.obj", b"v 0 0 0\nv 1 0 inf\nv 0 1 0\nf 1 2 3\n", &["non-finite", "line 2"]);
    expect_err(
        "nan_ascii.ply",
        b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
          element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 NaN 0\n3 0 1 2\n",
        &["non-finite", "line 12"],
    );
    let mut b = b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
        property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
        .to_vec();
    for c in [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, f32::INFINITY, 0.0] {
        b.extend(c.to_le_bytes());
    }
    b.push(3);
    for i in [0i32, 1, 2] {
        b.extend(i.to_le_bytes());
    }
    expect_err("inf.ply", &b, &["non-finite", "vertex 2"]);
    let mut s = Vec::new();
    s.extend([0u8; 80]);
    s.extend(1u32.to_le_bytes());
    s.extend([0u8; 12]);
    for c in [0.0f32, 0.0, 0.0, f32::NAN, 0.0, 0.0, 0.0, 1.0, 0.0] {
        s.extend(c.to_le_bytes());
    }
    s.extend([0u8; 2]);
    expect_err("nan.stl", &s, &["non-finite"]);
}

#[test]
fn no_faces_and_all_degenerate() {
    expect_err("points.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\n", &["no faces"]);
    expect_err("nothing.obj", b"# only a comment\n", &["no vertices"]);
    expect_err("points.off", b"OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n", &["no faces"]);
    expect_err(
        "points.ply",
        b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n",
        &["no faces"],
    );
    expect_err(
        "edges.off",
        b"OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n1 2\n",
        &["no faces", "2 faces with fewer than 3"],
    );
    expect_err("emptyface.obj", b"v 0 0 0\nf\n", &["line 2", "no vertices"]);
    expect_err("flat.off", b"OFF\n3 2 0\n0 0 0\n1 0 0\n2 0 0\n3 0 1 2\n3 0 0 1\n", &["degenerate"]);
    expect_err("novertex.ply", b"ply\nformat ascii 1.0\nelement face 0\nend_header\n", &["vertex"]);
    expect_err(
        "noindices.ply",
        b"ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\nproperty float z\n\
          element face 1\nproperty list uchar int corners\nend_header\n0\n",
        &["vertex_indices"],
    );
    expect_err("binary.off", b"OFF BINARY\n", &["unsupported"]);
    expect_err("four.off", b"4OFF\n", &["unsupported"]);
}

// ------------------------------------------------------------ atomic write

#[test]
fn write_atomic_replaces_or_leaves_untouched() {
    let dir = TempDir::new("atomic");
    let p = dir.path("out.txt");
    write_atomic(&p, |w| w.write_all(b"first")).unwrap();
    assert_eq!(std::fs::read(&p).unwrap(), b"first");
    let err = write_atomic(&p, |w| {
        w.write_all(b"partial")?;
        Err(std::io::Error::other("simulated failure"))
    });
    assert!(err.is_err());
    assert_eq!(std::fs::read(&p).unwrap(), b"first", "a failed write leaves the old file");
    let names: Vec<_> = std::fs::read_dir(dir.dir()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(names, vec![std::ffi::OsString::from("out.txt")], "temporary file removed");
    write_atomic(&p, |w| w.write_all(b"second")).unwrap();
    assert_eq!(std::fs::read(&p).unwrap(), b"second");
    // A writer into a directory that does not exist fails cleanly.
    assert!(write_obj(&cube(), &dir.path("no/such/dir/x.obj")).is_err());
}

#[test]
fn obj_parser_errors_name_the_line() {
    // Five values after "v" pass the pre-scan but not tobj.
    expect_err("colour.obj", b"v 0 0 0\nv 1 0 0 1 2\nv 0 1 0\nf 1 2 3\n", &["line 2", "OBJ parse error", "color"]);
    // CRLF line endings and a trailing line without newline are fine.
    let dir = TempDir::new("crlf");
    let (m, _) = read_ok(&dir.write("crlf.obj", b"v 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nf 1 2 3"));
    assert_eq!(m.triangles(), &[[0, 1, 2]]);
}

#[test]
fn empty_ply_faces_warn() {
    let s = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
        element face 3\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n0\n3 0 1 2\n2 0 1\n";
    let dir = TempDir::new("plyempty");
    let (m, w) = read_ok(&dir.write("t.ply", s.as_bytes()));
    assert_eq!(m.triangles(), &[[0, 1, 2]]);
    assert!(has_warning(&w, "skipped 2 faces with fewer than 3 vertices"), "{w:?}");
}

/// Corrupted and truncated files of every format must give Ok or Err, never
/// a panic, a hang or a huge allocation.
#[test]
fn corrupted_files_never_panic() {
    let dir = TempDir::new("fuzz");
    let m = icosphere(0);
    type Writer = fn(&TriMesh, &Path) -> std::io::Result<()>;
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut rand = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        seed
    };
    for (name, write) in
        [("f.obj", write_obj as Writer), ("f.off", write_off), ("f.ply", write_ply), ("f.stl", write_stl)]
    {
        let p = dir.path(name);
        write(&m, &p).unwrap();
        let good = std::fs::read(&p).unwrap();
        for round in 0..300 {
            let mut b = good.clone();
            match round % 3 {
                0 => b.truncate(rand() as usize % b.len()),
                1 => {
                    for _ in 0..1 + rand() % 4 {
                        let i = rand() as usize % b.len();
                        b[i] = rand() as u8;
                    }
                }
                _ => {
                    // Digits and 0xff in the header region hit count fields.
                    let i = rand() as usize % b.len().min(200);
                    b[i] = if rand() % 2 == 0 { b'9' } else { 0xff };
                }
            }
            let q = dir.write(&format!("mut_{round}_{name}"), &b);
            let t = Instant::now();
            match read(&q) {
                Ok(_) => {}
                Err(e) => assert!(!e.to_string().contains('\n')),
            }
            assert!(t.elapsed() < Duration::from_secs(2), "{name} round {round} took {:?}", t.elapsed());
            let _ = std::fs::remove_file(&q);
        }
    }
}
