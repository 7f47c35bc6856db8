//! Wavefront OBJ: `v` lines for nodes, `l` lines for edges.

use super::{malformed, parse_f64, tokens, SkeletonIoErrorKind};
use crate::Skeleton;
use glam::DVec3;
use std::io::{self, Write};

pub(super) fn write(skel: &Skeleton, edges: &[[u32; 2]], w: &mut dyn Write) -> io::Result<()> {
    writeln!(w, "# rbfskel curve skeleton: {} nodes (v), {} edges (l, 1-based)", skel.nodes.len(), edges.len())?;
    for p in &skel.nodes {
        writeln!(w, "v {} {} {}", p.x, p.y, p.z)?;
    }
    for e in edges {
        writeln!(w, "l {} {}", e[0] + 1, e[1] + 1)?;
    }
    Ok(())
}

/// Reads `v` and `l` lines and ignores every other statement (`vn`, `f`,
/// `o`, `g`, ...), so a skeleton saved by another tool alongside other data
/// still loads. An `l` with more than two indices is a polyline and gives
/// its consecutive edges; negative indices count back from the last `v` read
/// so far, as OBJ defines.
pub(super) fn read(text: &str) -> Result<Skeleton, SkeletonIoErrorKind> {
    let mut nodes = Vec::new();
    // Positive indices may refer forward, so they are range-checked once
    // every `v` is known; each keeps its line for the error message.
    let mut refs: Vec<(usize, i64, u64)> = Vec::new();
    let mut edges_raw: Vec<[usize; 2]> = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let ln = i + 1;
        let mut t = tokens(line);
        match t.next() {
            Some("v") => {
                let mut c = [0.0; 3];
                for (k, slot) in c.iter_mut().enumerate() {
                    let tok = t.next().ok_or_else(|| malformed(ln, format!("`v` needs 3 coordinates, found {k}")))?;
                    *slot = parse_f64(tok, ln, "coordinate")?;
                }
                nodes.push(DVec3::from_array(c));
            }
            Some("l") => {
                let first = refs.len();
                for tok in t {
                    // `l` may carry texture indices as `v/vt`.
                    let vtok = tok.split('/').next().unwrap_or("");
                    let idx: i64 =
                        vtok.parse().map_err(|_| malformed(ln, format!("index {tok:?} is not an integer")))?;
                    let resolved = if idx > 0 {
                        idx as u64 - 1
                    } else if idx < 0 {
                        let abs = nodes.len() as i64 + idx;
                        if abs < 0 {
                            return Err(SkeletonIoErrorKind::IndexOutOfRange {
                                line: ln,
                                index: idx,
                                count: nodes.len(),
                            });
                        }
                        abs as u64
                    } else {
                        return Err(malformed(ln, "index 0 (OBJ indices start at 1)"));
                    };
                    refs.push((ln, idx, resolved));
                }
                let n = refs.len() - first;
                if n < 2 {
                    return Err(malformed(ln, format!("`l` needs at least 2 indices, found {n}")));
                }
                edges_raw.extend((first..refs.len() - 1).map(|k| [k, k + 1]));
            }
            _ => {}
        }
    }
    for &(ln, idx, r) in &refs {
        if r >= nodes.len() as u64 {
            return Err(SkeletonIoErrorKind::IndexOutOfRange { line: ln, index: idx, count: nodes.len() });
        }
    }
    if nodes.len() > u32::MAX as usize {
        return Err(SkeletonIoErrorKind::Invalid(format!("{} nodes is more than u32 can index", nodes.len())));
    }
    let edges = edges_raw.iter().map(|&[a, b]| [refs[a].2 as u32, refs[b].2 as u32]).collect();
    Ok(Skeleton { nodes, edges, ..Default::default() })
}
