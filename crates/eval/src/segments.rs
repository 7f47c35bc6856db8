//! Nearest point on a set of segments (a skeleton's edges or a truth's
//! polylines), through a kd-tree over points sampled densely along them.
//!
//! The kd-tree answers "nearest sample", which is within half a sampling
//! step of the true answer; the exact nearest segment is then found by
//! projecting onto every segment with a sample within that slack (see
//! [`SegmentIndex::nearest`]), so results do not depend on the step beyond
//! which bin they fall in.

use glam::DVec3;
use kiddo::{ImmutableKdTree, SquaredEuclidean};

/// Most samples an index holds.
const MAX_SAMPLES: f64 = 2.0e7;

/// Where the nearest point of the segment set is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Nearest {
    /// Distance to the query.
    pub dist: f64,
    /// Segment index.
    pub seg: usize,
    /// Parameter along the segment, 0 at its first point.
    pub t: f64,
    /// The nearest point itself.
    pub foot: DVec3,
    /// The bin of the foot point: its nearest sample along the curve, with
    /// samples at shared points counted once (see [`SegmentIndex::bins`]).
    pub bin: usize,
}

/// Segments between indexed points, with the dense samples that the
/// kd-tree holds.
pub(crate) struct SegmentIndex {
    points: Vec<DVec3>,
    segs: Vec<[u32; 2]>,
    /// Pieces each segment is cut into (0 for a degenerate one).
    pieces: Vec<u32>,
    /// Bin index of each segment's first interior sample.
    interior_bin: Vec<usize>,
    /// For each kd-tree entry, its segment and sample number along it.
    entry: Vec<(u32, u32)>,
    tree: Option<ImmutableKdTree<f64, 3>>,
    step: f64,
    n_bins: usize,
}

impl SegmentIndex {
    /// Indexes the segments `edges` between `points`, sampled at most `step`
    /// apart. Points on no edge become zero-length segments, so an isolated
    /// skeleton node or a one-point polyline still counts.
    ///
    /// `edges` must index into `points`; out-of-range edges are dropped
    /// rather than trusted.
    pub fn new(points: &[DVec3], edges: &[[u32; 2]], step: f64) -> Self {
        let n = points.len();
        let mut on_edge = vec![false; n];
        let mut segs = Vec::with_capacity(edges.len());
        for e in edges {
            if (e[0] as usize) < n && (e[1] as usize) < n {
                on_edge[e[0] as usize] = true;
                on_edge[e[1] as usize] = true;
                segs.push(*e);
            }
        }
        segs.extend((0..n as u32).filter(|&i| !on_edge[i as usize]).map(|i| [i, i]));
        let step = if step > 0.0 && step.is_finite() { step } else { f64::INFINITY };
        // A stray edge thousands of steps long must not exhaust memory: past
        // the budget the step grows, which only coarsens the bins.
        let total: f64 = segs.iter().map(|e| points[e[0] as usize].distance(points[e[1] as usize])).sum();
        let step = step.max(total / MAX_SAMPLES);
        let mut pieces = Vec::with_capacity(segs.len());
        let mut interior_bin = Vec::with_capacity(segs.len());
        let mut entry = Vec::new();
        let mut coords = Vec::new();
        let mut n_bins = n;
        for (s, e) in segs.iter().enumerate() {
            let (a, b) = (points[e[0] as usize], points[e[1] as usize]);
            let len = (b - a).length();
            let m = if len > 0.0 { (len / step).ceil().clamp(1.0, u32::MAX as f64 - 1.0) as u32 } else { 0 };
            pieces.push(m);
            interior_bin.push(n_bins);
            n_bins += m.saturating_sub(1) as usize;
            for j in 0..=m {
                let t = if m == 0 { 0.0 } else { j as f64 / m as f64 };
                coords.push(a.lerp(b, t).to_array());
                entry.push((s as u32, j));
            }
        }
        let tree = if coords.is_empty() { None } else { ImmutableKdTree::new_from_slice(&coords).ok() };
        Self { points: points.to_vec(), segs, pieces, interior_bin, entry, tree, step, n_bins }
    }

