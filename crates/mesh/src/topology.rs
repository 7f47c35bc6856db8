//! Edges, connected components, boundaries and genus.

use crate::union_find::find;
use crate::TriMesh;
use rayon::prelude::*;

/// An undirected edge as one sortable integer, low vertex in the high bits:
/// sorting these sorts the edges as `[low, high]` pairs, at the cost of one
/// comparison instead of two.
fn edge_key(a: u32, b: u32) -> u64 {
    (u64::from(a.min(b)) << 32) | u64::from(a.max(b))
}

/// The unique undirected edges of a mesh and how many faces share each.
#[derive(Clone, Debug)]
pub struct EdgeTopology {
    /// Unique edges `(a, b)` with `a < b`, sorted.
    pub edges: Vec<[u32; 2]>,
    /// Number of triangles on each edge (1: boundary, 2: manifold, more: non-manifold).
    pub face_count: Vec<u32>,
}

impl EdgeTopology {
    /// Collects the edges of `mesh`, sorted so the result does not depend on
    /// hashing or thread count.
    pub fn of(mesh: &TriMesh) -> Self {
        Self::of_triangles(mesh.triangles())
    }

    /// [`EdgeTopology::of`] a list of triangles.
    pub fn of_triangles(triangles: &[[u32; 3]]) -> Self {
        // Filled in place: collecting a flat map would hold the edges twice.
        let mut all = vec![0u64; 3 * triangles.len()];
        all.par_chunks_mut(3).zip(triangles).for_each(|(out, t)| {
            for k in 0..3 {
                out[k] = edge_key(t[k], t[(k + 1) % 3]);
            }
        });
        all.par_sort_unstable();
        let mut edges = Vec::with_capacity(all.len() / 2 + 1);
        let mut face_count: Vec<u32> = Vec::with_capacity(all.len() / 2 + 1);
        let mut last = u64::MAX;
        for e in all {
            if e == last {
                *face_count.last_mut().expect("pushed with edge") += 1;
            } else {
                edges.push([(e >> 32) as u32, e as u32]);
                face_count.push(1);
                last = e;
            }
        }
        Self { edges, face_count }
    }

    /// Number of boundary edges (on exactly one triangle).
    pub fn n_boundary(&self) -> usize {
        self.face_count.iter().filter(|&&c| c == 1).count()
    }

    /// Number of non-manifold edges (on three or more triangles).
    pub fn n_nonmanifold(&self) -> usize {
        self.face_count.iter().filter(|&&c| c > 2).count()
    }
}

/// Connected components of the vertices reachable through triangles.
#[derive(Clone, Debug)]
pub struct Components {
    /// Component of each vertex; `u32::MAX` for a vertex on no triangle.
    pub vertex_label: Vec<u32>,
    /// Component of each triangle.
    pub triangle_label: Vec<u32>,
    /// Number of components.
    pub count: usize,
}

impl Components {
    /// Labels components in order of their lowest vertex index, so labels
    /// are deterministic.
    pub fn of(mesh: &TriMesh) -> Self {
        let n = mesh.n_vertices();
        let mut parent: Vec<u32> = (0..n as u32).collect();
        let mut used = vec![false; n];
        for t in mesh.triangles() {
            for &v in t {
                used[v as usize] = true;
            }
            for k in 1..3 {
                let (a, b) = (find(&mut parent, t[0]), find(&mut parent, t[k]));
                if a != b {
                    let (lo, hi) = (a.min(b), a.max(b));
                    parent[hi as usize] = lo;
                }
            }
        }
        let mut root_label = vec![u32::MAX; n];
        let mut vertex_label = vec![u32::MAX; n];
        let mut count = 0u32;
        for v in 0..n {
            if !used[v] {
                continue;
            }
            let r = find(&mut parent, v as u32) as usize;
            if root_label[r] == u32::MAX {
                root_label[r] = count;
                count += 1;
            }
            vertex_label[v] = root_label[r];
        }
        let triangle_label = mesh.triangles().iter().map(|t| vertex_label[t[0] as usize]).collect();
        Self { vertex_label, triangle_label, count: count as usize }
    }
}

/// One component's Euler characteristic, boundary loops, and whether it
/// is closed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ComponentEuler {
    /// χ = V − E + F.
    pub chi: i64,
    /// Loops of boundary edges (edges on one triangle): chains of boundary
    /// edges joined at their vertices.
    pub boundary_loops: i64,
    /// Whether every edge of the component is on exactly two triangles.
    pub closed: bool,
    /// Pieces of the surface once split at the vertices where holes touch:
    /// 1 but where a patch hangs on the rest by single vertices only.
    pub pieces: i64,
}

