//! A small facade over kiddo's kd-tree for 3D points.
//!
//! kiddo 6's query builder is generic over many strategies; every stage
//! needs the same two queries, so they live here once, with the
//! determinism rule (ties and result order by index) applied in one place.

use glam::DVec3;
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use std::num::NonZero;

/// An immutable kd-tree over points, returning indices into the slice it was
/// built from.
pub struct PointIndex {
    tree: ImmutableKdTree<f64, 3>,
    len: usize,
}

impl PointIndex {
    /// Builds the index. `points` must be non-empty... an empty index answers
    /// every query with nothing.
    pub fn new(points: &[DVec3]) -> Self {
        let pts: Vec<[f64; 3]> = points.iter().map(|p| p.to_array()).collect();
        let tree = ImmutableKdTree::new_from_slice(&pts)
            .unwrap_or_else(|_| ImmutableKdTree::new_from_slice(&[[f64::MAX; 3]]).expect("one-point tree"));
        Self { tree, len: points.len() }
    }

    /// Number of indexed points.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether the index is empty.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The nearest point: `(index, squared distance)`, or `None` when empty.
    pub fn nearest(&self, p: DVec3) -> Option<(usize, f64)> {
        if self.len == 0 {
            return None;
        }
        let r = self.tree.query(&p.to_array()).nearest_one::<SquaredEuclidean<f64>>().execute();
        Some((r.item as usize, r.distance))
    }

    /// The `k` nearest points, closest first, ties by index.
    pub fn nearest_n(&self, p: DVec3, k: usize) -> Vec<(usize, f64)> {
        let Some(k) = NonZero::new(k.min(self.len)) else { return Vec::new() };
        let mut v: Vec<(usize, f64)> = self
            .tree
            .query(&p.to_array())
            .nearest_n::<SquaredEuclidean<f64>>(k)
            .execute()
            .into_iter()
            .map(|r| (r.item as usize, r.distance))
            .collect();
        v.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
        v
    }

    /// Every point within distance `r` of `p` as `(index, squared distance)`,
    /// sorted by index so callers' sums run in a fixed order.
    pub fn within(&self, p: DVec3, r: f64) -> Vec<(usize, f64)> {
        if self.len == 0 {
            return Vec::new();
        }
        let mut v: Vec<(usize, f64)> = self
            .tree
            .query(&p.to_array())
            .within::<SquaredEuclidean<f64>>(r * r)
            .unsorted()
            .execute()
            .into_iter()
            .map(|r| (r.item as usize, r.distance))
            .collect();
        v.sort_unstable_by_key(|e| e.0);
        v
    }
}

/// Distance from points to a mesh's surface.
///
/// Two queries. [`SurfaceDistance::closest`] checks the triangles round
/// the `K` nearest vertices: the closest surface point lies on one of them
/// on any reasonably sampled mesh, and every stage's rules were measured
/// with it. [`SurfaceDistance::closest_exact`] walks a tree of boxes over
/// the triangles ([`crate::tri_tree`]): among long triangles (a boolean
/// union's cylinders, a CAD export's faces) a point in a tube's middle is
/// far from every vertex of the wall beside it, and the first query reads
/// up to twice the true distance there, which lets a sphere-traced ray
/// step through the wall.
pub struct SurfaceDistance<'a> {
    mesh: &'a crate::TriMesh,
    /// Only the vertices on some triangle: isolated ones lead to no surface,
    /// and K of them around a point would leave it at infinite distance.
    vertices: PointIndex,
    /// The mesh vertex of each indexed point.
    vertex_of: Vec<u32>,
    /// The triangles on each vertex `v`: `tris_at[at[v]..at[v + 1]]` (one
    /// flat array: a vector per vertex was millions of allocations).
    at: Vec<u32>,
    tris_at: Vec<u32>,
    /// The exact query's tree, built on its first use.
    tree: std::sync::OnceLock<BoxTree>,
}

/// The tree of [`SurfaceDistance::closest_exact`]: triangle indices in
/// tree order (a leaf's are a range) and each node's box.
struct BoxTree {
    order: Vec<u32>,
    nodes: Vec<BoxNode>,
}

/// A node of [`BoxTree`]: the box of its triangles, and `(first, count)`
/// as [`crate::tri_tree::layout`] gives them.
struct BoxNode {
    lo: DVec3,
    hi: DVec3,
    first: u32,
    count: u32,
}

impl BoxTree {
    /// Triangles per leaf.
    const LEAF: usize = 8;

