//! The paper's Appendix B error measure.
//!
//! 1. Sample the surface densely (`n` points `v`).
//! 2. For each `v`, find the nearest point `k` on the skeleton; `v` belongs
//!    to `M⁻¹(k)` and `ρ(v)` is their distance.
//! 3. `r(k) = min ρ(v)` over `M⁻¹(k)`, the "zero error" radius at `k`, and
//!    `e(v) = ρ(v) / r(k)`.
//! 4. The paper's figure is `sqrt(Σ e² / n)`.
//!
//! "The nearest point on the skeleton" is made concrete here: the skeleton's
//! edges are segments, the nearest point is the exact projection onto the
//! nearest segment, and `k` is that point's bin: the skeleton sampled every
//! `0.002 × diagonal` along its edges (nodes once each), each foot point
//! assigned to the nearest sample along its edge. Without bins every `v`
//! would have its own `k` and `e` would always be 1.
//!
//! Since `r(k)` is a minimum, every `e(v) ≥ 1` and the paper's RMS is at
//! least 1 even for a perfect skeleton, so the headline figure here is
//! `deviation = sqrt(mean((e − 1)²))`, which is 0 when every surface point
//! of a bin is equally far from the skeleton (a tube around its axis) and
//! grows as the skeleton leaves the centre. Both are reported.

use crate::segments::SegmentIndex;
use glam::DVec3;
use rayon::prelude::*;
use rbfskel_skeleton::Skeleton;

/// Bin spacing along the skeleton, as a fraction of the mesh diagonal.
pub const BIN_STEP: f64 = 0.002;

/// The Appendix B figures for one skeleton.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct AppendixB {
    /// Surface samples taken.
    pub samples: usize,
    /// Samples that entered the means (all but `skipped_zero_radius`).
    pub used: usize,
    /// Samples skipped because their bin's `r(k)` is zero: some surface
    /// sample lies on the skeleton there, so `e` is undefined.
    pub skipped_zero_radius: usize,
    /// Bins (skeleton points `k`) that received at least one sample.
    pub bins_hit: usize,
    /// Bin spacing along the skeleton, in mesh units.
    pub bin_step: f64,
    /// The paper's figure, `sqrt(mean(e²))` (at least 1).
    pub rms_e: f64,
    /// `sqrt(mean((e − 1)²))`: 0 for a perfectly centred skeleton.
    pub deviation: f64,
    /// Mean `ρ`, the distance from a surface sample to the skeleton.
    pub mean_rho: f64,
    /// Largest `e`.
    pub max_e: f64,
}

/// Appendix B for `skel` against the surface `samples` (from
/// [`crate::sample_surface`]), with bins `BIN_STEP × diagonal` apart.
///
/// `None` when the skeleton has no nodes (or a non-finite one) or there are
/// no samples.
pub fn appendix_b(skel: &Skeleton, samples: &[DVec3], diagonal: f64) -> Option<AppendixB> {
    if samples.is_empty() || skel.nodes.is_empty() || skel.nodes.iter().any(|p| !p.is_finite()) {
        return None;
    }
    let index = SegmentIndex::new(&skel.nodes, &skel.edges, BIN_STEP * diagonal);
    let hits: Vec<(usize, f64)> =
        samples.par_iter().map(|&v| index.nearest(v).map(|n| (n.bin, n.dist))).collect::<Option<_>>()?;
    let mut r = vec![f64::INFINITY; index.n_bins()];
    for &(k, rho) in &hits {
        r[k] = r[k].min(rho);
    }
    // Below this a radius is rounding noise, not a distance to the surface.
    let eps = 1e-12 * diagonal.max(f64::MIN_POSITIVE);
    let (mut sum_e2, mut sum_d2, mut sum_rho, mut max_e) = (0.0, 0.0, 0.0, 0.0f64);
    let mut used = 0usize;
    for &(k, rho) in &hits {
        sum_rho += rho;
        if r[k] <= eps {
            continue;
        }
        let e = rho / r[k];
        sum_e2 += e * e;
        sum_d2 += (e - 1.0) * (e - 1.0);
        max_e = max_e.max(e);
        used += 1;
    }
    let mean = |s: f64| if used > 0 { s / used as f64 } else { f64::NAN };
    Some(AppendixB {
        samples: samples.len(),
        used,
        skipped_zero_radius: samples.len() - used,
        bins_hit: r.iter().filter(|x| x.is_finite()).count(),
        bin_step: index.step(),
        rms_e: mean(sum_e2).sqrt(),
        deviation: mean(sum_d2).sqrt(),
        mean_rho: sum_rho / samples.len() as f64,
        max_e,
    })
}