impl ComponentEuler {
    /// The genus (2p − χ − b)/2 of an orientable surface of p pieces with
    /// b boundary loops, at least 0: the genus of the surface with its
    /// holes capped.
    pub fn genus(&self) -> i64 {
        ((2 * self.pieces - self.chi - self.boundary_loops) / 2).max(0)
    }
}

impl Components {
    /// Each component's Euler characteristic and closedness, from the
    /// mesh's triangles and edges (`edges` = [`EdgeTopology::of`] the same
    /// mesh).
    ///
    /// Two holes that touch at a vertex (a scan's dropout leaves many) are
    /// two loops, and that vertex is two vertices of the surface, one per
    /// fan of triangles around it: counted as one vertex on one loop, each
    /// such touch would add a handle that is not there.
    pub fn euler(&self, triangles: &[[u32; 3]], edges: &EdgeTopology) -> Vec<ComponentEuler> {
        let n = self.count;
        let mut chi = vec![0i64; n];
        let mut closed = vec![true; n];
        for &l in &self.vertex_label {
            if l != u32::MAX {
                chi[l as usize] += 1;
            }
        }
        for (edge, &c) in edges.edges.iter().zip(&edges.face_count) {
            let l = self.vertex_label[edge[0] as usize] as usize;
            chi[l] -= 1;
            closed[l] &= c == 2;
        }
        for &l in &self.triangle_label {
            chi[l as usize] += 1;
        }
        let mut loops = vec![0i64; n];
        let mut pieces = vec![1i64; n];
        if edges.n_boundary() > 0 {
            let (walks, extra_fans) = boundary_walks(triangles, edges);
            for (walk, _) in walks {
                loops[self.vertex_label[walk[0] as usize] as usize] += 1;
            }
            for &v in &extra_fans {
                chi[self.vertex_label[v as usize] as usize] += 1;
            }
            if !extra_fans.is_empty() {
                pieces = vec![0; n];
                for root in edge_connected_roots(triangles) {
                    pieces[self.triangle_label[root as usize] as usize] += 1;
                }
            }
        }
        (0..n)
            .map(|c| ComponentEuler { chi: chi[c], boundary_loops: loops[c], closed: closed[c], pieces: pieces[c] })
            .collect()
    }

    /// The boundary loops of each component that are not boundary of
    /// `whole`, a mesh it was cut from by taking triangles away (`whole` =
    /// [`EdgeTopology::of`] that mesh), each as its component and its
    /// vertices: where a part of a union was cut along the region buried
    /// in another part, the seams along which the union's surface is
    /// glued, not holes.
    pub fn cut_loops(
        &self,
        triangles: &[[u32; 3]],
        edges: &EdgeTopology,
        whole: &EdgeTopology,
    ) -> Vec<(u32, Vec<u32>)> {
        if edges.n_boundary() == 0 {
            return Vec::new();
        }
        let on_boundary_of_whole = |a: u32, b: u32| {
            let e = [a.min(b), a.max(b)];
            whole.edges.binary_search(&e).is_ok_and(|i| whole.face_count[i] == 1)
        };
        boundary_walks(triangles, edges)
            .0
            .into_iter()
            .filter(|(walk, _)| walk.len() >= 2 && !on_boundary_of_whole(walk[0], walk[1]))
            .map(|(walk, _)| (self.vertex_label[walk[0] as usize], walk))
            .collect()
    }

    /// The genus of each component with its holes capped, whatever their
    /// size: the handles of the solid a user sees. A hole is a missed spot
    /// or a cut, and neither adds a handle; an opening that cuts through a
    /// handle (a ring cut across) leaves none, which capping counts right.
    /// `None` for a component with edges on more than two triangles, whose
    /// Euler characteristic gives no genus.
    pub fn capped_genus(&self, triangles: &[[u32; 3]], edges: &EdgeTopology) -> Vec<Option<usize>> {
        let mut manifold = vec![true; self.count];
        for (e, &c) in edges.edges.iter().zip(&edges.face_count) {
            if c > 2 {
                manifold[self.vertex_label[e[0] as usize] as usize] = false;
            }
        }
        self.euler(triangles, edges).iter().zip(manifold).map(|(e, m)| m.then(|| e.genus() as usize)).collect()
    }
}

