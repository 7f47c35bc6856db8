//! PLY reader (ASCII, binary little- and big-endian).
//!
//! Hand-written rather than using `ply-rs`: that crate is unmaintained and
//! trusts the header, reserving memory from element and list counts before
//! any data is seen, so a hostile or corrupt header claiming billions of
//! vertices aborts the process. Here every count is checked against the bytes
//! actually left in the file before anything is allocated or looped over, and
//! a PLY header is simple enough that the reader stays small.

use super::{mismatch, quote, MeshErrorKind, Soup};
use crate::InvalidMesh;
use glam::DVec3;

/// The scalar types of the PLY specification (with their sized aliases).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(s: &str) -> Option<Self> {
        Some(match s {
            "char" | "int8" => Self::I8,
            "uchar" | "uint8" => Self::U8,
            "short" | "int16" => Self::I16,
            "ushort" | "uint16" => Self::U16,
            "int" | "int32" => Self::I32,
            "uint" | "uint32" => Self::U32,
            "float" | "float32" => Self::F32,
            "double" | "float64" => Self::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Self::I8 | Self::U8 => 1,
            Self::I16 | Self::U16 => 2,
            Self::I32 | Self::U32 | Self::F32 => 4,
            Self::F64 => 8,
        }
    }

    fn is_int(self) -> bool {
        !matches!(self, Self::F32 | Self::F64)
    }

    /// Decodes `b` (exactly `size()` bytes). Every PLY scalar converts to
    /// `f64` exactly (the widest integer is 32 bits), so one value type serves
    /// coordinates, counts and indices alike.
    fn decode(self, b: &[u8], big: bool) -> f64 {
        macro_rules! num {
            ($t:ty) => {{
                let a = b.try_into().expect("slice has the type's size");
                (if big { <$t>::from_be_bytes(a) } else { <$t>::from_le_bytes(a) }) as f64
            }};
        }
        match self {
            Self::I8 => b[0] as i8 as f64,
            Self::U8 => b[0] as f64,
            Self::I16 => num!(i16),
            Self::U16 => num!(u16),
            Self::I32 => num!(i32),
            Self::U32 => num!(u32),
            Self::F32 => num!(f32),
            Self::F64 => num!(f64),
        }
    }
}

