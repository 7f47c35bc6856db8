//! The binary tree over triangles that the winding number
//! ([`crate::inside::InsideTest`]) and the exact distance to the surface
//! ([`crate::spatial::SurfaceDistance`]) both walk: median splits of the
//! triangles' centroids, made in parallel, in a layout that depends only on
//! the triangle count, so every query's answer is the same on any number of
//! threads.
//!
//! Why not a crate: kiddo indexes points only, and the triangle trees that
//! crates offer either pull in nalgebra (parry) or build on one thread
//! (rstar's bulk load), where this tree's splits run in parallel.

use glam::DVec3;

/// Below this many triangles a subtree is split on one thread: spawning
/// costs more than the split.
const PARALLEL_SPLIT: usize = 1 << 14;

/// Orders `ids` for a tree with leaves of at most `leaf` triangles: split
/// at the median centroid along the longest side of their centroids' box,
/// recursively, the halves in parallel. Ties are broken by triangle index,
/// so the order depends only on the mesh. The split is always at the
/// middle, so the tree's shape depends only on the count ([`layout`]).
pub(crate) fn partition(ids: &mut [u32], centroid: &[DVec3], leaf: usize) {
    if ids.len() <= leaf {
        return;
    }
    let (lo, hi) = ids.iter().fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), &t| {
        let c = centroid[t as usize];
        (lo.min(c), hi.max(c))
    });
    let ext = hi - lo;
    let axis = if ext.x >= ext.y && ext.x >= ext.z {
        0
    } else if ext.y >= ext.z {
        1
    } else {
        2
    };
    let mid = ids.len() / 2;
    ids.select_nth_unstable_by(mid, |&a, &b| {
        centroid[a as usize][axis].total_cmp(&centroid[b as usize][axis]).then(a.cmp(&b))
    });
    let (l, r) = ids.split_at_mut(mid);
    if l.len() >= PARALLEL_SPLIT {
        rayon::join(|| partition(l, centroid, leaf), || partition(r, centroid, leaf));
    } else {
        partition(l, centroid, leaf);
        partition(r, centroid, leaf);
    }
}

/// The shape of the tree over `count` triangles in [`partition`]'s order,
/// as `(first, count)` per node, the root first: a leaf holds
/// `first..first + count` (count ≤ `leaf`); an inner node has `count == 0`
/// and its two children at `first` and `first + 1`, the left one's subtree
/// laid out before the right one's, so children always come after their
/// parent.
pub(crate) fn layout(count: usize, leaf: usize) -> Vec<(u32, u32)> {
    fn go(nodes: &mut Vec<(u32, u32)>, i: usize, count: usize, offset: usize, leaf: usize) {
        if count <= leaf {
            nodes[i] = (offset as u32, count as u32);
            return;
        }
        let mid = count / 2;
        let left = nodes.len();
        nodes.push((0, 0));
        nodes.push((0, 0));
        nodes[i] = (left as u32, 0);
        go(nodes, left, mid, offset, leaf);
        go(nodes, left + 1, count - mid, offset + mid, leaf);
    }
    let mut nodes = Vec::with_capacity(2 * count / leaf.max(1) + 2);
    if count > 0 {
        nodes.push((0, 0));
        go(&mut nodes, 0, count, 0, leaf);
    }
    nodes
}
