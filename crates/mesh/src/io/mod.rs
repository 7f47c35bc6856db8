//! Mesh readers and writers.
//!
//! Every reader turns its file into a [`Soup`] (positions plus fan-triangulated
//! faces) and hands it to one shared pipeline, so welding, validation and the
//! warnings are identical whatever the format.

mod obj;
mod off;
mod ply;
mod stl;

use crate::{EdgeTopology, InvalidMesh, TriMesh};
use glam::DVec3;
use rayon::prelude::*;
use rustc_hash::FxHashMap;
use std::fmt;
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// A problem worth telling the user that does not stop the run.
#[derive(Clone, Debug, PartialEq)]
pub struct Warning(pub String);

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

/// The extensions [`read`] understands, for error messages.
const SUPPORTED: &str = ".obj, .ply, .off, .stl";

/// What is wrong with a mesh file. Every message is a single line, so that
/// [`MeshError`] prints as one `"<path>: <what is wrong>"` line.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MeshErrorKind {
    /// The file could not be read (missing, a directory, no permission…).
    #[error("{}", describe_io(.0))]
    Io(#[from] io::Error),
    /// The file has no bytes at all.
    #[error("the file is empty")]
    Empty,
    /// The file name has no extension to choose a format by.
    #[error("no file extension, cannot tell the mesh format (supported: {SUPPORTED})")]
    NoExtension,
    /// The extension is not one of the supported formats.
    #[error("unknown mesh file extension \".{0}\" (supported: {SUPPORTED})")]
    UnknownExtension(String),
    /// The content contradicts the extension.
    #[error("extension/content mismatch: the extension says {expected} but {found}")]
    Mismatch {
        /// Format implied by the extension.
        expected: &'static str,
        /// What the content looks like instead.
        found: String,
    },
    /// The data ends before what the header (or the syntax) promises.
    #[error("truncated file: {0}")]
    Truncated(String),
    /// A syntax error in a text format (or a text header) at a given line.
    #[error("line {line}: {msg}")]
    Syntax {
        /// 1-based line number.
        line: usize,
        /// What is wrong there.
        msg: String,
    },
    /// A structural fault without a meaningful line number (binary data).
    #[error("{0}")]
    Malformed(String),
    /// A valid file using a feature this reader does not implement.
    #[error("unsupported: {0}")]
    Unsupported(String),
    /// A face refers to a vertex that does not exist.
    #[error("{}face {face} refers to vertex {index}, but there are only {n_vertices} vertices (index out of range)", line_prefix(*.line))]
    IndexOutOfRange {
        /// 0-based face number in file order.
        face: u64,
        /// The offending index as written (0-based for PLY/OFF, 1-based for OBJ).
        index: i64,
        /// Number of vertices in the file.
        n_vertices: u64,
        /// Line of the face, for text formats.
        line: Option<usize>,
    },
    /// A vertex coordinate is NaN or infinite.
    #[error("vertex {vertex} has a non-finite coordinate (NaN or infinity)")]
    NonFinite {
        /// 0-based vertex number.
        vertex: usize,
    },
    /// A vertex coordinate is so large that areas and normals overflow.
    #[error(
        "vertex {vertex} has a coordinate beyond ±{MAX_COORDINATE:e}, too large to compute areas and normals with"
    )]
    CoordinateTooLarge {
        /// 0-based vertex number.
        vertex: usize,
    },
    /// The file declares no vertices.
    #[error("the file has no vertices")]
    NoVertices,
    /// No face with at least three vertices.
    #[error("the file has no faces{}", skipped_note(*.skipped))]
    NoFaces {
        /// Faces with fewer than three vertices that were skipped.
        skipped: usize,
    },
    /// Rejected by [`TriMesh::new`] (e.g. every face degenerate).
    #[error("{0}")]
    Invalid(#[from] InvalidMesh),
    /// An error reported by the OBJ parser (`tobj`).
    #[error("{}OBJ parse error: {msg}", line_prefix(*.line))]
    Obj {
        /// Line the parser stopped at, when it means something.
        line: Option<usize>,
        /// The parser's description.
        msg: String,
    },
}

/// Largest coordinate magnitude accepted from a file. [`TriMesh::new`] and
/// the cube normalisation work at any magnitude, but stages that stay in
/// input units do not: areas and normals (squared cross products) overflow
/// `f64` from about 1e77 and nearest-vertex searches (squared distances)
/// from about 1e154. 1e50 keeps a wide margin, is far beyond any real
/// model's units, and gives a clear error naming the file rather than a
/// silently wrong answer.
pub const MAX_COORDINATE: f64 = 1e50;

