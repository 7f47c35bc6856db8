//! rbfskel's JSON skeleton: the only format that keeps every field, plus the
//! caller's `meta`.
//!
//! ```text
//! {
//!   "format": "rbfskel-skeleton",
//!   "version": 1,
//!   "nodes": [[x, y, z], ...],
//!   "edges": [[i, j], ...],            // 0-based, i < j
//!   "radius": [r, ...],                // one per node, or empty when unknown
//!   "is_maximum": [bool, ...],         // one per node, or empty when unknown
//!   "correspondence": [node|null, ...],// one per mesh vertex, or empty
//!   "meta": <any JSON value>
//! }
//! ```

use super::SkeletonIoErrorKind;
use crate::Skeleton;
use glam::DVec3;
use serde::Deserialize;
use std::io::{self, Write};

/// The `format` tag, so that a stray JSON file is refused with a clear
/// message instead of being read as an empty skeleton.
pub(super) const FORMAT_TAG: &str = "rbfskel-skeleton";
/// The newest version this code reads and the one it writes.
pub(super) const VERSION: u64 = 1;

/// Scalars per line in the long flat arrays: keeps the file diffable and
/// its lines short without one line per number.
const PER_LINE: usize = 16;

fn num(x: f64) -> String {
    // serde_json's float formatting is valid JSON and round-trips exactly;
    // the caller has checked the value is finite.
    serde_json::to_string(&x).unwrap_or_else(|_| "null".into())
}

fn write_flat<T>(w: &mut dyn Write, key: &str, items: &[T], fmt: impl Fn(&T) -> String, last: bool) -> io::Result<()> {
    write!(w, "  \"{key}\": [")?;
    for (i, chunk) in items.chunks(PER_LINE).enumerate() {
        w.write_all(if i == 0 { b"\n    " } else { b",\n    " })?;
        let parts: Vec<String> = chunk.iter().map(&fmt).collect();
        w.write_all(parts.join(", ").as_bytes())?;
    }
    if !items.is_empty() {
        w.write_all(b"\n  ")?;
    }
    writeln!(w, "]{}", if last { "" } else { "," })
}

pub(super) fn write(
    skel: &Skeleton,
    edges: &[[u32; 2]],
    meta: &serde_json::Value,
    w: &mut dyn Write,
) -> io::Result<()> {
    writeln!(w, "{{")?;
    writeln!(w, "  \"format\": \"{FORMAT_TAG}\",")?;
    writeln!(w, "  \"version\": {VERSION},")?;
    write!(w, "  \"nodes\": [")?;
    for (i, p) in skel.nodes.iter().enumerate() {
        write!(w, "{}\n    [{}, {}, {}]", if i == 0 { "" } else { "," }, num(p.x), num(p.y), num(p.z))?;
    }
    writeln!(w, "{}],", if skel.nodes.is_empty() { "" } else { "\n  " })?;
    write!(w, "  \"edges\": [")?;
    for (i, chunk) in edges.chunks(PER_LINE / 2).enumerate() {
        w.write_all(if i == 0 { b"\n    " } else { b",\n    " })?;
        let parts: Vec<String> = chunk.iter().map(|e| format!("[{}, {}]", e[0], e[1])).collect();
        w.write_all(parts.join(", ").as_bytes())?;
    }
    writeln!(w, "{}],", if edges.is_empty() { "" } else { "\n  " })?;
    write_flat(w, "radius", &skel.radius, |&r| num(r), false)?;
    write_flat(w, "is_maximum", &skel.is_maximum, |b| b.to_string(), false)?;
    write_flat(w, "correspondence", &skel.correspondence, |c| c.map_or("null".into(), |c| c.to_string()), false)?;
    let meta = serde_json::to_string_pretty(meta).map_err(io::Error::other)?;
    writeln!(w, "  \"meta\": {}", meta.replace('\n', "\n  "))?;
    writeln!(w, "}}")
}

#[derive(Deserialize)]
struct Header {
    format: Option<String>,
    version: Option<u64>,
}

#[derive(Deserialize)]
struct Body {
    nodes: Vec<[f64; 3]>,
    #[serde(default)]
    edges: Vec<[u64; 2]>,
    #[serde(default)]
    radius: Vec<f64>,
    #[serde(default)]
    is_maximum: Vec<bool>,
    #[serde(default)]
    correspondence: Vec<Option<u64>>,
    #[serde(default)]
    meta: serde_json::Value,
}

pub(super) fn read(text: &str) -> Result<(Skeleton, serde_json::Value), SkeletonIoErrorKind> {
    let json_err = |e: serde_json::Error| SkeletonIoErrorKind::Json(e.to_string());
    // The tag is checked before the body, so that a JSON file of some other
    // kind is named as such rather than reported as a missing field.
    let header: Header = serde_json::from_str(text).map_err(json_err)?;
    match header.format.as_deref() {
        Some(FORMAT_TAG) => {}
        Some(other) => {
            return Err(SkeletonIoErrorKind::Json(format!("\"format\" is {other:?}, expected \"{FORMAT_TAG}\"")))
        }
        None => return Err(SkeletonIoErrorKind::Json(format!("no \"format\": \"{FORMAT_TAG}\" field"))),
    }
    match header.version {
        Some(v) if v <= VERSION && v >= 1 => {}
        Some(v) => {
            return Err(SkeletonIoErrorKind::Json(format!(
                "version {v} is not supported (this reads version {VERSION})"
            )))
        }
        None => return Err(SkeletonIoErrorKind::Json("no \"version\" field".into())),
    }
    let body: Body = serde_json::from_str(text).map_err(json_err)?;
    let n = body.nodes.len();
    let invalid = |m: String| SkeletonIoErrorKind::Invalid(m);
    let idx = |i: u64, what: &str| -> Result<u32, SkeletonIoErrorKind> {
        if i < n as u64 {
            Ok(i as u32)
        } else {
            Err(invalid(format!("{what} refers to node {i}, but there are {n} nodes")))
        }
    };
    let edges = body
        .edges
        .iter()
        .enumerate()
        .map(|(k, e)| Ok([idx(e[0], &format!("edge {k}"))?, idx(e[1], &format!("edge {k}"))?]))
        .collect::<Result<Vec<_>, SkeletonIoErrorKind>>()?;
    let correspondence = body
        .correspondence
        .iter()
        .enumerate()
        .map(|(v, c)| c.map(|c| idx(c, &format!("correspondence of mesh vertex {v}"))).transpose())
        .collect::<Result<Vec<_>, SkeletonIoErrorKind>>()?;
    let skel = Skeleton {
        nodes: body.nodes.into_iter().map(DVec3::from_array).collect(),
        edges,
        radius: body.radius,
        is_maximum: body.is_maximum,
        correspondence,
    };
    Ok((skel, body.meta))
}
