//! What the fuzz targets check, shared with `tests/fuzz_corpus.rs` (which
//! includes this file as a module) so that `cargo test` replays the corpus
//! with exactly the fuzzers' assertions and without cargo-fuzz.
//!
//! Only `glam` and the `rbfskel` facade are used, because both the fuzz
//! crate and the main crate's tests can name them.

use glam::DVec3;
use rbfskel_mesh::TriMesh;
use rbfskel_pipeline::{self as pipeline, NoProgress, Params, Solver};
use rbfskel_skeleton::Skeleton;
use std::path::Path;

/// Largest mesh the pipeline target also runs through the dense solver:
/// beyond it the O(n³) fit would slow the fuzzer down for no new paths.
pub const DENSE_MAX_VERTICES: usize = 60;

/// Reads `data` as a mesh file with extension `ext` and asserts the reader's
/// contract: no panic (the caller is the fuzzer), a valid mesh on success, a
/// single-line message naming the file on failure, single-line warnings.
pub fn check_read(data: &[u8], ext: &str) {
    let name = format!("fuzz.{ext}");
    match rbfskel_mesh::read_bytes(data, ext, Path::new(&name)) {
        Ok((mesh, warnings)) => {
            check_mesh(&mesh);
            for w in &warnings {
                assert!(!w.0.contains('\n'), "multi-line warning: {w:?}");
            }
        }
        Err(e) => {
            let msg = e.to_string();
            assert!(!msg.contains('\n'), "multi-line error: {msg:?}");
            assert!(msg.starts_with(&name), "error does not name the file: {msg:?}");
        }
    }
}

/// The invariants [`TriMesh`] promises.
pub fn check_mesh(mesh: &TriMesh) {
    let p = mesh.positions();
    assert!(!mesh.triangles().is_empty(), "a mesh without triangles");
    assert!(p.iter().all(|q| q.is_finite()), "non-finite vertex");
    for t in mesh.triangles() {
        assert!(t.iter().all(|&i| (i as usize) < p.len()), "index out of range in {t:?}");
        assert!(t[0] != t[1] && t[1] != t[2] && t[0] != t[2], "repeated vertex in {t:?}");
        // Judged at unit size, as TriMesh promises: an unscaled cross
        // product underflows for tiny but real triangles.
        let [a, b, c] = t.map(|i| p[i as usize]);
        assert!(rbfskel_mesh::triangle_has_area([a, b, c]), "zero-area triangle {t:?}");
    }
}

/// Decodes a tiny mesh from `data` (see [`mesh_from_bytes`]) and runs the
/// pipeline on it with the scalable solver and, when small enough, the dense
/// one. Errors are fine; panics, NaN and nonsense output are not.
pub fn check_pipeline(data: &[u8]) {
    let Some(mesh) = mesh_from_bytes(data) else {
        return;
    };
    let dense = mesh.n_vertices() <= DENSE_MAX_VERTICES;
    for solver in [Solver::Pou, Solver::Dense] {
        if solver == Solver::Dense && !dense {
            continue;
        }
        let mut params = Params::with_solver(solver);
        // The decoded meshes are a few dozen vertices over the whole cube,
        // so the low-poly resampling would turn each into thousands and the
        // fuzzer (and the dense solve) would crawl; the stages are fuzzed at
        // the mesh's own sampling, and the resampling is tested on its own
        // (rbfskel_mesh::refine, tests/low_poly.rs).
        params.fit.max_edge = f64::MAX;
        // The same for the thin retry's resampling: a few hundred vertices
        // still take its path.
        params.thin_retry_max_vertices = Some(500);
        // And the points sampled on thin sheets.
        params.fit.thin_sample_max_points = 500;
        // And the split across thin parts.
        params.fit.thin_split_max_triangles = 200;
        if let Ok(out) = pipeline::run(&mesh, &params, &NoProgress) {
            check_skeleton(&mesh, &out.skeleton);
        }
    }
}