/// Whether every undirected edge is on an even number of triangles, so
/// none is a boundary edge: the XOR of a mixing hash of each triangle's
/// edges, zero when each edge comes an even number of times (and, for a
/// mesh with one on an odd number, zero only by a 2⁻⁶⁴ accident). Sorting
/// the edges of a multi-million-triangle mesh costs half a second, and
/// closed manifold meshes, the common case, have no boundary edge and no
/// edge on three triangles.
pub(crate) fn every_edge_even(mesh: &TriMesh) -> bool {
    let mix = |a: u32, b: u32| {
        // SplitMix64's finaliser over the edge as one integer.
        let mut z = (u64::from(a.min(b)) << 32 | u64::from(a.max(b))).wrapping_add(0x9e37_79b9_7f4a_7c15);
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    };
    let x = mesh
        .triangles()
        .par_iter()
        .map(|t| mix(t[0], t[1]) ^ mix(t[1], t[2]) ^ mix(t[2], t[0]))
        .reduce(|| 0, |a, b| a ^ b);
    x == 0
}

/// One triangle of each set of triangles joined through shared edges (not
/// through single vertices).
fn edge_connected_roots(triangles: &[[u32; 3]]) -> Vec<u32> {
    let mut half: Vec<(u64, u32)> = triangles
        .par_iter()
        .enumerate()
        .flat_map_iter(|(t, tri)| (0..3).map(move |k| (edge_key(tri[k], tri[(k + 1) % 3]), t as u32)))
        .collect();
    half.par_sort_unstable();
    let mut parent: Vec<u32> = (0..triangles.len() as u32).collect();
    for w in half.windows(2) {
        if w[0].0 == w[1].0 {
            let (a, b) = (find(&mut parent, w[0].1), find(&mut parent, w[1].1));
            parent[a.max(b) as usize] = a.min(b);
        }
    }
    (0..triangles.len() as u32).filter(|&t| find(&mut parent, t) == t).collect()
}

/// The boundary's walks, and one entry per extra fan at a vertex where
/// holes touch (a vertex with k outgoing boundary half-edges is k vertices
/// of the surface). A walk follows each boundary half-edge `a → b`, in the
/// direction its triangle runs it, to the next one out of `b` around the
/// same fan of triangles, which at an ordinary boundary vertex is the only
/// one; it is its vertices, and whether it came back to its start (a
/// hole; on a non-manifold boundary a walk can break off). Deterministic:
/// walks start from the lowest unused half-edge.
pub(crate) fn boundary_walks(triangles: &[[u32; 3]], edges: &EdgeTopology) -> (Vec<(Vec<u32>, bool)>, Vec<u32>) {
    let count = |a: u32, b: u32| {
        let e = [a.min(b), a.max(b)];
        edges.edges.binary_search(&e).map_or(0, |i| edges.face_count[i])
    };
    // Boundary half-edges as the triangles run them, sorted by origin.
    let mut half: Vec<([u32; 2], u32)> = triangles
        .par_iter()
        .enumerate()
        .flat_map_iter(|(t, tri)| (0..3).map(move |k| ([tri[k], tri[(k + 1) % 3]], t as u32)))
        .filter(|&([a, b], _)| count(a, b) == 1)
        .collect();
    half.sort_unstable();
    let out_of = |v: u32| {
        let lo = half.partition_point(|h| h.0[0] < v);
        lo..lo + half[lo..].iter().take_while(|h| h.0[0] == v).count()
    };
    let mut extra = Vec::new();
    let mut pinched = std::collections::BTreeSet::new();
    let mut k = 0;
    while k < half.len() {
        let r = out_of(half[k].0[0]);
        if r.len() > 1 {
            extra.extend(std::iter::repeat_n(half[k].0[0], r.len() - 1));
            pinched.insert(half[k].0[0]);
        }
        k = r.end;
    }
    // The triangles around each vertex where holes touch, for the fan walk.
    let mut around: std::collections::BTreeMap<u32, Vec<u32>> = std::collections::BTreeMap::new();
    if !pinched.is_empty() {
        for (t, tri) in triangles.iter().enumerate() {
            for v in tri {
                if pinched.contains(v) {
                    around.entry(*v).or_default().push(t as u32);
                }
            }
        }
    }
    // `tri` turned so that `v` comes first: (v, p, q).
    let turned = |tri: [u32; 3], v: u32| {
        let i = tri.iter().position(|&x| x == v).expect("the triangle has the vertex");
        [tri[i], tri[(i + 1) % 3], tri[(i + 2) % 3]]
    };
    let successor = |h: usize| -> Option<usize> {
        let ([_, b], t) = half[h];
        let r = out_of(b);
        if r.len() <= 1 {
            return (r.len() == 1).then_some(r.start);
        }
        // Around `b` from the triangle that holds `a → b` (its `q → b`),
        // across `b → p` to the triangle holding `p → b`, until `b → p` is
        // a boundary edge.
        let fan = &around[&b];
        let mut tri = turned(triangles[t as usize], b);
        for _ in 0..fan.len() {
            let p = tri[1];
            if count(b, p) == 1 {
                return r.clone().find(|&j| half[j].0[1] == p);
            }
            let next = fan.iter().map(|&u| turned(triangles[u as usize], b)).find(|u| u[2] == p)?;
            tri = next;
        }
        None
    };
    let next: Vec<Option<usize>> = (0..half.len()).map(successor).collect();
    let mut used = vec![false; half.len()];
    let mut walks = Vec::new();
    for start in 0..half.len() {
        if used[start] {
            continue;
        }
        let (mut walk, mut h, mut closed) = (Vec::new(), start, false);
        // Each step uses a half-edge, so the walk ends.
        loop {
            used[h] = true;
            walk.push(half[h].0[0]);
            match next[h] {
                Some(s) if s == start => closed = true,
                Some(s) if !used[s] => {
                    h = s;
                    continue;
                }
                _ => {}
            }
            break;
        }
        walks.push((walk, closed));
    }
    (walks, extra)
}

