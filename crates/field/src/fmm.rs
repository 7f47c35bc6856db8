//! The paper's global field solved iteratively (`--solver fmm`): the system
//! of §3.1,
//!
//! ```text
//! [ W + Λ  P ] [d]   [h]
//! [ Pᵀ     0 ] [a] = [0]
//! ```
//!
//! with the inverse multiquadric W, λ on the diagonal and the linear
//! polynomial P, by projected preconditioned conjugate gradients (Gould,
//! Hribar and Nocedal, 2001): CG on W + Λ restricted to Pᵀd = 0, which is
//! symmetric positive definite there, with the polynomial recovered from
//! the last projection. Nothing is factored: products with W + Λ come from
//! its packed lower triangle up to [`FmmParams::store_min_compressed`]
//! constraints, from W compressed as a hierarchical matrix
//! ([`crate::hmatrix`]) above, where either fits
//! [`FmmParams::store_max_bytes`], else from direct sums, or from the
//! treecode ([`crate::treecode`]) above [`FmmParams::direct_max`]
//! constraints: memory O(n) without the matrix. Above that range the
//! field itself is evaluated by the treecode.
//!
//! **Corrections.** The compressed matrix is accurate to about 1e-7 per
//! block, which leaves the true residual of a solve near 4e-5. The first
//! solve stops there; the residual is then recomputed by direct sums and
//! the same system solved for it, until the exact residual meets the
//! tolerance (iterative refinement: one correction at 26k vertices).
//!
//! **Preconditioner.** Additive Schwarz on compact groups of constraints
//! (the treecode's median splits, [`FmmParams::block_size`] constraints
//! each), every group widened by [`FmmParams::halo`] RBF radii of its
//! neighbours and its W + Λ factored by Cholesky. A surface constraint and
//! its normal partner 0.01 inside it have nearly equal kernel columns; the
//! pair is what makes the system stiff, and a block holds both.

use crate::dense::DenseField;
use crate::hmatrix::{HMatrix, HParams};
use crate::kernel::{imq_sum, InverseMultiquadric};
use crate::linalg::Cholesky;
use crate::treecode::{leaf_groups, Charges, ImqTreecode, TreecodeParams};
use crate::{Constraints, Field, FieldError, Lambda};
use glam::DVec3;
use rayon::prelude::*;
use std::time::Instant;

/// Entries per parallel work item in dot products: fixed, so the partial
/// sums, and every iterate, are the same at any thread count.
const CHUNK: usize = 2048;

/// Parameters of the iterative global fit, cube units.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct FmmParams {
    /// RBF radius c of the kernel.
    pub rbf_radius: f64,
    /// λ on the diagonal.
    pub lambda: Lambda,
    /// Relative residual ‖h − (W + Λ)d − Pa‖ / ‖h‖ the solve must reach.
    pub tolerance: f64,
    /// Iteration cap; reaching it is [`FieldError::NoConvergence`].
    pub max_iterations: usize,
    /// Constraints per preconditioner block.
    pub block_size: usize,
    /// Width of the overlap each block takes from its neighbours, in RBF
    /// radii: with it the preconditioner is additive Schwarz, and CG needs
    /// a tenth of the iterations (docs/TUNING.md).
    pub halo: f64,
    /// Up to this many constraints, products no kept matrix serves are
    /// summed directly (exact, and faster than the tree there), and so is
    /// the field; above, both by the treecode.
    pub direct_max: usize,
    /// Largest matrix W + Λ the solver keeps in memory for its products,
    /// bytes; above, it sums them directly or by the treecode.
    pub store_max_bytes: u64,
    /// The treecode's accuracy.
    pub treecode: TreecodeParams,
    /// Up to this many constraints a kept matrix is the packed one, exact;
    /// above, the compressed one (where it fits `store_max_bytes`). At
    /// 5,000 both fit the octopus in the same time, the packed one without
    /// corrections; at 13,000 the packed one would take 675 MB.
    pub store_min_compressed: usize,
    /// How the compressed matrix is built.
    pub hmatrix: HParams,
}