/// What every skeleton the pipeline returns must satisfy.
pub fn check_skeleton(mesh: &TriMesh, s: &Skeleton) {
    let n = s.nodes.len();
    assert!(s.nodes.iter().all(|p| p.is_finite()), "non-finite node");
    assert!(s.radius.len() == n && s.radius.iter().all(|r| r.is_finite() && *r >= 0.0), "bad radii");
    assert!(s.edges.iter().all(|e| e[0] < e[1] && (e[1] as usize) < n), "bad edge");
    assert!(s.edges.windows(2).all(|w| w[0] < w[1]), "edges not sorted and unique");
    assert_eq!(s.correspondence.len(), mesh.n_vertices(), "correspondence length");
    assert!(s.correspondence.iter().flatten().all(|&c| (c as usize) < n), "correspondence out of range");
    // Nodes come from ascents inside the shape and snakes between them; one
    // diagonal beyond the box is far more slack than any sane result needs,
    // so only a blow-up trips it.
    let (lo, hi) = mesh.bounds();
    let d = (hi - lo).length();
    assert!(
        s.nodes.iter().all(|p| p.cmpge(lo - d).all() && p.cmple(hi + d).all()),
        "node far outside the mesh's bounding box"
    );
}

/// A cursor over the fuzzer's bytes that yields zeros once they run out, so
/// every input decodes to something.
struct Bytes<'a> {
    data: &'a [u8],
    pos: usize,
}

impl Bytes<'_> {
    fn next(&mut self) -> u8 {
        let b = self.data.get(self.pos).copied().unwrap_or(0);
        self.pos += 1;
        b
    }
    fn done(&self) -> bool {
        self.pos >= self.data.len()
    }
    /// A value in [−1, 1).
    fn signed(&mut self) -> f64 {
        self.next() as i8 as f64 / 128.0
    }
}

/// Decodes a small mesh. The first byte picks a family, so the fuzzer
/// reaches both valid closed shapes (where the pipeline's real work happens)
/// and arbitrary triangle soups:
///
/// * 0: a soup of 4–60 vertices and up to 200 triangles;
/// * 1: a perturbed, stretched, scaled and moved closed polyhedron with
///   some faces flipped or dropped;
/// * 2: two such polyhedra of different sizes side by side;
/// * 3: a polyhedron with duplicated faces and isolated vertices.
///
/// `None` when the result is not a valid [`TriMesh`].
pub fn mesh_from_bytes(data: &[u8]) -> Option<TriMesh> {
    let mut b = Bytes { data, pos: 0 };
    let (pos, tris) = match b.next() % 4 {
        0 => {
            let n = 4 + (b.next() % 57) as usize;
            let pos: Vec<DVec3> = (0..n).map(|_| DVec3::new(b.signed(), b.signed(), b.signed())).collect();
            let mut tris = Vec::new();
            while !b.done() && tris.len() < 200 {
                tris.push([b.next(), b.next(), b.next()].map(|i| (i as usize % n) as u64));
            }
            (pos, tris)
        }
        1 => polyhedron(&mut b),
        2 => {
            let (mut pos, mut tris) = polyhedron(&mut b);
            let (p2, t2) = polyhedron(&mut b);
            let rel = [1.0, 0.1, 0.01][b.next() as usize % 3];
            let (lo, hi) = bounds(&pos);
            let (lo2, _) = bounds(&p2);
            let size = (hi - lo).max_element();
            let base = pos.len() as u64;
            pos.extend(p2.iter().map(|&q| (q - lo2) * rel + DVec3::new(hi.x + 0.1 * size, lo.y, lo.z)));
            tris.extend(t2.iter().map(|t| t.map(|i| i + base)));
            (pos, tris)
        }
        _ => {
            let (mut pos, mut tris) = polyhedron(&mut b);
            let n_dup = b.next() as usize % 8;
            for k in 0..n_dup.min(tris.len()) {
                let t = tris[(k * 7) % tris.len()];
                tris.push(if k % 2 == 0 { t } else { [t[0], t[2], t[1]] });
            }
            let (lo, hi) = bounds(&pos);
            for _ in 0..b.next() % 4 {
                let f = DVec3::new(b.next() as f64, b.next() as f64, b.next() as f64) / 255.0;
                pos.push(lo + (hi - lo) * f);
            }
            (pos, tris)
        }
    };
    TriMesh::new(pos, tris).ok().map(|(m, _)| m)
}