#[derive(Clone, Copy, Debug)]
enum Kind {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

#[derive(Debug)]
struct Property {
    name: String,
    kind: Kind,
}

#[derive(Debug)]
struct Element {
    name: String,
    count: u64,
    props: Vec<Property>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Encoding {
    Ascii,
    Binary { big: bool },
}

#[derive(Debug)]
struct Header {
    encoding: Encoding,
    elements: Vec<Element>,
    /// Byte offset of the first data byte.
    data_start: usize,
    /// Number of header lines, to continue line numbering in ASCII data.
    lines: usize,
}

fn syntax(line: usize, msg: impl Into<String>) -> MeshErrorKind {
    MeshErrorKind::Syntax { line, msg: msg.into() }
}

fn parse_header(data: &[u8]) -> Result<Header, MeshErrorKind> {
    let magic_ok = data.starts_with(b"ply") && matches!(data.get(3), Some(b'\n' | b'\r'));
    if !magic_ok {
        return Err(mismatch("PLY", data, "the content does not start with a \"ply\" line"));
    }
    let mut pos = 0;
    let mut line_no = 0;
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    loop {
        let Some(nl) = data[pos..].iter().position(|&b| b == b'\n') else {
            return Err(MeshErrorKind::Truncated("the PLY header has no end_header line".into()));
        };
        let raw = &data[pos..pos + nl];
        pos += nl + 1;
        line_no += 1;
        let text = String::from_utf8_lossy(raw);
        let toks: Vec<&str> = text.split_whitespace().collect();
        match toks.first().copied() {
            None => {}
            Some("ply") if line_no == 1 => {}
            Some("comment" | "obj_info") => {}
            Some("format") => {
                encoding = Some(match toks.get(1).copied() {
                    Some("ascii") => Encoding::Ascii,
                    Some("binary_little_endian") => Encoding::Binary { big: false },
                    Some("binary_big_endian") => Encoding::Binary { big: true },
                    other => return Err(syntax(line_no, format!("unknown PLY format {}", quote(other.unwrap_or(""))))),
                });
            }
            Some("element") => {
                let (Some(name), Some(count)) = (toks.get(1), toks.get(2)) else {
                    return Err(syntax(line_no, "element line needs a name and a count"));
                };
                let count = count
                    .parse::<u64>()
                    .map_err(|_| syntax(line_no, format!("malformed element count {}", quote(count))))?;
                elements.push(Element { name: (*name).to_owned(), count, props: Vec::new() });
            }
            Some("property") => {
                let Some(el) = elements.last_mut() else {
                    return Err(syntax(line_no, "property line before any element line"));
                };
                let ty = |s: Option<&&str>| -> Result<Scalar, MeshErrorKind> {
                    let s = s.copied().unwrap_or("");
                    Scalar::parse(s).ok_or_else(|| syntax(line_no, format!("unknown property type {}", quote(s))))
                };
                let prop = if toks.get(1) == Some(&"list") {
                    let count = ty(toks.get(2))?;
                    let item = ty(toks.get(3))?;
                    if !count.is_int() {
                        return Err(syntax(line_no, "a list's count type must be an integer type"));
                    }
                    let Some(name) = toks.get(4) else {
                        return Err(syntax(line_no, "list property has no name"));
                    };
                    Property { name: (*name).to_owned(), kind: Kind::List { count, item } }
                } else {
                    let s = ty(toks.get(1))?;
                    let Some(name) = toks.get(2) else {
                        return Err(syntax(line_no, "property has no name"));
                    };
                    Property { name: (*name).to_owned(), kind: Kind::Scalar(s) }
                };
                el.props.push(prop);
            }
            Some("end_header") => break,
            Some(other) => {
                return Err(syntax(line_no, format!("unexpected PLY header line starting with {}", quote(other))))
            }
        }
    }
    let Some(encoding) = encoding else {
        return Err(MeshErrorKind::Malformed("the PLY header has no format line".into()));
    };
    Ok(Header { encoding, elements, data_start: pos, lines: line_no })
}

/// A source of PLY values, ASCII or binary.
trait Values {
    /// The next value of type `ty`; `Ok(None)` at the end of the data.
    fn value(&mut self, ty: Scalar) -> Result<Option<f64>, MeshErrorKind>;
    /// Skips `n` values; `Ok(false)` if the data ends first.
    fn skip(&mut self, ty: Scalar, n: u64) -> Result<bool, MeshErrorKind>;
    /// The fewest bytes one value of each of `types` can take together.
    fn min_len(&self, types: &[Scalar]) -> u128;
    /// Bytes of data not yet consumed.
    fn remaining(&self) -> usize;
    /// Current line, for text data.
    fn line(&self) -> Option<usize>;

    /// Whether `n` groups of values of the given types could still be in
    /// the file. The last value of an ASCII file needs no separator, hence
    /// the one byte of slack. Saturating, because an ASCII list count is
    /// any integer-valued number (`1e130` saturates `n` to `u128::MAX`).
    fn fits(&self, n: u128, types: &[Scalar]) -> bool {
        n.saturating_mul(self.min_len(types)) <= self.remaining() as u128 + 1
    }
}

struct Binary<'a> {
    data: &'a [u8],
    pos: usize,
    big: bool,
}

impl Values for Binary<'_> {
    fn value(&mut self, ty: Scalar) -> Result<Option<f64>, MeshErrorKind> {
        let end = self.pos + ty.size();
        let Some(b) = self.data.get(self.pos..end) else {
            return Ok(None);
        };
        self.pos = end;
        Ok(Some(ty.decode(b, self.big)))
    }
    fn skip(&mut self, ty: Scalar, n: u64) -> Result<bool, MeshErrorKind> {
        let bytes = n as u128 * ty.size() as u128;
        if bytes > (self.data.len() - self.pos) as u128 {
            return Ok(false);
        }
        self.pos += bytes as usize;
        Ok(true)
    }
    fn min_len(&self, types: &[Scalar]) -> u128 {
        types.iter().map(|t| t.size() as u128).sum()
    }
    fn remaining(&self) -> usize {
        self.data.len() - self.pos
    }
    fn line(&self) -> Option<usize> {
        None
    }
}

struct Ascii<'a> {
    data: &'a [u8],
    pos: usize,
    line: usize,
}