impl Default for FmmParams {
    fn default() -> Self {
        Self {
            rbf_radius: 0.1,
            lambda: Lambda::default(),
            tolerance: 1e-6,
            max_iterations: 500,
            block_size: 256,
            halo: 0.5,
            direct_max: 20_000,
            store_max_bytes: 512 << 20,
            treecode: TreecodeParams::default(),
            store_min_compressed: 6_000,
            hmatrix: HParams::default(),
        }
    }
}

/// What the solve did, for the report and the benchmark.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct FmmInfo {
    /// Constraints (the paper's pairs).
    pub n_constraints: usize,
    /// Whether products went through the treecode (else direct sums).
    pub treecode: bool,
    /// Whether the matrix was kept in memory for the products.
    pub stored: bool,
    /// Bytes of the compressed matrix the products used (0: none).
    pub compressed_bytes: u64,
    /// Share of the matrix's entries the compressed one holds in low-rank
    /// blocks.
    pub compressed_share: f64,
    /// Correction solves after the first, against the exact residual.
    pub refinements: usize,
    /// Preconditioner blocks.
    pub n_blocks: usize,
    /// Mean constraints per block, its overlap included.
    pub mean_block: f64,
    /// CG iterations.
    pub iterations: usize,
    /// Final ‖h − (W + Λ)d − Pa‖ / ‖h‖, recomputed from the solution.
    pub rel_residual: f64,
    /// Largest |f(cᵢ) − hᵢ| over the constraints. Includes λ's deliberate
    /// smoothing, so it measures approximation, not solver error.
    pub max_residual: f64,
    /// Seconds building the matrix or the tree and factoring the blocks.
    pub setup_seconds: f64,
    /// Seconds in CG.
    pub solve_seconds: f64,
}

/// Products with W + Λ over the constraint points.
enum Operator<'a> {
    Direct {
        pts: &'a [DVec3],
        c2: f64,
        diag: Vec<f64>,
        xs: Vec<f64>,
        ys: Vec<f64>,
        zs: Vec<f64>,
    },
    Tree {
        tree: Box<ImqTreecode>,
        diag: Vec<f64>,
    },
    /// The lower triangle of W + Λ, packed by rows: a product streams it
    /// once from memory instead of evaluating n² square roots, each entry
    /// serving its row and, mirrored, its column.
    Stored(Packed),
    /// W as a hierarchical matrix (near blocks whole, far ones low rank):
    /// a fraction of the packed matrix's bytes, at an accuracy the solve
    /// makes up by correction steps against direct sums.
    Compressed {
        h: Box<HMatrix>,
        diag: Vec<f64>,
    },
}

impl<'a> Operator<'a> {
    /// Products summed directly over `pts`, λ `diag` on the diagonal.
    fn direct(pts: &'a [DVec3], c: f64, diag: Vec<f64>) -> Self {
        Operator::Direct {
            pts,
            c2: c * c,
            diag,
            xs: pts.iter().map(|p| p.x).collect(),
            ys: pts.iter().map(|p| p.y).collect(),
            zs: pts.iter().map(|p| p.z).collect(),
        }
    }

    fn apply(&self, x: &[f64]) -> Vec<f64> {
        match self {
            Operator::Direct { pts, c2, diag, xs, ys, zs } => pts
                .par_iter()
                .with_min_len(64)
                .enumerate()
                .map(|(i, &p)| imq_sum::<false>(p, *c2, xs, ys, zs, x).0 + diag[i] * x[i])
                .collect(),
            Operator::Stored(a) => a.product(x),
            Operator::Compressed { h, diag } => {
                let mut y = h.product(x);
                y.par_iter_mut().zip(x.par_iter().zip(diag)).for_each(|(yi, (xi, di))| *yi += di * xi);
                y
            }
            Operator::Tree { tree, diag } => {
                let ch = tree.charges(x);
                let mut y = tree.apply_at_sources(&ch);
                y.par_iter_mut().zip(x.par_iter().zip(diag)).for_each(|(yi, (xi, di))| *yi += di * xi);
                y
            }
        }
    }
}