    fn new(mesh: &crate::TriMesh) -> Self {
        use rayon::prelude::*;
        let pos = mesh.positions();
        let tris = mesh.triangles();
        let centroids: Vec<DVec3> =
            tris.par_iter().map(|t| t.iter().map(|&v| pos[v as usize]).sum::<DVec3>() / 3.0).collect();
        let mut order: Vec<u32> = (0..tris.len() as u32).collect();
        crate::tri_tree::partition(&mut order, &centroids, Self::LEAF);
        drop(centroids);
        let shape = crate::tri_tree::layout(tris.len(), Self::LEAF);
        let mut nodes: Vec<BoxNode> = shape
            .par_iter()
            .map(|&(first, count)| {
                let (mut lo, mut hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
                for &t in &order[first as usize..(first + count) as usize] {
                    for &v in &tris[t as usize] {
                        lo = lo.min(pos[v as usize]);
                        hi = hi.max(pos[v as usize]);
                    }
                }
                BoxNode { lo, hi, first, count }
            })
            .collect();
        // Inner nodes from their children, from the last back (children
        // come after their parent).
        for i in (0..nodes.len()).rev() {
            if nodes[i].count == 0 {
                let l = nodes[i].first as usize;
                let (lo, hi) = (nodes[l].lo.min(nodes[l + 1].lo), nodes[l].hi.max(nodes[l + 1].hi));
                (nodes[i].lo, nodes[i].hi) = (lo, hi);
            }
        }
        Self { order, nodes }
    }

    /// The closest point to `p` of `mesh`'s triangles `abc` that `keep`
    /// within distance `within` (`None` if there is none), its distance and
    /// triangle: depth first, nearer child first, skipping every box
    /// farther than the best so far. Ties go to the triangle met first in
    /// the tree's fixed order. The bound matters where few triangles are
    /// kept: a search for the nearest face turned back from a point deep
    /// in a large part otherwise visits every box nearer than that face.
    fn closest(
        &self,
        mesh: &crate::TriMesh,
        p: DVec3,
        within: f64,
        keep: impl Fn(DVec3, DVec3, DVec3) -> bool,
    ) -> Option<(DVec3, f64, u32)> {
        if self.nodes.is_empty() || !p.is_finite() {
            return None;
        }
        let (pos, tris) = (mesh.positions(), mesh.triangles());
        // Squared gaps to the boxes: only compared, and `distance` below
        // keeps the answer safe from overflow. A gap that overflows is
        // infinite and its box is still visited while nothing is found.
        let gap = |n: &BoxNode| p.distance_squared(p.clamp(n.lo, n.hi));
        let mut best: Option<(DVec3, f64, u32)> = None;
        let mut best2 = if within.is_finite() { within * within } else { f64::INFINITY };
        // Depth-first, so at most two entries per level: the tree over
        // 2³² triangles is 30 levels deep.
        let mut stack = [(0u32, 0.0f64); 64];
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let (i, bound) = stack[top];
            if bound > best2 {
                continue;
            }
            let node = &self.nodes[i as usize];
            if node.count > 0 {
                for &t in &self.order[node.first as usize..(node.first + node.count) as usize] {
                    let [a, b, c] = tris[t as usize].map(|v| pos[v as usize]);
                    // The triangle's box first: most of a leaf's
                    // triangles are farther than the best so far.
                    if p.distance_squared(p.clamp(a.min(b).min(c), a.max(b).max(c))) > best2 || !keep(a, b, c) {
                        continue;
                    }
                    let q = closest_point_on_triangle(p, a, b, c);
                    let d = distance(q, p);
                    if !d.is_nan() && best.is_none_or(|(_, bd, _)| d < bd) {
                        best = Some((q, d, t));
                        best2 = q.distance_squared(p);
                    }
                }
            } else {
                let (l, r) = (node.first, node.first + 1);
                let (gl, gr) = (gap(&self.nodes[l as usize]), gap(&self.nodes[r as usize]));
                // The nearer child is popped first.
                let (near, far) = if gl <= gr { ((l, gl), (r, gr)) } else { ((r, gr), (l, gl)) };
                stack[top] = far;
                stack[top + 1] = near;
                top += 2;
            }
        }
        best
    }
}

impl<'a> SurfaceDistance<'a> {
    const K: usize = 8;

    /// Indexes the mesh.
    pub fn new(mesh: &'a crate::TriMesh) -> Self {
        Self::of_part(mesh, |_| true)
    }

