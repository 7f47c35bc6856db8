//! Ground-truth curve skeletons: the axis curves of a shape's primitives,
//! joined into a graph.

use crate::{Primitive, Shape};
use glam::DVec3;
use serde::{Deserialize, Serialize};

/// Largest distance between consecutive truth polyline points.
pub const TRUTH_SPACING: f64 = 0.01;

/// Points closer than this are the same graph node. Generous compared with
/// rounding, tight compared with any feature of the shapes.
const WELD: f64 = 1e-9;

/// The known curve skeleton of a shape, as written to
/// `<name>.truth.json`.
///
/// `polylines` are the graph's branches: each runs between two nodes that
/// are leaves or junctions, passing through degree-2 joints (where one
/// primitive's axis continues into another's). A loop without junctions is
/// a closed polyline whose last point repeats its first. Branches share
/// their end points exactly (up to JSON rounding), which is how
/// [`Truth::truth_graph`] finds the nodes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Truth {
    /// Shape name.
    pub name: String,
    /// Branches of the skeleton; consecutive points at most
    /// [`TRUTH_SPACING`] apart.
    pub polylines: Vec<Vec<[f64; 3]>>,
    /// Local radius at each polyline point: `−sdf`, the depth inside the
    /// deepest primitive. This is the distance to the surface except near
    /// junctions, where the union's true inscribed radius can be larger.
    pub radius: Vec<Vec<f64>>,
    /// Connected components of the skeleton graph.
    pub components: usize,
    /// Independent cycles (the first Betti number, `E − V + C`); equals the
    /// surface genus for these shapes.
    pub loops: usize,
    /// Nodes of degree 1 (branch ends).
    pub leaves: usize,
    /// Nodes of degree ≥ 3; a hub where many branches meet counts once.
    pub junctions: usize,
}

/// One branch of a [`TruthGraph`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TruthEdge {
    /// Node at the polyline's first point.
    pub a: usize,
    /// Node at the polyline's last point (equal to `a` for a closed loop).
    pub b: usize,
    /// Index into [`Truth::polylines`].
    pub polyline: usize,
}

/// The skeleton as a graph of branch end points and branches.
#[derive(Clone, Debug, PartialEq)]
pub struct TruthGraph {
    /// Node positions.
    pub nodes: Vec<DVec3>,
    /// Branches; a closed loop is a self-loop edge.
    pub edges: Vec<TruthEdge>,
}

impl TruthGraph {
    /// Degree of each node; a self-loop counts twice.
    pub fn degrees(&self) -> Vec<usize> {
        let mut d = vec![0; self.nodes.len()];
        for e in &self.edges {
            d[e.a] += 1;
            d[e.b] += 1;
        }
        d
    }

    /// Number of connected components (an isolated node is one).
    pub fn components(&self) -> usize {
        let mut parent: Vec<usize> = (0..self.nodes.len()).collect();
        fn find(p: &mut [usize], mut x: usize) -> usize {
            while p[x] != x {
                p[x] = p[p[x]];
                x = p[x];
            }
            x
        }
        let mut count = self.nodes.len();
        for e in &self.edges {
            let (ra, rb) = (find(&mut parent, e.a), find(&mut parent, e.b));
            if ra != rb {
                parent[ra.max(rb)] = ra.min(rb);
                count -= 1;
            }
        }
        count
    }

    /// Independent cycles, `E − V + C`.
    pub fn loops(&self) -> usize {
        self.edges.len() + self.components() - self.nodes.len()
    }

    /// Nodes of degree 1.
    pub fn leaves(&self) -> usize {
        self.degrees().iter().filter(|&&d| d == 1).count()
    }

    /// Nodes of degree ≥ 3.
    pub fn junctions(&self) -> usize {
        self.degrees().iter().filter(|&&d| d >= 3).count()
    }
}

fn find_or_add(nodes: &mut Vec<DVec3>, p: DVec3) -> usize {
    if let Some(i) = nodes.iter().position(|&q| (q - p).length() <= WELD) {
        i
    } else {
        nodes.push(p);
        nodes.len() - 1
    }
}

impl Truth {
    /// The branch graph: nodes are the polylines' end points (welded within
    /// 1e-9, so it works on truth read back from JSON), edges the polylines.
    /// A one-point polyline is an isolated node.
    pub fn truth_graph(&self) -> TruthGraph {
        let mut nodes = Vec::new();
        let mut edges = Vec::new();
        for (i, pl) in self.polylines.iter().enumerate() {
            let (Some(first), Some(last)) = (pl.first(), pl.last()) else {
                continue;
            };
            let a = find_or_add(&mut nodes, DVec3::from_array(*first));
            if pl.len() == 1 {
                continue;
            }
            let b = find_or_add(&mut nodes, DVec3::from_array(*last));
            edges.push(TruthEdge { a, b, polyline: i });
        }
        TruthGraph { nodes, edges }
    }