fn describe_io(e: &io::Error) -> String {
    match e.kind() {
        io::ErrorKind::NotFound => "file not found".to_owned(),
        io::ErrorKind::PermissionDenied => "permission denied".to_owned(),
        _ => format!("cannot read the file: {e}"),
    }
}

fn line_prefix(line: Option<usize>) -> String {
    line.map(|l| format!("line {l}: ")).unwrap_or_default()
}

fn skipped_note(skipped: usize) -> String {
    if skipped == 0 {
        String::new()
    } else {
        format!(" ({skipped} faces with fewer than 3 vertices were skipped)")
    }
}

/// A mesh file could not be read.
#[derive(Debug, thiserror::Error)]
#[error("{}: {kind}", path.display())]
pub struct MeshError {
    /// The file.
    pub path: PathBuf,
    /// The fault.
    pub kind: MeshErrorKind,
}

/// Shortens and quotes a piece of file content for an error message, so a
/// binary blob or a huge line cannot turn the message into several lines.
pub(crate) fn quote(s: &str) -> String {
    let short: String = s.chars().take(40).collect();
    if short.len() < s.len() {
        format!("{:?}…", short)
    } else {
        format!("{short:?}")
    }
}

/// Parses a coordinate of a text format; NaN and infinity are refused here
/// (rather than later by vertex number) so the message can give the line.
pub(crate) fn parse_coord(tok: &str, line: usize) -> Result<f64, MeshErrorKind> {
    match tok.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(MeshErrorKind::Syntax { line, msg: format!("non-finite coordinate {}", quote(tok)) }),
        Err(_) => Err(MeshErrorKind::Syntax { line, msg: format!("malformed number {}", quote(tok)) }),
    }
}

/// Positions and triangles straight from a file, before welding and
/// validation.
#[derive(Default)]
pub(crate) struct Soup {
    pub positions: Vec<DVec3>,
    /// Indices into `positions`, already range-checked by the reader (which
    /// knows the face number and line to report).
    pub tris: Vec<[u32; 3]>,
    /// Faces with one or two vertices, skipped.
    pub short_faces: usize,
    /// OBJ polylines (`l`), skipped: they are not surface.
    pub polylines: usize,
    /// Each polygon of more than three vertices: its first triangle in
    /// `tris` and its first index in `polygon_indices`, whose run holds its
    /// vertices; triangulated as a fan until [`Soup::retriangulate_concave`].
    pub polygons: Vec<(u32, u32)>,
    /// The vertices of the polygons in `polygons`, one run after another.
    pub polygon_indices: Vec<u32>,
}

impl Soup {
    /// Adds a polygon as a triangle fan `(0, i, i + 1)`, exact for the
    /// convex polygons that mesh files mostly contain; a polygon of more
    /// than three vertices is remembered, so that a concave one can be
    /// triangulated again once every position is known (a PLY file may
    /// list its faces before its vertices).
    pub fn push_polygon(&mut self, idx: &[u32]) {
        if idx.len() < 3 {
            self.short_faces += 1;
            return;
        }
        if idx.len() > 3 {
            self.polygons.push((self.tris.len() as u32, self.polygon_indices.len() as u32));
            self.polygon_indices.extend_from_slice(idx);
        }
        for k in 1..idx.len() - 1 {
            self.tris.push([idx[0], idx[k], idx[k + 1]]);
        }
    }

    /// Replaces the fan of every concave polygon by an ear-clipping
    /// triangulation in its own plane: a fan over a concave polygon (an
    /// L-shaped or star-shaped cap of a CAD export) covers area outside it
    /// and folds over itself. Convex polygons keep their fan, so files of
    /// quads are read as before. Returns how many were redone.
    pub fn retriangulate_concave(&mut self) -> usize {
        let mut redone = 0;
        let mut earcut = earcut::Earcut::new();
        let (mut flat, mut out) = (Vec::new(), Vec::<u32>::new());
        for (k, &(first_tri, start)) in self.polygons.iter().enumerate() {
            let end = self.polygons.get(k + 1).map_or(self.polygon_indices.len(), |p| p.1 as usize);
            let idx = &self.polygon_indices[start as usize..end];
            // An index past the vertices is reported by `finish`'s checks.
            if idx.iter().any(|&i| i as usize >= self.positions.len()) {
                continue;
            }
            let pts: Vec<DVec3> = idx.iter().map(|&i| self.positions[i as usize]).collect();
            let Some((u, v)) = plane_of(&pts) else { continue };
            flat.clear();
            flat.extend(pts.iter().map(|p| [p.dot(u), p.dot(v)]));
            if is_convex(&flat) {
                continue;
            }
            earcut.earcut(flat.iter().copied(), &[], &mut out);
            if out.len() != 3 * (idx.len() - 2) {
                // Ear clipping gave up (a self-crossing outline): the fan
                // stays, as good a guess as any.
                continue;
            }
            for (t, tri) in out.chunks_exact(3).enumerate() {
                self.tris[first_tri as usize + t] = [idx[tri[0] as usize], idx[tri[1] as usize], idx[tri[2] as usize]];
            }
            redone += 1;
        }
        redone
    }
}

