//! Comparison with a ground-truth skeleton (the `Truth` JSON written by
//! `rbfskel-shapes`).

use crate::segments::SegmentIndex;
use glam::DVec3;
use rayon::prelude::*;
use rbfskel_skeleton::{GraphStats, Skeleton};
use std::path::Path;

/// A ground-truth skeleton: polylines with the distance to the surface at
/// each point, and the graph counts the shape should have.
///
/// Unknown fields are ignored, so the format can grow without breaking
/// older readers.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Truth {
    /// Shape name.
    #[serde(default)]
    pub name: String,
    /// Curves of the ideal skeleton, points at most about 0.01 apart; curves
    /// meet where they share an end point.
    pub polylines: Vec<Vec<[f64; 3]>>,
    /// Distance to the surface at each polyline point, same shape as
    /// `polylines`.
    #[serde(default)]
    pub radius: Vec<Vec<f64>>,
    /// Connected components of the ideal skeleton, when given.
    #[serde(default)]
    pub components: Option<usize>,
    /// Independent loops, when given.
    #[serde(default)]
    pub loops: Option<usize>,
    /// End points (degree 1), when given.
    #[serde(default)]
    pub leaves: Option<usize>,
    /// Branch points (degree ≥ 3), when given.
    #[serde(default)]
    pub junctions: Option<usize>,
}

/// A truth file that cannot be used.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct TruthError(pub String);

impl Truth {
    /// Parses and [validates](Truth::validate) a truth JSON document.
    pub fn from_json(text: &str) -> Result<Truth, TruthError> {
        let t: Truth = serde_json::from_str(text).map_err(|e| TruthError(format!("malformed truth JSON: {e}")))?;
        t.validate().map_err(TruthError)?;
        Ok(t)
    }

    /// Reads, parses and validates a truth file; errors name the file.
    pub fn load(path: &Path) -> Result<Truth, TruthError> {
        let text = std::fs::read_to_string(path).map_err(|e| TruthError(format!("{}: {e}", path.display())))?;
        Truth::from_json(&text).map_err(|e| TruthError(format!("{}: {e}", path.display())))
    }

    /// Checks that there is one finite, non-negative radius per finite
    /// point.
    pub fn validate(&self) -> Result<(), String> {
        if self.radius.len() != self.polylines.len() {
            return Err(format!("{} radius lists for {} polylines", self.radius.len(), self.polylines.len()));
        }
        for (i, (line, r)) in self.polylines.iter().zip(&self.radius).enumerate() {
            if line.len() != r.len() {
                return Err(format!("polyline {i} has {} points but {} radii", line.len(), r.len()));
            }
            if line.iter().flatten().any(|c| !c.is_finite()) {
                return Err(format!("polyline {i} has a non-finite coordinate"));
            }
            if r.iter().any(|x| !x.is_finite() || *x < 0.0) {
                return Err(format!("polyline {i} has a negative or non-finite radius"));
            }
        }
        Ok(())
    }
}

/// How a skeleton compares with the truth. Distances are divided by the
/// truth's local radius, so they read as "fractions of the local
/// thickness" whatever the shape's size.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct TruthReport {
    /// The truth's shape name.
    pub name: String,
    /// Mean, over skeleton samples, of distance to the truth ÷ truth radius
    /// there (NaN for an empty skeleton or truth).
    pub mean_dist_r: f64,
    /// Largest such ratio.
    pub max_dist_r: f64,
    /// Fraction of the truth (by samples along it) with skeleton within half
    /// the local radius.
    pub coverage: f64,
    /// Sampling step along both skeletons, in mesh units.
    pub step: f64,
    /// Skeleton samples compared.
    pub skeleton_samples: usize,
    /// Truth samples tested for coverage.
    pub truth_samples: usize,
    /// Whether the skeleton has the truth's number of components (`None`
    /// when the truth does not say).
    pub components_match: Option<bool>,
    /// Whether the skeleton has the truth's number of loops.
    pub loops_match: Option<bool>,
    /// The skeleton's graph counts.
    pub skeleton_stats: GraphStats,
    /// The truth's components.
    pub truth_components: Option<usize>,
    /// The truth's loops.
    pub truth_loops: Option<usize>,
    /// The truth's leaves.
    pub truth_leaves: Option<usize>,
    /// The truth's junctions.
    pub truth_junctions: Option<usize>,
}