impl Values for Ascii<'_> {
    fn value(&mut self, _ty: Scalar) -> Result<Option<f64>, MeshErrorKind> {
        while let Some(&b) = self.data.get(self.pos) {
            if !b.is_ascii_whitespace() {
                break;
            }
            if b == b'\n' {
                self.line += 1;
            }
            self.pos += 1;
        }
        let start = self.pos;
        while self.data.get(self.pos).is_some_and(|b| !b.is_ascii_whitespace()) {
            self.pos += 1;
        }
        if start == self.pos {
            return Ok(None);
        }
        let tok = String::from_utf8_lossy(&self.data[start..self.pos]);
        // Integers are parsed as f64 too: exact for every PLY integer type,
        // and the callers check integrality where it matters.
        tok.parse::<f64>().map(Some).map_err(|_| syntax(self.line, format!("malformed number {}", quote(&tok))))
    }
    fn skip(&mut self, ty: Scalar, n: u64) -> Result<bool, MeshErrorKind> {
        for _ in 0..n {
            if self.value(ty)?.is_none() {
                return Ok(false);
            }
        }
        Ok(true)
    }
    fn min_len(&self, types: &[Scalar]) -> u128 {
        // At least one character and one separator per value.
        2 * types.len() as u128
    }
    fn remaining(&self) -> usize {
        self.data.len() - self.pos
    }
    fn line(&self) -> Option<usize> {
        Some(self.line)
    }
}

/// Parses a PLY file into a soup.
pub(crate) fn parse(data: &[u8]) -> Result<Soup, MeshErrorKind> {
    let h = parse_header(data)?;
    let body = &data[h.data_start..];
    match h.encoding {
        Encoding::Ascii => read_body(&mut Ascii { data: body, pos: 0, line: h.lines + 1 }, &h),
        Encoding::Binary { big } => read_body(&mut Binary { data: body, pos: 0, big }, &h),
    }
}

/// The fewest-bytes signature of one element: its scalars plus each list's
/// count (a list may be empty).
fn element_types(el: &Element) -> Vec<Scalar> {
    el.props
        .iter()
        .map(|p| match p.kind {
            Kind::Scalar(s) => s,
            Kind::List { count, .. } => count,
        })
        .collect()
}

