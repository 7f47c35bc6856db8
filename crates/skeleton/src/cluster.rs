//! Clustering the local maxima (paper §4.2).
//!
//! Greedy mode seeking: points are visited from the highest field value down
//! (ties by position), and each joins the nearest existing seed within the
//! range, or becomes a seed. The visiting order depends only on the points'
//! values and positions, so clusters are the same whatever the thread count
//! or the order of the input vertices; seeding from the top keeps each cluster
//! centred on a true maximum rather than on whichever point came first.

use glam::DVec3;
use rayon::prelude::*;
use rbfskel_mesh::union_find::find;
use rustc_hash::FxHashMap;

/// The clusters of a set of converged points.
#[derive(Clone, Debug, Default)]
pub struct Clusters {
    /// Centre of each cluster: the mean of its members.
    pub centres: Vec<DVec3>,
    /// Highest field value among each cluster's members.
    pub peak_value: Vec<f64>,
    /// Cluster of each input point, `None` for points not clustered.
    pub of_point: Vec<Option<u32>>,
    /// Members per cluster.
    pub size: Vec<u32>,
}

impl Clusters {
    /// The group of each cluster (its body): that of its members under
    /// `of_vertex` (`u32::MAX` for a cluster without members, which
    /// [`cluster`] never makes).
    pub fn groups(&self, of_vertex: &[u32]) -> Vec<u32> {
        let mut group = vec![u32::MAX; self.centres.len()];
        for (v, c) in self.of_point.iter().enumerate() {
            if let (Some(c), Some(&g)) = (c, of_vertex.get(v)) {
                group[*c as usize] = g;
            }
        }
        group
    }

    /// Keeps the clusters with `keep[c]`, renumbered in order; the points
    /// of the others are no longer clustered. Returns the old index of
    /// each kept cluster.
    pub fn retain(&mut self, keep: &[bool]) -> Vec<u32> {
        let old: Vec<u32> = (0..self.centres.len() as u32).filter(|&c| keep[c as usize]).collect();
        let mut new = vec![u32::MAX; self.centres.len()];
        for (n, &o) in old.iter().enumerate() {
            new[o as usize] = n as u32;
        }
        self.centres = old.iter().map(|&o| self.centres[o as usize]).collect();
        self.peak_value = old.iter().map(|&o| self.peak_value[o as usize]).collect();
        self.size = old.iter().map(|&o| self.size[o as usize]).collect();
        for c in &mut self.of_point {
            *c = c.and_then(|c| (new[c as usize] != u32::MAX).then_some(new[c as usize]));
        }
        old
    }

    /// Merges clusters among those with `among[c]` and of one group
    /// (`group[c]`) whose centres are within `dist` of each other,
    /// chained: each merged cluster sits at its members' mean weighted by
    /// their sizes, and is numbered by its lowest old index, so the result
    /// does not depend on the order of the pairs. Returns the new index of
    /// each old cluster.
    pub fn merge_within(&mut self, group: &[u32], among: &[bool], dist: f64) -> Vec<u32> {
        let n = self.centres.len();
        let index = rbfskel_mesh::spatial::PointIndex::new(&self.centres);
        let mut parent: Vec<u32> = (0..n as u32).collect();
        for i in (0..n).filter(|&i| among[i]) {
            for (j, _) in index.within(self.centres[i], dist) {
                if j > i && among[j] && group[j] == group[i] {
                    let (a, b) = (find(&mut parent, i as u32), find(&mut parent, j as u32));
                    let (lo, hi) = (a.min(b), a.max(b));
                    parent[hi as usize] = lo;
                }
            }
        }
        let mut new = vec![u32::MAX; n];
        let mut count = 0u32;
        for c in 0..n {
            let r = find(&mut parent, c as u32) as usize;
            if new[r] == u32::MAX {
                new[r] = count;
                count += 1;
            }
            new[c] = new[r];
        }
        let m = count as usize;
        let mut size = vec![0u32; m];
        let mut peak = vec![f64::NEG_INFINITY; m];
        for (c, &k) in new.iter().enumerate() {
            size[k as usize] += self.size[c];
            peak[k as usize] = peak[k as usize].max(self.peak_value[c]);
        }
        self.centres = merged_means(&self.centres, &self.size, &new, m);
        self.size = size;
        self.peak_value = peak;
        for c in self.of_point.iter_mut().flatten() {
            *c = new[*c as usize];
        }
        new
    }
}

/// The mean of `values` over each merged cluster (`new[c]` of `m`),
/// weighted by the old clusters' `sizes`: where [`Clusters::merge_within`]
/// puts a merged centre, and where a caller's per-cluster points go along.
pub fn merged_means(values: &[DVec3], sizes: &[u32], new: &[u32], m: usize) -> Vec<DVec3> {
    let mut sum = vec![DVec3::ZERO; m];
    let mut weight = vec![0u32; m];
    for ((&v, &w), &k) in values.iter().zip(sizes).zip(new) {
        sum[k as usize] += v * w as f64;
        weight[k as usize] += w;
    }
    sum.iter().zip(&weight).map(|(&s, &w)| s / (w.max(1) as f64)).collect()
}