    /// The sampling step actually used (the requested one unless that would
    /// exceed the sample budget).
    pub fn step(&self) -> f64 {
        self.step
    }

    /// Number of bins: one per point plus one per interior sample.
    pub fn n_bins(&self) -> usize {
        self.n_bins
    }

    /// Every bin as `(segment, t)`, the bins of shared points once: the
    /// curve sampled at most `step` apart without duplicates.
    pub fn bins(&self) -> Vec<(usize, f64)> {
        let mut out = vec![(usize::MAX, 0.0); self.n_bins];
        for (s, e) in self.segs.iter().enumerate() {
            let m = self.pieces[s];
            if out[e[0] as usize].0 == usize::MAX {
                out[e[0] as usize] = (s, 0.0);
            }
            if out[e[1] as usize].0 == usize::MAX {
                out[e[1] as usize] = (s, 1.0);
            }
            for j in 1..m {
                out[self.interior_bin[s] + j as usize - 1] = (s, j as f64 / m as f64);
            }
        }
        out
    }

    /// The endpoints of a segment.
    pub fn segment(&self, s: usize) -> [u32; 2] {
        self.segs[s]
    }

    /// The point at parameter `t` of segment `s`.
    pub fn point_at(&self, s: usize, t: f64) -> DVec3 {
        let e = self.segs[s];
        self.points[e[0] as usize].lerp(self.points[e[1] as usize], t)
    }

    fn project(&self, s: usize, p: DVec3) -> (f64, f64) {
        let e = self.segs[s];
        let (a, b) = (self.points[e[0] as usize], self.points[e[1] as usize]);
        let d = b - a;
        let l2 = d.length_squared();
        let t = if l2 > 0.0 { ((p - a).dot(d) / l2).clamp(0.0, 1.0) } else { 0.0 };
        (t, (a + d * t).distance(p))
    }

    fn bin_of(&self, s: usize, t: f64) -> usize {
        let m = self.pieces[s];
        let j = (t * m as f64).round() as u32;
        let e = self.segs[s];
        if j == 0 {
            e[0] as usize
        } else if j >= m {
            e[1] as usize
        } else {
            self.interior_bin[s] + j as usize - 1
        }
    }

    /// The exact nearest point on the segments, `None` when there are none.
    ///
    /// Every point of a segment is within `step / 2` of one of its samples,
    /// so the nearest segment has a sample within `d0 + step / 2` of the
    /// query, `d0` being the nearest sample's distance; projecting onto the
    /// segments of all samples in that ball finds it. Ties go to the lower
    /// segment index, so the answer does not depend on kd-tree order.
    pub fn nearest(&self, p: DVec3) -> Option<Nearest> {
        let tree = self.tree.as_ref()?;
        let q = p.to_array();
        let first = tree.query(&q).nearest_one::<SquaredEuclidean<f64>>().execute();
        let d0 = first.distance.sqrt();
        let slack = if self.step.is_finite() { 0.5 * self.step } else { f64::INFINITY };
        let mut best: Option<(f64, usize, f64)> = None;
        let mut consider = |s: usize| {
            let (t, d) = self.project(s, p);
            let better = match best {
                None => true,
                Some((bd, bs, _)) => d < bd || (d == bd && s < bs),
            };
            if better {
                best = Some((d, s, t));
            }
        };
        if slack.is_finite() {
            // Relative and absolute margins cover rounding in the kd-tree's
            // squared distances.
            let r = (d0 + slack) * (1.0 + 1e-9) + 1e-300;
            let found = tree.query(&q).within::<SquaredEuclidean<f64>>(r * r).unsorted().execute();
            for item in &found {
                consider(self.entry[item.item as usize].0 as usize);
            }
            consider(self.entry[first.item as usize].0 as usize);
        } else {
            // Every segment is a single sample apart from its ends: check all.
            (0..self.segs.len()).for_each(&mut consider);
        }
        let (dist, seg, t) = best?;
        Some(Nearest { dist, seg, t, foot: self.point_at(seg, t), bin: self.bin_of(seg, t) })
    }
}

