//! ASCII PLY with a `vertex` element (x, y, z and, when known, radius) and
//! an `edge` element (vertex1, vertex2), the layout MeshLab shows as edges.

use super::{malformed, parse_f64, SkeletonIoErrorKind};
use crate::Skeleton;
use glam::DVec3;
use std::io::{self, Write};

pub(super) fn write(skel: &Skeleton, edges: &[[u32; 2]], w: &mut dyn Write) -> io::Result<()> {
    let with_radius = skel.radius.len() == skel.nodes.len() && !skel.nodes.is_empty();
    writeln!(w, "ply")?;
    writeln!(w, "format ascii 1.0")?;
    writeln!(w, "comment rbfskel curve skeleton")?;
    writeln!(w, "element vertex {}", skel.nodes.len())?;
    for c in ["x", "y", "z"] {
        writeln!(w, "property double {c}")?;
    }
    if with_radius {
        writeln!(w, "property double radius")?;
    }
    writeln!(w, "element edge {}", edges.len())?;
    writeln!(w, "property int vertex1")?;
    writeln!(w, "property int vertex2")?;
    writeln!(w, "end_header")?;
    for (i, p) in skel.nodes.iter().enumerate() {
        if with_radius {
            writeln!(w, "{} {} {} {}", p.x, p.y, p.z, skel.radius[i])?;
        } else {
            writeln!(w, "{} {} {}", p.x, p.y, p.z)?;
        }
    }
    for e in edges {
        writeln!(w, "{} {}", e[0], e[1])?;
    }
    Ok(())
}

struct Property {
    name: String,
    /// A list property's values are preceded by their count.
    list: bool,
}

struct Element {
    name: String,
    count: usize,
    props: Vec<Property>,
    line: usize,
}

/// Reads the header generally (any elements and properties, in any order)
/// so that files from other tools load too, then takes `x y z [radius]`
/// from `vertex` and `vertex1 vertex2` from `edge` by name; other elements
/// and properties are skipped.
pub(super) fn read(text: &str) -> Result<Skeleton, SkeletonIoErrorKind> {
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l));
    let elements = read_header(text, &mut lines)?;

    let mut nodes = Vec::new();
    let mut radius = Vec::new();
    let mut edges = Vec::new();
    let mut last_line = text.lines().count();
    let mut body = lines.filter(|(_, l)| !l.trim().is_empty());
    for el in &elements {
        let find = |name: &str| el.props.iter().position(|p| p.name == name && !p.list);
        let role = match el.name.as_str() {
            "vertex" => {
                let (Some(x), Some(y), Some(z)) = (find("x"), find("y"), find("z")) else {
                    return Err(malformed(el.line, "the vertex element lacks an x, y or z property"));
                };
                Some((vec![x, y, z], find("radius")))
            }
            "edge" => {
                let (Some(a), Some(b)) = (find("vertex1"), find("vertex2")) else {
                    return Err(malformed(el.line, "the edge element lacks a vertex1 or vertex2 property"));
                };
                Some((vec![a, b], None))
            }
            _ => None,
        };
        for k in 0..el.count {
            let Some((ln, line)) = body.next() else {
                return Err(malformed(last_line, format!("the file ends after {k} of {} {} lines", el.count, el.name)));
            };
            last_line = ln;
            let Some((wanted, rad)) = &role else { continue };
            let values = parse_values(line, &el.props, ln)?;
            if el.name == "vertex" {
                let c: Vec<f64> =
                    wanted.iter().map(|&i| parse_f64(values[i], ln, "coordinate")).collect::<Result<_, _>>()?;
                nodes.push(DVec3::new(c[0], c[1], c[2]));
                if let Some(r) = rad {
                    radius.push(parse_f64(values[*r], ln, "radius")?);
                }
            } else {
                let mut e = [0u32; 2];
                for (slot, &i) in e.iter_mut().zip(wanted) {
                    let tok = values[i];
                    let v: i64 =
                        tok.parse().map_err(|_| malformed(ln, format!("vertex index {tok:?} is not an integer")))?;
                    if v < 0 || v as u64 >= el_count(&elements, "vertex") as u64 {
                        return Err(SkeletonIoErrorKind::IndexOutOfRange {
                            line: ln,
                            index: v,
                            count: el_count(&elements, "vertex"),
                        });
                    }
                    *slot = v as u32;
                }
                edges.push(e);
            }
        }
    }
    Ok(Skeleton { nodes, edges, radius, ..Default::default() })
}

/// The header's elements and their properties, up to `end_header`.
fn read_header<'a>(
    text: &str,
    lines: &mut impl Iterator<Item = (usize, &'a str)>,
) -> Result<Vec<Element>, SkeletonIoErrorKind> {
    match lines.next() {
        Some((_, l)) if l.trim() == "ply" => {}
        _ => return Err(malformed(1, "not a PLY file (the first line must be `ply`)")),
    }
    let mut elements: Vec<Element> = Vec::new();
    let mut ended = false;
    for (ln, line) in lines.by_ref() {
        let t: Vec<&str> = line.split_whitespace().collect();
        match t.first().copied() {
            None | Some("comment") | Some("obj_info") => {}
            Some("format") => {
                if t.get(1) != Some(&"ascii") {
                    return Err(malformed(
                        ln,
                        format!("PLY format {:?} is not supported (only ascii)", t.get(1).unwrap_or(&"")),
                    ));
                }
            }
            Some("element") => {
                let (Some(name), Some(count)) = (t.get(1), t.get(2)) else {
                    return Err(malformed(ln, "`element` needs a name and a count"));
                };
                let count =
                    count.parse().map_err(|_| malformed(ln, format!("element count {count:?} is not a number")))?;
                elements.push(Element { name: name.to_string(), count, props: Vec::new(), line: ln });
            }
            Some("property") => {
                let Some(el) = elements.last_mut() else {
                    return Err(malformed(ln, "`property` before any `element`"));
                };
                let prop = match t.get(1).copied() {
                    Some("list") if t.len() >= 5 => Property { name: t[4].to_string(), list: true },
                    Some(_) if t.len() >= 3 => Property { name: t[2].to_string(), list: false },
                    _ => return Err(malformed(ln, "`property` needs a type and a name")),
                };
                el.props.push(prop);
            }
            Some("end_header") => {
                ended = true;
                break;
            }
            Some(other) => return Err(malformed(ln, format!("unknown PLY header keyword {other:?}"))),
        }
    }
    if !ended {
        return Err(malformed(text.lines().count().max(1), "the PLY header has no `end_header`"));
    }
    Ok(elements)
}

fn el_count(elements: &[Element], name: &str) -> usize {
    elements.iter().find(|e| e.name == name).map_or(0, |e| e.count)
}

/// Splits one element line into its properties' first tokens (a list
/// property's count; its values are not needed here).
fn parse_values<'a>(line: &'a str, props: &[Property], ln: usize) -> Result<Vec<&'a str>, SkeletonIoErrorKind> {
    let mut t = line.split_whitespace();
    let mut out = Vec::with_capacity(props.len());
    for p in props {
        let tok = t.next().ok_or_else(|| malformed(ln, format!("missing value for property {:?}", p.name)))?;
        out.push(tok);
        if p.list {
            let n: usize = tok.parse().map_err(|_| malformed(ln, format!("list count {tok:?} is not a number")))?;
            for _ in 0..n {
                t.next().ok_or_else(|| malformed(ln, format!("list {:?} is shorter than its count", p.name)))?;
            }
        }
    }
    Ok(out)
}
