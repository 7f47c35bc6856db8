//! Turning the fine marching-tetrahedra surface into a mesh of the requested
//! size with well-shaped triangles: shortest-edge collapse, Delaunay edge
//! flips and tangential relaxation, every vertex kept on the exact zero set.
//!
//! Marching tetrahedra alone makes many slivers and near-coincident vertices
//! (wherever the surface passes close to a lattice point), which would make
//! RBF systems on the vertices ill-conditioned. Extracting finer than needed
//! and collapsing down also resolves thin parts (a tail thinner than the
//! target spacing) that a coarse grid would break apart.
//!
//! Every operation keeps the mesh a closed oriented 2-manifold of the same
//! topology: collapses are checked with the link condition, flips refuse to
//! create an existing edge, and moves only change positions. Geometric
//! checks refuse operations that would fold a triangle against the surface
//! normal. Everything runs sequentially in a fixed order, so the result does
//! not depend on the thread count.

use glam::DVec3;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// A triangle is acceptable when its normal is within about 78° of the
/// surface normal at its centroid.
const MIN_NORMAL_COS: f64 = 0.2;

/// A closed triangle mesh under editing, with a signed distance field
/// `field(p) -> (distance, unit gradient)` whose zero set it approximates.
pub(crate) struct Remesher<'f, F> {
    field: &'f F,
    pos: Vec<DVec3>,
    tris: Vec<[u32; 3]>,
    tri_alive: Vec<bool>,
    vert_alive: Vec<bool>,
    /// Faces around each vertex, unordered.
    vf: Vec<Vec<u32>>,
    n_alive: usize,
}

impl<'f, F: Fn(DVec3) -> (f64, DVec3)> Remesher<'f, F> {
    pub(crate) fn new(field: &'f F, pos: Vec<DVec3>, tris: Vec<[u32; 3]>) -> Self {
        let mut vf = vec![Vec::new(); pos.len()];
        for (f, t) in tris.iter().enumerate() {
            for &v in t {
                vf[v as usize].push(f as u32);
            }
        }
        let vert_alive: Vec<bool> = vf.iter().map(|f| !f.is_empty()).collect();
        let n_alive = vert_alive.iter().filter(|&&a| a).count();
        Self { field, tri_alive: vec![true; tris.len()], pos, tris, vert_alive, vf, n_alive }
    }

    /// Moves `p` onto the zero set by Newton steps along the gradient, which
    /// for a true distance field land there in one step.
    fn project(&self, mut p: DVec3) -> DVec3 {
        for _ in 0..16 {
            let (d, g) = (self.field)(p);
            if d.abs() < 1e-14 || g == DVec3::ZERO {
                break;
            }
            p -= d * g;
        }
        p
    }

    fn tri_ok(&self, [a, b, c]: [DVec3; 3]) -> bool {
        let n = (b - a).cross(c - a);
        let l = n.length();
        if l <= 0.0 || !l.is_finite() {
            return false;
        }
        let (_, g) = (self.field)((a + b + c) / 3.0);
        n.dot(g) > MIN_NORMAL_COS * l
    }

    fn tri_pos(&self, f: u32) -> [DVec3; 3] {
        self.tris[f as usize].map(|v| self.pos[v as usize])
    }

    fn neighbors(&self, v: u32) -> Vec<u32> {
        let mut n: Vec<u32> =
            self.vf[v as usize].iter().flat_map(|&f| self.tris[f as usize]).filter(|&w| w != v).collect();
        n.sort_unstable();
        n.dedup();
        n
    }

    fn edge_faces(&self, a: u32, b: u32) -> Vec<u32> {
        self.vf[a as usize].iter().copied().filter(|&f| self.tris[f as usize].contains(&b)).collect()
    }

    fn third(&self, f: u32, a: u32, b: u32) -> u32 {
        *self.tris[f as usize].iter().find(|&&v| v != a && v != b).expect("triangle has three distinct vertices")
    }

    fn len_key(&self, a: u32, b: u32) -> u64 {
        // Non-negative floats order like their bit patterns.
        (self.pos[a as usize] - self.pos[b as usize]).length().to_bits()
    }