    /// Every skeleton point once (shared branch ends and the repeated point
    /// of closed loops are not repeated) with its radius, for nearest-point
    /// comparisons.
    pub fn sample_points(&self) -> (Vec<DVec3>, Vec<f64>) {
        let mut seen = std::collections::HashSet::new();
        let (mut pts, mut rad) = (Vec::new(), Vec::new());
        for (pl, rl) in self.polylines.iter().zip(&self.radius) {
            for (p, &r) in pl.iter().zip(rl) {
                if seen.insert(p.map(f64::to_bits)) {
                    pts.push(DVec3::from_array(*p));
                    rad.push(r);
                }
            }
        }
        (pts, rad)
    }

    /// Pretty JSON with one point per line: readable and diff-friendly, a
    /// fraction of the size of `serde_json::to_string_pretty`. Parses back
    /// with `serde_json::from_str`.
    pub fn to_json(&self) -> String {
        let num = |x: f64| serde_json::to_string(&x).expect("finite float");
        let mut s = String::from("{\n");
        s += &format!("  \"name\": {},\n", serde_json::to_string(&self.name).expect("string"));
        s += &format!("  \"components\": {},\n", self.components);
        s += &format!("  \"loops\": {},\n", self.loops);
        s += &format!("  \"leaves\": {},\n", self.leaves);
        s += &format!("  \"junctions\": {},\n", self.junctions);
        s += "  \"polylines\": [\n";
        for (i, pl) in self.polylines.iter().enumerate() {
            s += "    [\n";
            for (j, p) in pl.iter().enumerate() {
                let sep = if j + 1 < pl.len() { "," } else { "" };
                s += &format!("      [{}, {}, {}]{sep}\n", num(p[0]), num(p[1]), num(p[2]));
            }
            s += if i + 1 < self.polylines.len() { "    ],\n" } else { "    ]\n" };
        }
        s += "  ],\n  \"radius\": [\n";
        for (i, rl) in self.radius.iter().enumerate() {
            s += "    [";
            for (j, chunk) in rl.chunks(8).enumerate() {
                s += if j == 0 { "\n      " } else { ",\n      " };
                s += &chunk.iter().map(|&r| num(r)).collect::<Vec<_>>().join(", ");
            }
            s += if i + 1 < self.radius.len() { "\n    ],\n" } else { "\n    ]\n" };
        }
        s += "  ]\n}\n";
        s
    }
}

/// A piece of an axis curve between two nodes.
struct Piece {
    a: usize,
    b: usize,
    pts: Vec<DVec3>,
}

/// Samples primitive `prim`'s axis from parameter `t0` to `t1` (with `t1`
/// possibly past 1 on a closed curve), ending exactly at the node points.
fn sample(prim: &Primitive, t0: f64, t1: f64, pa: DVec3, pb: DVec3) -> Vec<DVec3> {
    let len = prim.axis_length() * (t1 - t0);
    let n = ((len / TRUTH_SPACING).ceil() as usize).max(1);
    (0..=n)
        .map(|i| match i {
            0 => pa,
            _ if i == n => pb,
            _ => {
                let t = t0 + (t1 - t0) * i as f64 / n as f64;
                prim.axis_point(if t > 1.0 { t - 1.0 } else { t })
            }
        })
        .collect()
}

/// The point where the straight axes of two capsules (or slabs) meet, if
/// they meet at a point inside both (not at an end, which the ends' nodes
/// already cover).
fn crossing(p: &Primitive, q: &Primitive) -> Option<DVec3> {
    let seg = |p: &Primitive| match *p {
        Primitive::Capsule { a, b, .. } | Primitive::Slab { a, b, .. } => (a != b).then_some((a, b)),
        Primitive::Arc { .. } => None,
    };
    let ((a, b), (c, d)) = (seg(p)?, seg(q)?);
    // Closest points of the two lines, then whether they coincide.
    let (u, v, w) = (b - a, d - c, a - c);
    let (uu, uv, vv, uw, vw) = (u.dot(u), u.dot(v), v.dot(v), u.dot(w), v.dot(w));
    let den = uu * vv - uv * uv;
    if den <= 1e-12 * uu * vv {
        return None;
    }
    let (s, t) = ((uv * vw - vv * uw) / den, (uu * vw - uv * uw) / den);
    let inside = |x: f64| x > 1e-9 && x < 1.0 - 1e-9;
    let (x, y) = (a + s * u, c + t * v);
    (inside(s) && inside(t) && x.distance(y) <= WELD).then_some(x)
}