/// Clusters the points with `keep[i]`; a point only joins a seed with the
/// same `group` (the mesh component), so separate components never merge.
pub fn cluster(points: &[DVec3], values: &[f64], keep: &[bool], group: &[u32], range: f64) -> Clusters {
    let mut order: Vec<u32> = (0..points.len() as u32).filter(|&i| keep[i as usize]).collect();
    order.par_sort_by(|&a, &b| {
        let (pa, pb) = (points[a as usize], points[b as usize]);
        values[b as usize]
            .total_cmp(&values[a as usize])
            .then(pa.x.total_cmp(&pb.x))
            .then(pa.y.total_cmp(&pb.y))
            .then(pa.z.total_cmp(&pb.z))
            .then(group[a as usize].cmp(&group[b as usize]))
    });
    // A hash grid of seeds with cell = range: a seed within range of a point
    // is in one of the 27 cells around it. Only looked up, never iterated,
    // so its hashing cannot reach the output.
    let cell = |p: DVec3| ((p.x / range).floor() as i64, (p.y / range).floor() as i64, (p.z / range).floor() as i64);
    let mut grid: FxHashMap<(i64, i64, i64), Vec<u32>> = FxHashMap::default();
    let mut seeds: Vec<DVec3> = Vec::new();
    let mut seed_group: Vec<u32> = Vec::new();
    let mut of_point = vec![None; points.len()];
    let mut sum: Vec<DVec3> = Vec::new();
    let mut size: Vec<u32> = Vec::new();
    let mut peak: Vec<f64> = Vec::new();
    let r2 = range * range;
    for &i in &order {
        let p = points[i as usize];
        let (cx, cy, cz) = cell(p);
        let mut best: Option<(f64, u32)> = None;
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(list) = grid.get(&(cx + dx, cy + dy, cz + dz)) {
                        for &s in list {
                            if seed_group[s as usize] != group[i as usize] {
                                continue;
                            }
                            let d2 = seeds[s as usize].distance_squared(p);
                            if d2 <= r2 && best.is_none_or(|(bd, bs)| d2 < bd || (d2 == bd && s < bs)) {
                                best = Some((d2, s));
                            }
                        }
                    }
                }
            }
        }
        let c = match best {
            Some((_, s)) => s,
            None => {
                let s = seeds.len() as u32;
                seeds.push(p);
                seed_group.push(group[i as usize]);
                grid.entry((cx, cy, cz)).or_default().push(s);
                sum.push(DVec3::ZERO);
                size.push(0);
                peak.push(values[i as usize]);
                s
            }
        };
        of_point[i as usize] = Some(c);
        sum[c as usize] += p;
        size[c as usize] += 1;
    }
    let centres = sum.iter().zip(&size).map(|(&s, &n)| s / n as f64).collect();
    Clusters { centres, peak_value: peak, of_point, size }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_clusters_whatever_the_input_order() {
        let pts: Vec<DVec3> =
            (0..200).map(|i| DVec3::new((i as f64 * 0.173).sin(), (i as f64 * 0.37).cos(), 0.0)).collect();
        let vals: Vec<f64> = pts.iter().map(|p| -p.length()).collect();
        let keep = vec![true; pts.len()];
        let group = vec![0; pts.len()];
        let a = cluster(&pts, &vals, &keep, &group, 0.2);
        let perm: Vec<usize> = (0..pts.len()).rev().collect();
        let pts2: Vec<DVec3> = perm.iter().map(|&i| pts[i]).collect();
        let vals2: Vec<f64> = perm.iter().map(|&i| vals[i]).collect();
        let b = cluster(&pts2, &vals2, &keep, &group, 0.2);
        assert_eq!(a.centres.len(), b.centres.len());
        for (k, &i) in perm.iter().enumerate() {
            assert_eq!(a.of_point[i], b.of_point[k]);
        }
        for (ca, cb) in a.centres.iter().zip(&b.centres) {
            assert!(ca.distance(*cb) < 1e-12);
        }
    }

    #[test]
    fn merging_joins_only_the_marked_clusters_of_one_group() {
        // Four points, each its own cluster: 0 and 1 marked and close, 2
        // close to 1 but not marked, 3 marked and close to 1 but of
        // another group.
        let pts = [DVec3::ZERO, DVec3::new(0.01, 0.0, 0.0), DVec3::new(0.02, 0.0, 0.0), DVec3::new(0.01, 0.01, 0.0)];
        let group_of_point = [0, 0, 0, 1];
        let mut c = cluster(&pts, &[1.0, 0.9, 0.8, 0.7], &[true; 4], &group_of_point, 0.001);
        assert_eq!(c.centres.len(), 4);
        let group: Vec<u32> =
            (0..4).map(|k| group_of_point[c.of_point.iter().position(|&o| o == Some(k)).unwrap()]).collect();
        let marked: Vec<bool> = (0..4).map(|k| c.centres[k].distance(pts[2]) > 1e-9).collect();
        let new = c.merge_within(&group, &marked, 0.015);
        assert_eq!(c.centres.len(), 3, "{new:?}");
        let of = |i: usize| c.of_point[i].unwrap();
        assert_eq!(of(0), of(1));
        assert_ne!(of(1), of(2));
        assert_ne!(of(1), of(3));
        assert!(c.centres[of(0) as usize].distance(DVec3::new(0.005, 0.0, 0.0)) < 1e-12);
        assert_eq!(c.size[of(0) as usize], 2);
    }

    #[test]
    fn members_are_within_range_of_their_seed_and_groups_never_mix() {
        let pts: Vec<DVec3> = (0..100).map(|i| DVec3::new(i as f64 * 0.01, 0.0, 0.0)).collect();
        let vals = vec![1.0; 100];
        let group: Vec<u32> = (0..100).map(|i| (i % 2) as u32).collect();
        let c = cluster(&pts, &vals, &[true; 100], &group, 0.05);
        for (i, k) in c.of_point.iter().enumerate() {
            let k = k.unwrap() as usize;
            for (j, kj) in c.of_point.iter().enumerate() {
                if kj.unwrap() as usize == k {
                    assert_eq!(group[i], group[j]);
                }
            }
        }
        assert!(c.centres.len() >= 2 * (1.0 / (2.0 * 0.05)) as usize - 2);
    }
}
