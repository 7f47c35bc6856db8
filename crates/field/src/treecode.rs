//! Fast sums of the inverse multiquadric, s(x) = Σⱼ qⱼ (|x − yⱼ|² + c²)^(−1/2),
//! and their gradient: a barycentric Lagrange treecode (Wang, Krasny and
//! Tlupova, 2020) on a kd-tree of the sources.
//!
//! Each cluster of sources with more than (p+1)³ members carries proxy
//! charges at the (p+1)³ Chebyshev points of its bounding box: the kernel,
//! as a function of the source position, interpolated on those points. A
//! target takes a cluster through its proxies when the cluster is well
//! separated, directly otherwise. Proxy charges come up the tree by nested
//! interpolation (children's proxies interpolated on the parent's points,
//! one 1-D contraction per axis), so a new set of charges costs
//! O(n (p+1)³), not O(n (p+1)³ log n).
//!
//! **Separation follows the kernel, not the geometry.** The kernel's
//! singularities sit at complex distance i·c, so interpolating it over a
//! box of radius R around a centre at distance d from the target converges
//! like (R / √(d² + c²))^p, not (R / d)^p as for 1/r. The acceptance test
//! is R < θ √(d² + c²): a box smaller than θ·c is accepted even around its
//! own points, which keeps the exact near field small.
//!
//! **Degree follows the separation.** A cluster carries proxies at degree
//! p = 8 and at 2, 3, 4 and 6 where it has more sources than proxies; a
//! target takes the lowest degree whose error bound at its separation ρ
//! matches the top degree's at θ (ρ ≤ θ^((P+1)/p)), so a far cluster costs
//! 27 or 64 kernel evaluations instead of 729.
//!
//! **Error.** Measured against direct summation (the tests): with the
//! defaults (p = 8, θ = 0.5) the relative 2-norm error over the targets is
//! 2–3·10⁻⁷ for values and 2–7·10⁻⁷ for gradients on random points
//! (c = 0.05–0.2), 2·10⁻⁷ on a sphere's constraint pairs with nearly
//! cancelling charges.
//!
//! **Determinism.** Every target's sum is taken in one fixed order (the
//! tree's), independent of which thread computes it, and every node's proxy
//! charges are a fixed function of its children's: the same charges give
//! the same bits at any thread count.
//!
//! Written here because the Rust FMMs (kifmm-rs, ferreus_bbfmm) bring
//! BLAS/LAPACK or faer, minutes of cold build on the 2-core CI machine,
//! and a treecode for one smooth kernel is a few hundred lines.

use crate::kernel::imq_sum;
use glam::DVec3;
use rayon::prelude::*;

/// Accuracy parameters of the treecode.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct TreecodeParams {
    /// Interpolation degree p: (p+1)³ proxies per cluster.
    pub degree: usize,
    /// Acceptance θ: a cluster of radius R is taken through its proxies
    /// from a target at distance d when R < θ √(d² + c²).
    pub theta: f64,
    /// Most sources in a leaf.
    pub leaf_size: usize,
}

impl Default for TreecodeParams {
    fn default() -> Self {
        Self { degree: 8, theta: 0.5, leaf_size: 32 }
    }
}

pub(crate) const NONE: u32 = u32::MAX;

/// Interpolation degrees below the top one a cluster also carries proxies
/// at, for targets farther away: the error of degree p at separation ρ
/// goes like ρ^(p+1), so a cluster at ρ ≤ θ^((P+1)/(p+1)) meets the top
/// degree P's bound at θ with (p+1)³ proxies instead of (P+1)³.
const LOWER_DEGREES: [usize; 4] = [2, 3, 4, 6];

#[derive(Clone, Debug)]
pub(crate) struct Node {
    /// Range of the node's sources in tree order.
    pub(crate) lo: u32,
    pub(crate) hi: u32,
    /// Children, `NONE` for a leaf.
    pub(crate) left: u32,
    pub(crate) right: u32,
    /// Centre and half extents of the bounding box.
    pub(crate) centre: DVec3,
    pub(crate) half: DVec3,
    /// Half the box's diagonal.
    pub(crate) radius: f64,
}

