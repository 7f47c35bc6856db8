//! The skeleton as a graph: nodes in space, edges between them.

pub mod paths;

use glam::DVec3;
use paths::{union, Adjacency};
use rbfskel_mesh::union_find::find;

/// A curve skeleton: a graph embedded in space.
///
/// Coordinates are in whatever frame the producer chose; the pipeline
/// returns them in the input mesh's own coordinates.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Skeleton {
    /// Node positions.
    pub nodes: Vec<DVec3>,
    /// Undirected edges `(a, b)` with `a < b`, no duplicates.
    pub edges: Vec<[u32; 2]>,
    /// Local radius per node: distance to the nearest surface point. Empty
    /// when unknown (a skeleton read from an `.obj`).
    pub radius: Vec<f64>,
    /// Whether each node is a cluster of local maxima (the paper's red
    /// points) rather than a snake sample (green). Empty when unknown.
    pub is_maximum: Vec<bool>,
    /// For each mesh vertex, the node it shrank to (the paper's M(q)), or
    /// `None` for a vertex whose ascent failed or that is on no triangle.
    /// Empty when unknown.
    pub correspondence: Vec<Option<u32>>,
}

/// Counts that describe a skeleton's shape as a graph.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub struct GraphStats {
    /// Nodes.
    pub nodes: usize,
    /// Edges.
    pub edges: usize,
    /// Connected components (isolated nodes count).
    pub components: usize,
    /// Independent cycles, `E - V + C`.
    pub loops: usize,
    /// Nodes of degree 1.
    pub leaves: usize,
    /// Branching regions: nodes of degree 3 or more, where one lies within
    /// the other's inscribed ball (closer than the larger of their local
    /// radii) and a skeleton path of at most twice that radius joins them,
    /// count once: four legs leaving a body axis a little apart are one
    /// junction, as in the truth, and so are two legs that part just below
    /// the body, still inside its ball (the solid's own axis forks there).
    /// Distance is measured straight, as the ball is: the path between two
    /// such points wanders with the snakes, by resolution. Without radii
    /// every such node counts.
    pub junctions: usize,
}

/// Each node's neighbours along `edges`, in edge order.
pub fn neighbours(n: usize, edges: &[[u32; 2]]) -> Vec<Vec<u32>> {
    Adjacency::new(n, edges, None).nodes
}

impl Skeleton {
    /// Degree of every node.
    pub fn degrees(&self) -> Vec<u32> {
        let mut d = vec![0u32; self.nodes.len()];
        for e in &self.edges {
            d[e[0] as usize] += 1;
            d[e[1] as usize] += 1;
        }
        d
    }

    /// Component label of every node, numbered by lowest node index.
    pub fn component_labels(&self) -> (Vec<u32>, usize) {
        let n = self.nodes.len();
        let mut parent: Vec<u32> = (0..n as u32).collect();
        for e in &self.edges {
            union(&mut parent, e[0], e[1]);
        }
        let mut label = vec![u32::MAX; n];
        let mut out = vec![0u32; n];
        let mut count = 0;
        for (v, o) in out.iter_mut().enumerate() {
            let r = find(&mut parent, v as u32) as usize;
            if label[r] == u32::MAX {
                label[r] = count;
                count += 1;
            }
            *o = label[r];
        }
        (out, count as usize)
    }

    /// Graph statistics: components, loops, leaves, junctions.
    pub fn stats(&self) -> GraphStats {
        let (_, components) = self.component_labels();
        let deg = self.degrees();
        GraphStats {
            nodes: self.nodes.len(),
            edges: self.edges.len(),
            components,
            loops: (self.edges.len() + components).saturating_sub(self.nodes.len()),
            leaves: deg.iter().filter(|&&d| d == 1).count(),
            junctions: self.junction_regions(&deg),
        }
    }

