//! The kernel matrix W of the inverse multiquadric over one fixed point
//! set, kept as a hierarchical matrix (Hackbusch 1999; Bebendorf 2000): the
//! products of an iterative solve, all with the same matrix, then stream a
//! compressed copy instead of evaluating n² kernels or reading n²/2 stored
//! entries each time.
//!
//! **Blocks.** A kd-tree of the points (the treecode's median splits)
//! pairs every target cluster with source clusters at its own level. A pair
//! is admissible when its larger diameter is at most η √(d² + c²), d the
//! gap between the two boxes: the kernel's singularities sit at complex
//! distance i·c, so, as in the treecode, a pair closer than c apart but
//! small against it is smooth over both boxes (a cluster smaller than η·c
//! is admissible against itself). An admissible pair is kept as a low-rank
//! product U Vᵀ found by adaptive cross approximation with partial pivoting
//! (Bebendorf 2000): a row and a column of the residual per rank, no entry
//! computed twice, stopped when the new term's norm falls under
//! [`HParams::tolerance`] of the block's. Leaf pairs that are not
//! admissible are kept whole.
//!
//! **Accuracy.** ACA's stopping test is an estimate, not a bound; the
//! solver does not trust it: its final residual is recomputed by direct
//! sums, and a correction solve follows where that misses the tolerance
//! (see [`crate::fmm`]). The tests measure the product against direct sums.
//!
//! **Determinism.** Each block is a function of its points alone; a
//! product sums each target cluster's blocks in one fixed order into a
//! buffer of its own, and the buffers into the result in node order.
//!
//! Written here because the Rust hierarchical-matrix crates bring BLAS,
//! LAPACK or faer (minutes of cold build on the 2-core CI machine), and
//! ACA for one smooth kernel is a few hundred lines.

use crate::treecode::{build, Node, NONE};
use glam::DVec3;
use rayon::prelude::*;

/// How the matrix is compressed.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct HParams {
    /// Most points in a leaf cluster.
    pub leaf_size: usize,
    /// Admissibility η: a pair of clusters is compressed when its larger
    /// diameter is at most η √(d² + c²).
    pub eta: f64,
    /// Relative accuracy at which a block's cross approximation stops.
    pub tolerance: f64,
}

impl Default for HParams {
    fn default() -> Self {
        Self { leaf_size: 64, eta: 3.0, tolerance: 1e-7 }
    }
}

/// One block of the matrix, rows and columns in tree order.
enum Kind {
    /// Row-major, rows × columns.
    Full(Vec<f64>),
    /// U Vᵀ: `u` holds the rank's columns of U (each `rows` long) one after
    /// another, `v` those of V (each `cols` long).
    LowRank { rank: usize, u: Vec<f64>, v: Vec<f64> },
}

struct Block {
    rows: std::ops::Range<usize>,
    cols: std::ops::Range<usize>,
    kind: Kind,
}

/// A cluster's range (tree order) and the blocks that add to it: their
/// index, and whether transposed.
type Target = (std::ops::Range<usize>, Vec<(u32, bool)>);

/// The compressed kernel matrix.
pub(crate) struct HMatrix {
    /// Tree position → input index.
    order: Vec<u32>,
    /// The blocks of the lower triangle of block pairs (W is symmetric:
    /// a pair of distinct clusters is kept once and serves both).
    blocks: Vec<Block>,
    /// Clusters with blocks, in node order (parents before children):
    /// their range and the blocks that add to it, transposed or not.
    targets: Vec<Target>,
    /// Bytes of the blocks' entries.
    pub(crate) bytes: u64,
    /// Share of the blocks' entries that are low rank, by the entries of
    /// the dense matrix they stand for.
    pub(crate) compressed_share: f64,
}

/// Coordinates in tree order.
struct Points {
    xs: Vec<f64>,
    ys: Vec<f64>,
    zs: Vec<f64>,
    c2: f64,
}

impl Points {
    /// Row i of the kernel over columns `cols` into `out` (by symmetry,
    /// column i over rows `cols`).
    fn row(&self, i: usize, cols: std::ops::Range<usize>, out: &mut [f64]) {
        let (x, y, z) = (self.xs[i], self.ys[i], self.zs[i]);
        for (((o, a), b), c) in
            out.iter_mut().zip(&self.xs[cols.clone()]).zip(&self.ys[cols.clone()]).zip(&self.zs[cols])
        {
            let (dx, dy, dz) = (x - a, y - b, z - c);
            *o = 1.0 / (dx * dx + dy * dy + dz * dz + self.c2).sqrt();
        }
    }
}

