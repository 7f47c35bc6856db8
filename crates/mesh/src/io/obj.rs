//! OBJ reader: `tobj` does the parsing and triangulation; a light pre-scan
//! of our own supplies what `tobj` does not.
//!
//! `tobj` renumbers vertices per model in order of first use and drops
//! unused ones, so its output alone would neither keep a file's vertex
//! numbering nor join models that share vertices. The pre-scan reads the `v`
//! lines in file order; `tobj`'s positions, parsed by the same `f64` parser,
//! map back to them bit for bit. The pre-scan also validates every face index
//! first, which gives errors with line numbers and keeps hostile indices away
//! from `tobj`'s unchecked index arithmetic (which can overflow).

use super::{mismatch, parse_coord, quote, sniff, MeshErrorKind, Soup};
use glam::DVec3;
use rustc_hash::FxHashMap;
use std::io::{self, BufRead, Read};

fn syntax(line: usize, msg: impl Into<String>) -> MeshErrorKind {
    MeshErrorKind::Syntax { line, msg: msg.into() }
}

/// A `BufRead` over memory that remembers how far the parser got, to turn
/// `tobj`'s position-less errors into line numbers.
struct Counting<'a> {
    data: &'a [u8],
    pos: usize,
}

impl Read for Counting<'_> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let n = buf.len().min(self.data.len() - self.pos);
        buf[..n].copy_from_slice(&self.data[self.pos..self.pos + n]);
        self.pos += n;
        Ok(n)
    }
}

impl BufRead for Counting<'_> {
    fn fill_buf(&mut self) -> io::Result<&[u8]> {
        Ok(&self.data[self.pos..])
    }
    fn consume(&mut self, amt: usize) {
        self.pos = (self.pos + amt).min(self.data.len());
    }
}

impl Counting<'_> {
    /// The line last handed to the parser (it reads one line at a time).
    fn line(&self) -> usize {
        let done = &self.data[..self.pos];
        let n = done.iter().filter(|&&b| b == b'\n').count();
        n + usize::from(done.last().is_some_and(|&b| b != b'\n'))
    }
}

/// Counts of the three indexable kinds of OBJ data.
#[derive(Clone, Copy, Default)]
struct Counts {
    v: usize,
    vt: usize,
    vn: usize,
}

/// Checks one `f` entry `v`, `v/vt`, `v//vn` or `v/vt/vn` against the data
/// declared so far (relative indices) or in the whole file (absolute ones).
fn check_ref(tok: &str, line: usize, face: u64, so_far: Counts, total: Counts) -> Result<(), MeshErrorKind> {
    // Split without a vector per token: a large scan has millions.
    let mut all = [""; 3];
    let mut n = 0;
    for part in tok.split('/') {
        if n < all.len() {
            all[n] = part;
        }
        n += 1;
    }
    // A trailing slash ("7/", "4/4/") is not OBJ (v, v/vt, v/vt/vn, v//vn),
    // and tobj 4.0.5 reads its empty index as usize::MAX and overflows on it
    // (found by CI's fuzzing): refused here.
    if n > 3 || all[0].is_empty() || (n > 1 && all[n - 1].is_empty()) {
        return Err(syntax(line, format!("malformed face vertex {}", quote(tok))));
    }
    let parts = &all[..n];
    let kinds =
        [(so_far.v, total.v, "vertex"), (so_far.vt, total.vt, "texture coordinate"), (so_far.vn, total.vn, "normal")];
    for (k, part) in parts.iter().enumerate() {
        if part.is_empty() {
            continue;
        }
        let x: i64 = part.parse().map_err(|_| syntax(line, format!("malformed face index {}", quote(tok))))?;
        let (before, all, what) = kinds[k];
        let ok = match x {
            0 => return Err(syntax(line, format!("{what} index 0 in {} (OBJ indices start at 1)", quote(tok)))),
            x if x < 0 => x.unsigned_abs() <= before as u64,
            x => x as u64 <= all as u64,
        };
        if !ok {
            if k == 0 {
                return Err(MeshErrorKind::IndexOutOfRange {
                    face,
                    index: x,
                    n_vertices: all as u64,
                    line: Some(line),
                });
            }
            return Err(syntax(line, format!("{what} index {x} out of range ({all} defined)")));
        }
    }
    Ok(())
}

