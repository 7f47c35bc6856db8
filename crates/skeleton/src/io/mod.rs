//! Skeleton file formats, chosen by the file's extension:
//!
//! | extension | keeps | notes |
//! | --- | --- | --- |
//! | `.obj` | nodes, edges | `v x y z` and `l i j` (1-based); opens in Blender and MeshLab |
//! | `.json` | everything, plus caller's `meta` | `{"format": "rbfskel-skeleton", "version": 1, ...}` |
//! | `.ply` | nodes, edges, radius | ASCII; `element vertex` (x y z \[radius\]) and `element edge` |
//! | `.swc` | nodes, edges, radius | neuron morphology; forests only; nodes come back in BFS order |
//!
//! Writing is atomic: the file is written to a temporary sibling and renamed
//! into place, so a reader never sees half a skeleton and a failed write
//! leaves any previous file untouched. Reading never panics on bad input;
//! errors name the file and, where there is one, the offending line.
//!
//! Every reader returns edges normalised to `(min, max)`, deduplicated,
//! without self-loops and sorted, which is what [`Skeleton`] promises.

mod json;
mod obj;
mod ply;
pub mod swc;

use crate::Skeleton;
use rbfskel_mesh::write_atomic;
use std::fs;
use std::io;
use std::path::{Path, PathBuf};

/// A skeleton file format.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Format {
    /// Wavefront OBJ: `v` and `l` lines.
    Obj,
    /// rbfskel's own JSON, the only format that keeps everything.
    Json,
    /// ASCII PLY with vertex and edge elements.
    Ply,
    /// SWC neuron morphology (trees only).
    Swc,
}

impl Format {
    /// Every format, in the order they are documented.
    pub const ALL: [Format; 4] = [Format::Obj, Format::Json, Format::Ply, Format::Swc];

    /// The format named by the path's extension (case-insensitive), if any.
    pub fn from_path(path: &Path) -> Option<Format> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "obj" => Some(Format::Obj),
            "json" => Some(Format::Json),
            "ply" => Some(Format::Ply),
            "swc" => Some(Format::Swc),
            _ => None,
        }
    }

    /// The extension, without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            Format::Obj => "obj",
            Format::Json => "json",
            Format::Ply => "ply",
            Format::Swc => "swc",
        }
    }
}