    /// Collapses edge `a`–`b` into `a` at the projected midpoint, if that
    /// keeps the topology and does not fold triangles.
    fn try_collapse(&mut self, a: u32, b: u32) -> bool {
        let shared = self.edge_faces(a, b);
        if shared.len() != 2 {
            return false;
        }
        let (c, d) = (self.third(shared[0], a, b), self.third(shared[1], a, b));
        if c == d || self.vf[c as usize].len() <= 3 || self.vf[d as usize].len() <= 3 {
            return false;
        }
        let (na, nb) = (self.neighbors(a), self.neighbors(b));
        // Link condition: the ends may share only the two opposite vertices,
        // otherwise the collapse would pinch the surface.
        let common = na.iter().filter(|v| nb.binary_search(v).is_ok()).count();
        if common != 2 || na.len() + nb.len() < 7 {
            return false;
        }
        let p = self.project(0.5 * (self.pos[a as usize] + self.pos[b as usize]));
        let (mut bad_before, mut bad_after) = (0, 0);
        for &f in self.vf[a as usize].iter().chain(&self.vf[b as usize]) {
            if shared.contains(&f) {
                continue;
            }
            let before = self.tri_pos(f);
            let mut after = before;
            for (k, &v) in self.tris[f as usize].iter().enumerate() {
                if v == a || v == b {
                    after[k] = p;
                }
            }
            bad_before += usize::from(!self.tri_ok(before));
            bad_after += usize::from(!self.tri_ok(after));
        }
        // Slivers of the raw extraction may already be bad; a collapse must
        // just not add to them.
        if bad_after > bad_before {
            return false;
        }
        for &f in &shared {
            self.tri_alive[f as usize] = false;
            for v in self.tris[f as usize] {
                self.vf[v as usize].retain(|&x| x != f);
            }
        }
        let moved = std::mem::take(&mut self.vf[b as usize]);
        for f in moved {
            for v in self.tris[f as usize].iter_mut() {
                if *v == b {
                    *v = a;
                }
            }
            self.vf[a as usize].push(f);
        }
        self.vert_alive[b as usize] = false;
        self.pos[a as usize] = p;
        self.n_alive -= 1;
        true
    }