/// An orthonormal basis of the plane of a polygon, oriented by its Newell
/// normal so that a counter-clockwise outline stays counter-clockwise;
/// `None` for a polygon of no area.
fn plane_of(pts: &[DVec3]) -> Option<(DVec3, DVec3)> {
    let c = pts.iter().sum::<DVec3>() / pts.len() as f64;
    let mut n = DVec3::ZERO;
    for (i, &a) in pts.iter().enumerate() {
        n += (a - c).cross(pts[(i + 1) % pts.len()] - c);
    }
    let n = n.try_normalize()?;
    let u = n.any_orthonormal_vector();
    Some((u, n.cross(u)))
}

/// Whether a counter-clockwise outline turns left (or goes straight) at
/// every vertex.
fn is_convex(pts: &[[f64; 2]]) -> bool {
    let m = pts.len();
    (0..m).all(|i| {
        let [a, b, c] = [pts[i], pts[(i + 1) % m], pts[(i + 2) % m]];
        (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0]) >= 0.0
    })
}

/// The formats [`read`] knows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Format {
    Obj,
    Ply,
    Off,
    Stl,
}

impl Format {
    fn of(path: &Path) -> Result<Self, MeshErrorKind> {
        let Some(ext) = path.extension() else {
            return Err(MeshErrorKind::NoExtension);
        };
        Self::of_ext(&ext.to_string_lossy())
    }

    fn of_ext(ext: &str) -> Result<Self, MeshErrorKind> {
        match ext.to_ascii_lowercase().as_str() {
            "obj" => Ok(Self::Obj),
            "ply" => Ok(Self::Ply),
            "off" => Ok(Self::Off),
            "stl" => Ok(Self::Stl),
            _ => Err(MeshErrorKind::UnknownExtension(ext.to_owned())),
        }
    }

    fn name(self) -> &'static str {
        match self {
            Self::Obj => "OBJ",
            Self::Ply => "PLY",
            Self::Off => "OFF",
            Self::Stl => "STL",
        }
    }
}

/// Guesses a format from content alone, to make mismatch messages say what
/// the file looks like instead of only what it is not.
pub(crate) fn sniff(data: &[u8]) -> Option<&'static str> {
    if stl::is_binary(data) {
        return Some("a binary STL file");
    }
    let head = String::from_utf8_lossy(&data[..data.len().min(4096)]);
    let first = head.lines().map(str::trim).find(|l| !l.is_empty() && !l.starts_with('#'))?;
    let tok = first.split_whitespace().next()?;
    if tok == "ply" {
        Some("a PLY file")
    } else if tok.ends_with("OFF") && first.len() < 64 {
        Some("an OFF file")
    } else if tok == "solid" {
        Some("an ASCII STL file")
    } else if matches!(tok, "v" | "vn" | "vt" | "f" | "o" | "g" | "mtllib" | "usemtl" | "s") {
        Some("an OBJ file")
    } else {
        None
    }
}

/// Builds a [`MeshErrorKind::Mismatch`] whose message names what the content
/// seems to be.
pub(crate) fn mismatch(expected: &'static str, data: &[u8], what: &str) -> MeshErrorKind {
    let found = match sniff(data) {
        Some(s) => format!("{what} (it looks like {s})"),
        None => what.to_owned(),
    };
    MeshErrorKind::Mismatch { expected, found }
}