/// The proxies of one interpolation degree: every node with more sources
/// than (p+1)³ has a block of them.
#[derive(Clone, Debug)]
struct Degree {
    /// The degree p.
    p: usize,
    /// Largest ρ² = R² / (d² + c²) at which this degree is accurate enough.
    rho2_max: f64,
    /// Chebyshev points of the second kind on [−1, 1] and their
    /// barycentric weights.
    cheb: Vec<f64>,
    bary: Vec<f64>,
    /// Node → its block, `NONE` where it has none.
    block_of: Vec<u32>,
    /// Block → its node, in post-order (children before parents, a
    /// subtree's blocks contiguous and ending with its root's).
    nodes: Vec<u32>,
    /// Proxy points, (p+1)³ per block, structure of arrays.
    px: Vec<f64>,
    py: Vec<f64>,
    pz: Vec<f64>,
}

impl Degree {
    fn m(&self) -> usize {
        (self.p + 1).pow(3)
    }

    /// Barycentric Lagrange basis on the Chebyshev points at t ∈ [−1, 1].
    fn basis(&self, t: f64, out: &mut [f64]) {
        let mut sum = 0.0;
        for k in 0..self.cheb.len() {
            let d = t - self.cheb[k];
            if d == 0.0 {
                out.fill(0.0);
                out[k] = 1.0;
                return;
            }
            out[k] = self.bary[k] / d;
            sum += out[k];
        }
        for o in out.iter_mut() {
            *o /= sum;
        }
    }
}

/// The tree over a fixed set of sources, for one kernel width c. Charges
/// are set apart ([`ImqTreecode::charges`]), so one tree serves every
/// matrix–vector product of a solve and the final field.
#[derive(Clone, Debug)]
pub struct ImqTreecode {
    c2: f64,
    nodes: Vec<Node>,
    /// Tree position → input index.
    order: Vec<u32>,
    /// Source coordinates in tree order.
    xs: Vec<f64>,
    ys: Vec<f64>,
    zs: Vec<f64>,
    /// Lowest degree first; the last is `params.degree`.
    degrees: Vec<Degree>,
}

/// Charges on a tree's sources, with the proxy charges they give.
#[derive(Clone, Debug)]
pub struct Charges {
    /// In tree order.
    tree: Vec<f64>,
    /// Per degree, (p+1)³ per block.
    proxy: Vec<Vec<f64>>,
}

impl ImqTreecode {
    /// Builds the tree over `sources` for the kernel (r² + c²)^(−1/2).
    pub fn new(sources: &[DVec3], c: f64, params: TreecodeParams) -> Self {
        let top = params.degree.max(1);
        let params = TreecodeParams { degree: top, leaf_size: params.leaf_size.max(1), ..params };
        let mut order: Vec<u32> = (0..sources.len() as u32).collect();
        let mut nodes = Vec::new();
        if !sources.is_empty() {
            build(&mut nodes, &mut order, 0, sources, params.leaf_size);
        }
        let mut list: Vec<usize> = LOWER_DEGREES.iter().copied().filter(|&p| p < top).collect();
        list.push(top);
        let degrees = list
            .into_iter()
            .map(|p| {
                let rho_max = params.theta.powf((top + 1) as f64 / p as f64);
                let mut d = Degree {
                    p,
                    rho2_max: rho_max * rho_max,
                    cheb: (0..=p).map(|k| (std::f64::consts::PI * k as f64 / p as f64).cos()).collect(),
                    bary: (0..=p)
                        .map(|k| {
                            let s = if k % 2 == 0 { 1.0 } else { -1.0 };
                            if k == 0 || k == p {
                                0.5 * s
                            } else {
                                s
                            }
                        })
                        .collect(),
                    block_of: vec![NONE; nodes.len()],
                    nodes: Vec::new(),
                    px: Vec::new(),
                    py: Vec::new(),
                    pz: Vec::new(),
                };
                if !nodes.is_empty() {
                    assign_proxies(&nodes, 0, d.m(), &mut d.block_of, &mut d.nodes);
                }
                for &ni in &d.nodes {
                    let nd = &nodes[ni as usize];
                    for a in 0..=p {
                        for b in 0..=p {
                            for cc in 0..=p {
                                d.px.push(nd.centre.x + nd.half.x * d.cheb[a]);
                                d.py.push(nd.centre.y + nd.half.y * d.cheb[b]);
                                d.pz.push(nd.centre.z + nd.half.z * d.cheb[cc]);
                            }
                        }
                    }
                }
                d
            })
            .collect();
        let pick = |f: fn(&DVec3) -> f64| order.iter().map(|&i| f(&sources[i as usize])).collect::<Vec<f64>>();
        Self { c2: c * c, xs: pick(|v| v.x), ys: pick(|v| v.y), zs: pick(|v| v.z), nodes, order, degrees }
    }