fn bounds(p: &[DVec3]) -> (DVec3, DVec3) {
    p.iter().fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), &q| (lo.min(q), hi.max(q)))
}

/// A closed, outward-oriented polyhedron chosen and deformed by the bytes.
fn polyhedron(b: &mut Bytes) -> (Vec<DVec3>, Vec<[u64; 3]>) {
    let (mut pos, tris) = base_polyhedron(b.next() % 6);
    let stretch = DVec3::new(b.next() as f64, b.next() as f64, b.next() as f64).map(|v| (v / 255.0 * 8.0 - 4.0).exp2());
    let scale = 10f64.powi((b.next() % 13) as i32 - 6);
    let o = b.next();
    let offset = if o & 1 == 1 { DVec3::splat(10f64.powi(((o >> 1) % 8) as i32)) } else { DVec3::ZERO };
    let amp = 0.3 * (b.next() as f64 / 255.0);
    for p in &mut pos {
        let d = DVec3::new(b.signed(), b.signed(), b.signed()) * amp;
        *p = (*p + d) * stretch * scale + offset;
    }
    let mut out = Vec::with_capacity(tris.len());
    for t in tris {
        let f = b.next();
        if f & 6 == 6 {
            continue;
        }
        out.push(if f & 1 == 1 { [t[0], t[2], t[1]] } else { t }.map(u64::from));
    }
    (pos, out)
}

/// Tetrahedron, octahedron, cube, icosahedron and the icosahedron subdivided
/// once and twice (12, 42, 162 vertices), counter-clockwise from outside.
fn base_polyhedron(which: u8) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let v = DVec3::new;
    match which {
        0 => (
            vec![v(1., 1., 1.), v(1., -1., -1.), v(-1., 1., -1.), v(-1., -1., 1.)],
            vec![[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]],
        ),
        1 => (
            vec![v(1., 0., 0.), v(-1., 0., 0.), v(0., 1., 0.), v(0., -1., 0.), v(0., 0., 1.), v(0., 0., -1.)],
            vec![[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]],
        ),
        2 => {
            let pos = (0..8).map(|i| v((i & 1) as f64, (i >> 1 & 1) as f64, (i >> 2 & 1) as f64) * 2.0 - 1.0).collect();
            let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
            (pos, quads.iter().flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]).collect())
        }
        k => {
            let t = (1.0 + 5f64.sqrt()) / 2.0;
            let mut pos: Vec<DVec3> = [
                v(-1., t, 0.),
                v(1., t, 0.),
                v(-1., -t, 0.),
                v(1., -t, 0.),
                v(0., -1., t),
                v(0., 1., t),
                v(0., -1., -t),
                v(0., 1., -t),
                v(t, 0., -1.),
                v(t, 0., 1.),
                v(-t, 0., -1.),
                v(-t, 0., 1.),
            ]
            .iter()
            .map(|p| p.normalize())
            .collect();
            let mut tris: Vec<[u32; 3]> = vec![
                [0, 11, 5],
                [0, 5, 1],
                [0, 1, 7],
                [0, 7, 10],
                [0, 10, 11],
                [1, 5, 9],
                [5, 11, 4],
                [11, 10, 2],
                [10, 7, 6],
                [7, 1, 8],
                [3, 9, 4],
                [3, 4, 2],
                [3, 2, 6],
                [3, 6, 8],
                [3, 8, 9],
                [4, 9, 5],
                [2, 4, 11],
                [6, 2, 10],
                [8, 6, 7],
                [9, 8, 1],
            ];
            for _ in 3..k {
                let mut mid = std::collections::HashMap::new();
                let mut split = |a: u32, b: u32, pos: &mut Vec<DVec3>| {
                    *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                        pos.push(((pos[a as usize] + pos[b as usize]) * 0.5).normalize());
                        pos.len() as u32 - 1
                    })
                };
                let mut next = Vec::with_capacity(tris.len() * 4);
                for [a, b, c] in tris {
                    let (ab, bc, ca) = (split(a, b, &mut pos), split(b, c, &mut pos), split(c, a, &mut pos));
                    next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
                }
                tris = next;
            }
            (pos, tris)
        }
    }
}