    fn junction_regions(&self, deg: &[u32]) -> usize {
        let n = self.nodes.len();
        if self.radius.len() != n {
            return deg.iter().filter(|&&d| d >= 3).count();
        }
        let adj = neighbours(n, &self.edges);
        // From each junction, walk the graph up to twice its radius;
        // junctions met on the way within its ball join its region. The
        // larger ball's walk reaches the smaller, so the test is symmetric,
        // and union-find keeps it order-free.
        let mut parent: Vec<u32> = (0..n as u32).collect();
        for j in (0..n).filter(|&v| deg[v] >= 3) {
            let limit = 2.0 * self.radius[j];
            let mut dist = std::collections::HashMap::from([(j, 0.0f64)]);
            let mut stack = vec![j];
            while let Some(v) = stack.pop() {
                let dv = dist[&v];
                for &u in &adj[v] {
                    let u = u as usize;
                    let du = dv + self.nodes[v].distance(self.nodes[u]);
                    if du <= limit && dist.get(&u).is_none_or(|&d| du < d) {
                        dist.insert(u, du);
                        stack.push(u);
                        if deg[u] >= 3 && self.nodes[u].distance(self.nodes[j]) <= self.radius[j] {
                            union(&mut parent, j as u32, u as u32);
                        }
                    }
                }
            }
        }
        (0..n).filter(|&v| deg[v] >= 3 && find(&mut parent, v as u32) == v as u32).count()
    }

    /// Total edge length.
    pub fn length(&self) -> f64 {
        self.edges.iter().map(|e| (self.nodes[e[0] as usize] - self.nodes[e[1] as usize]).length()).sum()
    }

    /// Points sampled along every edge at most `step` apart, nodes included:
    /// what distance measures between skeletons compare.
    pub fn sample(&self, step: f64) -> Vec<DVec3> {
        let mut out = self.nodes.clone();
        for e in &self.edges {
            let (a, b) = (self.nodes[e[0] as usize], self.nodes[e[1] as usize]);
            let n = ((a - b).length() / step).ceil() as usize;
            for k in 1..n {
                out.push(a.lerp(b, k as f64 / n as f64));
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A body axis along x with radius `rb`, and a fork of radius `rf` at
    /// depth `depth` below x = 0.5 with two legs and a stem up to the axis.
    fn body_with_fork(rb: f64, rf: f64, depth: f64) -> Skeleton {
        let mut nodes: Vec<DVec3> = (0..=10).map(|i| DVec3::new(0.1 * i as f64, 0.0, 0.0)).collect();
        let mut radius = vec![rb; nodes.len()];
        let mut edges: Vec<[u32; 2]> = (0..10).map(|i| [i, i + 1]).collect();
        let fork = nodes.len() as u32;
        nodes.push(DVec3::new(0.5, -depth, 0.0));
        radius.push(rf);
        edges.push([5, fork]);
        for z in [-0.3, 0.3] {
            let leg = nodes.len() as u32;
            nodes.push(DVec3::new(0.5, -depth - 0.5, z));
            radius.push(rf);
            edges.push([fork, leg]);
        }
        Skeleton { nodes, edges, radius, ..Default::default() }
    }

    #[test]
    fn a_fork_within_the_body_ball_is_one_junction() {
        assert_eq!(body_with_fork(0.2, 0.08, 0.18).stats().junctions, 1);
    }

    #[test]
    fn a_fork_inside_the_body_ball_along_a_winding_path_is_one_junction() {
        // The stem from the axis to the fork detours sideways: a path longer
        // than the body's radius to a fork inside its ball.
        let mut s = body_with_fork(0.2, 0.08, 0.18);
        let fork = 11u32;
        let k = s.edges.iter().position(|&e| e == [5, fork]).unwrap();
        let mid = s.nodes.len() as u32;
        s.nodes.push(DVec3::new(0.58, -0.09, 0.0));
        s.radius.push(0.15);
        s.edges[k] = [5, mid];
        s.edges.push([mid, fork]);
        let path = s.nodes[5].distance(s.nodes[mid as usize]) + s.nodes[mid as usize].distance(s.nodes[11]);
        assert!(path > 0.2 && s.nodes[5].distance(s.nodes[11]) < 0.2);
        assert_eq!(s.stats().junctions, 1);
    }

    #[test]
    fn a_fork_far_below_the_body_is_its_own_junction() {
        let s = body_with_fork(0.2, 0.08, 0.5).stats();
        assert_eq!((s.junctions, s.leaves, s.loops), (2, 4, 0));
    }
}