/// Parses an OBJ file into a soup (all models in one, vertex numbering as
/// in the file).
pub(crate) fn parse(data: &[u8]) -> Result<Soup, MeshErrorKind> {
    if data[..data.len().min(4096)].contains(&0) {
        return Err(mismatch("OBJ", data, "the content is binary, not OBJ text"));
    }
    if sniff(data).is_some_and(|s| s != "an OBJ file") {
        return Err(mismatch("OBJ", data, "the content is not OBJ text"));
    }
    // Invalid UTF-8 (Latin-1 names and comments) is replaced rather than
    // refused; only numbers matter here and they are ASCII.
    let text = String::from_utf8_lossy(data);

    let mut total = Counts::default();
    let mut other_lines = false;
    for line in text.lines() {
        match line.split_whitespace().next() {
            Some("v") => total.v += 1,
            Some("vt") => total.vt += 1,
            Some("vn") => total.vn += 1,
            Some("f") | None => {}
            Some(_) => other_lines = true,
        }
    }
    if total.v > u32::MAX as usize {
        return Err(crate::InvalidMesh::TooManyVertices(total.v).into());
    }

    let mut soup = Soup::default();
    soup.positions.reserve_exact(total.v);
    let mut so_far = Counts::default();
    let mut face = 0u64;
    for (ln, line) in text.lines().enumerate() {
        let ln = ln + 1;
        let mut w = line.split_whitespace();
        match w.next() {
            Some("v") => {
                // At most the five fields that matter, without a vector per
                // line: a 144 MB scan has millions of these.
                let mut c = [""; 5];
                let mut n = 0;
                for t in w {
                    if n < c.len() {
                        c[n] = t;
                    }
                    n += 1;
                }
                if n < 3 {
                    return Err(syntax(ln, format!("a vertex needs 3 coordinates, found {n}")));
                }
                let mut p = DVec3::new(parse_coord(c[0], ln)?, parse_coord(c[1], ln)?, parse_coord(c[2], ln)?);
                // A lone fourth value is the homogeneous weight; tobj divides
                // by it, so the mapping below must too.
                if n == 4 {
                    let wt = parse_coord(c[3], ln)?;
                    if wt == 0.0 {
                        return Err(syntax(ln, "vertex weight w is 0"));
                    }
                    p /= wt;
                }
                soup.positions.push(p);
                so_far.v += 1;
            }
            Some("vt") => so_far.vt += 1,
            Some("vn") => so_far.vn += 1,
            Some("l") => soup.polylines += 1,
            Some("f") => {
                let mut n = 0;
                for tok in w {
                    check_ref(tok, ln, face, so_far, total)?;
                    n += 1;
                }
                if n == 0 {
                    return Err(syntax(ln, "face with no vertices"));
                }
                if n < 3 {
                    soup.short_faces += 1;
                }
                face += 1;
            }
            _ => {}
        }
    }

    // The update is needless only until another crate enables tobj's
    // `merging` or `reordering` feature, which add fields.
    #[allow(clippy::needless_update)]
    let opts = tobj::LoadOptions {
        // A single index would split vertices at UV and normal seams.
        single_index: false,
        // Polygons come whole (`face_arities`), so that `Soup::push_polygon`
        // triangulates them as for the other formats: tobj fans every
        // polygon, a concave one too.
        triangulate: false,
        // One- and two-vertex faces are counted by the pre-scan and skipped.
        ignore_points: true,
        ignore_lines: true,
        ..Default::default()
    };
    // tobj is handed only the statements checked above (v, vt, vn, f); the
    // rest become blank lines, so its line numbers stay ours. It reads an
    // `l` polyline of three or more points as a triangle (a polyline is not
    // surface) and without the checks `f` gets: `l 1/-9 2 3` overflowed its
    // texture index arithmetic (found by CI's fuzzing). Materials, groups
    // and smoothing do not change the geometry.
    let filtered: String;
    let feed: &str = if other_lines {
        filtered = text
            .lines()
            .flat_map(|l| match l.split_whitespace().next() {
                Some("v" | "vt" | "vn" | "f") => [l, "\n"],
                _ => ["", "\n"],
            })
            .collect();
        &filtered
    } else {
        &text
    };
    let mut reader = Counting { data: feed.as_bytes(), pos: 0 };
    // Materials are irrelevant to the geometry; never open .mtl files.
    let loaded = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        tobj::load_obj_buf(&mut reader, &opts, |_| Err(tobj::LoadError::OpenFileFailed))
    }));
    let models = match loaded {
        Ok(Ok((models, _materials))) => models,
        Ok(Err(e)) => {
            use tobj::LoadError as E;
            // Errors raised while parsing a line have a meaningful position;
            // the others surface when a model is closed, lines later.
            let at_line = matches!(
                e,
                E::UnrecognizedCharacter
                    | E::PositionParseError
                    | E::ScalingByZeroError
                    | E::ColorParseError
                    | E::NormalParseError
                    | E::TexcoordParseError
                    | E::FaceParseError
                    | E::MaterialParseError
                    | E::InvalidObjectName
            );
            return Err(MeshErrorKind::Obj { line: at_line.then(|| reader.line()), msg: e.to_string() });
        }
        Err(_) => return Err(MeshErrorKind::Obj { line: None, msg: "the OBJ parser panicked".into() }),
    };

    let mut first: FxHashMap<[u64; 3], u32> =
        FxHashMap::with_capacity_and_hasher(soup.positions.len(), Default::default());
    for (i, p) in soup.positions.iter().enumerate() {
        first.entry(p.to_array().map(f64::to_bits)).or_insert(i as u32);
    }
    soup.tris.clear();
    let mut local = Vec::new();
    let mut poly = Vec::new();
    for m in &models {
        local.clear();
        for c in m.mesh.positions.chunks_exact(3) {
            match first.get(&[c[0].to_bits(), c[1].to_bits(), c[2].to_bits()]) {
                Some(&g) => local.push(g),
                None => return Ok(tobj_numbering(&models, soup.short_faces, soup.polylines)),
            }
        }
        for_each_face(&m.mesh, |face| {
            poly.clear();
            poly.extend(face.iter().map(|&i| local[i as usize]));
            soup.push_polygon(&poly);
        });
    }
    Ok(soup)
}

