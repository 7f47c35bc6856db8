//! STL reader (binary and ASCII).
//!
//! Both are hand-parsed. Binary STL is a fixed record layout, and parsing it
//! here lets the triangle count be checked against the file length before
//! anything is allocated. `stl_io`'s ASCII reader reports no line numbers and
//! refuses the common `solid` line without a name, so ASCII is read here too
//! (`stl_io` still writes binary STL, see [`super::write_stl`]).

use super::{mismatch, parse_coord, quote, sniff, MeshErrorKind, Soup, Warning};
use crate::InvalidMesh;
use glam::DVec3;

const HEADER: usize = 84;
const RECORD: usize = 50;

fn declared_triangles(data: &[u8]) -> Option<u64> {
    let b = data.get(80..84)?;
    Some(u32::from_le_bytes(b.try_into().expect("4 bytes")) as u64)
}

/// A binary STL is recognised by its length matching the declared triangle
/// count exactly: the 80-byte header is free text and often starts with
/// "solid" too, so the first word proves nothing.
pub(crate) fn is_binary(data: &[u8]) -> bool {
    declared_triangles(data).is_some_and(|n| HEADER as u64 + RECORD as u64 * n == data.len() as u64)
}

/// How many bytes of an STL file of `len` bytes, starting with `head`, the
/// parser needs: all of an ASCII file; of a binary one, what its header's
/// triangles fill, refusing at once a header that declares more than the
/// file holds, or no triangle at all.
pub(crate) fn bytes_needed(head: &[u8], len: u64) -> Result<u64, MeshErrorKind> {
    let start = &head[..head.len().min(1024)];
    if String::from_utf8_lossy(start).trim_start().starts_with("solid") && !start.contains(&0) {
        return Ok(len);
    }
    // Another format's file: its first bytes are enough for the parser to
    // say which.
    if sniff(head).is_some_and(|s| !s.contains("STL")) {
        return Ok(head.len() as u64);
    }
    let Some(n) = declared_triangles(head) else {
        return Ok(len);
    };
    let expected = HEADER as u64 + RECORD as u64 * n;
    if len < expected {
        return Err(MeshErrorKind::Truncated(format!(
            "the binary STL header declares {n} triangles ({expected} bytes) but the file has only {len} bytes"
        )));
    }
    if n == 0 && len > expected {
        return Err(MeshErrorKind::Truncated(format!(
            "the binary STL header declares no triangle, yet {} bytes follow it",
            len - expected
        )));
    }
    // The trailing bytes are read too, up to a bound, so the parser can
    // tell how many it ignores; beyond it they are never looked at.
    Ok(len.min(expected + (1 << 20)))
}

/// Parses an STL file into a soup, one vertex per triangle corner (welding
/// restores the sharing).
/// `len` is the file's length, of which `data` may be the first part only.
pub(crate) fn parse(data: &[u8], len: u64, warnings: &mut Vec<Warning>) -> Result<Soup, MeshErrorKind> {
    if is_binary(data) {
        return binary(data, declared_triangles(data).unwrap_or(0));
    }
    let head = &data[..data.len().min(1024)];
    let text_start = String::from_utf8_lossy(head);
    if text_start.trim_start().starts_with("solid") && !head.contains(&0) {
        return ascii(data, warnings);
    }
    if sniff(data).is_some_and(|s| !s.contains("STL")) {
        return Err(mismatch("STL", data, "the content is neither binary nor ASCII STL"));
    }
    let Some(n) = declared_triangles(data) else {
        return Err(MeshErrorKind::Truncated(format!(
            "{} bytes is too short for a binary STL (at least 84) and there is no ASCII \"solid\" line",
            data.len()
        )));
    };
    let expected = HEADER as u64 + RECORD as u64 * n;
    if (data.len() as u64) < expected {
        return Err(MeshErrorKind::Truncated(format!(
            "the binary STL header declares {n} triangles ({expected} bytes) but the file has only {} bytes",
            data.len()
        )));
    }
    warnings.push(Warning(format!(
        "ignored {} bytes after the {n} triangles the binary STL header declares",
        len - expected
    )));
    binary(data, n)
}