/// Brute-force nearest point on segments, for tests.
#[cfg(test)]
pub(crate) fn brute_nearest(points: &[DVec3], segs: &[[u32; 2]], p: DVec3) -> f64 {
    segs.iter()
        .map(|e| {
            let (a, b) = (points[e[0] as usize], points[e[1] as usize]);
            let d = b - a;
            let l2 = d.length_squared();
            let t = if l2 > 0.0 { ((p - a).dot(d) / l2).clamp(0.0, 1.0) } else { 0.0 };
            (a + d * t).distance(p)
        })
        .fold(f64::INFINITY, f64::min)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sample::SplitMix64;

    fn rand_point(r: &mut SplitMix64) -> DVec3 {
        DVec3::new(r.next_f64(), r.next_f64(), r.next_f64()) * 2.0 - DVec3::ONE
    }

    #[test]
    fn kd_tree_nearest_point_matches_brute_force() {
        let mut r = SplitMix64::new(7);
        let pts: Vec<[f64; 3]> = (0..2000).map(|_| rand_point(&mut r).to_array()).collect();
        let tree: ImmutableKdTree<f64, 3> = ImmutableKdTree::new_from_slice(&pts).unwrap();
        for _ in 0..500 {
            let q = rand_point(&mut r).to_array();
            let got = tree.query(&q).nearest_one::<SquaredEuclidean<f64>>().execute();
            let brute = pts
                .iter()
                .map(|p| DVec3::from_array(*p).distance_squared(DVec3::from_array(q)))
                .fold(f64::INFINITY, f64::min);
            assert_eq!(got.distance, brute);
            let at = DVec3::from_array(pts[got.item as usize]).distance_squared(DVec3::from_array(q));
            assert_eq!(at, brute);
        }
    }

    #[test]
    fn nearest_segment_matches_brute_force() {
        let mut r = SplitMix64::new(11);
        let points: Vec<DVec3> = (0..60).map(|_| rand_point(&mut r)).collect();
        // A random graph with long and short edges, a repeated point and an
        // isolated one.
        let mut edges: Vec<[u32; 2]> = (0..80)
            .map(|_| {
                let a = (r.next_u64() % 59) as u32;
                let b = (r.next_u64() % 59) as u32;
                [a.min(b), a.max(b)]
            })
            .filter(|e| e[0] != e[1])
            .collect();
        edges.push([3, 3]);
        for step in [0.5, 0.05, 0.013] {
            let idx = SegmentIndex::new(&points, &edges, step);
            // Points on no edge count as zero-length segments.
            let mut all = edges.clone();
            all.extend((0..60u32).filter(|&i| !edges.iter().any(|e| e[0] == i || e[1] == i)).map(|i| [i, i]));
            assert!(all.len() > edges.len());
            for _ in 0..300 {
                let q = rand_point(&mut r) * 1.5;
                let got = idx.nearest(q).unwrap();
                let brute = brute_nearest(&points, &all, q);
                assert!((got.dist - brute).abs() <= 1e-12, "step {step}: {} vs {brute}", got.dist);
                assert!((got.foot.distance(q) - got.dist).abs() < 1e-12);
                assert!(got.bin < idx.n_bins());
            }
        }
    }

    #[test]
    fn bins_cover_the_curve_once() {
        let points = vec![DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::new(5.0, 5.0, 5.0)];
        let idx = SegmentIndex::new(&points, &[[0, 1], [1, 2]], 0.1);
        let bins = idx.bins();
        assert_eq!(bins.len(), 4 + 9 + 9);
        assert_eq!(idx.n_bins(), bins.len());
        let mut pts: Vec<DVec3> = bins.iter().map(|&(s, t)| idx.point_at(s, t)).collect();
        pts.sort_by(|a, b| a.to_array().partial_cmp(&b.to_array()).unwrap());
        pts.dedup();
        assert_eq!(pts.len(), 22);
        // The foot of a query maps to the bin whose sample is nearest.
        let n = idx.nearest(DVec3::new(0.31, -1.0, 0.0)).unwrap();
        let (s, t) = bins[n.bin];
        assert!(idx.point_at(s, t).distance(DVec3::new(0.3, 0.0, 0.0)) < 1e-12);
        assert!(SegmentIndex::new(&[], &[], 0.1).nearest(DVec3::ZERO).is_none());
    }
}