impl HMatrix {
    /// Compresses W for the kernel (r² + c²)^(−1/2) over `pts`; `None` when
    /// its blocks would pass `max_bytes` (judged before the low-rank
    /// blocks are built from the full blocks' exact size and a rank of 16
    /// for the others, and again after).
    pub(crate) fn new(pts: &[DVec3], c: f64, params: &HParams, max_bytes: u64) -> Option<Self> {
        let n = pts.len();
        let mut order: Vec<u32> = (0..n as u32).collect();
        let mut nodes = Vec::new();
        if n > 0 {
            build(&mut nodes, &mut order, 0, pts, params.leaf_size.max(1));
        }
        let p = Points {
            xs: order.iter().map(|&i| pts[i as usize].x).collect(),
            ys: order.iter().map(|&i| pts[i as usize].y).collect(),
            zs: order.iter().map(|&i| pts[i as usize].z).collect(),
            c2: c * c,
        };
        let mut pairs = Vec::new();
        if n > 0 {
            pair(&nodes, 0, 0, params.eta, c * c, &mut pairs);
        }
        // The recursion is symmetric in its two clusters.
        pairs.retain(|&(t, s, _)| t <= s);
        let size = |&(t, s, _): &(u32, u32, bool)| {
            let (a, b) = (&nodes[t as usize], &nodes[s as usize]);
            ((a.hi - a.lo) as u64, (b.hi - b.lo) as u64)
        };
        let estimate: u64 = pairs
            .iter()
            .map(|q| {
                let (m, k) = size(q);
                8 * if q.2 { (16 * (m + k)).min(m * k) } else { m * k }
            })
            .sum();
        if estimate > max_bytes {
            return None;
        }
        let blocks: Vec<Block> = pairs
            .par_iter()
            .map(|&(t, s, admissible)| {
                let (a, b) = (&nodes[t as usize], &nodes[s as usize]);
                let rows = a.lo as usize..a.hi as usize;
                let cols = b.lo as usize..b.hi as usize;
                let kind = if admissible { aca(&p, rows.clone(), cols.clone(), params.tolerance) } else { None };
                let kind = kind.unwrap_or_else(|| {
                    let w = cols.len();
                    let mut full = vec![0.0; rows.len() * w];
                    for (r, i) in rows.clone().enumerate() {
                        p.row(i, cols.clone(), &mut full[r * w..(r + 1) * w]);
                    }
                    Kind::Full(full)
                });
                Block { rows, cols, kind }
            })
            .collect();
        let (mut bytes, mut low_entries, mut all) = (0u64, 0u64, 0u64);
        for (b, &(t, s, _)) in blocks.iter().zip(&pairs) {
            let entries = (b.rows.len() * b.cols.len()) as u64 * if t == s { 1 } else { 2 };
            all += entries;
            match &b.kind {
                Kind::Full(f) => bytes += 8 * f.len() as u64,
                Kind::LowRank { u, v, .. } => {
                    bytes += 8 * (u.len() + v.len()) as u64;
                    low_entries += entries;
                }
            }
        }
        if bytes > max_bytes {
            return None;
        }
        // Each cluster's blocks in the recursion's order, its own rows'
        // blocks first: a fixed order of sums.
        let mut by_node: Vec<Vec<(u32, bool)>> = vec![Vec::new(); nodes.len()];
        for (i, &(t, _, _)) in pairs.iter().enumerate() {
            by_node[t as usize].push((i as u32, false));
        }
        for (i, &(t, s, _)) in pairs.iter().enumerate() {
            if t != s {
                by_node[s as usize].push((i as u32, true));
            }
        }
        let targets = by_node
            .into_iter()
            .enumerate()
            .filter(|(_, b)| !b.is_empty())
            .map(|(t, b)| (nodes[t].lo as usize..nodes[t].hi as usize, b))
            .collect();
        Some(Self { order, blocks, targets, bytes, compressed_share: low_entries as f64 / all.max(1) as f64 })
    }