    /// Number of sources.
    pub fn len(&self) -> usize {
        self.order.len()
    }

    /// Whether there are no sources.
    pub fn is_empty(&self) -> bool {
        self.order.is_empty()
    }

    /// Estimated bytes of a tree over `n` sources and one set of its
    /// charges, before building it.
    pub fn estimate_bytes(n: usize, params: &TreecodeParams) -> u64 {
        let nodes = 2 * n as u64 / params.leaf_size.max(1) as u64 + 1;
        // About 2n/m blocks of m proxies (nodes above m sources, halving)
        // per degree: 2n points and their charges each.
        let degrees = LOWER_DEGREES.iter().filter(|&&p| p < params.degree).count() as u64 + 1;
        nodes * (std::mem::size_of::<Node>() as u64 + 4 * degrees) + n as u64 * 36 + degrees * 2 * n as u64 * 32
    }

    /// The proxy charges for charges `q` on the sources (input order).
    pub fn charges(&self, q: &[f64]) -> Charges {
        assert_eq!(q.len(), self.len(), "one charge per source");
        let tree: Vec<f64> = self.order.iter().map(|&i| q[i as usize]).collect();
        let proxy = self
            .degrees
            .par_iter()
            .map(|d| {
                let mut out = vec![0.0; d.nodes.len() * d.m()];
                if !d.nodes.is_empty() {
                    self.upward(d, 0, &tree, &mut out);
                }
                out
            })
            .collect();
        Charges { tree, proxy }
    }

    /// Fills the blocks of `node`'s subtree at degree `d`, which are the
    /// whole of `out` (post-order: a subtree's blocks are contiguous and
    /// end with the subtree root's).
    fn upward(&self, d: &Degree, node: u32, q: &[f64], out: &mut [f64]) {
        let own = d.block_of[node as usize];
        if own == NONE {
            return;
        }
        let nd = &self.nodes[node as usize];
        let m = d.m();
        let base = self.first_block(d, node);
        debug_assert_eq!(out.len(), (own as usize + 1 - base) * m);
        let (below, mine) = out.split_at_mut((own as usize - base) * m);
        let (l, r) = (nd.left, nd.right);
        let block = |c: u32| if c == NONE { NONE } else { d.block_of[c as usize] };
        if block(l) != NONE || block(r) != NONE {
            let lb = if block(l) != NONE { block(l) as usize + 1 - base } else { 0 };
            let (lo_part, hi_part) = below.split_at_mut(lb * m);
            rayon::join(
                || {
                    if block(l) != NONE {
                        self.upward(d, l, q, lo_part)
                    }
                },
                || {
                    if block(r) != NONE {
                        self.upward(d, r, q, hi_part)
                    }
                },
            );
            for c in [l, r] {
                if c == NONE {
                    continue;
                }
                let cn = &self.nodes[c as usize];
                if block(c) == NONE {
                    self.sources_to_proxy(d, nd, cn.lo as usize..cn.hi as usize, q, mine);
                } else {
                    let off = (block(c) as usize - base) * m;
                    self.proxy_to_proxy(d, nd, cn, &below[off..off + m], mine);
                }
            }
        } else {
            self.sources_to_proxy(d, nd, nd.lo as usize..nd.hi as usize, q, mine);
        }
    }