/// Summary of a mesh's topology, per component and in total.
#[derive(Clone, Debug, PartialEq)]
pub struct TopologyReport {
    /// Number of connected components.
    pub components: usize,
    /// Whether every edge is on exactly two triangles.
    pub closed: bool,
    /// Sum of the components' genera, `(2 − χ − b)/2` with `b` boundary
    /// loops: for an open component, the genus of the surface with its holes
    /// capped.
    pub genus: i64,
    /// Boundary edge count.
    pub boundary_edges: usize,
    /// Non-manifold edge count.
    pub nonmanifold_edges: usize,
}

impl TriMesh {
    /// Components, closedness and genus.
    pub fn topology(&self) -> TopologyReport {
        let et = EdgeTopology::of(self);
        let comps = Components::of(self);
        let genus = comps.euler(self.triangles(), &et).iter().map(ComponentEuler::genus).sum();
        TopologyReport {
            components: comps.count,
            closed: et.n_boundary() == 0 && et.n_nonmanifold() == 0,
            genus,
            boundary_edges: et.n_boundary(),
            nonmanifold_edges: et.n_nonmanifold(),
        }
    }

    /// Makes neighbouring triangles agree on orientation: across every
    /// manifold edge (on exactly two triangles) the two must traverse the
    /// edge in opposite directions. Returns how many triangles were flipped.
    ///
    /// Files with a random subset of faces reversed are common (exports that
    /// ignore winding, meshes stitched from parts), and vertex normals, hence
    /// the field's constraints, are meaningless without a consistent winding.
    /// Orientation spreads breadth-first over manifold edges only, because a
    /// non-manifold edge has no "other side" to agree with. In each region so
    /// reached the majority of the triangles keeps its winding, so a mostly
    /// right open mesh stays right; which way a closed surface faces is left
    /// to [`TriMesh::orient_outward`]. On a non-orientable region (a Möbius
    /// band) the first assignment wins and the contradiction stays.
    pub fn orient_consistently(&mut self) -> usize {
        let nt = self.triangles.len();
        // Every directed edge as (undirected key, triangle, runs low→high).
        let mut half = vec![(0u64, 0u32, false); 3 * nt];
        half.par_chunks_mut(3).zip(&self.triangles).enumerate().for_each(|(t, (out, tri))| {
            for k in 0..3 {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                out[k] = (edge_key(a, b), t as u32, a < b);
            }
        });
        half.par_sort_unstable();
        // Neighbours across manifold edges, with whether the pair agrees
        // now: at most one per edge, so three per triangle, in flat arrays
        // (a vector per triangle was millions of allocations).
        const NONE: u32 = u32::MAX;
        let mut adj: Vec<[(u32, bool); 3]> = vec![[(NONE, false); 3]; nt];
        let push = |adj: &mut Vec<[(u32, bool); 3]>, t: u32, u: u32, agree: bool| {
            let slot = adj[t as usize].iter_mut().find(|s| s.0 == NONE).expect("a triangle has three edges");
            *slot = (u, agree);
        };
        let mut i = 0;
        while i < half.len() {
            let mut j = i + 1;
            while j < half.len() && half[j].0 == half[i].0 {
                j += 1;
            }
            if j - i == 2 {
                let ((_, t1, f1), (_, t2, f2)) = (half[i], half[i + 1]);
                let agree = f1 != f2;
                push(&mut adj, t1, t2, agree);
                push(&mut adj, t2, t1, agree);
            }
            i = j;
        }
        drop(half);
        let mut flip: Vec<Option<bool>> = vec![None; nt];
        let mut queue = std::collections::VecDeque::new();
        let mut region = Vec::new();
        let mut n_flipped = 0;
        for seed in 0..nt {
            if flip[seed].is_some() {
                continue;
            }
            flip[seed] = Some(false);
            queue.push_back(seed);
            region.clear();
            while let Some(t) = queue.pop_front() {
                region.push(t);
                let ft = flip[t].expect("queued after assignment");
                for &(u, agree) in adj[t].iter().take_while(|s| s.0 != NONE) {
                    if flip[u as usize].is_none() {
                        // A pair that agrees now must stay alike; one that
                        // disagrees must end up different.
                        flip[u as usize] = Some(if agree { ft } else { !ft });
                        queue.push_back(u as usize);
                    }
                }
            }
            let flipped = region.iter().filter(|&&t| flip[t] == Some(true)).count();
            let invert = 2 * flipped > region.len();
            for &t in &region {
                let f = flip[t] == Some(true);
                flip[t] = Some(f != invert);
            }
            n_flipped += if invert { region.len() - flipped } else { flipped };
        }
        self.flip_triangles(|t| flip[t] == Some(true));
        n_flipped
    }