/// Reads a triangle mesh from an OBJ, PLY (ASCII or binary), OFF or STL
/// (ASCII or binary) file, chosen by the extension (case-insensitive) and
/// checked against the content.
///
/// Polygons are triangulated by fan. Duplicate vertices are always welded:
/// two vertices merge when they are within `1e-7 ×` the bounding-box diagonal
/// of all vertices. That is far below any real mesh's edge length, so distinct
/// vertices never merge, yet catches copies of a vertex that differ only by
/// round-off (computed twice, or in `f32` and `f64`). The first occurrence
/// survives, so a file without duplicates keeps its vertex numbering (for OBJ
/// too: the order of the `v` lines). Degenerate faces and repeated faces (same
/// vertex set) are dropped.
///
/// Warnings report what was repaired and what makes the skeleton less
/// reliable (open or non-manifold surface). Every error is a one-line
/// [`MeshError`] naming the file; no input makes this panic or allocate more
/// than the file size justifies.
pub fn read(path: &Path) -> Result<(TriMesh, Vec<Warning>), MeshError> {
    read_mapped(path).map(|r| (r.mesh, r.warnings))
}

/// A mesh as read, with the map from the file's own vertices to the mesh's.
#[derive(Clone, Debug)]
pub struct ReadMesh {
    /// The mesh (welded, validated).
    pub mesh: TriMesh,
    /// What was repaired, and what makes the skeleton less reliable.
    pub warnings: Vec<Warning>,
    /// For each vertex of the file, in the file's order, its vertex in
    /// `mesh` (welded duplicates share their twin's). `None` for STL, which
    /// has no vertices of its own, only triangle corners: there the mesh's
    /// welded vertices are the input's.
    pub input_vertex: Option<Vec<u32>>,
}

/// [`read`], keeping the map from the file's vertices to the mesh's, so
/// that anything per vertex (the skeleton's vertex → node map) can be given
/// for the vertices of the file as the user numbers them.
pub fn read_mapped(path: &Path) -> Result<ReadMesh, MeshError> {
    let err = |kind| MeshError { path: path.to_path_buf(), kind };
    // The extension is checked before the file is opened, so a missing file
    // with an unsupported extension reports the extension.
    let format = Format::of(path).map_err(err)?;
    let (data, len) = read_checked(path, format).map_err(err)?;
    parse_mapped(&data, len, format).map_err(err)
}

/// A mesh from vertex and face arrays already in memory (a Python caller's
/// numpy arrays, a mesh built by code), put through the same checks and
/// repairs as a file: welding of duplicate vertices, degenerate and
/// repeated faces dropped, the same warnings. An exporter that did not
/// weld its seams gives the same mesh here as in a file. Faces with a
/// negative or out-of-range index are an error naming the face.
pub fn from_arrays(positions: Vec<DVec3>, faces: &[[i64; 3]]) -> Result<ReadMesh, MeshErrorKind> {
    let n = positions.len();
    if faces.is_empty() {
        return Err(InvalidMesh::NoFaces.into());
    }
    if n > u32::MAX as usize {
        return Err(InvalidMesh::TooManyVertices(n).into());
    }
    let mut tris = Vec::with_capacity(faces.len());
    for (face, f) in faces.iter().enumerate() {
        if let Some(&index) = f.iter().find(|&&i| i < 0 || i as u64 >= n as u64) {
            return Err(MeshErrorKind::IndexOutOfRange { face: face as u64, index, n_vertices: n as u64, line: None });
        }
        tris.push(f.map(|i| i as u32));
    }
    let mut warnings = Vec::new();
    let soup = Soup { positions, tris, ..Default::default() };
    let (mesh, remap) = finish(soup, true, &mut warnings)?;
    Ok(ReadMesh { mesh, warnings, input_vertex: Some(remap) })
}

/// How much of a file is looked at before the rest is read.
const HEAD_BYTES: usize = 1 << 16;

/// Reads a mesh file, refusing from its first bytes what cannot be a mesh
/// of `format` (a text format with a NUL byte, a PLY without its magic, a
/// binary STL whose header contradicts the file's length) before the rest
/// is read: a huge file of garbage is refused without holding it in memory.
/// A binary STL is read only as far as its header's triangles reach.
fn read_checked(path: &Path, format: Format) -> Result<(Vec<u8>, u64), MeshErrorKind> {
    use std::io::Read;
    let mut file = File::open(path)?;
    let len = file.metadata()?.len();
    let mut data = Vec::with_capacity((len as usize).min(HEAD_BYTES));
    (&mut file).take(HEAD_BYTES as u64).read_to_end(&mut data)?;
    if data.is_empty() {
        return Err(MeshErrorKind::Empty);
    }
    let text = || {
        match data.iter().position(|&b| b == 0) {
            // Another format's file under this name: say which.
            Some(_) if sniff(&data).is_some() => Err(mismatch(format.name(), &data, "the content is not text")),
            Some(at) => Err(MeshErrorKind::Syntax {
                line: 1 + data[..at].iter().filter(|&&b| b == b'\n').count(),
                msg: format!("byte {at} is NUL: this is not a text {} file", format.name()),
            }),
            None => Ok(()),
        }
    };
    let mut limit = len;
    match format {
        Format::Obj | Format::Off => text()?,
        Format::Ply if !data.starts_with(b"ply") => {
            return Err(mismatch("PLY", &data, "it does not start with the `ply` magic line"))
        }
        Format::Stl => limit = stl::bytes_needed(&data, len)?,
        Format::Ply => {}
    }
    (&mut file).take(limit.saturating_sub(data.len() as u64)).read_to_end(&mut data)?;
    Ok((data, len))
}