    /// Indexes the triangles of `mesh` that `keep` (by index) for
    /// [`SurfaceDistance::closest`] and the queries built on it: the
    /// surface near a few places of a large mesh, without indexing the
    /// rest. [`SurfaceDistance::closest_exact`] still sees every triangle.
    pub fn of_part(mesh: &'a crate::TriMesh, keep: impl Fn(usize) -> bool) -> Self {
        let n = mesh.n_vertices();
        let mut at = vec![0u32; n + 1];
        for (t, tri) in mesh.triangles().iter().enumerate() {
            if keep(t) {
                for &v in tri {
                    at[v as usize + 1] += 1;
                }
            }
        }
        for v in 0..n {
            at[v + 1] += at[v];
        }
        let mut fill = at.clone();
        let mut tris_at = vec![0u32; at[n] as usize];
        for (t, tri) in mesh.triangles().iter().enumerate() {
            if keep(t) {
                for &v in tri {
                    tris_at[fill[v as usize] as usize] = t as u32;
                    fill[v as usize] += 1;
                }
            }
        }
        let vertex_of: Vec<u32> = (0..n as u32).filter(|&v| at[v as usize + 1] > at[v as usize]).collect();
        let on_surface: Vec<DVec3> = vertex_of.iter().map(|&v| mesh.positions()[v as usize]).collect();
        Self { mesh, vertices: PointIndex::new(&on_surface), vertex_of, at, tris_at, tree: std::sync::OnceLock::new() }
    }

    /// The mesh vertices on some triangle within `r` of `p`, as
    /// `(vertex, squared distance)` sorted by vertex.
    pub fn vertices_within(&self, p: DVec3, r: f64) -> Vec<(usize, f64)> {
        let mut v: Vec<(usize, f64)> =
            self.vertices.within(p, r).into_iter().map(|(k, d2)| (self.vertex_of[k] as usize, d2)).collect();
        v.sort_unstable_by_key(|e| e.0);
        v
    }

    /// Distance from `p` to the surface.
    pub fn distance(&self, p: DVec3) -> f64 {
        self.closest(p).map_or(f64::INFINITY, |(_, d)| d)
    }

    /// The surface point closest to `p` and its distance; `None` for a mesh
    /// without triangles.
    pub fn closest(&self, p: DVec3) -> Option<(DVec3, f64)> {
        self.closest_among(p, |_, _, _| true)
    }

    /// [`SurfaceDistance::closest`] over every triangle, exactly (see the
    /// type's doc): what sphere tracing needs, whose every step must stay
    /// short of the surface.
    pub fn closest_exact(&self, p: DVec3) -> Option<(DVec3, f64)> {
        self.exact_tree().closest(self.mesh, p, f64::INFINITY, |_, _, _| true).map(|(q, d, _)| (q, d))
    }

    fn exact_tree(&self) -> &BoxTree {
        self.tree.get_or_init(|| BoxTree::new(self.mesh))
    }

    /// [`SurfaceDistance::closest`] among the triangles `abc` that `keep`.
    fn closest_among(&self, p: DVec3, keep: impl Fn(DVec3, DVec3, DVec3) -> bool) -> Option<(DVec3, f64)> {
        self.closest_triangle_among(p, keep).map(|(q, d, _)| (q, d))
    }

    /// [`SurfaceDistance::closest_among`] with the triangle's index.
    fn closest_triangle_among(
        &self,
        p: DVec3,
        keep: impl Fn(DVec3, DVec3, DVec3) -> bool,
    ) -> Option<(DVec3, f64, u32)> {
        let mut best: Option<(DVec3, f64, u32)> = None;
        for (k, _) in self.vertices.nearest_n(p, Self::K) {
            let v = self.vertex_of[k] as usize;
            for &t in &self.tris_at[self.at[v] as usize..self.at[v + 1] as usize] {
                let [a, b, c] = self.mesh.triangles()[t as usize].map(|i| self.mesh.positions()[i as usize]);
                if !keep(a, b, c) {
                    continue;
                }
                let q = closest_point_on_triangle(p, a, b, c);
                let d = distance(q, p);
                if !d.is_nan() && best.is_none_or(|(_, bd, _)| d < bd) {
                    best = Some((q, d, t));
                }
            }
        }
        best
    }
}

