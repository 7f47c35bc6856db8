//! OFF reader (ASCII).
//!
//! Line-based, as practically every OFF writer is: that is what lets a face
//! line carry an optional colour after its indices, and it gives line numbers
//! for errors.

use super::{mismatch, parse_coord, quote, MeshErrorKind, Soup};
use crate::InvalidMesh;
use glam::DVec3;

/// Lines with `#` comments removed, skipping blank ones, tracking the line
/// number and how many bytes are left.
struct Lines<'a> {
    text: &'a str,
    pos: usize,
    line: usize,
}

impl<'a> Lines<'a> {
    fn next(&mut self) -> Option<(usize, &'a str)> {
        while self.pos < self.text.len() {
            let rest = &self.text[self.pos..];
            let end = rest.find('\n').map_or(rest.len(), |i| i + 1);
            self.pos += end;
            self.line += 1;
            let content = rest[..end].split('#').next().unwrap_or("").trim();
            if !content.is_empty() {
                return Some((self.line, content));
            }
        }
        None
    }

    fn remaining(&self) -> usize {
        self.text.len() - self.pos
    }
}

fn syntax(line: usize, msg: impl Into<String>) -> MeshErrorKind {
    MeshErrorKind::Syntax { line, msg: msg.into() }
}

/// Parses an OFF file into a soup.
pub(crate) fn parse(data: &[u8], warnings: &mut Vec<super::Warning>) -> Result<Soup, MeshErrorKind> {
    let text = String::from_utf8_lossy(data);
    let mut lines = Lines { text: &text, pos: 0, line: 0 };
    let not_off = || mismatch("OFF", data, "the content does not start with an OFF header");
    let Some((header_line, header)) = lines.next() else {
        return Err(not_off());
    };
    let mut toks = header.split_whitespace();
    let kw = toks.next().unwrap_or("");
    // [ST][C][N][4][n]OFF: the letter prefixes announce per-vertex extras
    // (texture coordinates, colour, normal) after the coordinates, which the
    // line-based reader ignores; 4 and n change the dimension.
    let Some(prefix) = kw.strip_suffix("OFF") else {
        return Err(not_off());
    };
    if prefix.contains(['4', 'n']) {
        return Err(MeshErrorKind::Unsupported(format!("{} (only 3D OFF is supported)", quote(kw))));
    }
    if !prefix.chars().all(|c| "STCN".contains(c)) {
        return Err(not_off());
    }
    let rest: Vec<&str> = toks.collect();
    if rest.first() == Some(&"BINARY") {
        return Err(MeshErrorKind::Unsupported("binary OFF".into()));
    }
    let (count_line, counts) = if rest.is_empty() {
        match lines.next() {
            Some((l, s)) => (l, s.split_whitespace().collect()),
            None => return Err(MeshErrorKind::Truncated("no vertex and face counts after the OFF header".into())),
        }
    } else {
        (header_line, rest)
    };
    let count = |k: usize, what: &str| -> Result<u64, MeshErrorKind> {
        let tok = counts.get(k).ok_or_else(|| syntax(count_line, "expected the vertex and face counts"))?;
        tok.parse::<u64>().map_err(|_| syntax(count_line, format!("malformed {what} count {}", quote(tok))))
    };
    let (nv, nf) = (count(0, "vertex")?, count(1, "face")?);

    // The shortest vertex line is "0 0 0\n" and the shortest face line "0\n";
    // refusing counts the remaining bytes cannot hold keeps a corrupt header
    // from driving the reservations below.
    let need = (nv as u128 * 6 + nf as u128 * 2).saturating_sub(1);
    if need > lines.remaining() as u128 {
        return Err(MeshErrorKind::Truncated(format!(
            "the header declares {nv} vertices and {nf} faces, more than the remaining {} bytes can hold",
            lines.remaining()
        )));
    }
    if nv > u32::MAX as u64 {
        return Err(InvalidMesh::TooManyVertices(nv as usize).into());
    }

    let mut soup = Soup::default();
    soup.positions.reserve_exact(nv as usize);
    for i in 0..nv {
        let Some((l, s)) = lines.next() else {
            return Err(MeshErrorKind::Truncated(format!("the file ends after {i} of {nv} vertices")));
        };
        let c: Vec<&str> = s.split_whitespace().take(3).collect();
        if c.len() < 3 {
            return Err(syntax(l, format!("expected 3 coordinates, found {}", c.len())));
        }
        soup.positions.push(DVec3::new(parse_coord(c[0], l)?, parse_coord(c[1], l)?, parse_coord(c[2], l)?));
    }

    // A face line may be a bare "0", so the face count is capped by what the
    // bytes left could encode as triangles ("3 0 1 2\n").
    soup.tris.reserve((nf as usize).min(lines.remaining() / 8));
    let mut idx: Vec<u32> = Vec::new();
    for i in 0..nf {
        let Some((l, s)) = lines.next() else {
            return Err(MeshErrorKind::Truncated(format!("the file ends after {i} of {nf} faces")));
        };
        let mut t = s.split_whitespace();
        let n_tok = t.next().unwrap_or("");
        let n: usize = n_tok.parse().map_err(|_| syntax(l, format!("malformed face vertex count {}", quote(n_tok))))?;
        idx.clear();
        // Anything after the n indices is an optional colour.
        for tok in t.by_ref().take(n) {
            let v: i64 = tok.parse().map_err(|_| syntax(l, format!("malformed vertex index {}", quote(tok))))?;
            if v < 0 || v as u64 >= nv {
                return Err(MeshErrorKind::IndexOutOfRange { face: i, index: v, n_vertices: nv, line: Some(l) });
            }
            idx.push(v as u32);
        }
        if idx.len() < n {
            return Err(syntax(l, format!("face {i} declares {n} vertices but lists only {}", idx.len())));
        }
        soup.push_polygon(&idx);
    }
    // Lines past the faces the header counts are not read: a header that
    // undercounts (an editor's append, a concatenated file) would drop
    // faces unseen, so it is said.
    let mut extra = 0usize;
    let mut first_extra = None;
    while let Some((l, _)) = lines.next() {
        extra += 1;
        first_extra.get_or_insert(l);
    }
    if let Some(l) = first_extra {
        warnings.push(super::Warning(format!(
            "ignored {extra} line(s) after the {nf} faces the header declares (from line {l})"
        )));
    }
    Ok(soup)
}