pub(crate) fn truth_of(shape: &Shape) -> Truth {
    let prims = &shape.primitives;
    // Nodes: axis ends and ball centres. Where an end lies inside another
    // axis (a leg leaving the body's axis), that axis is split there below.
    let mut nodes: Vec<DVec3> = Vec::new();
    for p in prims {
        if !p.is_closed() {
            find_or_add(&mut nodes, p.axis_point(0.0));
            find_or_add(&mut nodes, p.axis_point(1.0));
        }
    }
    // Where two straight axes cross in their interiors (a plus sign), the
    // crossing is a node of both: the skeleton of the union branches there.
    for (i, p) in prims.iter().enumerate() {
        for q in &prims[i + 1..] {
            if let Some(x) = crossing(p, q) {
                find_or_add(&mut nodes, x);
            }
        }
    }
    let mut pieces: Vec<Piece> = Vec::new();
    for prim in prims.iter().filter(|p| !p.is_point()) {
        let mut cuts: Vec<(f64, usize)> = nodes
            .iter()
            .enumerate()
            .filter(|(_, &n)| (prim.closest_axis_point(n) - n).length() <= WELD)
            .map(|(i, &n)| (prim.axis_param(n), i))
            .collect();
        if prim.is_closed() {
            if cuts.is_empty() {
                // A loop needs one node to hang on.
                let p = prim.axis_point(0.0);
                cuts.push((0.0, find_or_add(&mut nodes, p)));
            }
            cuts.sort_by(|x, y| x.0.total_cmp(&y.0));
            let first = cuts[0];
            cuts.push((first.0 + 1.0, first.1));
        } else {
            cuts.sort_by(|x, y| x.0.total_cmp(&y.0));
        }
        for w in cuts.windows(2) {
            let ((t0, a), (t1, b)) = (w[0], w[1]);
            if a == b && !prim.is_closed() {
                continue;
            }
            pieces.push(Piece { a, b, pts: sample(prim, t0, t1, nodes[a], nodes[b]) });
        }
    }

    // Join pieces through degree-2 nodes into branches.
    let mut inc: Vec<Vec<(usize, bool)>> = vec![Vec::new(); nodes.len()];
    for (i, p) in pieces.iter().enumerate() {
        inc[p.a].push((i, false));
        inc[p.b].push((i, true));
    }
    let deg: Vec<usize> = inc.iter().map(Vec::len).collect();
    let mut used = vec![false; pieces.len()];
    let oriented = |i: usize, reversed: bool| -> (Vec<DVec3>, usize) {
        let p = &pieces[i];
        if reversed {
            (p.pts.iter().rev().copied().collect(), p.a)
        } else {
            (p.pts.clone(), p.b)
        }
    };
    let walk = |start_piece: usize, reversed: bool, used: &mut Vec<bool>, stop_at: Option<usize>| {
        used[start_piece] = true;
        let (mut pts, mut cur) = oriented(start_piece, reversed);
        while deg[cur] == 2 && Some(cur) != stop_at {
            let Some(&(next, rev)) = inc[cur].iter().find(|(i, _)| !used[*i]) else {
                break;
            };
            used[next] = true;
            let (more, end) = oriented(next, rev);
            pts.extend_from_slice(&more[1..]);
            cur = end;
        }
        pts
    };
    let mut branches: Vec<Vec<DVec3>> = Vec::new();
    for n in 0..nodes.len() {
        if deg[n] == 2 {
            continue;
        }
        if deg[n] == 0 {
            branches.push(vec![nodes[n]]);
            continue;
        }
        for &(i, rev) in &inc[n] {
            if !used[i] {
                branches.push(walk(i, rev, &mut used, None));
            }
        }
    }
    // What is left are cycles of degree-2 nodes only.
    for i in 0..pieces.len() {
        if !used[i] {
            let start = pieces[i].a;
            branches.push(walk(i, false, &mut used, Some(start)));
        }
    }

    let polylines: Vec<Vec<[f64; 3]>> = branches.iter().map(|b| b.iter().map(|p| p.to_array()).collect()).collect();
    let radius = branches.iter().map(|b| b.iter().map(|&p| -shape.sdf(p)).collect()).collect();
    let mut truth =
        Truth { name: shape.name.to_string(), polylines, radius, components: 0, loops: 0, leaves: 0, junctions: 0 };
    let g = truth.truth_graph();
    truth.components = g.components();
    truth.loops = g.loops();
    truth.leaves = g.leaves();
    truth.junctions = g.junctions();
    truth
}