/// What went wrong reading or writing a skeleton file.
#[derive(Debug, thiserror::Error)]
pub enum SkeletonIoErrorKind {
    /// The operating system refused (missing file, permissions, disk full...).
    #[error("{0}")]
    Io(#[from] io::Error),
    /// The extension names no skeleton format.
    #[error("unknown skeleton file extension {0:?} (expected .obj, .json, .ply or .swc)")]
    UnknownExtension(String),
    /// A line that cannot be parsed.
    #[error("malformed line {line}: {message}")]
    Malformed {
        /// 1-based line number.
        line: usize,
        /// What is wrong with it.
        message: String,
    },
    /// A line refers to a node that does not exist.
    #[error("line {line}: index {index} out of range (the file has {count} nodes)")]
    IndexOutOfRange {
        /// 1-based line number.
        line: usize,
        /// The index as written in the file.
        index: i64,
        /// Number of nodes in the file.
        count: usize,
    },
    /// The JSON does not parse or does not have the expected shape.
    #[error("malformed JSON: {0}")]
    Json(String),
    /// The skeleton's own data is inconsistent (an edge to a missing node,
    /// a radius list of the wrong length, a non-finite coordinate...).
    #[error("invalid skeleton: {0}")]
    Invalid(String),
}

/// A skeleton file could not be read or written.
#[derive(Debug, thiserror::Error)]
#[error("{}: {kind}", path.display())]
pub struct SkeletonIoError {
    /// The file.
    pub path: PathBuf,
    /// What went wrong.
    pub kind: SkeletonIoErrorKind,
}

fn format_or_err(path: &Path) -> Result<Format, SkeletonIoError> {
    Format::from_path(path).ok_or_else(|| SkeletonIoError {
        path: path.to_path_buf(),
        kind: SkeletonIoErrorKind::UnknownExtension(
            path.extension().map(|e| e.to_string_lossy().into_owned()).unwrap_or_default(),
        ),
    })
}

/// Writes `skel` in the format named by `path`'s extension, atomically.
///
/// `meta` (parameters, timings, statistics: anything) is stored only by
/// `.json`; the other formats have nowhere to put it. Edges are written
/// normalised (`a < b`, sorted, no duplicates or self-loops).
///
/// Errors, without touching `path`, when the extension is unknown, the
/// skeleton is inconsistent (see [`SkeletonIoErrorKind::Invalid`]). SWC
/// gets a skeleton with loops as its spanning forest (see [`swc`]).
pub fn write(skel: &Skeleton, meta: &serde_json::Value, path: &Path) -> Result<(), SkeletonIoError> {
    let err = |kind| SkeletonIoError { path: path.to_path_buf(), kind };
    let format = format_or_err(path)?;
    validate(skel).map_err(err)?;
    let edges = normalise_edges(skel.edges.clone());
    let result = match format {
        Format::Obj => write_atomic(path, |w| obj::write(skel, &edges, w)),
        Format::Json => write_atomic(path, |w| json::write(skel, &edges, meta, w)),
        Format::Ply => write_atomic(path, |w| ply::write(skel, &edges, w)),
        Format::Swc => {
            // Checked before the file is created, so a refused SWC leaves
            // nothing behind.
            let plan = swc::plan(skel, &edges).map_err(err)?;
            write_atomic(path, |w| swc::write(skel, &plan, w))
        }
    };
    result.map_err(|e| err(SkeletonIoErrorKind::Io(e)))
}

/// Reads a skeleton in the format named by `path`'s extension.
///
/// What comes back depends on what the format keeps: `.obj` gives nodes and
/// edges only (radius, `is_maximum` and correspondence empty); `.ply` and
/// `.swc` add radius (empty for a PLY without a `radius` property or an SWC
/// written with unknown radii); `.json` gives everything. SWC nodes are in
/// the file's order, which for files written here is breadth-first per
/// component, not the original order.
pub fn read(path: &Path) -> Result<Skeleton, SkeletonIoError> {
    read_with_meta(path).map(|(s, _)| s)
}

/// Like [`read`], also returning the `meta` value stored in a `.json` file
/// (`Null` for the other formats or when absent).
pub fn read_with_meta(path: &Path) -> Result<(Skeleton, serde_json::Value), SkeletonIoError> {
    let err = |kind| SkeletonIoError { path: path.to_path_buf(), kind };
    let format = format_or_err(path)?;
    let text = fs::read_to_string(path).map_err(|e| err(SkeletonIoErrorKind::Io(e)))?;
    let parsed = match format {
        Format::Obj => obj::read(&text).map(|s| (s, serde_json::Value::Null)),
        Format::Json => json::read(&text),
        Format::Ply => ply::read(&text).map(|s| (s, serde_json::Value::Null)),
        Format::Swc => swc::read(&text).map(|s| (s, serde_json::Value::Null)),
    };
    let (mut s, meta) = parsed.map_err(err)?;
    s.edges = normalise_edges(std::mem::take(&mut s.edges));
    validate(&s).map_err(err)?;
    Ok((s, meta))
}

/// Orders each edge `(min, max)`, drops self-loops and duplicates, sorts.
fn normalise_edges(mut edges: Vec<[u32; 2]>) -> Vec<[u32; 2]> {
    for e in &mut edges {
        if e[0] > e[1] {
            e.swap(0, 1);
        }
    }
    edges.retain(|e| e[0] != e[1]);
    edges.sort_unstable();
    edges.dedup();
    edges
}

/// Checks what the formats rely on, so that a bad skeleton gives an error
/// rather than a panic (in `stats()`) or an unreadable file (NaN in JSON).
fn validate(s: &Skeleton) -> Result<(), SkeletonIoErrorKind> {
    let n = s.nodes.len();
    let invalid = |m: String| Err(SkeletonIoErrorKind::Invalid(m));
    if n > u32::MAX as usize {
        return invalid(format!("{n} nodes is more than a u32 index can address"));
    }
    if let Some(i) = s.nodes.iter().position(|p| !p.is_finite()) {
        return invalid(format!("node {i} has a non-finite coordinate"));
    }
    if let Some(e) = s.edges.iter().find(|e| e[0] as usize >= n || e[1] as usize >= n) {
        return invalid(format!("edge ({}, {}) refers to a missing node; there are {n} nodes", e[0], e[1]));
    }
    if !s.radius.is_empty() && s.radius.len() != n {
        return invalid(format!("{} radii for {n} nodes", s.radius.len()));
    }
    if let Some(i) = s.radius.iter().position(|r| !r.is_finite()) {
        return invalid(format!("radius of node {i} is not finite"));
    }
    if !s.is_maximum.is_empty() && s.is_maximum.len() != n {
        return invalid(format!("{} is_maximum flags for {n} nodes", s.is_maximum.len()));
    }
    if let Some((v, c)) =
        s.correspondence.iter().enumerate().find_map(|(v, c)| c.filter(|&c| c as usize >= n).map(|c| (v, c)))
    {
        return invalid(format!("mesh vertex {v} corresponds to node {c}; there are {n} nodes"));
    }
    Ok(())
}

/// Splits a line into whitespace-separated tokens after dropping a `#`
/// comment.
fn tokens(line: &str) -> std::str::SplitWhitespace<'_> {
    line.split('#').next().unwrap_or("").split_whitespace()
}

/// Parses a finite coordinate or radius.
fn parse_f64(tok: &str, line: usize, what: &str) -> Result<f64, SkeletonIoErrorKind> {
    match tok.parse::<f64>() {
        Ok(x) if x.is_finite() => Ok(x),
        Ok(_) => Err(malformed(line, format!("{what} {tok:?} is not finite"))),
        Err(_) => Err(malformed(line, format!("{what} {tok:?} is not a number"))),
    }
}

fn malformed(line: usize, message: impl Into<String>) -> SkeletonIoErrorKind {
    SkeletonIoErrorKind::Malformed { line, message: message.into() }
}