/// Reads `n` records; the caller has checked they are all in `data`.
fn binary(data: &[u8], n: u64) -> Result<Soup, MeshErrorKind> {
    if 3 * n > u32::MAX as u64 {
        return Err(InvalidMesh::TooManyVertices((3 * n) as usize).into());
    }
    let mut soup = Soup::default();
    soup.positions.reserve_exact(3 * n as usize);
    soup.tris.reserve_exact(n as usize);
    let f = |b: &[u8], k: usize| f32::from_le_bytes(b[4 * k..4 * k + 4].try_into().expect("4 bytes")) as f64;
    for (i, rec) in data[HEADER..].chunks_exact(RECORD).take(n as usize).enumerate() {
        // The stored normal is ignored: orientation comes from the corner
        // order, as for every other format, and exporters often write zeros.
        let v = &rec[12..48];
        for k in 0..3 {
            soup.positions.push(DVec3::new(f(v, 3 * k), f(v, 3 * k + 1), f(v, 3 * k + 2)));
        }
        let b = 3 * i as u32;
        soup.tris.push([b, b + 1, b + 2]);
    }
    Ok(soup)
}

fn syntax(line: usize, msg: impl Into<String>) -> MeshErrorKind {
    MeshErrorKind::Syntax { line, msg: msg.into() }
}

/// Reads ASCII STL. Loops with more than three vertices are accepted and
/// fanned; several `solid` blocks in one file are concatenated.
fn ascii(data: &[u8], warnings: &mut Vec<Warning>) -> Result<Soup, MeshErrorKind> {
    let text = String::from_utf8_lossy(data);
    let mut soup = Soup::default();
    let mut idx: Vec<u32> = Vec::new();
    let (mut in_solid, mut in_facet, mut in_loop) = (false, false, false);
    let mut last_line = 0;
    for (ln, raw) in text.lines().enumerate() {
        let ln = ln + 1;
        let mut t = raw.split_whitespace();
        let Some(kw) = t.next() else {
            continue;
        };
        last_line = ln;
        let misplaced = || syntax(ln, format!("unexpected {}", quote(kw)));
        match kw {
            "solid" if !in_solid => in_solid = true,
            "endsolid" if in_solid && !in_facet => in_solid = false,
            // The facet normal is ignored, as for binary STL.
            "facet" if in_solid && !in_facet => in_facet = true,
            "outer" if in_facet && !in_loop => {
                in_loop = true;
                idx.clear();
            }
            "vertex" if in_loop => {
                let c: Vec<&str> = t.take(3).collect();
                if c.len() < 3 {
                    return Err(syntax(ln, format!("expected 3 coordinates, found {}", c.len())));
                }
                if soup.positions.len() >= u32::MAX as usize {
                    return Err(InvalidMesh::TooManyVertices(soup.positions.len() + 1).into());
                }
                idx.push(soup.positions.len() as u32);
                soup.positions.push(DVec3::new(parse_coord(c[0], ln)?, parse_coord(c[1], ln)?, parse_coord(c[2], ln)?));
            }
            "endloop" if in_loop => {
                in_loop = false;
                soup.push_polygon(&idx);
            }
            "endfacet" if in_facet && !in_loop => in_facet = false,
            "solid" | "endsolid" | "facet" | "outer" | "vertex" | "endloop" | "endfacet" => return Err(misplaced()),
            _ => return Err(syntax(ln, format!("unknown ASCII STL keyword {}", quote(kw)))),
        }
    }
    if in_facet {
        return Err(MeshErrorKind::Truncated(format!("the file ends inside a facet (line {last_line})")));
    }
    if in_solid {
        warnings.push(Warning("ASCII STL has no final endsolid line; the file may be truncated".into()));
    }
    Ok(soup)
}