impl SurfaceDistance<'_> {
    /// [`SurfaceDistance::closest`] among the triangles that face `n`'s
    /// way back (normal · n < 0): the far side of a part seen from a point
    /// whose outward normal is `n`. This leaves out the triangles at a
    /// sharp edge or corner, which cut into any ball tangent there and
    /// would shrink it to nothing.
    /// Exactly (over the tree of every triangle) where `exact`, and then
    /// only within `within` of `p`.
    fn closest_facing(
        &self,
        p: DVec3,
        n: DVec3,
        opposition: f64,
        exact: bool,
        within: f64,
    ) -> Option<(DVec3, f64, u32)> {
        let facing = |a: DVec3, b: DVec3, c: DVec3| {
            let m = (b - a).cross(c - a);
            m.dot(n) < -opposition * m.length()
        };
        if exact {
            self.exact_tree().closest(self.mesh, p, within, facing)
        } else {
            self.closest_triangle_among(p, facing)
        }
    }

    /// Radius of the largest ball inside the surface tangent at `p` with
    /// outward normal `n`, at most `max_r`: the shrinking-ball iteration
    /// (Ma, Bae and Choi 2012) against the closest point on the triangles
    /// facing back (`closest_facing`) rather than the nearest vertex, so that a coarse mesh's thickness is
    /// read from its faces: on a plate tessellated more coarsely than it is
    /// thick, the nearest vertex across lies far to the side and the
    /// vertex-based ball overestimates the thickness several times.
    pub fn inscribed_radius(&self, p: DVec3, n: DVec3, max_r: f64) -> f64 {
        self.inscribed_ball(p, n, max_r).0
    }

    /// [`SurfaceDistance::inscribed_radius`] and the surface point across
    /// that last shrank the ball with its triangle's unit normal (`None`
    /// when nothing did): a ball closed by the far side of a part touches
    /// it opposite `p`, on a face turned back against `n`; one cut by a
    /// nearby face at a crease, a sliver or a scan's bump touches it beside
    /// `p`, or on a face turned aside.
    pub fn inscribed_ball(&self, p: DVec3, n: DVec3, max_r: f64) -> (f64, Option<(DVec3, DVec3)>) {
        self.inscribed_ball_across(p, n, max_r, 0.0, false)
    }

    /// [`SurfaceDistance::inscribed_radius`] against only the triangles
    /// whose unit normal `m` has `m · n < −opposition`: the thickness of the
    /// part `p` lies on, across it, rather than the distance to a convex
    /// edge beside it (on a box, within d of an edge the ball against every
    /// face turned back is d; the faces there are turned aside by 90°).
    pub fn thickness_across(&self, p: DVec3, n: DVec3, max_r: f64, opposition: f64) -> f64 {
        self.inscribed_ball_across(p, n, max_r, opposition, false).0
    }

    /// [`SurfaceDistance::inscribed_radius`] against every triangle facing
    /// back, exactly ([`SurfaceDistance::closest_exact`]'s tree): among
    /// triangles far longer than the part is thick, those round the
    /// nearest vertices miss the wall across and the ball passes through
    /// it. Used where a point is placed on the ball's centre.
    pub fn inscribed_radius_exact(&self, p: DVec3, n: DVec3, max_r: f64) -> f64 {
        self.inscribed_ball_across(p, n, max_r, 0.0, true).0
    }

    fn inscribed_ball_across(
        &self,
        p: DVec3,
        n: DVec3,
        max_r: f64,
        opposition: f64,
        exact: bool,
    ) -> (f64, Option<(DVec3, DVec3)>) {
        let mut r = max_r;
        let mut touched = None;
        for _ in 0..40 {
            let c = p - r * n;
            // A tree query at a non-finite point has no answer to give.
            if !c.is_finite() {
                return (r, touched);
            }
            // Nothing facing back within r: the ball is empty.
            let Some((q, d, t)) = self.closest_facing(c, n, opposition, exact, r) else { return (r, touched) };
            if d >= r * (1.0 - 1e-9) {
                break;
            }
            let pq = p - q;
            let denom = 2.0 * n.dot(pq);
            if denom <= 0.0 {
                break;
            }
            let r_new = pq.length_squared() / denom;
            if r_new.is_nan() || r_new >= r * (1.0 - 1e-9) {
                break;
            }
            r = r_new;
            let [a, b, c] = self.mesh.triangles()[t as usize].map(|i| self.mesh.positions()[i as usize]);
            touched = Some((q, (b - a).cross(c - a).normalize_or_zero()));
        }
        (r, touched)
    }
}

/// Squared lengths outside this range may have overflowed or underflowed.
const SAFE_SQUARE: std::ops::Range<f64> = 1e-280..1e280;