/// Reads a mesh from memory: what [`read`] does after loading the file, with
/// the format chosen by `ext` (case-insensitive, with or without the leading
/// dot) instead of a path's extension. `name` only labels errors.
///
/// This is the entry point for data that never was a file (an upload, a
/// fuzzer's input); every guarantee of [`read`] holds.
pub fn read_bytes(bytes: &[u8], ext: &str, name: &Path) -> Result<(TriMesh, Vec<Warning>), MeshError> {
    let err = |kind| MeshError { path: name.to_path_buf(), kind };
    let ext = ext.strip_prefix('.').unwrap_or(ext);
    if ext.is_empty() {
        return Err(err(MeshErrorKind::NoExtension));
    }
    let format = Format::of_ext(ext).map_err(err)?;
    parse_mapped(bytes, bytes.len() as u64, format).map(|r| (r.mesh, r.warnings)).map_err(err)
}

/// Parses `data`, the first bytes of a file of `len` bytes (all of it but
/// for a binary STL's ignored tail).
fn parse_mapped(data: &[u8], len: u64, format: Format) -> Result<ReadMesh, MeshErrorKind> {
    if data.is_empty() {
        return Err(MeshErrorKind::Empty);
    }
    let mut warnings = Vec::new();
    let soup = match format {
        Format::Obj => obj::parse(data),
        Format::Ply => ply::parse(data),
        Format::Off => off::parse(data, &mut warnings),
        Format::Stl => stl::parse(data, len, &mut warnings),
    }?;
    // STL stores every triangle's corners separately, so welding there is the
    // normal way to recover connectivity, not a repair worth mentioning.
    let (mesh, remap) = finish(soup, format != Format::Stl, &mut warnings)?;
    Ok(ReadMesh { mesh, warnings, input_vertex: (format != Format::Stl).then_some(remap) })
}

/// The format-independent part of reading: validate, weld, build, and
/// report repairs and topology.
fn finish(soup: Soup, warn_welded: bool, warnings: &mut Vec<Warning>) -> Result<(TriMesh, Vec<u32>), MeshErrorKind> {
    let mut soup = soup;
    let concave = if soup.positions.iter().all(|p| p.is_finite()) { soup.retriangulate_concave() } else { 0 };
    let Soup { positions, mut tris, short_faces, polylines, .. } = soup;
    if positions.is_empty() {
        return Err(MeshErrorKind::NoVertices);
    }
    if tris.is_empty() {
        return Err(MeshErrorKind::NoFaces { skipped: short_faces });
    }
    if positions.len() > u32::MAX as usize {
        return Err(InvalidMesh::TooManyVertices(positions.len()).into());
    }
    if let Some(vertex) = positions.iter().position(|p| !p.is_finite()) {
        return Err(MeshErrorKind::NonFinite { vertex });
    }
    if let Some(vertex) = positions.iter().position(|p| p.abs().max_element() > MAX_COORDINATE) {
        return Err(MeshErrorKind::CoordinateTooLarge { vertex });
    }
    if short_faces > 0 {
        warnings.push(Warning(format!("skipped {short_faces} faces with fewer than 3 vertices")));
    }
    if polylines > 0 {
        warnings.push(Warning(format!("skipped {polylines} polylines (OBJ `l` lines are not surface)")));
    }
    if concave > 0 {
        warnings.push(Warning(format!("triangulated {concave} concave polygons by ear clipping")));
    }

    let (positions, remap, tol) = weld(&positions);
    let n_welded = remap.len() - positions.len();
    for t in &mut tris {
        *t = t.map(|i| remap[i as usize]);
    }
    if n_welded > 0 && warn_welded {
        warnings.push(Warning(format!(
            "welded {n_welded} duplicate vertices (closer than 1e-7 x bounding-box diagonal = {tol:.3e})"
        )));
    }

    let tris64: Vec<[u64; 3]> = tris.iter().map(|t| t.map(u64::from)).collect();
    drop(tris);
    let (mut mesh, dropped) = TriMesh::new(positions, tris64)?;
    if dropped > 0 {
        warnings.push(Warning(format!("dropped {dropped} degenerate faces (repeated vertex or zero area)")));
    }

    let n_dup = remove_duplicate_faces(&mut mesh);
    if n_dup > 0 {
        warnings.push(Warning(format!("removed {n_dup} duplicate faces (same three vertices as an earlier face)")));
    }

    let et = EdgeTopology::of(&mesh);
    let nb = et.n_boundary();
    if nb > 0 {
        warnings
            .push(Warning(format!("mesh is open ({nb} boundary edges); the skeleton of open parts is less reliable")));
    }
    let nm = et.n_nonmanifold();
    if nm > 0 {
        warnings.push(Warning(format!(
            "mesh has {nm} non-manifold edges (shared by more than two faces); the skeleton near them is less reliable"
        )));
    }
    let mut used = vec![false; mesh.n_vertices()];
    for t in mesh.triangles() {
        for &v in t {
            used[v as usize] = true;
        }
    }
    let unused = used.iter().filter(|&&u| !u).count();
    if unused > 0 {
        warnings.push(Warning(format!("{unused} vertices are on no face")));
    }
    Ok((mesh, remap))
}