fn read_body<R: Values>(r: &mut R, h: &Header) -> Result<Soup, MeshErrorKind> {
    let Some(vi) = h.elements.iter().position(|e| e.name == "vertex") else {
        return Err(MeshErrorKind::Malformed("the PLY header declares no \"vertex\" element".into()));
    };
    // A second "vertex" or "face" element would be read as data of no
    // meaning, and the first one's count would bound indices into the
    // other's positions.
    for name in ["vertex", "face"] {
        if h.elements.iter().filter(|e| e.name == name).count() > 1 {
            return Err(MeshErrorKind::Malformed(format!("the PLY header declares more than one \"{name}\" element")));
        }
    }
    let n_vertices = h.elements[vi].count;
    let fi = h.elements.iter().position(|e| e.name == "face");
    let mut soup = Soup::default();
    let mut idx: Vec<u32> = Vec::new();

    for (ei, el) in h.elements.iter().enumerate() {
        if el.count == 0 || (el.props.is_empty() && ei != vi) {
            continue;
        }
        let types = element_types(el);
        if !r.fits(el.count as u128, &types) {
            return Err(MeshErrorKind::Truncated(format!(
                "the header declares {} \"{}\" elements, more than the remaining data can hold",
                el.count, el.name
            )));
        }
        let ends = |i: u64| {
            MeshErrorKind::Truncated(format!("the data ends in \"{}\" element {i} of {} declared", el.name, el.count))
        };
        // Reads a list count, which must be a non-negative integer that the
        // rest of the file can hold.
        let list_len = |r: &mut R, i: u64, p: &Property, count: Scalar, item: Scalar| {
            let n = r.value(count)?.ok_or_else(|| ends(i))?;
            if n < 0.0 || n.fract() != 0.0 {
                return Err(MeshErrorKind::Malformed(format!(
                    "{}\"{}\" element {i}: list \"{}\" has invalid length {n}",
                    line_prefix(r.line()),
                    el.name,
                    p.name
                )));
            }
            if !r.fits(n as u128, &[item]) {
                return Err(ends(i));
            }
            Ok(n as u64)
        };

        if ei == vi {
            if el.count > u32::MAX as u64 {
                return Err(InvalidMesh::TooManyVertices(el.count as usize).into());
            }
            let coord = |name: &str| -> Result<usize, MeshErrorKind> {
                match el.props.iter().position(|p| p.name == name) {
                    Some(k) if matches!(el.props[k].kind, Kind::Scalar(_)) => Ok(k),
                    Some(_) => Err(MeshErrorKind::Malformed(format!("vertex property \"{name}\" is a list"))),
                    None => Err(MeshErrorKind::Malformed(format!("the vertex element has no \"{name}\" property"))),
                }
            };
            let slots = [coord("x")?, coord("y")?, coord("z")?];
            // `fits` above bounds the count by the file size.
            soup.positions.reserve_exact(el.count as usize);
            for i in 0..el.count {
                let mut xyz = [0.0; 3];
                for (k, p) in el.props.iter().enumerate() {
                    match p.kind {
                        Kind::Scalar(s) => {
                            let v = r.value(s)?.ok_or_else(|| ends(i))?;
                            if let Some(axis) = slots.iter().position(|&s| s == k) {
                                if !v.is_finite() {
                                    if let Some(line) = r.line() {
                                        return Err(syntax(line, format!("vertex {i} has a non-finite coordinate")));
                                    }
                                }
                                xyz[axis] = v;
                            }
                        }
                        Kind::List { count, item } => {
                            let n = list_len(r, i, p, count, item)?;
                            if !r.skip(item, n)? {
                                return Err(ends(i));
                            }
                        }
                    }
                }
                soup.positions.push(DVec3::from_array(xyz));
            }
        } else if Some(ei) == fi {
            let list = el.props.iter().enumerate().find_map(|(k, p)| match p.kind {
                Kind::List { item, .. } if p.name == "vertex_indices" || p.name == "vertex_index" => Some((k, item)),
                _ => None,
            });
            let Some((li, item)) = list else {
                return Err(MeshErrorKind::Malformed(
                    "the face element has no \"vertex_indices\" (or \"vertex_index\") list".into(),
                ));
            };
            // Faces may legally be empty lists, so the face count alone could
            // promise far more triangles than the bytes can encode.
            let mut tri_types = types.clone();
            tri_types.extend([item; 3]);
            let max_tris = r.remaining() as u128 / r.min_len(&tri_types).max(1);
            soup.tris.reserve(max_tris.min(el.count as u128) as usize);
            for i in 0..el.count {
                for (k, p) in el.props.iter().enumerate() {
                    match p.kind {
                        Kind::Scalar(s) => {
                            r.value(s)?.ok_or_else(|| ends(i))?;
                        }
                        Kind::List { count, item } if k == li => {
                            let n = list_len(r, i, p, count, item)?;
                            idx.clear();
                            for _ in 0..n {
                                let v = r.value(item)?.ok_or_else(|| ends(i))?;
                                if v.fract() != 0.0 || !v.is_finite() {
                                    return Err(MeshErrorKind::Malformed(format!(
                                        "{}face {i}: vertex index {v} is not an integer",
                                        line_prefix(r.line())
                                    )));
                                }
                                if v < 0.0 || v >= n_vertices as f64 {
                                    return Err(MeshErrorKind::IndexOutOfRange {
                                        face: i,
                                        index: v as i64,
                                        n_vertices,
                                        line: r.line(),
                                    });
                                }
                                idx.push(v as u32);
                            }
                            soup.push_polygon(&idx);
                        }
                        Kind::List { count, item } => {
                            let n = list_len(r, i, p, count, item)?;
                            if !r.skip(item, n)? {
                                return Err(ends(i));
                            }
                        }
                    }
                }
            }
        } else {
            for i in 0..el.count {
                for p in &el.props {
                    match p.kind {
                        Kind::Scalar(s) => {
                            if !r.skip(s, 1)? {
                                return Err(ends(i));
                            }
                        }
                        Kind::List { count, item } => {
                            let n = list_len(r, i, p, count, item)?;
                            if !r.skip(item, n)? {
                                return Err(ends(i));
                            }
                        }
                    }
                }
            }
        }
    }
    Ok(soup)
}

fn line_prefix(line: Option<usize>) -> String {
    super::line_prefix(line)
}