/// A symmetric matrix by its lower triangle, packed row after row (row i
/// holds columns 0..=i at offset i(i+1)/2): half the memory, and half the
/// bytes a product streams, of the full matrix.
struct Packed {
    a: Vec<f64>,
    n: usize,
    /// Row ranges of the product's parallel tasks, of about equal entries.
    /// Fixed by n alone, so the partial sums, and the product, are the same
    /// whatever the thread count.
    bounds: Vec<usize>,
}

/// Bytes of W + Λ for `n` constraints, kept as its packed lower triangle.
pub fn packed_bytes(n: usize) -> u64 {
    (n as u64) * (n as u64 + 1) / 2 * 8
}

/// Entries per task of a packed product.
const PACKED_TASK: usize = 1 << 20;

impl Packed {
    /// W + Λ for the kernel of width `c` over `pts`, `diag` the Λ.
    fn new(pts: &[DVec3], c: f64, diag: &[f64]) -> Self {
        let n = pts.len();
        let (xs, ys, zs): (Vec<f64>, Vec<f64>, Vec<f64>) =
            (pts.iter().map(|p| p.x).collect(), pts.iter().map(|p| p.y).collect(), pts.iter().map(|p| p.z).collect());
        let c2 = c * c;
        let mut a = vec![0.0; n * (n + 1) / 2];
        let mut rows: Vec<&mut [f64]> = Vec::with_capacity(n);
        let mut rest = a.as_mut_slice();
        for i in 0..n {
            let (row, tail) = rest.split_at_mut(i + 1);
            rows.push(row);
            rest = tail;
        }
        rows.into_par_iter().with_min_len(16).enumerate().for_each(|(i, row)| {
            // Structure of arrays and no reduction: a loop the compiler
            // vectorises.
            let p = pts[i];
            for (((aij, x), y), z) in row.iter_mut().zip(&xs).zip(&ys).zip(&zs) {
                let (dx, dy, dz) = (p.x - x, p.y - y, p.z - z);
                *aij = 1.0 / (dx * dx + dy * dy + dz * dz + c2).sqrt();
            }
            row[i] += diag[i];
        });
        let mut bounds = vec![0];
        let mut since = 0;
        for i in 0..n {
            since += i + 1;
            if since >= PACKED_TASK {
                bounds.push(i + 1);
                since = 0;
            }
        }
        if *bounds.last().expect("starts at 0") != n {
            bounds.push(n);
        }
        Self { a, n, bounds }
    }

    /// A x: each task takes its rows' dot products (the lower triangle)
    /// and adds each row, scaled, into a column sum of its own (the upper
    /// triangle, by symmetry); the column sums are added in task order.
    fn product(&self, x: &[f64]) -> Vec<f64> {
        let parts: Vec<(usize, Vec<f64>, Vec<f64>)> = self
            .bounds
            .par_windows(2)
            .map(|w| {
                let (r0, r1) = (w[0], w[1]);
                let mut low = Vec::with_capacity(r1 - r0);
                let mut up = vec![0.0; r1];
                for i in r0..r1 {
                    let row = &self.a[i * (i + 1) / 2..i * (i + 1) / 2 + i + 1];
                    low.push(crate::linalg::dot(row, &x[..=i]));
                    let xi = x[i];
                    for (u, aij) in up[..i].iter_mut().zip(&row[..i]) {
                        *u += aij * xi;
                    }
                }
                (r0, low, up)
            })
            .collect();
        let mut y = vec![0.0; self.n];
        for (r0, low, _) in &parts {
            y[*r0..r0 + low.len()].copy_from_slice(low);
        }
        for (_, _, up) in &parts {
            for (yj, u) in y.iter_mut().zip(up) {
                *yj += u;
            }
        }
        y
    }
}