/// `|a − b|`, also where its square would overflow (coordinates beyond
/// about 1e154) or underflow (below about 1e-154).
fn distance(a: DVec3, b: DVec3) -> f64 {
    let d2 = a.distance_squared(b);
    if d2 == 0.0 || SAFE_SQUARE.contains(&d2) {
        return d2.sqrt();
    }
    let v = a - b;
    let m = v.abs().max_element();
    if m == 0.0 || !m.is_finite() {
        return m;
    }
    m * (v / m).length()
}

/// The closest point to `p` on triangle `abc` (Ericson, Real-Time Collision
/// Detection, §5.1.5): region tests on barycentric coordinates.
///
/// The region tests multiply four coordinate differences, which overflows
/// from edges of about 1e77 (and underflows below 1e-77), so larger or
/// smaller triangles are solved with `a` at the origin and the edges
/// scaled near unit length by a power of two, which is exact.
pub fn closest_point_on_triangle(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> DVec3 {
    let m = (b - a).abs().max((c - a).abs()).max_element();
    if (1e-60..1e60).contains(&m) {
        return closest_point_unscaled(p, a, b, c);
    }
    let k = crate::unit_scale(m);
    a + closest_point_unscaled((p - a) * k, DVec3::ZERO, (b - a) * k, (c - a) * k) / k
}

fn closest_point_unscaled(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> DVec3 {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denom = 1.0 / (va + vb + vc);
    a + ab * (vb * denom) + ac * (vc * denom)
}

/// Groups points by grid cell (cell size `cell`) and an extra key, and
/// returns each point's group and each group's representative: the member
/// nearest to the group's mean, ties by lowest index.
///
/// Groups are numbered in order of their lowest member, so the result does
/// not depend on hashing or threads; the hash map is only looked up.
pub fn grid_groups(points: &[DVec3], extra: impl Fn(usize) -> u32, cell: f64) -> (Vec<u32>, Vec<usize>) {
    let mut map: rustc_hash::FxHashMap<(i64, i64, i64, u32), u32> = Default::default();
    let mut group = Vec::with_capacity(points.len());
    let mut sums: Vec<(DVec3, u32)> = Vec::new();
    for (i, p) in points.iter().enumerate() {
        let q = *p / cell;
        let k = (q.x.floor() as i64, q.y.floor() as i64, q.z.floor() as i64, extra(i));
        let next = sums.len() as u32;
        let g = *map.entry(k).or_insert(next);
        if g == next {
            sums.push((DVec3::ZERO, 0));
        }
        sums[g as usize].0 += *p;
        sums[g as usize].1 += 1;
        group.push(g);
    }
    let means: Vec<DVec3> = sums.iter().map(|(s, n)| *s / *n as f64).collect();
    let mut rep: Vec<usize> = vec![usize::MAX; sums.len()];
    for (i, &g) in group.iter().enumerate() {
        let r = &mut rep[g as usize];
        if *r == usize::MAX
            || points[i].distance_squared(means[g as usize]) < points[*r].distance_squared(means[g as usize])
        {
            *r = i;
        }
    }
    (group, rep)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A box of half sizes `h`, two triangles a face, outward.
    fn coarse_box(h: DVec3) -> crate::TriMesh {
        let p: Vec<DVec3> =
            (0..8).map(|i| DVec3::new([-1.0, 1.0][i & 1], [-1.0, 1.0][i >> 1 & 1], [-1.0, 1.0][i >> 2]) * h).collect();
        let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
        let tris = quads.iter().flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]).collect();
        crate::TriMesh::new(p, tris).expect("a box").0
    }

    /// A thin tube of long triangles (a torus of 8 rings): from the middle
    /// of a side, the wall across is on triangles of no nearby vertex (the
    /// ball against those round the nearest vertices reads its cap, 1).
    #[test]
    fn the_exact_inscribed_ball_of_a_tube_of_long_triangles_is_its_radius() {
        let m = crate::TriMesh::torus(0.5, 0.01, 8, 16);
        let sd = SurfaceDistance::new(&m);
        let (a, b) = (m.positions()[0], m.positions()[16]);
        let p = (a + b) / 2.0;
        let n = DVec3::new(p.x, p.y, 0.0).normalize();
        let r = sd.inscribed_radius_exact(p, n, 1.0);
        // The sides there are chords, cos(π/8) of the tube's 0.02 apart.
        assert!((0.0088..=0.0093).contains(&r), "{r}");
    }

    #[test]
    fn the_inscribed_ball_of_a_coarse_plate_is_half_its_thickness() {
        let m = coarse_box(DVec3::new(1.0, 1.0, 0.01));
        let sd = SurfaceDistance::new(&m);
        // From the top face, where no vertex lies across within the plate's
        // width: the vertices' ball would be about half the plate wide.
        let r = sd.inscribed_radius(DVec3::new(0.3, -0.2, 0.01), DVec3::Z, 1.0);
        assert!((r - 0.01).abs() < 1e-9, "{r}");
        // Capped where the surface does not close within it.
        let r = sd.inscribed_radius(DVec3::new(0.0, 0.0, 0.01), -DVec3::Z, 0.5);
        assert_eq!(r, 0.5);
        // At a cube's corner, with the corner's averaged normal, the ball
        // is held by the far faces, not cut to nothing by the corner's own.
        let cube = coarse_box(DVec3::ONE);
        let r = SurfaceDistance::new(&cube).inscribed_radius(DVec3::ONE, DVec3::ONE.normalize(), 4.0);
        let expected = 2.0 / (1.0 + 1.0 / 3f64.sqrt());
        assert!((r - expected).abs() < 1e-6, "{r} for {expected}");
    }

    #[test]
    fn the_distance_inside_a_tube_of_long_triangles_is_to_its_wall() {
        // A 16-sided tube of radius 0.05 and length 2 whose walls are single
        // triangles from end to end, with finely meshed end caps: from the
        // middle of the tube the nearest vertices are all at the ends, and
        // the triangles round them are not the wall beside the point.
        let (n, r) = (16, 0.05);
        let mut p = Vec::new();
        for &x in &[-1.0, 1.0] {
            for k in 0..n {
                let a = std::f64::consts::TAU * k as f64 / n as f64;
                p.push(DVec3::new(x, r * a.cos(), r * a.sin()));
            }
        }
        p.push(DVec3::new(-1.0, 0.0, 0.0));
        p.push(DVec3::new(1.0, 0.0, 0.0));
        let mut tris = Vec::new();
        let n64 = n as u64;
        for k in 0..n64 {
            let k1 = (k + 1) % n64;
            tris.push([k, k1, n64 + k1]);
            tris.push([k, n64 + k1, n64 + k]);
            tris.push([2 * n64, k1, k]);
            tris.push([2 * n64 + 1, n64 + k, n64 + k1]);
        }
        let m = crate::TriMesh::new(p, tris).expect("a tube").0;
        let sd = SurfaceDistance::new(&m);
        let brute = |q: DVec3| {
            m.triangles()
                .iter()
                .map(|t| {
                    let [a, b, c] = t.map(|v| m.positions()[v as usize]);
                    closest_point_on_triangle(q, a, b, c).distance(q)
                })
                .fold(f64::INFINITY, f64::min)
        };
        for i in 0..200 {
            let t = i as f64 / 200.0;
            let q = DVec3::new(1.9 * t - 0.95, 0.03 * (7.0 * t).sin(), 0.03 * (5.0 * t).cos() - 0.01);
            let d = sd.closest_exact(q).expect("a tube").1;
            assert!((d - brute(q)).abs() < 1e-12, "at {q}: {d} for {}", brute(q));
            assert!(d < r, "inside the tube the wall is nearer than its radius: {d}");
        }
        // Far outside too, and beyond a cap.
        for q in [DVec3::new(0.0, 3.0, -2.0), DVec3::new(2.5, 0.01, 0.0)] {
            assert!((sd.closest_exact(q).expect("a tube").1 - brute(q)).abs() < 1e-12);
        }
    }

    #[test]
    fn matches_brute_force() {
        let mut s = 12345u64;
        let mut rnd = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let pts: Vec<DVec3> = (0..2000).map(|_| DVec3::new(rnd(), rnd(), rnd())).collect();
        let idx = PointIndex::new(&pts);
        for _ in 0..50 {
            let q = DVec3::new(rnd(), rnd(), rnd());
            let (bi, bd) = pts
                .iter()
                .enumerate()
                .map(|(i, p)| (i, p.distance_squared(q)))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap();
            assert_eq!(idx.nearest(q), Some((bi, bd)));
            let got: Vec<usize> = idx.within(q, 0.1).into_iter().map(|e| e.0).collect();
            let want: Vec<usize> = (0..pts.len()).filter(|&i| pts[i].distance(q) <= 0.1).collect();
            assert_eq!(got, want);
        }
    }
}