    /// Turns the surface to bound its solid with normals pointing out of
    /// it. Returns how many components were flipped.
    ///
    /// A component that lies inside no other is flipped when its signed
    /// volume is negative: an inside-out export. A component wholly inside
    /// another ([`nesting`]) keeps the orientation it has relative to its
    /// innermost container, flipped only with it: facing against it, it
    /// bounds a cavity (a hollow ball's inner wall, which faces inward); facing
    /// as it does, it is a part inside a part (a double-layer scan, a shell
    /// left inside a solid), which the bodies bury. Flipping every
    /// negative component, as the rule once was, filled every cavity.
    ///
    /// Open components are judged the same way: for a scan with a few holes
    /// (the usual open mesh) the volume measured from the bounding-box
    /// centre still has the sign of the enclosed volume, and an inside-out
    /// open scan would otherwise put every maximum outside.
    pub fn orient_outward(&mut self) -> usize {
        let comps = Components::of(self);
        let mut by_comp: Vec<Vec<usize>> = vec![Vec::new(); comps.count];
        for (t, &l) in comps.triangle_label.iter().enumerate() {
            by_comp[l as usize].push(t);
        }
        let negative: Vec<bool> =
            by_comp.iter().map(|tris| self.signed_volume_of(tris.iter().copied()) < 0.0).collect();
        let container = nesting(self, &comps, &by_comp);
        // Outermost first, so each container's flip is known before its
        // contents'.
        let depth = |mut c: usize| {
            let mut d = 0;
            while let Some(p) = container[c] {
                (c, d) = (p, d + 1);
            }
            d
        };
        let mut order: Vec<usize> = (0..comps.count).collect();
        order.sort_by_key(|&c| (depth(c), c));
        let mut flip = vec![false; comps.count];
        for c in order {
            flip[c] = match container[c] {
                None => negative[c],
                Some(d) => flip[d],
            };
        }
        let labels = comps.triangle_label;
        self.flip_triangles(|t| flip[labels[t] as usize]);
        flip.iter().filter(|&&f| f).count()
    }
}

/// Vertices of a component tested against a possible container: enough
/// that a component only partly inside another is seen to be.
const NESTING_PROBES: usize = 32;

