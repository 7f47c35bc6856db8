//! SWC neuron morphology: `id type x y z radius parent`, one node a line.
//!
//! SWC stores a forest as parent pointers. A skeleton with loops is written
//! as its breadth-first spanning forest, as neuron tools want it: each loop
//! is cut at the edge the search reaches last, and the cut edges are listed
//! in a `# cut:` header line (SWC ids), so nothing is lost silently and the
//! loops can be restored. Each component is rooted at its node of largest radius (its
//! lowest-numbered node when radii are unknown), and nodes are listed
//! breadth-first from the root, so every parent precedes its children as
//! many SWC tools expect. The type column is 0 (undefined): a curve skeleton
//! has no soma, axon or dendrite.

use super::{malformed, parse_f64, tokens, SkeletonIoErrorKind};
use crate::Skeleton;
use glam::DVec3;
use std::collections::{HashMap, VecDeque};
use std::io::{self, Write};

/// Marks a file written from a skeleton without radii, whose radius column
/// therefore holds placeholder zeros; reading it back gives no radii rather
/// than invented ones.
const NO_RADIUS: &str = "# radius unknown: the radius column is 0";

/// The write order: `(node, parent node)` per line, and the edges left
/// out to cut the loops.
pub(super) struct Plan {
    order: Vec<(u32, Option<u32>)>,
    cut: Vec<[u32; 2]>,
}

/// How many edges SWC leaves out of this skeleton: one per independent loop.
pub fn loops_cut(skel: &Skeleton) -> usize {
    let (_, components) = skel.component_labels();
    (super::normalise_edges(skel.edges.clone()).len() + components).saturating_sub(skel.nodes.len())
}

pub(super) fn plan(skel: &Skeleton, edges: &[[u32; 2]]) -> Result<Plan, SkeletonIoErrorKind> {
    let n = skel.nodes.len();
    let (labels, components) = skel.component_labels();
    let adj = crate::neighbours(n, edges);
    // First node of largest radius per component (ties and unknown radii go
    // to the lowest index).
    let mut root: Vec<Option<u32>> = vec![None; components];
    for (v, &c) in labels.iter().enumerate() {
        let c = c as usize;
        let better = match root[c] {
            None => true,
            Some(r) => skel.radius.len() == n && skel.radius[v] > skel.radius[r as usize],
        };
        if better {
            root[c] = Some(v as u32);
        }
    }
    let mut seen = vec![false; n];
    let mut order = Vec::with_capacity(n);
    let mut queue = VecDeque::new();
    for r in root.into_iter().flatten() {
        seen[r as usize] = true;
        queue.push_back((r, None));
        while let Some((v, parent)) = queue.pop_front() {
            order.push((v, parent));
            for &u in &adj[v as usize] {
                if !seen[u as usize] {
                    seen[u as usize] = true;
                    queue.push_back((u, Some(v)));
                }
            }
        }
    }
    let mut tree: std::collections::HashSet<[u32; 2]> = std::collections::HashSet::with_capacity(n);
    for &(v, parent) in &order {
        if let Some(u) = parent {
            tree.insert([v.min(u), v.max(u)]);
        }
    }
    let cut = edges.iter().copied().filter(|e| !tree.contains(e)).collect();
    Ok(Plan { order, cut })
}

pub(super) fn write(skel: &Skeleton, plan: &Plan, w: &mut dyn Write) -> io::Result<()> {
    let n = skel.nodes.len();
    let with_radius = skel.radius.len() == n;
    writeln!(w, "# rbfskel curve skeleton: {n} nodes")?;
    writeln!(w, "# id type x y z radius parent (type 0 = undefined; parent -1 = root)")?;
    if !with_radius && n > 0 {
        writeln!(w, "{NO_RADIUS}")?;
    }
    let mut id = vec![0u64; n];
    for (k, &(v, _)) in plan.order.iter().enumerate() {
        id[v as usize] = k as u64 + 1;
    }
    if !plan.cut.is_empty() {
        let pairs: Vec<String> =
            plan.cut.iter().map(|e| format!("{}-{}", id[e[0] as usize], id[e[1] as usize])).collect();
        writeln!(w, "# cut: {} loop edge(s) not written (SWC holds a tree): {}", plan.cut.len(), pairs.join(" "))?;
    }
    for &(v, parent) in &plan.order {
        let p = skel.nodes[v as usize];
        let r = if with_radius { skel.radius[v as usize] } else { 0.0 };
        let parent = parent.map_or(-1, |u| id[u as usize] as i64);
        writeln!(w, "{} 0 {} {} {} {} {}", id[v as usize], p.x, p.y, p.z, r, parent)?;
    }
    Ok(())
}

/// Reads any SWC: ids need not be contiguous or ordered, and a parent may
/// appear after its child; any negative parent marks a root.
pub(super) fn read(text: &str) -> Result<Skeleton, SkeletonIoErrorKind> {
    let mut nodes = Vec::new();
    let mut radius = Vec::new();
    let mut index_of: HashMap<i64, u32> = HashMap::new();
    let mut parents: Vec<(usize, u32, i64)> = Vec::new();
    let mut radius_unknown = false;
    for (i, line) in text.lines().enumerate() {
        let ln = i + 1;
        if line.trim() == NO_RADIUS {
            radius_unknown = true;
        }
        let t: Vec<&str> = tokens(line).collect();
        if t.is_empty() {
            continue;
        }
        if t.len() < 7 {
            return Err(malformed(ln, format!("SWC needs 7 columns (id type x y z radius parent), found {}", t.len())));
        }
        let int = |tok: &str, what: &str| -> Result<i64, SkeletonIoErrorKind> {
            tok.parse().map_err(|_| malformed(ln, format!("{what} {tok:?} is not an integer")))
        };
        let id = int(t[0], "id")?;
        let parent = int(t[6], "parent")?;
        let p = DVec3::new(
            parse_f64(t[2], ln, "coordinate")?,
            parse_f64(t[3], ln, "coordinate")?,
            parse_f64(t[4], ln, "coordinate")?,
        );
        let r = parse_f64(t[5], ln, "radius")?;
        if nodes.len() >= u32::MAX as usize {
            return Err(malformed(ln, "more nodes than a u32 index can address"));
        }
        let v = nodes.len() as u32;
        if index_of.insert(id, v).is_some() {
            return Err(malformed(ln, format!("id {id} appears twice")));
        }
        nodes.push(p);
        radius.push(r);
        parents.push((ln, v, parent));
    }
    let mut edges = Vec::with_capacity(parents.len());
    for (ln, v, parent) in parents {
        if parent < 0 {
            continue;
        }
        let Some(&u) = index_of.get(&parent) else {
            return Err(malformed(ln, format!("parent id {parent} is not the id of any node")));
        };
        edges.push([v, u]);
    }
    if radius_unknown {
        radius.clear();
    }
    Ok(Skeleton { nodes, edges, radius, ..Default::default() })
}