/// Skeleton samples beyond this are not worth the time: the step grows
/// instead (only for a skeleton thousands of radii long).
const MAX_SAMPLES: f64 = 4.0e6;

/// Compares `skel` (in the truth's coordinates, i.e. the mesh's) with
/// `truth`.
///
/// Both are sampled every `step`, a quarter of the smallest truth radius,
/// so that no feature of the radius scale is skipped. Radii are floored at
/// 1% of the median radius first: a truth whose radius goes to zero at a
/// tip would otherwise make both the step and the ratios there unbounded.
/// Each skeleton sample's distance to the truth polylines (as segments) is
/// divided by the truth radius interpolated at its nearest truth point;
/// coverage tests each truth sample for a skeleton point (on the edges, not
/// just the samples) within half its radius.
///
/// Expects a [validated](Truth::validate) truth; missing radii are taken as
/// the floor rather than trusted.
pub fn compare_truth(skel: &Skeleton, truth: &Truth) -> TruthReport {
    let mut pts = Vec::new();
    let mut rad = Vec::new();
    let mut segs = Vec::new();
    for (i, line) in truth.polylines.iter().enumerate() {
        let base = pts.len() as u32;
        for (j, p) in line.iter().enumerate() {
            pts.push(DVec3::from_array(*p));
            rad.push(truth.radius.get(i).and_then(|r| r.get(j)).copied().unwrap_or(0.0));
        }
        segs.extend((1..line.len() as u32).map(|j| [base + j - 1, base + j]));
    }
    let mut positive: Vec<f64> = rad.iter().copied().filter(|r| r.is_finite() && *r > 0.0).collect();
    positive.sort_by(f64::total_cmp);
    let floor = match positive.get(positive.len() / 2) {
        Some(&median) => 0.01 * median,
        None => {
            // No radius at all: fall back to the truth's extent so the
            // numbers stay finite, if not meaningful.
            let (lo, hi) = pts.iter().fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(l, h), &p| (l.min(p), h.max(p)));
            let d = (hi - lo).length();
            if d.is_finite() && d > 0.0 {
                1e-3 * d
            } else {
                1.0
            }
        }
    };
    let rad: Vec<f64> = rad.iter().map(|&r| r.max(floor)).collect();
    let r_min = rad.iter().copied().fold(f64::INFINITY, f64::min);
    let mut step = if r_min.is_finite() { 0.25 * r_min } else { 0.25 * floor };
    let len = skel.length();
    if len / step > MAX_SAMPLES {
        step = len / MAX_SAMPLES;
    }

    let truth_index = SegmentIndex::new(&pts, &segs, step);
    let skel_samples = if skel.nodes.is_empty() { Vec::new() } else { skel.sample(step) };
    let radius_at = |seg: usize, t: f64| {
        let e = truth_index.segment(seg);
        rad[e[0] as usize] * (1.0 - t) + rad[e[1] as usize] * t
    };
    let ratios: Vec<f64> = skel_samples
        .par_iter()
        .filter_map(|&p| truth_index.nearest(p).map(|n| n.dist / radius_at(n.seg, n.t)))
        .collect();
    let (mean_dist_r, max_dist_r) = if ratios.is_empty() {
        (f64::NAN, f64::NAN)
    } else {
        (ratios.iter().sum::<f64>() / ratios.len() as f64, ratios.iter().copied().fold(0.0, f64::max))
    };

    let skel_index = SegmentIndex::new(&skel.nodes, &skel.edges, step);
    let bins = truth_index.bins();
    let covered = bins
        .par_iter()
        .filter(|&&(s, t)| {
            let p = truth_index.point_at(s, t);
            skel_index.nearest(p).is_some_and(|n| n.dist <= 0.5 * radius_at(s, t))
        })
        .count();
    let coverage = if bins.is_empty() { f64::NAN } else { covered as f64 / bins.len() as f64 };

    let stats = skel.stats();
    TruthReport {
        name: truth.name.clone(),
        mean_dist_r,
        max_dist_r,
        coverage,
        step,
        skeleton_samples: skel_samples.len(),
        truth_samples: bins.len(),
        components_match: truth.components.map(|c| c == stats.components),
        loops_match: truth.loops.map(|l| l == stats.loops),
        skeleton_stats: stats,
        truth_components: truth.components,
        truth_loops: truth.loops,
        truth_leaves: truth.leaves,
        truth_junctions: truth.junctions,
    }
}