    /// The first block of `node`'s subtree at degree `d` (its leftmost
    /// descendant with one, or its own).
    fn first_block(&self, d: &Degree, mut node: u32) -> usize {
        loop {
            let nd = &self.nodes[node as usize];
            let next = [nd.left, nd.right].into_iter().find(|&c| c != NONE && d.block_of[c as usize] != NONE);
            match next {
                Some(c) => node = c,
                None => return d.block_of[node as usize] as usize,
            }
        }
    }

    /// Adds the sources `range` (tree order) to the proxies of `nd`.
    fn sources_to_proxy(&self, d: &Degree, nd: &Node, range: std::ops::Range<usize>, q: &[f64], out: &mut [f64]) {
        let n1 = d.p + 1;
        let (mut lx, mut ly, mut lz) = (vec![0.0; n1], vec![0.0; n1], vec![0.0; n1]);
        let mut lyz = vec![0.0; n1 * n1];
        for j in range {
            if q[j] == 0.0 {
                continue;
            }
            d.basis((self.xs[j] - nd.centre.x) / nd.half.x, &mut lx);
            d.basis((self.ys[j] - nd.centre.y) / nd.half.y, &mut ly);
            d.basis((self.zs[j] - nd.centre.z) / nd.half.z, &mut lz);
            for b in 0..n1 {
                for c in 0..n1 {
                    lyz[b * n1 + c] = ly[b] * lz[c];
                }
            }
            for a in 0..n1 {
                let qa = q[j] * lx[a];
                let row = &mut out[a * n1 * n1..(a + 1) * n1 * n1];
                for (o, &w) in row.iter_mut().zip(&lyz) {
                    *o += qa * w;
                }
            }
        }
    }

    /// Adds a child's proxy charges, interpolated on the parent's points,
    /// to the parent's: one 1-D contraction per axis.
    fn proxy_to_proxy(&self, d: &Degree, parent: &Node, child: &Node, q: &[f64], out: &mut [f64]) {
        let n1 = d.p + 1;
        // t[k][a]: parent basis k at the child's a-th point, per axis.
        let axis = |pc: f64, ph: f64, cc: f64, ch: f64| {
            let mut t = vec![0.0; n1 * n1];
            let mut l = vec![0.0; n1];
            for a in 0..n1 {
                d.basis((cc + ch * d.cheb[a] - pc) / ph, &mut l);
                for k in 0..n1 {
                    t[k * n1 + a] = l[k];
                }
            }
            t
        };
        let tx = axis(parent.centre.x, parent.half.x, child.centre.x, child.half.x);
        let ty = axis(parent.centre.y, parent.half.y, child.centre.y, child.half.y);
        let tz = axis(parent.centre.z, parent.half.z, child.centre.z, child.half.z);
        // q[a][b][c] → s1[k][b][c] → s2[k][l][c] → out[k][l][m].
        let mut s1 = vec![0.0; n1 * n1 * n1];
        for k in 0..n1 {
            for a in 0..n1 {
                let w = tx[k * n1 + a];
                let src = &q[a * n1 * n1..(a + 1) * n1 * n1];
                for (dst, &s) in s1[k * n1 * n1..(k + 1) * n1 * n1].iter_mut().zip(src) {
                    *dst += w * s;
                }
            }
        }
        let mut s2 = vec![0.0; n1 * n1 * n1];
        for k in 0..n1 {
            for l in 0..n1 {
                for b in 0..n1 {
                    let w = ty[l * n1 + b];
                    let src = &s1[(k * n1 + b) * n1..(k * n1 + b + 1) * n1];
                    for (dst, &s) in s2[(k * n1 + l) * n1..(k * n1 + l + 1) * n1].iter_mut().zip(src) {
                        *dst += w * s;
                    }
                }
            }
        }
        for kl in 0..n1 * n1 {
            let src = &s2[kl * n1..(kl + 1) * n1];
            for m in 0..n1 {
                let w = &tz[m * n1..(m + 1) * n1];
                out[kl * n1 + m] += w.iter().zip(src).map(|(a, b)| a * b).sum::<f64>();
            }
        }
    }