    /// Collapses shortest edges first until at most `target` vertices
    /// remain, or nothing more can be collapsed.
    pub(crate) fn decimate(&mut self, target: usize) {
        let mut heap = BinaryHeap::new();
        for (f, t) in self.tris.iter().enumerate() {
            if !self.tri_alive[f] {
                continue;
            }
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                // Each edge runs a→b in exactly one of its two faces.
                if a < b {
                    heap.push(Reverse((self.len_key(a, b), a, b)));
                }
            }
        }
        while self.n_alive > target {
            let Some(Reverse((len, a, b))) = heap.pop() else {
                break;
            };
            if !self.vert_alive[a as usize] || !self.vert_alive[b as usize] || self.len_key(a, b) != len {
                continue;
            }
            if self.edge_faces(a, b).is_empty() {
                continue;
            }
            if self.try_collapse(a, b) {
                for w in self.neighbors(a) {
                    let (x, y) = (a.min(w), a.max(w));
                    heap.push(Reverse((self.len_key(x, y), x, y)));
                }
            }
        }
    }

    /// Flips edge `a`–`b` when the two opposite angles sum to more than π
    /// (the Delaunay criterion), which removes obtuse slivers.
    fn try_flip(&mut self, a: u32, b: u32) -> bool {
        let shared = self.edge_faces(a, b);
        if shared.len() != 2 {
            return false;
        }
        // f1 holds a→b, f2 holds b→a, so the new faces below keep the
        // orientation of their neighbours.
        let runs = |f: u32, x: u32, y: u32| {
            let t = self.tris[f as usize];
            (0..3).any(|k| t[k] == x && t[(k + 1) % 3] == y)
        };
        let (f1, f2) = if runs(shared[0], a, b) { (shared[0], shared[1]) } else { (shared[1], shared[0]) };
        let (c, d) = (self.third(f1, a, b), self.third(f2, a, b));
        if c == d || self.vf[a as usize].len() <= 3 || self.vf[b as usize].len() <= 3 {
            return false;
        }
        if self.neighbors(c).binary_search(&d).is_ok() {
            return false;
        }
        let [pa, pb, pc, pd] = [a, b, c, d].map(|v| self.pos[v as usize]);
        let angle = |apex: DVec3| (pa - apex).angle_between(pb - apex);
        if angle(pc) + angle(pd) <= std::f64::consts::PI + 1e-9 {
            return false;
        }
        let bad_before = usize::from(!self.tri_ok([pa, pb, pc])) + usize::from(!self.tri_ok([pb, pa, pd]));
        let bad_after = usize::from(!self.tri_ok([pa, pd, pc])) + usize::from(!self.tri_ok([pb, pc, pd]));
        if bad_after > bad_before {
            return false;
        }
        self.tris[f1 as usize] = [a, d, c];
        self.tris[f2 as usize] = [b, c, d];
        self.vf[a as usize].retain(|&x| x != f2);
        self.vf[b as usize].retain(|&x| x != f1);
        self.vf[c as usize].push(f2);
        self.vf[d as usize].push(f1);
        true
    }

    /// One pass of Delaunay flips over all edges; returns the number of
    /// flips.
    fn flip_pass(&mut self) -> usize {
        let mut flips = 0;
        for f in 0..self.tris.len() {
            if !self.tri_alive[f] {
                continue;
            }
            for k in 0..3 {
                let t = self.tris[f];
                let (a, b) = (t[k], t[(k + 1) % 3]);
                if a < b && self.try_flip(a, b) {
                    flips += 1;
                    break;
                }
            }
        }
        flips
    }

    /// Moves each vertex part of the way towards the centroid of its
    /// neighbours within the tangent plane, then back onto the surface,
    /// which evens out edge lengths.
    fn relax_pass(&mut self, step: f64) {
        for v in 0..self.pos.len() as u32 {
            if !self.vert_alive[v as usize] {
                continue;
            }
            let nb = self.neighbors(v);
            let centroid = nb.iter().map(|&w| self.pos[w as usize]).sum::<DVec3>() / nb.len() as f64;
            let p = self.pos[v as usize];
            let (_, g) = (self.field)(p);
            let delta = centroid - p;
            let q = self.project(p + step * (delta - g * delta.dot(g)));
            let (mut bad_before, mut bad_after) = (0, 0);
            for &f in &self.vf[v as usize] {
                let before = self.tri_pos(f);
                let mut after = before;
                for (k, &w) in self.tris[f as usize].iter().enumerate() {
                    if w == v {
                        after[k] = q;
                    }
                }
                bad_before += usize::from(!self.tri_ok(before));
                bad_after += usize::from(!self.tri_ok(after));
            }
            if bad_after <= bad_before {
                self.pos[v as usize] = q;
            }
        }
    }

    /// Alternates flips and relaxation to improve triangle shapes.
    pub(crate) fn improve(&mut self, rounds: usize) {
        for _ in 0..rounds {
            self.flip_pass();
            self.relax_pass(0.5);
        }
        for _ in 0..10 {
            if self.flip_pass() == 0 {
                break;
            }
        }
    }

    /// Compacts the mesh: vertices in their original order, faces likewise.
    pub(crate) fn finish(self) -> (Vec<DVec3>, Vec<[u32; 3]>) {
        let mut new_index = vec![u32::MAX; self.pos.len()];
        let mut pos = Vec::with_capacity(self.n_alive);
        for (v, &alive) in self.vert_alive.iter().enumerate() {
            if alive {
                new_index[v] = pos.len() as u32;
                pos.push(self.pos[v]);
            }
        }
        let tris = self
            .tris
            .iter()
            .zip(&self.tri_alive)
            .filter(|(_, &alive)| alive)
            .map(|(t, _)| t.map(|v| new_index[v as usize]))
            .collect();
        (pos, tris)
    }
}