    /// W x, input order.
    pub(crate) fn product(&self, x: &[f64]) -> Vec<f64> {
        let n = self.order.len();
        let xt: Vec<f64> = self.order.iter().map(|&i| x[i as usize]).collect();
        let parts: Vec<Vec<f64>> = self
            .targets
            .par_iter()
            .map(|(range, list)| {
                let mut z = vec![0.0; range.len()];
                let mut w = Vec::new();
                for &(bi, transposed) in list {
                    let b = &self.blocks[bi as usize];
                    // Into z (this cluster's range) from the other side's x.
                    let (from, into_offset) = if transposed {
                        (&xt[b.rows.clone()], b.cols.start)
                    } else {
                        (&xt[b.cols.clone()], b.rows.start)
                    };
                    let z = &mut z[into_offset - range.start..];
                    let (m, k) = (b.rows.len(), b.cols.len());
                    match (&b.kind, transposed) {
                        (Kind::Full(f), false) => {
                            for (zi, row) in z.iter_mut().zip(f.chunks_exact(k)) {
                                *zi += crate::linalg::dot(row, from);
                            }
                        }
                        (Kind::Full(f), true) => {
                            for (xi, row) in from.iter().zip(f.chunks_exact(k)) {
                                for (zj, fij) in z.iter_mut().zip(row) {
                                    *zj += xi * fij;
                                }
                            }
                        }
                        (Kind::LowRank { rank, u, v }, _) => {
                            // U Vᵀ x, or V Uᵀ x transposed.
                            let (left, right, ll, rl) = if transposed { (v, u, k, m) } else { (u, v, m, k) };
                            w.clear();
                            w.extend(right.chunks_exact(rl).take(*rank).map(|r| crate::linalg::dot(r, from)));
                            for (l, wl) in left.chunks_exact(ll).zip(&w) {
                                for (zi, li) in z.iter_mut().zip(l) {
                                    *zi += wl * li;
                                }
                            }
                        }
                    }
                }
                z
            })
            .collect();
        let mut yt = vec![0.0; n];
        for ((range, _), z) in self.targets.iter().zip(parts) {
            for (y, zi) in yt[range.clone()].iter_mut().zip(z) {
                *y += zi;
            }
        }
        let mut y = vec![0.0; n];
        for (t, &i) in self.order.iter().enumerate() {
            y[i as usize] = yt[t];
        }
        y
    }
}

/// Collects the block pairs under (t, s): admissible ones, and leaf pairs.
fn pair(nodes: &[Node], t: u32, s: u32, eta: f64, c2: f64, out: &mut Vec<(u32, u32, bool)>) {
    let (a, b) = (&nodes[t as usize], &nodes[s as usize]);
    let gap = ((a.centre - b.centre).abs() - a.half - b.half).max(DVec3::ZERO);
    let diameter = 2.0 * a.radius.max(b.radius);
    if diameter * diameter <= eta * eta * (gap.length_squared() + c2) {
        out.push((t, s, true));
        return;
    }
    let children = |nd: &Node, me: u32| if nd.left == NONE { vec![me] } else { vec![nd.left, nd.right] };
    let (ct, cs) = (children(a, t), children(b, s));
    if ct.len() == 1 && cs.len() == 1 {
        out.push((t, s, false));
        return;
    }
    for &x in &ct {
        for &y in &cs {
            pair(nodes, x, y, eta, c2, out);
        }
    }
}