/// Additive Schwarz preconditioner G⁻¹ = Σ_b R_bᵀ A_b⁻¹ R_b over
/// overlapping blocks b of constraints.
struct Schwarz {
    blocks: Vec<(Vec<u32>, Cholesky)>,
}

impl Schwarz {
    fn new(
        pts: &[DVec3],
        diag: &[f64],
        kernel: InverseMultiquadric,
        size: usize,
        halo: f64,
    ) -> Result<Self, FieldError> {
        let mut groups = leaf_groups(pts, size);
        if halo > 0.0 {
            let index = rbfskel_mesh::spatial::PointIndex::new(pts);
            groups = groups
                .into_par_iter()
                .map(|g| {
                    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
                    for &i in &g {
                        lo = lo.min(pts[i as usize]);
                        hi = hi.max(pts[i as usize]);
                    }
                    let centre = 0.5 * (lo + hi);
                    let mut out: Vec<u32> = index
                        .within(centre, 0.5 * (hi - lo).length() + halo)
                        .into_iter()
                        .filter(|&(j, _)| {
                            let q = pts[j];
                            (q - q.clamp(lo, hi)).length() <= halo
                        })
                        .map(|(j, _)| j as u32)
                        .collect();
                    out.sort_unstable();
                    out
                })
                .collect();
        }
        let blocks = groups
            .into_par_iter()
            .map(|g| {
                let k = g.len();
                let mut a = vec![0.0; k * k];
                for (r, &i) in g.iter().enumerate() {
                    for (s, &j) in g.iter().enumerate().take(r + 1) {
                        a[r * k + s] = kernel.value(pts[i as usize] - pts[j as usize]);
                    }
                    a[r * k + r] += diag[i as usize];
                }
                let ch = Cholesky::factor(a, k).map_err(|p| FieldError::Singular { pivot: g[p] as usize })?;
                Ok((g, ch))
            })
            .collect::<Result<Vec<_>, FieldError>>()?;
        Ok(Self { blocks })
    }

    fn apply(&self, r: &[f64]) -> Vec<f64> {
        let parts: Vec<Vec<f64>> = self
            .blocks
            .par_iter()
            .map(|(g, ch)| {
                let mut v: Vec<f64> = g.iter().map(|&i| r[i as usize]).collect();
                ch.solve_in_place(&mut v);
                v
            })
            .collect();
        let mut z = vec![0.0; r.len()];
        for ((g, _), v) in self.blocks.iter().zip(parts) {
            for (&i, x) in g.iter().zip(v) {
                z[i as usize] += x;
            }
        }
        z
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.par_chunks(CHUNK)
        .zip(b.par_chunks(CHUNK))
        .map(|(x, y)| x.iter().zip(y).map(|(p, q)| p * q).sum::<f64>())
        .collect::<Vec<f64>>()
        .iter()
        .sum()
}

/// The polynomial basis (1, x, y, z) at `p`.
fn poly_row(p: DVec3) -> [f64; 4] {
    [1.0, p.x, p.y, p.z]
}

/// r −= P y.
fn subtract_poly(r: &mut [f64], pts: &[DVec3], y: &[f64; 4]) {
    r.par_iter_mut().zip(pts).for_each(|(ri, &p)| *ri -= y[0] + y[1] * p.x + y[2] * p.y + y[3] * p.z);
}

/// The projection of projected CG in the preconditioner's metric:
/// g = G⁻¹(r − P y) with y = (Pᵀ G⁻¹ P)⁻¹ Pᵀ G⁻¹ r, which makes Pᵀ g = 0.
struct Projection<'a> {
    pts: &'a [DVec3],
    g_inv_p: [Vec<f64>; 4],
    s: [[f64; 4]; 4],
}

