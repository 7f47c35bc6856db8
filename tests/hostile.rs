//! Hostile but valid meshes, one test each: what the pipeline must do with
//! them is a skeleton with finite coordinates and sane topology, or a clear
//! error; never a panic, never NaN.
//!
//! Most build on the shipped capsule (axis (−0.75, 0, 0)–(0.75, 0, 0),
//! radius 0.25), whose skeleton is checked by where it lies rather than by
//! comparison with the unmodified capsule's: even a rounding-level change
//! moves that skeleton by about 3% of the diagonal (see `properties.rs`).

mod support;

use glam::DVec3;
use rbfskel_mesh::TriMesh;
use rbfskel_pipeline::{PipelineError, Solver};
use rbfskel_skeleton::Skeleton;
use std::collections::HashMap;
use support::*;

const CAPSULE_A: DVec3 = DVec3::new(-0.75, 0.0, 0.0);
const CAPSULE_B: DVec3 = DVec3::new(0.75, 0.0, 0.0);
const CAPSULE_R: f64 = 0.25;

fn capsule() -> TriMesh {
    shape("capsule")
}

fn parts(m: &TriMesh) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    (m.positions().to_vec(), m.triangles().to_vec())
}

fn topo(s: &Skeleton) -> (usize, usize) {
    let st = s.stats();
    (st.components, st.loops)
}