/// Drops every triangle whose vertex set equals an earlier one's (in either
/// orientation): a doubled face makes its edges look non-manifold and
/// double-counts its area. Returns how many were dropped.
///
/// By sorting (vertex set, index) pairs in parallel rather than hashing:
/// the first face of each set is the lowest index of its run.
fn remove_duplicate_faces(mesh: &mut TriMesh) -> usize {
    let mut keys: Vec<([u32; 3], u32)> = mesh
        .triangles
        .par_iter()
        .enumerate()
        .map(|(i, t)| {
            let mut k = *t;
            k.sort_unstable();
            (k, i as u32)
        })
        .collect();
    keys.par_sort_unstable();
    let mut keep = vec![true; mesh.triangles.len()];
    for w in keys.windows(2) {
        if w[0].0 == w[1].0 {
            keep[w[1].1 as usize] = false;
        }
    }
    let before = mesh.triangles.len();
    let mut i = 0;
    mesh.triangles.retain(|_| {
        i += 1;
        keep[i - 1]
    });
    before - mesh.triangles.len()
}

/// Welds vertices closer than `1e-7 ×` the bounding-box diagonal.
///
/// Returns the surviving positions (first occurrences, in input order), the
/// map from input index to output index, and the tolerance used. Vertices are
/// hashed into cubic cells much larger than the tolerance, so nearly every
/// lookup touches one cell; the neighbour cells are searched only for the
/// rare vertex within the tolerance of a cell face. A vertex joins the
/// lowest-numbered earlier survivor within the tolerance, which makes the
/// result independent of hashing and deterministic.
pub(crate) fn weld(positions: &[DVec3]) -> (Vec<DVec3>, Vec<u32>, f64) {
    let (lo, hi) = positions.iter().fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), &p| (lo.min(p), hi.max(p)));
    let diag = (hi - lo).length();
    // A zero or overflowing diagonal leaves no sensible relative tolerance;
    // then only exact duplicates merge.
    let tol = if diag.is_finite() { 1e-7 * diag } else { 0.0 };
    let cell = if tol > 0.0 { 1024.0 * tol } else { 1.0 };
    let tol2 = tol * tol;
    let key = |p: DVec3| ((p - lo) / cell).floor().as_i64vec3().to_array();

    // Head of a per-cell linked list of survivors, threaded through `next`.
    let mut head: FxHashMap<[i64; 3], u32> = FxHashMap::default();
    let mut next: Vec<u32> = Vec::new();
    let mut out: Vec<DVec3> = Vec::new();
    let mut remap = Vec::with_capacity(positions.len());
    for &p in positions {
        let k = key(p);
        let mut found: Option<u32> = None;
        let search = |c: [i64; 3], found: &mut Option<u32>| {
            let mut r = head.get(&c).copied().unwrap_or(u32::MAX);
            while r != u32::MAX {
                if (out[r as usize] - p).length_squared() <= tol2 && found.is_none_or(|f| r < f) {
                    *found = Some(r);
                }
                r = next[r as usize];
            }
        };
        search(k, &mut found);
        if tol > 0.0 {
            // Which neighbours along each axis could hold a vertex within tol.
            let rel = (p - lo) / cell - DVec3::new(k[0] as f64, k[1] as f64, k[2] as f64);
            let near = |f: f64| -> [i64; 2] {
                let t = tol / cell;
                [if f < t { -1 } else { 0 }, if f > 1.0 - t { 1 } else { 0 }]
            };
            let (nx, ny, nz) = (near(rel.x), near(rel.y), near(rel.z));
            if nx != [0, 0] || ny != [0, 0] || nz != [0, 0] {
                for dx in [0, nx[0], nx[1]] {
                    for dy in [0, ny[0], ny[1]] {
                        for dz in [0, nz[0], nz[1]] {
                            if (dx, dy, dz) != (0, 0, 0) {
                                search([k[0] + dx, k[1] + dy, k[2] + dz], &mut found);
                            }
                        }
                    }
                }
            }
        }
        match found {
            Some(r) => remap.push(r),
            None => {
                let r = out.len() as u32;
                out.push(p);
                next.push(head.insert(k, r).unwrap_or(u32::MAX));
                remap.push(r);
            }
        }
    }
    (out, remap, tol)
}