impl<'a> Projection<'a> {
    fn new(pts: &'a [DVec3], pre: &Schwarz) -> Result<Self, FieldError> {
        let cols: Vec<Vec<f64>> = (0..4)
            .map(|k| {
                let v: Vec<f64> = pts.iter().map(|&p| poly_row(p)[k]).collect();
                pre.apply(&v)
            })
            .collect();
        let mut s = [[0.0; 4]; 4];
        for (r, row) in s.iter_mut().enumerate() {
            for (c, v) in row.iter_mut().enumerate() {
                *v = pts.iter().zip(&cols[c]).map(|(&p, g)| poly_row(p)[r] * g).sum();
            }
        }
        let g_inv_p = [cols[0].clone(), cols[1].clone(), cols[2].clone(), cols[3].clone()];
        // Fewer than four affinely independent points leave S singular.
        crate::dense::solve4(s, [0.0; 4]).ok_or(FieldError::Singular { pivot: pts.len() })?;
        Ok(Self { pts, g_inv_p, s })
    }

    /// (g, y) for the residual r, with z = G⁻¹ r given.
    fn project(&self, z: &[f64]) -> (Vec<f64>, [f64; 4]) {
        let mut rhs = [0.0; 4];
        for (k, v) in rhs.iter_mut().enumerate() {
            *v = self.pts.iter().zip(z).map(|(&p, zi)| poly_row(p)[k] * zi).sum();
        }
        let y = crate::dense::solve4(self.s, rhs).expect("checked in new");
        let g = (0..z.len()).map(|i| z[i] - (0..4).map(|k| self.g_inv_p[k][i] * y[k]).sum::<f64>()).collect();
        (g, y)
    }
}

/// Correction solves at most, with an approximate operator.
const MAX_REFINEMENTS: usize = 4;

/// Relative residual at which the first solve on the compressed matrix
/// stops: at its default accuracy the true residual stalls near 4e-5.
const FIRST_SOLVE_TOLERANCE: f64 = 1e-4;

/// Projected preconditioned CG on one operator.
struct Pcg<'a> {
    op: &'a Operator<'a>,
    pre: &'a Schwarz,
    proj: &'a Projection<'a>,
    pts: &'a [DVec3],
    max_iterations: usize,
}

impl Pcg<'_> {
    /// (d, a, iterations) with (W + Λ) d + P a ≈ h, Pᵀ d = 0, to a
    /// residual of `tolerance` ‖h‖ on this operator.
    fn solve(&self, h: &[f64], tolerance: f64) -> (Vec<f64>, [f64; 4], usize) {
        let (op, pre, proj, pts) = (self.op, self.pre, self.proj, self.pts);
        let n = h.len();
        let h_norm = dot(h, h).sqrt();
        let mut d = vec![0.0; n];
        let mut r: Vec<f64> = h.iter().map(|v| -v).collect();
        let (g, y0) = proj.project(&pre.apply(&r));
        // The residual update of Gould, Hribar and Nocedal: each
        // projection's polynomial part y is taken out of r at once and
        // summed into the polynomial, so r stays (to rounding) orthogonal to
        // the constraint's complement. Without it the recurrence drifts and
        // the residual stalls near 1e-7, then grows.
        let mut y_sum = y0;
        subtract_poly(&mut r, pts, &y0);
        let mut p: Vec<f64> = g.iter().map(|v| -v).collect();
        let mut rg = dot(&r, &g);
        // ‖r‖ / ‖h‖, r being the residual of the whole system once its
        // polynomial part is out. Not rᵀg, which weighs the residual by G⁻¹
        // and reads small long before the residual is.
        let residual = |r: &[f64]| dot(r, r).sqrt() / h_norm.max(f64::MIN_POSITIVE);
        let mut iterations = 0;
        while iterations < self.max_iterations && residual(&r) > tolerance {
            let ap = op.apply(&p);
            let pap = dot(&p, &ap);
            if pap <= 0.0 || !pap.is_finite() {
                break;
            }
            let alpha = rg / pap;
            d.par_iter_mut().zip(&p).for_each(|(di, pi)| *di += alpha * pi);
            r.par_iter_mut().zip(&ap).for_each(|(ri, ai)| *ri += alpha * ai);
            let (g_new, y_new) = proj.project(&pre.apply(&r));
            subtract_poly(&mut r, pts, &y_new);
            for (a, b) in y_sum.iter_mut().zip(&y_new) {
                *a += b;
            }
            let rg_new = dot(&r, &g_new);
            let beta = rg_new / rg;
            p.par_iter_mut().zip(&g_new).for_each(|(pi, gi)| *pi = -gi + beta * *pi);
            rg = rg_new;
            iterations += 1;
        }
        (d, [-y_sum[0], -y_sum[1], -y_sum[2], -y_sum[3]], iterations)
    }
}