    /// s(x) for the charges.
    pub fn value(&self, ch: &Charges, x: DVec3) -> f64 {
        self.walk::<false>(ch, x).0
    }

    /// s(x) and ∇s(x) for the charges.
    pub fn value_gradient(&self, ch: &Charges, x: DVec3) -> (f64, DVec3) {
        self.walk::<true>(ch, x)
    }

    /// s at the sources themselves (input order): the matrix–vector
    /// product W q of the kernel matrix, each target walking the tree on
    /// its own, in tree order so that neighbouring targets share cache
    /// lines. (One walk per leaf of targets, shared by them, was slower:
    /// docs/TUNING.md.)
    pub fn apply_at_sources(&self, ch: &Charges) -> Vec<f64> {
        let in_tree: Vec<f64> = (0..self.len())
            .into_par_iter()
            .with_min_len(64)
            .map(|i| self.value(ch, DVec3::new(self.xs[i], self.ys[i], self.zs[i])))
            .collect();
        let mut out = vec![0.0; self.len()];
        for (t, &i) in self.order.iter().enumerate() {
            out[i as usize] = in_tree[t];
        }
        out
    }

    fn walk<const GRAD: bool>(&self, ch: &Charges, x: DVec3) -> (f64, DVec3) {
        if self.nodes.is_empty() {
            return (0.0, DVec3::ZERO);
        }
        let (mut s, mut g) = (0.0, DVec3::ZERO);
        let mut stack = [0u32; 128];
        let mut top = 1;
        'nodes: while top > 0 {
            top -= 1;
            let ni = stack[top] as usize;
            let nd = &self.nodes[ni];
            let rho2 = nd.radius * nd.radius / ((x - nd.centre).length_squared() + self.c2);
            // The cheapest degree accurate enough here, if the node has it.
            for (d, q) in self.degrees.iter().zip(&ch.proxy) {
                let b = d.block_of[ni];
                if b != NONE && rho2 < d.rho2_max {
                    let m = d.m();
                    let o = b as usize * m;
                    let (a, gr) =
                        imq_sum::<GRAD>(x, self.c2, &d.px[o..o + m], &d.py[o..o + m], &d.pz[o..o + m], &q[o..o + m]);
                    s += a;
                    g += gr;
                    continue 'nodes;
                }
            }
            // Without even the lowest degree's proxies, the node has so few
            // sources that summing them beats descending.
            if nd.left == NONE || self.degrees[0].block_of[ni] == NONE {
                let r = nd.lo as usize..nd.hi as usize;
                let (a, gr) = imq_sum::<GRAD>(
                    x,
                    self.c2,
                    &self.xs[r.clone()],
                    &self.ys[r.clone()],
                    &self.zs[r.clone()],
                    &ch.tree[r],
                );
                s += a;
                g += gr;
                continue;
            }
            // Right first onto the stack so the left is summed first: a
            // fixed order for every target.
            for c in [nd.right, nd.left] {
                if c != NONE {
                    stack[top] = c;
                    top += 1;
                }
            }
        }
        (s, g)
    }
}