/// Writes a file atomically: the content goes to `.<name>.tmp-<pid>` in the
/// same directory (so the rename cannot cross file systems), which is synced
/// and renamed over `path` only when `f` and the flush succeeded. A reader of
/// `path` therefore sees the old file or the complete new one, never a torn
/// write; on failure the temporary file is removed.
///
/// Two threads of one process writing the same `path` at once would share the
/// temporary name; callers write distinct paths.
pub fn write_atomic(path: &Path, f: impl FnOnce(&mut BufWriter<File>) -> io::Result<()>) -> io::Result<()> {
    let name = path
        .file_name()
        .ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, format!("{}: no file name", path.display())))?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(name);
    tmp_name.push(format!(".tmp-{}", std::process::id()));
    let tmp = dir.join(tmp_name);
    let result = (|| {
        let mut w = BufWriter::new(File::create(&tmp)?);
        f(&mut w)?;
        let file = w.into_inner().map_err(io::IntoInnerError::into_error)?;
        file.sync_all()?;
        drop(file);
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Checks, before any work starts, that [`write_atomic`] can put a file at
/// `path`: it is not one of `inputs` (which it would replace), it is not a
/// folder, and its folder exists and takes a new file. The message names
/// the path and what is wrong.
pub fn check_output(path: &Path, inputs: &[&Path]) -> Result<(), String> {
    let shown = path.display();
    if path.is_dir() {
        return Err(format!("{shown}: is a folder, not a file name"));
    }
    let name = path.file_name().ok_or_else(|| format!("{shown}: no file name"))?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let canonical_dir =
        dir.canonicalize().map_err(|e| format!("{shown}: the folder {} cannot be used: {e}", dir.display()))?;
    if !canonical_dir.is_dir() {
        return Err(format!("{shown}: {} is not a folder", dir.display()));
    }
    let target = canonical_dir.join(name);
    for input in inputs {
        if input.canonicalize().is_ok_and(|i| i == target) {
            return Err(format!("{shown}: is the input {}; writing it would destroy the input", input.display()));
        }
    }
    // A probe file, as write_atomic's temporary would be: the only sure
    // test that the folder takes a new file (permissions, read-only mounts).
    let mut probe_name = std::ffi::OsString::from(".");
    probe_name.push(name);
    probe_name.push(format!(".probe-{}", std::process::id()));
    let probe = canonical_dir.join(probe_name);
    match File::create(&probe) {
        Ok(_) => {
            let _ = std::fs::remove_file(&probe);
            Ok(())
        }
        Err(e) => Err(format!("{shown}: cannot write in {}: {e}", dir.display())),
    }
}

/// Writes Wavefront OBJ: `v x y z` with shortest round-trip precision and
/// 1-based `f a b c`. Atomic (see [`write_atomic`]).
pub fn write_obj(mesh: &TriMesh, path: &Path) -> io::Result<()> {
    write_atomic(path, |w| {
        writeln!(w, "# {} vertices, {} triangles", mesh.n_vertices(), mesh.triangles().len())?;
        for p in mesh.positions() {
            writeln!(w, "v {} {} {}", p.x, p.y, p.z)?;
        }
        for t in mesh.triangles() {
            writeln!(w, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1)?;
        }
        Ok(())
    })
}

/// Writes OFF (ASCII) with shortest round-trip precision. Atomic (see
/// [`write_atomic`]).
pub fn write_off(mesh: &TriMesh, path: &Path) -> io::Result<()> {
    write_atomic(path, |w| {
        writeln!(w, "OFF")?;
        writeln!(w, "{} {} 0", mesh.n_vertices(), mesh.triangles().len())?;
        for p in mesh.positions() {
            writeln!(w, "{} {} {}", p.x, p.y, p.z)?;
        }
        for t in mesh.triangles() {
            writeln!(w, "3 {} {} {}", t[0], t[1], t[2])?;
        }
        Ok(())
    })
}

/// Writes binary little-endian PLY with `double` coordinates, so positions
/// survive a round trip bit for bit. Atomic (see [`write_atomic`]).
pub fn write_ply(mesh: &TriMesh, path: &Path) -> io::Result<()> {
    write_atomic(path, |w| {
        write!(
            w,
            "ply\nformat binary_little_endian 1.0\ncomment written by rbfskel\n\
             element vertex {}\nproperty double x\nproperty double y\nproperty double z\n\
             element face {}\nproperty list uchar uint vertex_indices\nend_header\n",
            mesh.n_vertices(),
            mesh.triangles().len()
        )?;
        for p in mesh.positions() {
            for c in p.to_array() {
                w.write_all(&c.to_le_bytes())?;
            }
        }
        for t in mesh.triangles() {
            w.write_all(&[3])?;
            for i in t {
                w.write_all(&i.to_le_bytes())?;
            }
        }
        Ok(())
    })
}

/// Writes binary STL. STL has no shared vertices and only `f32`
/// coordinates, so reading it back welds the corners again and positions are
/// rounded to `f32`. Atomic (see [`write_atomic`]).
pub fn write_stl(mesh: &TriMesh, path: &Path) -> io::Result<()> {
    let p = mesh.positions();
    let tris = mesh.triangles().iter().map(|t| {
        let [a, b, c] = t.map(|i| p[i as usize]);
        let n = (b - a).cross(c - a).normalize_or_zero().as_vec3();
        let v = |q: DVec3| stl_io::Vertex::new(q.as_vec3().to_array());
        stl_io::Triangle { normal: stl_io::Normal::new(n.to_array()), vertices: [v(a), v(b), v(c)] }
    });
    write_atomic(path, |w| stl_io::write_stl(w, tris))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weld_keeps_first_occurrence_and_order() {
        let p = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::X * (1.0 + 1e-12), DVec3::Z, DVec3::ZERO];
        let (out, remap, tol) = weld(&p);
        assert_eq!(out, vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z]);
        assert_eq!(remap, vec![0, 1, 2, 1, 3, 0]);
        assert!((tol / (1e-7 * 3f64.sqrt()) - 1.0).abs() < 1e-9);
    }

    #[test]
    fn weld_finds_neighbours_across_cell_faces() {
        // Points straddling many cell boundaries at offsets below and above
        // the tolerance; compare with brute force.
        let diag_pts = [DVec3::ZERO, DVec3::splat(1.0)];
        let tol = 1e-7 * 3f64.sqrt();
        let cell = 1024.0 * tol;
        let mut p = diag_pts.to_vec();
        for k in 1..40 {
            let base = DVec3::new(k as f64 * cell, (k % 7) as f64 * cell, 0.5);
            for (j, d) in [0.3, -0.3, 0.9, -1.5, 2.5].iter().enumerate() {
                let axis = [DVec3::X, DVec3::Y, DVec3::Z][j % 3];
                p.push(base);
                p.push(base + axis * (d * tol));
            }
        }
        let (out, remap, t) = weld(&p);
        assert!((t - tol).abs() < 1e-3 * tol);
        let tol = t;
        let mut reps: Vec<usize> = Vec::new();
        let mut want = Vec::new();
        for (i, &q) in p.iter().enumerate() {
            match reps.iter().position(|&r| (p[r] - q).length_squared() <= tol * tol) {
                Some(k) => want.push(k as u32),
                None => {
                    want.push(reps.len() as u32);
                    reps.push(i);
                }
            }
        }
        assert_eq!(remap, want);
        assert_eq!(out.len(), reps.len());
    }

    #[test]
    fn weld_of_identical_points_only_merges_exact_copies() {
        let (out, remap, tol) = weld(&[DVec3::ONE, DVec3::ONE]);
        assert_eq!((out.len(), remap, tol), (1, vec![0, 0], 0.0));
    }

    #[test]
    fn errors_are_one_line() {
        let e = MeshError { path: "a/b.obj".into(), kind: MeshErrorKind::Malformed(quote("x\ny")) };
        assert_eq!(e.to_string(), "a/b.obj: \"x\\ny\"");
    }
}