/// A fitted global field.
pub struct FmmField {
    eval: Evaluator,
    poly: [f64; 4],
    /// Fit statistics.
    pub info: FmmInfo,
}

enum Evaluator {
    Direct(DenseField),
    Tree(Box<ImqTreecode>, Charges),
}

impl FmmField {
    /// Fits the field to the constraints.
    pub fn fit(constraints: &Constraints, params: &FmmParams) -> Result<Self, FieldError> {
        let t0 = Instant::now();
        let n = constraints.len();
        let pts = &constraints.points;
        let kernel = InverseMultiquadric { c: params.rbf_radius };
        let diag: Vec<f64> = constraints.on_surface.iter().map(|&s| params.lambda.of(s)).collect();
        let use_tree = n > params.direct_max;
        let stored = !use_tree && n <= params.store_min_compressed && packed_bytes(n) <= params.store_max_bytes;
        let compressed =
            (!stored).then(|| HMatrix::new(pts, params.rbf_radius, &params.hmatrix, params.store_max_bytes)).flatten();
        let op = if stored {
            Operator::Stored(Packed::new(pts, params.rbf_radius, &diag))
        } else if let Some(h) = compressed {
            Operator::Compressed { h: Box::new(h), diag: diag.clone() }
        } else if use_tree {
            Operator::Tree {
                tree: Box::new(ImqTreecode::new(pts, params.rbf_radius, params.treecode)),
                diag: diag.clone(),
            }
        } else {
            Operator::direct(pts, params.rbf_radius, diag.clone())
        };
        let (compressed_bytes, compressed_share) = match &op {
            Operator::Compressed { h, .. } => (h.bytes, h.compressed_share),
            _ => (0, 0.0),
        };
        // The compressed matrix is approximate: the residuals that decide
        // convergence are the exact ones, by direct sums.
        let exact = (compressed_bytes > 0).then(|| Operator::direct(pts, params.rbf_radius, diag.clone()));
        let pre = Schwarz::new(pts, &diag, kernel, params.block_size, params.halo * params.rbf_radius)?;
        let proj = Projection::new(pts, &pre)?;
        let setup_seconds = t0.elapsed().as_secs_f64();
        let t1 = Instant::now();

        let h = &constraints.values;
        let h_norm = dot(h, h).sqrt().max(f64::MIN_POSITIVE);
        let solver = Pcg { op: &op, pre: &pre, proj: &proj, pts, max_iterations: params.max_iterations };
        // Stop a little below the tolerance, so the recomputed residual
        // meets it too.
        // On the compressed matrix the first solve stops where its true
        // residual stalls anyway (docs/TUNING.md), the corrections doing
        // the rest.
        let first =
            if exact.is_some() { FIRST_SOLVE_TOLERANCE.max(0.5 * params.tolerance) } else { 0.5 * params.tolerance };
        let (mut d, mut poly, mut iterations) = solver.solve(h, first);
        let mut refinements = 0;
        let (rel_residual, max_residual) = loop {
            // The true residual, from the solution.
            let ad = exact.as_ref().unwrap_or(&op).apply(&d);
            let mut res: Vec<f64> = h.iter().zip(&ad).map(|(hi, ai)| hi - ai).collect();
            subtract_poly(&mut res, pts, &poly);
            let rel = dot(&res, &res).sqrt() / h_norm;
            if exact.is_none() || rel <= params.tolerance || refinements == MAX_REFINEMENTS || rel.is_nan() {
                // f(cᵢ) − hᵢ = −resᵢ − λᵢ dᵢ: the constraint residuals
                // without another pass over the constraints.
                let max = res.iter().zip(&d).zip(&diag).map(|((r, di), l)| (r + l * di).abs()).fold(0.0, f64::max);
                break (rel, max);
            }
            // A correction: the same system for the residual, on the same
            // approximate operator. Each step multiplies the residual by
            // about the operator's error times the system's condition.
            let (dd, dp, it) = solver.solve(&res, 0.5 * params.tolerance / rel);
            d.iter_mut().zip(&dd).for_each(|(a, b)| *a += b);
            poly.iter_mut().zip(&dp).for_each(|(a, b)| *a += b);
            iterations += it;
            refinements += 1;
        };
        let solve_seconds = t1.elapsed().as_secs_f64();
        if rel_residual.is_nan() || rel_residual > params.tolerance {
            return Err(FieldError::NoConvergence {
                system: "global",
                rel_residual,
                iterations,
                tolerance: params.tolerance,
            });
        }
        let through_tree = matches!(op, Operator::Tree { .. });
        let eval = match op {
            Operator::Tree { tree, .. } => {
                let ch = tree.charges(&d);
                Evaluator::Tree(tree, ch)
            }
            // Above the direct range the field is evaluated by the treecode
            // even where the compressed matrix took the products.
            _ if use_tree => {
                let tree = ImqTreecode::new(pts, params.rbf_radius, params.treecode);
                let ch = tree.charges(&d);
                Evaluator::Tree(Box::new(tree), ch)
            }
            Operator::Direct { .. } | Operator::Stored(_) | Operator::Compressed { .. } => {
                Evaluator::Direct(DenseField::from_parts(kernel, pts, d, [0.0; 4]))
            }
        };
        let field = Self {
            eval,
            poly,
            info: FmmInfo {
                n_constraints: n,
                treecode: through_tree,
                stored,
                compressed_bytes,
                compressed_share,
                refinements,
                n_blocks: pre.blocks.len(),
                mean_block: pre.blocks.iter().map(|(g, _)| g.len()).sum::<usize>() as f64
                    / pre.blocks.len().max(1) as f64,
                iterations,
                rel_residual,
                max_residual,
                setup_seconds,
                solve_seconds,
            },
        };
        Ok(field)
    }