/// Builds the subtree over `ids` (sources' indices, reordered in place into
/// tree order); returns its node index. Splits at the median of the
/// longest axis, so the tree, and with it every sum's order, depends only
/// on the points.
pub(crate) fn build(nodes: &mut Vec<Node>, ids: &mut [u32], offset: usize, pts: &[DVec3], leaf: usize) -> u32 {
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for &i in ids.iter() {
        lo = lo.min(pts[i as usize]);
        hi = hi.max(pts[i as usize]);
    }
    let extent = hi - lo;
    // A flat box (all sources in one plane) would put every Chebyshev point
    // of that axis at one coordinate; a sliver of width keeps the basis
    // defined and is exact to rounding there.
    let pad = DVec3::splat(1e-9 * extent.max_element().max(1e-300));
    let half = (0.5 * extent).max(pad);
    let me = nodes.len() as u32;
    nodes.push(Node {
        lo: offset as u32,
        hi: (offset + ids.len()) as u32,
        left: NONE,
        right: NONE,
        centre: 0.5 * (lo + hi),
        half,
        radius: half.length(),
    });
    if ids.len() > leaf {
        let axis = if extent.x >= extent.y && extent.x >= extent.z {
            0
        } else if extent.y >= extent.z {
            1
        } else {
            2
        };
        let mid = ids.len() / 2;
        ids.select_nth_unstable_by(mid, |&a, &b| {
            pts[a as usize][axis].total_cmp(&pts[b as usize][axis]).then(a.cmp(&b))
        });
        let (l, r) = ids.split_at_mut(mid);
        let li = build(nodes, l, offset, pts, leaf);
        let ri = build(nodes, r, offset + mid, pts, leaf);
        nodes[me as usize].left = li;
        nodes[me as usize].right = ri;
    }
    me
}

/// The points split into groups of at most `size` by the tree's median
/// splits: compact, spatially coherent blocks (the solver's
/// preconditioner uses them).
pub(crate) fn leaf_groups(points: &[DVec3], size: usize) -> Vec<Vec<u32>> {
    let mut order: Vec<u32> = (0..points.len() as u32).collect();
    let mut nodes = Vec::new();
    if points.is_empty() {
        return Vec::new();
    }
    build(&mut nodes, &mut order, 0, points, size.max(1));
    nodes.iter().filter(|n| n.left == NONE).map(|n| order[n.lo as usize..n.hi as usize].to_vec()).collect()
}