/// Distance from `p` to the segment `a`–`b`, and where along it (0–1).
fn to_segment(p: DVec3, a: DVec3, b: DVec3) -> (f64, f64) {
    let t = ((p - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
    (p.distance(a + (b - a) * t), t)
}

/// Asserts that the whole skeleton lies within `tol` of the segments.
fn assert_within(what: &str, s: &Skeleton, segments: &[(DVec3, DVec3)], tol: f64) {
    for p in s.sample(0.2 * tol) {
        let d = segments.iter().map(|&(a, b)| to_segment(p, a, b).0).fold(f64::INFINITY, f64::min);
        assert!(d <= tol, "{what}: skeleton point {p} is {d:.3} from {segments:?}");
    }
}

/// Asserts that the skeleton's points within `tol` of the segment `a`–`b`
/// cover at least 70% of its length.
fn assert_covers(what: &str, s: &Skeleton, a: DVec3, b: DVec3, tol: f64) {
    let mut hit = [false; 100];
    for p in s.sample(0.2 * tol) {
        let (d, t) = to_segment(p, a, b);
        if d <= tol {
            hit[((t * 100.0) as usize).min(99)] = true;
        }
    }
    let covered = hit.iter().filter(|&&h| h).count();
    assert!(covered >= 70, "{what}: the skeleton covers only {covered}% of the axis {a}–{b}");
}

/// Asserts that the skeleton lies on the axis `a`–`b` of a capsule of radius
/// `r` (within a third of the radius) and covers at least 70% of it.
fn assert_on_axis(what: &str, s: &Skeleton, a: DVec3, b: DVec3, r: f64) {
    assert_within(what, s, &[(a, b)], r / 3.0);
    assert_covers(what, s, a, b, r / 3.0);
}

/// The pipeline's skeleton of `m` with the scalable solver, checked sane.
fn sane_pou(what: &str, m: &TriMesh) -> Skeleton {
    let out = pou(m);
    assert_sane(what, m, &out.skeleton);
    out.skeleton
}

/// Reflects `m` in the plane through `o` with unit normal `n` and appends
/// the copy, reversed so that it faces outward, sharing the vertices in
/// `shared` (which lie on the plane): the two touch exactly there.
fn glued_mirror(m: &TriMesh, o: DVec3, n: DVec3, shared: &[u32]) -> TriMesh {
    let reflect = |p: DVec3| p - 2.0 * (p - o).dot(n) * n;
    let (mut pos, mut tris) = parts(m);
    let mut map = vec![0u32; m.n_vertices()];
    for (i, &p) in m.positions().iter().enumerate() {
        if shared.contains(&(i as u32)) {
            map[i] = i as u32;
        } else {
            map[i] = pos.len() as u32;
            pos.push(reflect(p));
        }
    }
    tris.extend(m.triangles().iter().map(|t| [map[t[0] as usize], map[t[2] as usize], map[t[1] as usize]]));
    mesh(pos, tris)
}

#[test]
fn two_capsules_glued_along_an_edge() {
    // The cap edge facing (1, 1, 0) most: its plane touches the convex
    // capsule only there, so the mirror copy meets it in that edge alone.
    let m = capsule();
    let p = m.positions();
    let dir = DVec3::new(1.0, 1.0, 0.0).normalize();
    let et = rbfskel_mesh::EdgeTopology::of(&m);
    let score = |e: &[u32; 2]| ((p[e[0] as usize] + p[e[1] as usize]) * 0.5 - CAPSULE_B).normalize().dot(dir);
    let e = *et.edges.iter().max_by(|a, b| score(a).total_cmp(&score(b))).expect("edges");
    let faces: Vec<[u32; 3]> =
        m.triangles().iter().copied().filter(|t| t.contains(&e[0]) && t.contains(&e[1])).collect();
    let normal = |t: [u32; 3]| {
        let [a, b, c] = t.map(|i| p[i as usize]);
        (b - a).cross(c - a).normalize()
    };
    let n = (normal(faces[0]) + normal(faces[1])).normalize();
    let o = (p[e[0] as usize] + p[e[1] as usize]) * 0.5;
    let g = glued_mirror(&m, o, n, &e);
    let t = g.topology();
    assert_eq!((t.components, t.nonmanifold_edges, t.boundary_edges), (1, 1, 0), "{t:?}");

    let reflect = |q: DVec3| q - 2.0 * (q - o).dot(n) * n;
    let axes = [(CAPSULE_A, CAPSULE_B), (reflect(CAPSULE_A), reflect(CAPSULE_B))];
    // The scalable solver only: 10 000 constraints take the dense one a
    // minute.
    for solver in [Solver::Pou] {
        let s = run_solver(&g, solver).expect("runs").skeleton;
        let what = format!("edge-glued capsules, {solver:?}");
        assert_sane(&what, &g, &s);
        // On the two axes or on the way between them through the contact.
        let via = [axes[0], axes[1], (CAPSULE_B, o), (o, reflect(CAPSULE_B))];
        assert_within(&what, &s, &via, CAPSULE_R / 3.0);
        for (a, b) in axes {
            assert_covers(&what, &s, a, b, CAPSULE_R / 3.0);
        }
        assert!(topo(&s).0 <= 2, "{what}: {:?}", s.stats());
    }
}

#[test]
fn two_capsules_glued_at_a_vertex() {
    // Tip to tip through the vertex of largest x: one straight line.
    let m = capsule();
    let tip = (0..m.n_vertices()).max_by(|&a, &b| m.positions()[a].x.total_cmp(&m.positions()[b].x)).expect("vertices");
    let o = m.positions()[tip];
    let g = glued_mirror(&m, o, DVec3::X, &[tip as u32]);
    assert_eq!(g.topology().components, 1);
    let far = DVec3::new(2.0 * o.x, 0.0, 0.0);
    let axes = [(CAPSULE_A, CAPSULE_B), (far - CAPSULE_B, far - CAPSULE_A)];
    let what = "vertex-glued capsules";
    let s = sane_pou(what, &g);
    // One straight line through both and the contact.
    assert_within(what, &s, &[(axes[0].0, axes[1].1)], CAPSULE_R / 3.0);
    for (a, b) in axes {
        assert_covers(what, &s, a, b, CAPSULE_R / 3.0);
    }
    assert_eq!(topo(&s).1, 0, "{:?}", s.stats());
}

/// Reverses the faces `pick` chooses, by a deterministic pseudo-random draw.
fn with_flipped(m: &TriMesh, fraction: f64, seed: u64) -> TriMesh {
    let mut state = seed;
    let (pos, tris) = parts(m);
    let tris = tris
        .into_iter()
        .map(|t| {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            if ((state >> 11) as f64 / (1u64 << 53) as f64) < fraction {
                [t[0], t[2], t[1]]
            } else {
                t
            }
        })
        .collect();
    mesh(pos, tris)
}

#[test]
fn randomly_flipped_faces_are_reoriented_consistently() {
    // Expected: the pipeline restores one winding (the majority's, then
    // outward), so the skeleton is exactly that of the intact mesh.
    let m = shape("bent_tube");
    let want = pou(&m).skeleton;
    for fraction in [0.3, 0.7] {
        let f = with_flipped(&m, fraction, 42);
        assert_ne!(f, m);
        let out = pou(&f);
        assert_eq!(out.skeleton, want, "{fraction} of the faces flipped");
        assert!(out.report.warnings.iter().any(|w| w.contains("reversed")), "{:?}", out.report.warnings);
    }
}

#[test]
fn zero_area_triangles_are_dropped_or_harmless() {
    // Through the reader: a copy of a vertex (welded back) and faces that
    // repeat a vertex, which the reader drops with a warning.
    let m = capsule();
    let mut off = rbfskel_shapes::off_string(&m);
    let (nv, nf) = (m.n_vertices(), m.triangles().len());
    off = off.replacen(&format!("{nv} {nf} 0"), &format!("{} {} 0", nv + 1, nf + 3), 1);
    let p0 = m.positions()[0];
    let (head, faces) = off.split_at(off.find("\n3 ").expect("faces") + 1);
    let off = format!("{head}{} {} {}\n{faces}3 0 {nv} 1\n3 5 5 6\n3 7 8 7\n", p0.x, p0.y, p0.z);
    let dir = TempDir::new("hostile");
    let path = dir.join("degenerate.off");
    std::fs::write(&path, off).expect("writes");
    let (read, warnings) = rbfskel_mesh::read(&path).expect("reads");
    assert!(warnings.iter().any(|w| w.0.contains("degenerate")), "{warnings:?}");
    assert_eq!(read.triangles().len(), nf);
    let s = sane_pou("degenerate faces via the reader", &read);
    assert_on_axis("degenerate faces via the reader", &s, CAPSULE_A, CAPSULE_B, CAPSULE_R);

    // Built directly: every 7th edge split at its midpoint, one side into
    // two triangles and the other closed by the flat triangle (m, a, b),
    // which is dropped when exactly flat (leaving a crack of zero width) and
    // kept as a sliver of area ~1e-17 otherwise.
    let (mut pos, tris) = parts(&m);
    let mut owner: HashMap<[u32; 2], usize> = HashMap::new();
    for (k, t) in tris.iter().enumerate() {
        for j in 0..3 {
            owner.insert([t[j], t[(j + 1) % 3]], k);
        }
    }
    let mut out = Vec::new();
    let mut used = vec![false; tris.len()];
    for (k, t) in tris.iter().enumerate() {
        let (a, b, c) = (t[0], t[1], t[2]);
        if k % 7 == 0 && !used[k] && !used[owner[&[b, a]]] {
            used[k] = true;
            used[owner[&[b, a]]] = true;
            let mid = pos.len() as u32;
            pos.push((pos[a as usize] + pos[b as usize]) * 0.5);
            out.extend([[a, mid, c], [mid, b, c], [mid, a, b]]);
            out.push(tris[owner[&[b, a]]]);
        }
    }
    out.extend(tris.iter().enumerate().filter(|(k, _)| !used[*k]).map(|(_, t)| *t));
    let (sliver, dropped) = TriMesh::new(pos, out.iter().map(|t| t.map(u64::from)).collect()).expect("valid");
    assert!(sliver.triangles().len() + dropped == out.len());
    let s = sane_pou("sliver triangles", &sliver);
    assert_on_axis("sliver triangles", &s, CAPSULE_A, CAPSULE_B, CAPSULE_R);
}

#[test]
fn duplicate_faces_do_not_disturb_the_skeleton() {
    // TriMesh::new keeps them (the reader would drop them): every 10th face
    // twice more, once reversed, so those edges are non-manifold.
    let m = capsule();
    let (pos, mut tris) = parts(&m);
    for k in (0..m.triangles().len()).step_by(10) {
        let t = tris[k];
        tris.push(t);
        tris.push([t[0], t[2], t[1]]);
    }
    let d = mesh(pos, tris);
    assert!(d.topology().nonmanifold_edges > 0);
    let s = sane_pou("duplicate faces", &d);
    assert_on_axis("duplicate faces", &s, CAPSULE_A, CAPSULE_B, CAPSULE_R);
    assert_eq!(topo(&s), (1, 0), "{:?}", s.stats());
}

#[test]
fn isolated_vertices_are_ignored() {
    // Inside the shape (where a patch of their own would bend the field)
    // and outside (which shrank the shape in the cube when the
    // normalisation used every vertex).
    let m = capsule();
    let (mut pos, tris) = parts(&m);
    let n = pos.len();
    pos.extend([DVec3::ZERO, DVec3::new(0.5, 0.1, 0.0), DVec3::new(-0.3, -0.1, 0.05), DVec3::new(8.0, 3.0, -2.0)]);
    let iso = mesh(pos, tris);
    let s = sane_pou("isolated vertices", &iso);
    assert_on_axis("isolated vertices", &s, CAPSULE_A, CAPSULE_B, CAPSULE_R);
    assert!(s.correspondence[n..].iter().all(Option::is_none), "isolated vertices map to no node");
    assert_eq!(topo(&s), (1, 0), "{:?}", s.stats());
}

#[test]
fn mesh_with_holes_gives_a_skeleton_on_the_axis() {
    // One end cap cut off and a hole in the side.
    let m = capsule();
    let (pos, tris) = parts(&m);
    let tris: Vec<[u32; 3]> = tris
        .into_iter()
        .filter(|t| {
            let c = (pos[t[0] as usize] + pos[t[1] as usize] + pos[t[2] as usize]) / 3.0;
            c.x <= 0.85 && !((c.y - 0.25).abs() < 0.05 && c.x.abs() < 0.1)
        })
        .collect();
    let h = mesh(pos, tris);
    assert!(h.topology().boundary_edges > 0);
    let s = sane_pou("capsule with holes", &h);
    // The tube is intact up to x = 0.85, so its axis runs to the old cap's
    // centre; near the opening the skeleton may end anywhere on it.
    assert_on_axis("capsule with holes", &s, CAPSULE_A, CAPSULE_B, CAPSULE_R);
    assert_eq!(topo(&s), (1, 0), "{:?}", s.stats());
}

#[test]
fn components_of_very_different_sizes() {
    // A capsule and one a hundredth its size beside it: the big one keeps
    // its skeleton; the small one, below the method's resolution, may get a
    // few nodes of its own but nothing elsewhere.
    let m = capsule();
    let (mut pos, mut tris) = parts(&m);
    let base = pos.len() as u32;
    let at = DVec3::new(1.5, 0.0, 0.0);
    pos.extend(m.positions().iter().map(|&p| p * 0.01 + at));
    tris.extend(m.triangles().iter().map(|t| t.map(|i| i + base)));
    let two = mesh(pos, tris);
    let what = "big and tiny capsules";
    let s = sane_pou(what, &two);
    // The small capsule is 0.02 long: anything of its own lies within a few
    // of its radii (0.0025) of its axis.
    let (big, tiny) = ((CAPSULE_A, CAPSULE_B), (at + CAPSULE_A * 0.01, at + CAPSULE_B * 0.01));
    for p in s.sample(0.01) {
        let (db, dt) = (to_segment(p, big.0, big.1).0, to_segment(p, tiny.0, tiny.1).0);
        assert!(db <= CAPSULE_R / 3.0 || dt <= 0.01, "{what}: point {p} is on neither capsule's axis");
    }
    assert_covers(what, &s, big.0, big.1, CAPSULE_R / 3.0);
    let (c, _) = topo(&s);
    assert!((1..=2).contains(&c), "{what}: {:?}", s.stats());
    eprintln!("{what}: {:?}", s.stats());
}

/// A box centred at the origin with sides `size`, its faces cut into
/// `n[axis]` steps along each axis, closed and facing outward.
fn box_mesh(size: DVec3, n: [u32; 3]) -> TriMesh {
    let mut index: HashMap<[u32; 3], u32> = HashMap::new();
    let mut pos: Vec<DVec3> = Vec::new();
    let mut vid = |c: [u32; 3], pos: &mut Vec<DVec3>| -> u32 {
        *index.entry(c).or_insert_with(|| {
            let f = DVec3::new(c[0] as f64 / n[0] as f64, c[1] as f64 / n[1] as f64, c[2] as f64 / n[2] as f64);
            pos.push((f - 0.5) * size);
            pos.len() as u32 - 1
        })
    };
    let mut tris = Vec::new();
    for axis in 0..3 {
        let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
        for side in [0, n[axis]] {
            for a in 0..n[u] {
                for b in 0..n[v] {
                    let corner = |da: u32, db: u32| {
                        let mut c = [0u32; 3];
                        c[axis] = side;
                        c[u] = a + da;
                        c[v] = b + db;
                        c
                    };
                    // e_u × e_v = e_axis: counter-clockwise in (u, v) faces +axis.
                    let q = [corner(0, 0), corner(1, 0), corner(1, 1), corner(0, 1)].map(|c| vid(c, &mut pos));
                    if side == 0 {
                        tris.extend([[q[0], q[2], q[1]], [q[0], q[3], q[2]]]);
                    } else {
                        tris.extend([[q[0], q[1], q[2]], [q[0], q[2], q[3]]]);
                    }
                }
            }
        }
    }
    mesh(pos, tris)
}

#[test]
fn nearly_flat_sheet_gives_a_flat_skeleton_or_a_clear_error() {
    // 1 × 1 × 0.01: its medial axis is a surface, not a curve. A skeleton
    // must at least lie in the sheet; giving up must say so clearly.
    let b = box_mesh(DVec3::new(1.0, 1.0, 0.01), [36, 36, 1]);
    let t = b.topology();
    assert_eq!((t.components, t.closed), (1, true), "{t:?}");
    assert!(b.signed_volume_of(0..b.triangles().len()) > 0.0, "box faces outward");
    for solver in [Solver::Pou] {
        match run_solver(&b, solver) {
            Ok(out) => {
                let what = format!("thin sheet, {solver:?}");
                assert_sane(&what, &b, &out.skeleton);
                for p in &out.skeleton.nodes {
                    assert!(p.z.abs() <= 0.005 + 0.01 && p.x.abs() <= 0.51 && p.y.abs() <= 0.51, "{what}: node {p}");
                }
            }
            Err(e) => assert_clear(&e),
        }
    }
}

/// A clear error: one line, with advice on what to try (the CLI words it
/// as flags).
fn assert_clear(e: &PipelineError) {
    let msg = e.to_string();
    assert!(!msg.contains('\n'), "{msg}");
    assert_ne!(e.advice(), rbfskel_pipeline::Advice::None, "no advice for {msg:?}");
}

#[test]
fn single_tetrahedron_gives_a_clear_error_or_a_point_inside() {
    let v = DVec3::new;
    let tet = mesh(
        vec![v(1., 1., 1.), v(1., -1., -1.), v(-1., 1., -1.), v(-1., -1., 1.)],
        vec![[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]],
    );
    for solver in [Solver::Pou, Solver::Dense] {
        match run_solver(&tet, solver) {
            Ok(out) => {
                assert_sane("tetrahedron", &tet, &out.skeleton);
                assert!(out.skeleton.nodes.iter().all(|p| p.abs().max_element() < 1.0), "{:?}", out.skeleton.nodes);
            }
            Err(e) => {
                assert!(
                    matches!(e, PipelineError::Field(_) | PipelineError::NothingConverged { .. }),
                    "{solver:?}: {e}"
                );
                assert_clear(&e);
            }
        }
    }
}

/// `bent_tube` moved by `f`: its skeleton must move the same way, within
/// 3% of the diagonal.
fn assert_moves_with(what: &str, f: impl Fn(DVec3) -> DVec3) {
    let m = shape("bent_tube");
    let want = moved_skeleton(&pou(&m).skeleton, &f);
    let moved = moved(&m, &f);
    let got = sane_pou(what, &moved);
    let d = moved.diagonal();
    let h = skeleton_distance(&got, &want, 0.005 * d);
    assert!(h <= 0.03 * d, "{what}: moved by {:.4} of the diagonal", h / d);
    assert_eq!(topo(&got), topo(&want), "{what}");
}

#[test]
fn coordinates_around_1e6() {
    assert_moves_with("offset by 1e6", |p| p + DVec3::new(1e6, -2e6, 3e6));
}

#[test]
fn coordinates_around_1e_minus_6() {
    assert_moves_with("scaled by 1e-6", |p| p * 1e-6);
    assert_moves_with("scaled by 1e-6 and offset by 1e-5", |p| p * 1e-6 + DVec3::splat(1e-5));
}

#[test]
fn a_far_isolated_vertex_does_not_change_the_skeleton() {
    // The normalisation used every vertex, so a stray one a million units
    // away shrank the capsule to a point in cube units. Now the surface's
    // cube coordinates are bit for bit those of the capsule alone, so its
    // skeleton can be compared directly despite its sensitivity to
    // rounding (see the module comment).
    let m = capsule();
    let want = pou(&m).skeleton;
    let (mut pos, tris) = parts(&m);
    pos.push(DVec3::new(1e6, -4e5, 2e5));
    let stray = mesh(pos, tris);
    let got = sane_pou("far isolated vertex", &stray);
    assert_eq!(got.correspondence.last(), Some(&None), "the stray vertex maps to no node");
    let d = m.diagonal();
    let h = skeleton_distance(&got, &want, 0.005 * d);
    assert!(h <= 1e-9 * d, "far isolated vertex: moved by {:.2e} of the diagonal", h / d);
    assert_eq!(topo(&got), topo(&want));
}

#[test]
fn coordinates_around_1e100_and_1e_minus_100() {
    // Cross products of edges (areas, normals) and the fourth powers in the
    // closest-point search overflowed or underflowed here: radii came out
    // infinite at 1e100.
    assert_moves_with("scaled by 1e100", |p| p * 1e100);
    assert_moves_with("scaled by 1e100 and offset by 3e100", |p| p * 1e100 + DVec3::new(3e100, 0.0, -1e100));
    assert_moves_with("scaled by 1e-100", |p| p * 1e-100);
    // Built directly, an exactly flat face is still recognised and dropped;
    // at 1e160 its cross product was inf − inf = NaN, which is not zero, so
    // it was kept.
    let (mut pos, mut tris) = parts(&shape("bent_tube").map_positions(|p| p * 1e160));
    let n = pos.len() as u32;
    pos.extend([DVec3::ZERO, DVec3::splat(1e160), DVec3::splat(2e160)]);
    tris.push([n, n + 1, n + 2]);
    let (m, dropped) = TriMesh::new(pos, tris.iter().map(|t| t.map(u64::from)).collect()).expect("valid");
    assert_eq!((dropped, m.triangles().len()), (1, tris.len() - 1));
}

#[test]
fn a_file_at_1e100_gives_an_error_naming_it() {
    // The readers refuse coordinates beyond MAX_COORDINATE (stages in input
    // units square distances), with the file and the vertex in the message.
    let m = capsule().map_positions(|p| p * 1e100);
    let dir = TempDir::new("hostile");
    let path = dir.join("huge.off");
    std::fs::write(&path, rbfskel_shapes::off_string(&m)).expect("writes");
    let msg = rbfskel_mesh::read(&path).expect_err("refused").to_string();
    assert!(msg.contains("huge.off") && msg.contains("coordinate beyond") && !msg.contains('\n'), "{msg}");
}