    fn poly_at(&self, p: DVec3) -> f64 {
        self.poly[0] + self.poly[1] * p.x + self.poly[2] * p.y + self.poly[3] * p.z
    }
}

impl Field for FmmField {
    fn value(&self, p: DVec3) -> f64 {
        let s = match &self.eval {
            Evaluator::Direct(f) => f.value(p),
            Evaluator::Tree(t, ch) => t.value(ch, p),
        };
        s + self.poly_at(p)
    }

    fn value_gradient(&self, p: DVec3) -> (f64, DVec3) {
        let (s, g) = match &self.eval {
            Evaluator::Direct(f) => f.value_gradient(p),
            Evaluator::Tree(t, ch) => t.value_gradient(ch, p),
        };
        (s + self.poly_at(p), g + DVec3::new(self.poly[1], self.poly[2], self.poly[3]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::DenseParams;

    use crate::sphere_constraints;

    /// Largest |f_a − f_b| over the constraints and some interior points.
    fn max_gap(a: &dyn Field, b: &dyn Field, c: &Constraints) -> f64 {
        let mut pts = c.points.clone();
        pts.extend((0..50).map(|i| DVec3::new(0.0, 0.0, -0.7 + 0.028 * i as f64)));
        pts.iter().map(|&p| (a.value(p) - b.value(p)).abs()).fold(0.0, f64::max)
    }

    #[test]
    fn gives_the_dense_field_from_the_kept_the_compressed_matrix_and_direct_sums() {
        let c = sphere_constraints(1500);
        let dense = DenseField::fit(&c, &DenseParams::default()).unwrap();
        // (cap, up to which the kept matrix is the packed one): packed,
        // compressed, neither.
        for (store_max_bytes, store_min_compressed) in
            [(FmmParams::default().store_max_bytes, usize::MAX), (FmmParams::default().store_max_bytes, 0), (0, 0)]
        {
            // At the default tolerance the field is within about 2e-6 of the
            // dense one; a tenth of it gives the bar.
            let params = FmmParams { tolerance: 1e-7, store_max_bytes, store_min_compressed, ..Default::default() };
            let fmm = FmmField::fit(&c, &params).unwrap();
            assert!(!fmm.info.treecode);
            assert_eq!(fmm.info.stored, store_max_bytes > 0 && store_min_compressed > 0);
            assert_eq!(fmm.info.compressed_bytes > 0, store_max_bytes > 0 && store_min_compressed == 0);
            let gap = max_gap(&dense, &fmm, &c);
            assert!(
                gap < 1e-6,
                "largest difference from the dense field {gap:.2e} after {} iterations, {} corrections",
                fmm.info.iterations,
                fmm.info.refinements
            );
            assert!((dense.max_residual - fmm.info.max_residual).abs() < 1e-6);
        }
    }

    #[test]
    fn gives_the_dense_field_through_the_treecode() {
        let c = sphere_constraints(1500);
        let dense = DenseField::fit(&c, &DenseParams::default()).unwrap();
        // Above the direct range: products by the treecode where no matrix
        // may be kept, else by the compressed one; the field by the
        // treecode either way.
        for store_max_bytes in [0, FmmParams::default().store_max_bytes] {
            let fmm = FmmField::fit(&c, &FmmParams { direct_max: 0, store_max_bytes, ..Default::default() }).unwrap();
            assert_eq!(fmm.info.treecode, store_max_bytes == 0);
            assert_eq!(fmm.info.compressed_bytes > 0, store_max_bytes > 0);
            assert!(matches!(fmm.eval, Evaluator::Tree(..)));
            let gap = max_gap(&dense, &fmm, &c);
            assert!(
                gap < 1e-5,
                "largest difference from the dense field {gap:.2e} after {} iterations",
                fmm.info.iterations
            );
            let p = DVec3::new(0.1, -0.2, 0.3);
            let (_, g) = fmm.value_gradient(p);
            let fd = crate::central_difference_gradient(&fmm, p);
            assert!((g - fd).length() < 1e-4 * (1.0 + g.length()), "{g} vs {fd}");
        }
    }

    #[test]
    fn the_packed_product_is_the_direct_one_at_any_thread_count() {
        // Enough constraints for several tasks of the packed product.
        let c = sphere_constraints(1600);
        let diag: Vec<f64> = c.on_surface.iter().map(|&s| Lambda::default().of(s)).collect();
        let packed = Packed::new(&c.points, 0.1, &diag);
        assert!(packed.bounds.len() > 2, "{} tasks", packed.bounds.len() - 1);
        let direct = Operator::direct(&c.points, 0.1, diag.clone());
        let x: Vec<f64> = (0..c.len()).map(|i| ((i * 7919) % 13) as f64 - 6.0).collect();
        let run = |threads| {
            rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap().install(|| packed.product(&x))
        };
        let (one, three) = (run(1), run(3));
        assert_eq!(one, three);
        let exact = direct.apply(&x);
        let scale = exact.iter().map(|v| v.abs()).fold(0.0, f64::max);
        let gap = one.iter().zip(&exact).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(gap < 1e-12 * scale, "largest difference {gap:.2e} of {scale:.2e}");
    }

    #[test]
    fn an_iteration_cap_is_an_error_with_its_figures() {
        let c = sphere_constraints(800);
        let err = FmmField::fit(&c, &FmmParams { max_iterations: 1, ..Default::default() }).err().unwrap();
        assert!(matches!(err, FieldError::NoConvergence { iterations: 1, .. }), "{err}");
    }
}