/// Gives a block to every node with more than `m` sources, numbered in
/// post-order (a subtree's blocks contiguous, its root's last).
fn assign_proxies(nodes: &[Node], node: u32, m: usize, block_of: &mut [u32], out: &mut Vec<u32>) {
    let nd = &nodes[node as usize];
    if ((nd.hi - nd.lo) as usize) <= m {
        return;
    }
    for c in [nd.left, nd.right] {
        if c != NONE {
            assign_proxies(nodes, c, m, block_of, out);
        }
    }
    block_of[node as usize] = out.len() as u32;
    out.push(node);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic pseudo-random numbers in [0, 1).
    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (*seed >> 11) as f64 / (1u64 << 53) as f64
    }

    fn direct(src: &[DVec3], q: &[f64], c: f64, x: DVec3) -> (f64, DVec3) {
        let xs: Vec<f64> = src.iter().map(|p| p.x).collect();
        let ys: Vec<f64> = src.iter().map(|p| p.y).collect();
        let zs: Vec<f64> = src.iter().map(|p| p.z).collect();
        imq_sum::<true>(x, c * c, &xs, &ys, &zs, q)
    }

    /// ‖approx − exact‖₂ / ‖exact‖₂ of the values at `targets`, and the
    /// same for the gradients.
    fn errors(src: &[DVec3], q: &[f64], c: f64, targets: &[DVec3]) -> (f64, f64) {
        let tree = ImqTreecode::new(src, c, TreecodeParams::default());
        let ch = tree.charges(q);
        let (mut ev, mut nv, mut eg, mut ng) = (0.0, 0.0, 0.0, 0.0);
        for &x in targets {
            let (v, g) = direct(src, q, c, x);
            let (tv, tg) = tree.value_gradient(&ch, x);
            assert_eq!(tv, tree.value(&ch, x), "value and value_gradient agree bit for bit");
            ev += (tv - v).powi(2);
            nv += v * v;
            eg += (tg - g).length_squared();
            ng += g.length_squared();
        }
        ((ev / nv).sqrt(), (eg / ng).sqrt())
    }

    #[test]
    fn matches_direct_summation_on_random_points() {
        let mut seed = 7;
        let src: Vec<DVec3> =
            (0..20_000).map(|_| DVec3::new(lcg(&mut seed), lcg(&mut seed), lcg(&mut seed)) * 2.0 - 1.0).collect();
        let q: Vec<f64> = (0..src.len()).map(|_| lcg(&mut seed) - 0.5).collect();
        let targets: Vec<DVec3> =
            (0..300).map(|_| DVec3::new(lcg(&mut seed), lcg(&mut seed), lcg(&mut seed)) * 2.4 - 1.2).collect();
        for c in [0.05, 0.1, 0.2] {
            let (ev, eg) = errors(&src, &q, c, &targets);
            assert!(ev < 1e-6 && eg < 1e-6, "c = {c}: value error {ev:.2e}, gradient error {eg:.2e}");
        }
    }

    #[test]
    fn matches_direct_summation_on_a_surface_with_paired_charges() {
        // The fit's shape of problem: points on a sphere, each with a
        // partner 0.01 inside it carrying a nearly opposite charge, so the
        // sums cancel to a small fraction of their terms.
        let (pts, normals) = crate::fibonacci_sphere(10_000, 0.8);
        let mut src = Vec::new();
        let mut q = Vec::new();
        let mut seed = 3;
        for (p, n) in pts.iter().zip(&normals) {
            let a = lcg(&mut seed) + 0.5;
            src.push(*p);
            q.push(a);
            src.push(*p - 0.01 * *n);
            q.push(-a * (1.0 + 0.1 * (lcg(&mut seed) - 0.5)));
        }
        let mut targets: Vec<DVec3> = src.iter().step_by(67).copied().collect();
        targets.extend((0..100).map(|i| DVec3::new(0.0, 0.0, -0.9 + 0.018 * i as f64)));
        for c in [0.1, 0.2] {
            let (ev, eg) = errors(&src, &q, c, &targets);
            assert!(ev < 1e-6 && eg < 1e-6, "c = {c}: value error {ev:.2e}, gradient error {eg:.2e}");
        }
    }

    #[test]
    fn products_are_the_same_at_any_thread_count() {
        let (pts, _) = crate::fibonacci_sphere(5_000, 0.7);
        let q: Vec<f64> = (0..pts.len()).map(|i| ((i * 37) % 11) as f64 - 5.0).collect();
        let tree = ImqTreecode::new(&pts, 0.1, TreecodeParams::default());
        let run = |threads| {
            rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap().install(|| {
                let ch = tree.charges(&q);
                tree.apply_at_sources(&ch)
            })
        };
        assert_eq!(run(1), run(3));
    }

    #[test]
    fn a_flat_or_tiny_point_set_is_summed_exactly_enough() {
        // Every source in one plane: the flat boxes must not break the
        // interpolation.
        let mut seed = 11;
        let src: Vec<DVec3> = (0..3_000).map(|_| DVec3::new(lcg(&mut seed), lcg(&mut seed), 0.25)).collect();
        let q: Vec<f64> = (0..src.len()).map(|_| lcg(&mut seed) - 0.3).collect();
        let targets = [DVec3::new(0.5, 0.5, 0.25), DVec3::new(0.1, 0.9, 0.6), DVec3::new(2.0, 0.0, 0.0)];
        let (ev, eg) = errors(&src, &q, 0.1, &targets);
        assert!(ev < 1e-6 && eg < 1e-6, "value error {ev:.2e}, gradient error {eg:.2e}");
        let one = ImqTreecode::new(&src[..1], 0.1, TreecodeParams::default());
        let ch = one.charges(&q[..1]);
        let x = DVec3::new(0.3, 0.2, 0.1);
        assert_eq!(one.value(&ch, x), direct(&src[..1], &q[..1], 0.1, x).0);
    }
}