/// Calls `f` with each face's indices: runs of `face_arities` (all
/// triangles when it is empty, as tobj leaves it for a mesh of triangles).
fn for_each_face(mesh: &tobj::Mesh, mut f: impl FnMut(&[u32])) {
    if mesh.face_arities.is_empty() {
        mesh.indices.chunks_exact(3).for_each(f);
        return;
    }
    let mut at = 0;
    for &n in &mesh.face_arities {
        let n = n as usize;
        if let Some(face) = mesh.indices.get(at..at + n) {
            f(face);
        }
        at += n;
    }
}

/// Fallback should a tobj position not match the pre-scan (it should not
/// happen): tobj's own numbering, models concatenated; welding still joins
/// shared vertices.
fn tobj_numbering(models: &[tobj::Model], short_faces: usize, polylines: usize) -> Soup {
    let mut soup = Soup { short_faces, polylines, ..Soup::default() };
    for m in models {
        let base = soup.positions.len() as u32;
        soup.positions.extend(m.mesh.positions.chunks_exact(3).map(|c| DVec3::new(c[0], c[1], c[2])));
        let mut poly = Vec::new();
        for_each_face(&m.mesh, |face| {
            poly.clear();
            poly.extend(face.iter().map(|&i| base + i));
            soup.push_polygon(&poly);
        });
    }
    soup
}