/// The cross approximation of the block rows × cols; `None` when its rank
/// would reach the point where the full block is smaller.
fn aca(p: &Points, rows: std::ops::Range<usize>, cols: std::ops::Range<usize>, tolerance: f64) -> Option<Kind> {
    let (m, n) = (rows.len(), cols.len());
    let max_rank = (m * n) / (m + n);
    let (mut u, mut v) = (Vec::new(), Vec::new());
    let (mut row_used, mut col_used) = (vec![false; m], vec![false; n]);
    let mut norm2 = 0.0;
    let mut rank = 0;
    let mut i = 0;
    let mut row = vec![0.0; n];
    let mut col = vec![0.0; m];
    loop {
        if rank >= max_rank {
            return None;
        }
        row_used[i] = true;
        p.row(rows.start + i, cols.clone(), &mut row);
        for l in 0..rank {
            let uli = u[l * m + i];
            for (r, vl) in row.iter_mut().zip(&v[l * n..(l + 1) * n]) {
                *r -= uli * vl;
            }
        }
        let pivot = (0..n).filter(|&j| !col_used[j]).max_by(|&a, &b| row[a].abs().total_cmp(&row[b].abs()));
        let Some(j) = pivot else { break };
        let pv = row[j];
        if pv == 0.0 || !pv.is_finite() {
            // The row is already reproduced: take the next unused one.
            match (0..m).find(|&r| !row_used[r]) {
                Some(r) => {
                    i = r;
                    continue;
                }
                None => break,
            }
        }
        col_used[j] = true;
        for r in row.iter_mut() {
            *r /= pv;
        }
        p.row(cols.start + j, rows.clone(), &mut col);
        for l in 0..rank {
            let vlj = v[l * n + j];
            for (c, ul) in col.iter_mut().zip(&u[l * m..(l + 1) * m]) {
                *c -= vlj * ul;
            }
        }
        let uu: f64 = col.iter().map(|x| x * x).sum();
        let vv: f64 = row.iter().map(|x| x * x).sum();
        let mut cross = 0.0;
        for l in 0..rank {
            let a: f64 = u[l * m..(l + 1) * m].iter().zip(&col).map(|(x, y)| x * y).sum();
            let b: f64 = v[l * n..(l + 1) * n].iter().zip(&row).map(|(x, y)| x * y).sum();
            cross += a * b;
        }
        norm2 += uu * vv + 2.0 * cross;
        u.extend_from_slice(&col);
        v.extend_from_slice(&row);
        rank += 1;
        if uu * vv <= tolerance * tolerance * norm2 {
            break;
        }
        let next = (0..m).filter(|&r| !row_used[r]).max_by(|&a, &b| col[a].abs().total_cmp(&col[b].abs()));
        match next {
            Some(r) => i = r,
            None => break,
        }
    }
    Some(Kind::LowRank { rank, u, v })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::imq_sum;

    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (*seed >> 11) as f64 / (1u64 << 53) as f64
    }

    fn direct(pts: &[DVec3], c: f64, q: &[f64]) -> Vec<f64> {
        let (xs, ys, zs): (Vec<f64>, Vec<f64>, Vec<f64>) =
            (pts.iter().map(|p| p.x).collect(), pts.iter().map(|p| p.y).collect(), pts.iter().map(|p| p.z).collect());
        pts.iter().map(|&p| imq_sum::<false>(p, c * c, &xs, &ys, &zs, q).0).collect()
    }

    fn rel_error(a: &[f64], b: &[f64]) -> f64 {
        let num: f64 = a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum();
        let den: f64 = b.iter().map(|y| y * y).sum();
        (num / den).sqrt()
    }

    #[test]
    fn products_match_direct_sums_on_random_and_surface_points() {
        let mut seed = 7;
        let random: Vec<DVec3> =
            (0..4000).map(|_| DVec3::new(lcg(&mut seed), lcg(&mut seed), lcg(&mut seed)) * 2.0 - 1.0).collect();
        // A sphere's constraint pairs: a surface point and one 0.01 inside,
        // with charges of opposite sign, as the fit's are.
        let mut sphere = Vec::new();
        let mut pair_charges = Vec::new();
        let k = 2000;
        for i in 0..k {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / k as f64;
            let phi = i as f64 * 2.399963;
            let r = (1.0 - z * z).sqrt();
            let p = DVec3::new(r * phi.cos(), r * phi.sin(), z) * 0.8;
            sphere.push(p);
            sphere.push(p * (1.0 - 0.01 / 0.8));
            let q = lcg(&mut seed) - 0.5;
            pair_charges.push(100.0 * q);
            pair_charges.push(-100.0 * q + 0.1);
        }
        for c in [0.05, 0.1, 0.2] {
            for (pts, q) in [
                (&random, (0..random.len()).map(|_| lcg(&mut seed) - 0.5).collect::<Vec<f64>>()),
                (&sphere, pair_charges.clone()),
            ] {
                let params = HParams::default();
                let h = HMatrix::new(pts, c, &params, u64::MAX).unwrap();
                let e = rel_error(&h.product(&q), &direct(pts, c, &q));
                // Measured: 1.4–2.0e-7 on the random points, 7.3–8.2e-7 on
                // the sphere's pairs, whose charges nearly cancel.
                assert!(e < 10.0 * params.tolerance, "c {c}, {} points: relative error {e:e}", pts.len());
                // Most of the matrix stands in low-rank blocks, in under
                // half its bytes (0.23–0.37 measured).
                assert!(h.compressed_share > 0.6, "c {c}: {} low rank", h.compressed_share);
                assert!((h.bytes as f64) < 0.5 * 8.0 * (pts.len() * pts.len()) as f64, "c {c}: {} bytes", h.bytes);
            }
        }
    }

    #[test]
    fn the_product_is_the_same_at_any_thread_count() {
        let mut seed = 3;
        let pts: Vec<DVec3> =
            (0..3000).map(|_| DVec3::new(lcg(&mut seed), lcg(&mut seed), 0.1 * lcg(&mut seed)) * 2.0 - 1.0).collect();
        let q: Vec<f64> = (0..pts.len()).map(|_| lcg(&mut seed) - 0.5).collect();
        let h = HMatrix::new(&pts, 0.1, &HParams::default(), u64::MAX).unwrap();
        let run =
            |threads| rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap().install(|| h.product(&q));
        assert_eq!(run(1), run(3));
    }

    #[test]
    fn a_cap_below_the_blocks_size_refuses_to_build() {
        let pts: Vec<DVec3> = (0..500).map(|i| DVec3::new(i as f64 * 0.004, 0.0, 0.0)).collect();
        assert!(HMatrix::new(&pts, 0.1, &HParams::default(), 1000).is_none());
    }
}