/// The innermost component that wholly contains each component (`None`
/// for one inside no other): every probed vertex of it has a winding
/// number of magnitude above ½ with respect to the container alone, so
/// either orientation of the container counts, and parts that merely
/// overlap (a soup) are not nested. Only components whose bounding box
/// lies within another's are tested, each against a winding tree of that
/// one; of several containers the one of least bounding-box volume is the
/// innermost.
fn nesting(mesh: &TriMesh, comps: &Components, by_comp: &[Vec<usize>]) -> Vec<Option<usize>> {
    let nc = comps.count;
    let mut container = vec![None; nc];
    if nc < 2 {
        return container;
    }
    let pos = mesh.positions();
    let mut verts_of: Vec<Vec<u32>> = vec![Vec::new(); nc];
    let mut bbox = vec![(glam::DVec3::INFINITY, glam::DVec3::NEG_INFINITY); nc];
    for (v, &c) in comps.vertex_label.iter().enumerate() {
        if c != u32::MAX {
            verts_of[c as usize].push(v as u32);
            let b = &mut bbox[c as usize];
            *b = (b.0.min(pos[v]), b.1.max(pos[v]));
        }
    }
    let box_volume = |c: usize| (bbox[c].1 - bbox[c].0).max(glam::DVec3::ZERO).element_product();
    // A container's box is larger, or as large with a higher index, so that
    // two copies of one shell are not each other's container: the chain of
    // containers ends.
    let within = |c: usize, d: usize| {
        bbox[d].0.cmple(bbox[c].0).all()
            && bbox[c].1.cmple(bbox[d].1).all()
            && box_volume(c).total_cmp(&box_volume(d)).then(c.cmp(&d)).is_lt()
    };
    let candidates: Vec<Vec<usize>> = crate::bodies::overlapping_boxes(&bbox)
        .into_iter()
        .enumerate()
        .map(|(d, others)| others.into_iter().filter(|&c| within(c, d)).collect())
        .collect();
    for (d, inner) in candidates.iter().enumerate() {
        if inner.is_empty() {
            continue;
        }
        let tris: Vec<[u32; 3]> = by_comp[d].iter().map(|&t| mesh.triangles()[t]).collect();
        let test = crate::inside::InsideTest::of_triangles(pos, &tris);
        for &c in inner {
            let vs = &verts_of[c];
            let stride = vs.len().div_ceil(NESTING_PROBES).max(1);
            let probes: Vec<glam::DVec3> = vs.iter().step_by(stride).map(|&v| pos[v as usize]).collect();
            if test.windings(&probes).iter().all(|w| w.abs() > 0.5) {
                let tighter =
                    container[c].is_none_or(|e: usize| box_volume(d).total_cmp(&box_volume(e)).then(d.cmp(&e)).is_lt());
                if tighter {
                    container[c] = Some(d);
                }
            }
        }
    }
    container
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    fn octahedron() -> TriMesh {
        let v = DVec3::new;
        let pos = vec![v(1., 0., 0.), v(-1., 0., 0.), v(0., 1., 0.), v(0., -1., 0.), v(0., 0., 1.), v(0., 0., -1.)];
        let tris: [[u64; 3]; 8] =
            [[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]];
        TriMesh::new(pos, tris.to_vec()).unwrap().0
    }

    #[test]
    fn consistent_mesh_is_left_alone() {
        let mut m = octahedron();
        let before = m.clone();
        assert_eq!(m.orient_consistently(), 0);
        assert_eq!(m, before);
    }

    #[test]
    fn minority_of_flipped_faces_is_restored() {
        let mut m = octahedron();
        let want = m.clone();
        m.flip_triangles(|t| t == 1 || t == 6);
        assert_eq!(m.orient_consistently(), 2);
        assert_eq!(m, want);
    }

    #[test]
    fn majority_winds_the_region_and_orient_outward_fixes_the_sign() {
        let mut m = octahedron();
        let want = m.clone();
        m.flip_triangles(|t| t != 3);
        assert_eq!(m.orient_consistently(), 1);
        assert!(m.signed_volume_of(0..8) < 0.0);
        assert_eq!(m.orient_outward(), 1);
        assert_eq!(m, want);
    }

    #[test]
    fn orientation_does_not_cross_nonmanifold_edges() {
        // Three triangles on one edge: none is the other side of another, so
        // each keeps its winding.
        let v = DVec3::new;
        let pos = vec![v(0., 0., 0.), v(1., 0., 0.), v(0., 1., 0.), v(0., -1., 0.), v(0., 0., 1.)];
        let tris = vec![[0, 1, 2], [0, 1, 3], [1, 0, 4]];
        let mut m = TriMesh::new(pos, tris).unwrap().0;
        let before = m.clone();
        assert_eq!(m.orient_consistently(), 0);
        assert_eq!(m, before);
    }
}
