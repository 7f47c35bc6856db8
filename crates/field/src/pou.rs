//! The scalable field: a partition of unity of small dense inverse
//! multiquadric fits, each with its own linear polynomial, blended with
//! normalised Wendland weights.
//!
//! Why this construction (FIELD-NOTES, and the measurements in issue 3's
//! note): a compactly supported kernel with the paper's constraints gives a
//! flat interior with maxima on the offset shell unless its support exceeds
//! the local thickness, and then the matrix is dense. A partition of unity
//! keeps the paper's kernel, whose maxima sit on the axis, and makes it local
//! by cutting the domain instead of the kernel. Two conditions from the
//! notes are built in:
//!
//! * every patch sees the whole cross-section it covers: patches are centred
//!   on *medial* points (the centre of the largest inscribed ball at a
//!   vertex, found by the shrinking-ball iteration of Ma, Bae and Choi 2012)
//!   with a radius of [`PouParams::reach`] times the ball's radius, so a patch
//!   reaches the surface on every side instead of seeing one side from deep
//!   inside;
//! * every patch has its own linear polynomial, without which the maxima
//!   slide toward the shell.
//!
//! A point that no patch covers has no value: [`Field::value_gradient`]
//! returns `−∞` and a zero gradient there, and the ascent treats it as
//! having left the shape, instead of trusting a made-up value.

use crate::dense::{DenseField, DenseParams};
use crate::{ConstraintParams, Constraints, Field, FieldError, Lambda};
use glam::DVec3;
use rayon::prelude::*;
use rbfskel_mesh::spatial::PointIndex;
use rustc_hash::FxHashMap;

/// Parameters of the partition-of-unity field, cube units.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct PouParams {
    /// RBF radius c of every local fit.
    pub rbf_radius: f64,
    /// λ on the diagonal of every local fit.
    pub lambda: Lambda,
    /// Patch radius over medial-ball radius.
    pub reach: f64,
    /// Patch centres are at least this many ball radii apart.
    pub spacing: f64,
    /// Vertices per patch fit, at most (subsampled on a grid beyond this).
    pub max_patch_vertices: usize,
    /// Smallest patch radius.
    pub min_radius: f64,
    /// Fewest sample points a patch fits (a count): a ball holding fewer
    /// grows until it holds this many, so its linear polynomial is
    /// determined.
    pub min_patch_points: usize,
    /// Largest medial-ball radius considered (a vertex whose ball does not
    /// close, on an open mesh, is capped here).
    pub max_ball: f64,
    /// RBF radius of a patch on a tube, a small blob or a sheet over its
    /// medial radius (dimensionless; 0 keeps `rbf_radius` everywhere): a
    /// patch is on a tube or blob when its sample points spread little
    /// across it in both directions, on a sheet when they lie on two
    /// facing sides closer than twice the normal offset (a sheet's patch
    /// also has its offset cut to half its medial radius).
    pub thin_share: f64,
}

impl Default for PouParams {
    fn default() -> Self {
        Self {
            rbf_radius: 0.1,
            lambda: Lambda::default(),
            reach: 1.7,
            spacing: 1.0,
            max_patch_vertices: 160,
            min_radius: 0.05,
            min_patch_points: 10,
            max_ball: 1.0,
            thin_share: 3.0,
        }
    }
}

/// Statistics of the construction.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct PouInfo {
    /// Number of patches.
    pub n_patches: usize,
    /// Mean constraints per patch.
    pub mean_patch_constraints: f64,
    /// Largest constraints in a patch.
    pub max_patch_constraints: usize,
    /// Vertices outside every patch after construction (0 unless broken).
    pub uncovered_vertices: usize,
    /// Patches on a tube, blob or sheet thinner than the RBF radius allows,
    /// fitted with a kernel that follows its thickness
    /// ([`PouParams::thin_share`]).
    pub thin_patches: usize,
}

struct Level {
    max_radius: f64,
    index: PointIndex,
    ids: Vec<usize>,
}

struct Patch {
    centre: DVec3,
    radius: f64,
    fit: DenseField,
    thin: bool,
    /// The kernel width of its fit.
    kernel: f64,
    /// On a tube thinner than the floor, fitted at its own scale.
    fine: bool,
}

/// A fitted partition-of-unity field.
pub struct PouField {
    patches: Vec<Patch>,
    /// Patches grouped by radius, each group with its own kd-tree queried
    /// with the group's largest radius: one tree queried with the largest
    /// radius overall would return hundreds of small patches that do not
    /// reach the point.
    levels: Vec<Level>,
    /// Construction statistics.
    pub info: PouInfo,
}

/// Wendland's C² function ψ(t) = (1 − t)⁴(4t + 1) on [0, 1] and its derivative.
#[inline]
fn wendland(t: f64) -> (f64, f64) {
    if t >= 1.0 {
        return (0.0, 0.0);
    }
    let u = 1.0 - t;
    let u3 = u * u * u;
    (u3 * u * (4.0 * t + 1.0), -20.0 * t * u3)
}

/// Medial-ball radius at each vertex by the shrinking-ball iteration: start
/// with a large ball tangent at the vertex, and while its interior holds
/// another vertex, shrink it to the ball through that vertex.
pub fn medial_radii(points: &[DVec3], normals: &[DVec3], index: &PointIndex, max_ball: f64) -> Vec<f64> {
    points
        .par_iter()
        .zip(normals)
        .enumerate()
        .map(|(i, (&p, &n))| {
            if n == DVec3::ZERO {
                return 0.0;
            }
            let mut r = max_ball;
            for _ in 0..40 {
                let c = p - r * n;
                let Some((q, d2)) = index.nearest(c) else { return r };
                if q == i || d2.sqrt() >= r * (1.0 - 1e-9) {
                    break;
                }
                let pq = p - points[q];
                let denom = 2.0 * n.dot(pq);
                if denom <= 0.0 {
                    break;
                }
                let r_new = pq.length_squared() / denom;
                if r_new >= r {
                    break;
                }
                r = r_new;
            }
            r
        })
        .collect()
}

impl PouField {
    /// Fits the field to surface points with outward normals (cube units).
    pub fn fit(
        points: &[DVec3],
        normals: &[DVec3],
        constraint_params: &ConstraintParams,
        params: &PouParams,
    ) -> Result<Self, FieldError> {
        let vindex = PointIndex::new(points);
        let floor = constraint_params.offset * 2.0;
        let medial = medial_radii(points, normals, &vindex, params.max_ball);
        let radii = floor_radii(points, normals, &vindex, &medial, constraint_params, params);
        // The radius of a tube between the offset and the floor, whose
        // radius the floor hides (infinite elsewhere): its patches keep the
        // floor's size and kernel, but their inner constraints go to half
        // its radius, short of its axis, so the field rises there.
        let ring_radius: Vec<f64> = medial
            .into_par_iter()
            .enumerate()
            .map(|(i, r)| {
                // Only balls of that size are looked round: a thick part's
                // would hold thousands of points.
                let ring = (0.5 * floor..floor).contains(&r) && {
                    let near = vindex.within(points[i] - r * normals[i], TUBE_BALL * r);
                    near.len() >= 4 && surrounded(normals, &near) && spread_like_a_tube(points, &near, r)
                };
                if ring {
                    r
                } else {
                    f64::INFINITY
                }
            })
            .collect();
        // A tube thinner than the offset (half the floor; its inner
        // constraints would reach its axis) is fitted at its own scale: its
        // patches are as small as its thickness, and as close, so none
        // holds the empty space beside the tube, where a local fit's linear
        // part rises past the inner value and the ascents leave the tube.
        let fine: Vec<bool> = (0..points.len())
            .into_par_iter()
            .map(|i| radii[i] < 0.5 * floor && is_tube(points, &vindex, points[i] - radii[i] * normals[i], radii[i]))
            .collect();
        // Patch centres: medial points from the largest ball down (ties by
        // index), each kept unless an existing centre is within `spacing`
        // of its radius. Sorted order makes the choice deterministic.
        let mut order: Vec<usize> = (0..points.len()).filter(|&i| normals[i] != DVec3::ZERO).collect();
        order.sort_by(|&a, &b| radii[b].total_cmp(&radii[a]).then(a.cmp(&b)));
        let mut centres: Vec<(DVec3, f64, bool, f64)> = Vec::new();
        let cell = params.min_radius.max(1e-3);
        let key = |p: DVec3| ((p.x / cell).floor() as i64, (p.y / cell).floor() as i64, (p.z / cell).floor() as i64);
        let mut grid: FxHashMap<(i64, i64, i64), Vec<u32>> = FxHashMap::default();
        for &i in &order {
            let m = points[i] - radii[i] * normals[i];
            let r = radii[i];
            // A sheet's patches are as wide as the floor's (`radius_of`),
            // so they are spaced like them, not by its thinner radius.
            let sep = params.spacing * if fine[i] { r } else { r.max(floor) };
            let reach = (sep / cell).ceil() as i64;
            let (kx, ky, kz) = key(m);
            let mut near = false;
            'scan: for dx in -reach..=reach {
                for dy in -reach..=reach {
                    for dz in -reach..=reach {
                        if let Some(list) = grid.get(&(kx + dx, ky + dy, kz + dz)) {
                            for &j in list {
                                let (cj, rj, fj, _) = centres[j as usize];
                                // Close to a centre of similar or larger size.
                                let floor_j = if fj || fine[i] { 0.0 } else { floor };
                                if cj.distance(m) < sep.max(params.spacing * rj.min(r).max(floor_j)) && rj >= r * 0.999
                                {
                                    near = true;
                                    break 'scan;
                                }
                            }
                        }
                    }
                }
            }
            if !near {
                grid.entry((kx, ky, kz)).or_default().push(centres.len() as u32);
                centres.push((m, r, fine[i], ring_radius[i]));
            }
        }
        let radius_of =
            |r: f64, fine: bool| if fine { params.reach * r } else { (params.reach * r).max(params.min_radius) };
        // Drop a patch whose domain lies well inside a larger patch: noise on
        // a scan makes many small medial balls near the surface of a thick
        // part, whose patches would multiply the evaluation cost without
        // adding anything the larger fit does not already see.
        {
            let cidx = PointIndex::new(&centres.iter().map(|c| c.0).collect::<Vec<_>>());
            let rmax = centres.iter().map(|c| radius_of(c.1, c.2)).fold(0.0, f64::max);
            let mut keep = vec![true; centres.len()];
            // From the largest down, so a kept large patch can absorb smaller ones.
            for (i, &(ci, ri, fi, _)) in centres.iter().enumerate() {
                if !keep[i] {
                    continue;
                }
                let big = radius_of(ri, fi);
                for (j, d2) in cidx.within(ci, rmax.min(big)) {
                    let (_, rj, fj, _) = centres[j];
                    if j != i && keep[j] && rj < ri && d2.sqrt() + radius_of(rj, fj) < 0.9 * big {
                        keep[j] = false;
                    }
                }
            }
            let mut k = 0;
            centres.retain(|_| {
                k += 1;
                keep[k - 1]
            });
        }
        // Make sure every vertex is covered well inside some patch; a vertex
        // that is not gets a patch of its own.
        let mut cindex = PointIndex::new(&centres.iter().map(|c| c.0).collect::<Vec<_>>());
        let mut max_r = centres.iter().map(|c| radius_of(c.1, c.2)).fold(0.0, f64::max);
        let covered = |p: DVec3, cs: &[(DVec3, f64, bool, f64)], ix: &PointIndex, max_r: f64| {
            ix.within(p, max_r).iter().any(|&(j, d2)| d2.sqrt() < 0.8 * radius_of(cs[j].1, cs[j].2))
        };
        let missing: Vec<usize> =
            order.iter().copied().filter(|&i| !covered(points[i], &centres, &cindex, max_r)).collect();
        if !missing.is_empty() {
            let mut added = 0;
            for &i in &missing {
                if added > 0 && covered(points[i], &centres, &cindex, max_r) {
                    continue;
                }
                centres.push((points[i] - radii[i] * normals[i], radii[i], fine[i], ring_radius[i]));
                max_r = max_r.max(radius_of(radii[i], fine[i]));
                cindex = PointIndex::new(&centres.iter().map(|c| c.0).collect::<Vec<_>>());
                added += 1;
            }
        }
        let uncovered = order.iter().filter(|&&i| !covered(points[i], &centres, &cindex, max_r)).count();

        let dense = DenseParams { rbf_radius: params.rbf_radius, lambda: params.lambda, max_matrix_bytes: u64::MAX };
        let fits: Vec<Result<(Patch, usize), FieldError>> = centres
            .par_iter()
            .map(|&(c, r, fine, ring)| {
                let mut radius = radius_of(r, fine);
                let within = |radius: f64| -> Vec<usize> {
                    vindex.within(c, radius).into_iter().map(|e| e.0).filter(|&i| normals[i] != DVec3::ZERO).collect()
                };
                let mut inside = within(radius);
                // A patch's linear polynomial needs points spread in every
                // direction: on a coarse sample a small ball can hold two
                // points, and the fit is singular. It grows until it holds
                // enough (at most to the cube's size).
                while inside.len() < params.min_patch_points && radius < 4.0 {
                    radius *= 1.5;
                    inside = within(radius);
                }
                let (chosen, cell) = thin(points, &inside, radius, params.max_patch_vertices);
                let pts: Vec<DVec3> = chosen.iter().map(|&i| points[i]).collect();
                let ns: Vec<DVec3> = chosen.iter().map(|&i| normals[i]).collect();
                // A part thinner than the kernel in both directions across it
                // (a tail, a finger), or a sheet thinner than it (a wing, a
                // fin), gets a kernel that follows its thickness: with the
                // global one its cross-section has no maximum of its own
                // and its points climb to the body or out of the sheet.
                let narrow = params.thin_share > 0.0 && params.thin_share * r < dense.rbf_radius;
                // A sheet only below the floor, where the shared field's
                // inner constraints cross it: a thicker one (an ear) keeps
                // the shared kernel, since a finer one splits it into forks
                // that differ from one resolution to the next (docs/TUNING.md).
                let below = narrow && r < floor;
                let tube = narrow && is_tube(points, &vindex, c, r);
                let sheet = below && !tube;
                let thin = narrow && (sheet || tube);
                // The inner constraints stay on their own side of a sheet,
                // and short of a thin tube's axis.
                let own =
                    ConstraintParams { offset: constraint_params.offset.min(0.5 * r.min(ring)), ..*constraint_params };
                let cons = Constraints::from_vertices(
                    &pts,
                    &ns,
                    if below || tube && ring.is_finite() { &own } else { constraint_params },
                );
                let c_thin = if thin { params.thin_share * r } else { dense.rbf_radius };
                // The kernel must span the thinned sample, not the input's spacing:
                // a narrow kernel over sparse samples makes a bumpy field.
                let local = DenseParams { rbf_radius: c_thin.max(1.5 * cell), ..dense };
                let fit = DenseField::fit(&cons, &local)?;
                Ok((Patch { centre: c, radius, fit, thin, kernel: local.rbf_radius, fine }, cons.len()))
            })
            .collect();
        let mut patches = Vec::with_capacity(fits.len());
        let mut total = 0usize;
        let mut largest = 0usize;
        for f in fits {
            let (p, n) = f?;
            total += n;
            largest = largest.max(n);
            patches.push(p);
        }
        let mut groups: std::collections::BTreeMap<i32, Vec<usize>> = std::collections::BTreeMap::new();
        for (i, p) in patches.iter().enumerate() {
            groups.entry((p.radius / params.min_radius).log2().floor() as i32).or_default().push(i);
        }
        let levels: Vec<Level> = groups
            .into_values()
            .map(|ids| Level {
                max_radius: ids.iter().map(|&i| patches[i].radius).fold(0.0, f64::max),
                index: PointIndex::new(&ids.iter().map(|&i| patches[i].centre).collect::<Vec<_>>()),
                ids,
            })
            .collect();
        let info = PouInfo {
            n_patches: patches.len(),
            mean_patch_constraints: total as f64 / patches.len().max(1) as f64,
            max_patch_constraints: largest,
            uncovered_vertices: uncovered,
            thin_patches: patches.iter().filter(|p| p.thin).count(),
        };
        Ok(Self { patches, levels, info })
    }
}

/// Radius of the ball, in medial radii, whose sample points tell a tube
/// from a sheet (dimensionless): wide enough that a sheet's points spread
/// well beyond its thickness in two directions.
const TUBE_BALL: f64 = 4.0;

/// How many sample points have their medial ball in a tube, blob or sheet
/// too thin for the kernel `params.rbf_radius` (under
/// 1/[`PouParams::thin_share`] of it) that the surface surrounds: the parts
/// a single global kernel cannot resolve. Stricter than the patches' own
/// test, which also takes sharp edges and corners (harmless there: they get
/// a finer kernel).
pub fn count_thin_points(
    points: &[DVec3],
    normals: &[DVec3],
    constraint_params: &ConstraintParams,
    params: &PouParams,
) -> usize {
    if params.thin_share <= 0.0 {
        return 0;
    }
    let index = PointIndex::new(points);
    let radii = floored_radii(points, normals, &index, constraint_params, params);
    (0..points.len())
        .into_par_iter()
        .filter(|&i| {
            let r = radii[i];
            if normals[i] == DVec3::ZERO || params.thin_share * r >= params.rbf_radius {
                return false;
            }
            // A tube or blob, or a sheet thinner than the floor on radii,
            // which the global field's inner constraints would cross.
            let near = index.within(points[i] - r * normals[i], TUBE_BALL * r);
            let sheet = r < 2.0 * constraint_params.offset;
            (sheet || spread_like_a_tube(points, &near, r)) && surrounded(normals, &near)
        })
        .count()
}

/// Whether the sample points `near` a medial ball (those within
/// [`TUBE_BALL`] radii of its centre) surround it: their normals cancel (a
/// ring round a tube, a ball's sphere) rather than share a side (a sharp
/// edge's two faces, the bumps of a noisy scan seen from a tiny ball under
/// them).
pub(crate) fn surrounded(normals: &[DVec3], near: &[(usize, f64)]) -> bool {
    let sum: DVec3 = near.iter().map(|&(i, _)| normals[i]).sum();
    let v = sum.length() / near.len().max(1) as f64;
    v < SURROUND_MAX
}

/// Largest mean normal (length of the mean unit normal) of a surface that
/// surrounds a ball: 0 for a ring or a sphere sampled evenly, 0.33 at a
/// regular tetrahedron's corner and 0.58 at a cube's, so corners and edges
/// do not count; a tube's points near its tip read up to about 0.45.
const SURROUND_MAX: f64 = 0.25;

/// Largest middle spread (square root of the middle eigenvalue of the
/// points' covariance), in medial radii, of a tube or blob. A cylinder's
/// surface points spread 0.71 r across it and a ball's 0.58 r; a sheet's
/// within [`TUBE_BALL`] radii spread about 1.9 r in its plane.
const TUBE_SPREAD: f64 = 1.2;

/// Whether the medial ball at `centre` of radius `r` sits in a part thin
/// in both directions across it (a tube or a small blob), and not in a
/// sheet: from the covariance of the sample points within
/// [`TUBE_BALL`] radii.
fn is_tube(points: &[DVec3], index: &PointIndex, centre: DVec3, r: f64) -> bool {
    spread_like_a_tube(points, &index.within(centre, TUBE_BALL * r), r)
}

/// Each point's medial radius ([`medial_radii`]) as the patches use it:
/// at least twice the normal offset, since noise below that scale would
/// otherwise make pin-prick patches, except in a sheet or tube thinner
/// than that, whose faces or ring, not noise, closed the ball, and whose
/// patches need the kernel and offset of its real thickness.
fn floored_radii(
    points: &[DVec3],
    normals: &[DVec3],
    index: &PointIndex,
    constraint_params: &ConstraintParams,
    params: &PouParams,
) -> Vec<f64> {
    let medial = medial_radii(points, normals, index, params.max_ball);
    floor_radii(points, normals, index, &medial, constraint_params, params)
}

/// [`floored_radii`] from the points' medial radii, already measured.
fn floor_radii(
    points: &[DVec3],
    normals: &[DVec3],
    index: &PointIndex,
    medial: &[f64],
    constraint_params: &ConstraintParams,
    params: &PouParams,
) -> Vec<f64> {
    let floor = constraint_params.offset * 2.0;
    medial
        .par_iter()
        .copied()
        .enumerate()
        .map(|(i, r)| {
            if r < floor
                && params.thin_share > 0.0
                && is_thin_below_floor(points, normals, index, points[i] - r * normals[i], r, floor)
            {
                r.max(MIN_SHEET_RADIUS)
            } else {
                r.max(floor)
            }
        })
        .collect()
}

/// Whether the medial ball at `centre` of radius `r`, under the floor, is
/// closed by the part round it rather than by noise: the surface round it
/// surrounds it (its normals cancel, unlike a sharp edge's two faces or a
/// noisy scan's bumps over a tiny ball), as a sheet's two faces do
/// ([`two_faced`]) or, under half the floor (the normal offset, where a
/// tube's inner constraints reach its axis), a tube's ring
/// ([`spread_like_a_tube`]).
fn is_thin_below_floor(
    points: &[DVec3],
    normals: &[DVec3],
    index: &PointIndex,
    centre: DVec3,
    r: f64,
    floor: f64,
) -> bool {
    let near = index.within(centre, TUBE_BALL * r);
    near.len() >= 4
        && surrounded(normals, &near)
        && (two_faced(normals, &near) || (r < 0.5 * floor && spread_like_a_tube(points, &near, r)))
}

/// Whether the normals of the points `near` a ball lie along one axis,
/// either way (the largest eigenvalue of their mean outer product over
/// [`SHEET_ALIGNMENT`]): a sheet's two faces. A tube's ring of normals
/// reads 0.5, a noisy scan's scattered ones about a third.
pub(crate) fn two_faced(normals: &[DVec3], near: &[(usize, f64)]) -> bool {
    let mut m = [[0.0f64; 3]; 3];
    for &(i, _) in near {
        let n = normals[i].to_array();
        for a in 0..3 {
            for b in 0..3 {
                m[a][b] += n[a] * n[b] / near.len() as f64;
            }
        }
    }
    symmetric_eigenvalues(m)[2] > SHEET_ALIGNMENT
}

/// Least largest eigenvalue of the mean outer product of the normals round
/// a sheet's medial ball ([`two_faced`]): 1 for two flat faces, 0.5 for a
/// tube, about 1/3 for normals scattered by noise; a sheet curved by 30°
/// across the ball still reads about 0.93.
const SHEET_ALIGNMENT: f64 = 0.8;

/// Smallest medial radius of a sheet, cube units: below it the kernel
/// would need a sample finer than any the fit makes.
pub(crate) const MIN_SHEET_RADIUS: f64 = 0.002;

/// [`is_tube`] for the sample points `near` the ball, already found.
pub(crate) fn spread_like_a_tube(points: &[DVec3], near: &[(usize, f64)], r: f64) -> bool {
    if near.len() < 4 {
        return false;
    }
    let mean = near.iter().map(|&(i, _)| points[i]).sum::<DVec3>() / near.len() as f64;
    let mut m = [[0.0f64; 3]; 3];
    for &(i, _) in near {
        let d = (points[i] - mean).to_array();
        for a in 0..3 {
            for b in 0..3 {
                m[a][b] += d[a] * d[b];
            }
        }
    }
    let k = 1.0 / near.len() as f64;
    let e = symmetric_eigenvalues(m.map(|row| row.map(|x| x * k)));
    e[1].max(0.0).sqrt() < TUBE_SPREAD * r
}

/// Eigenvalues of a symmetric 3×3 matrix, ascending, by the trigonometric
/// solution of its characteristic cubic (Smith 1961): three values are all
/// that is needed here, not a linear-algebra crate's decomposition.
pub(crate) fn symmetric_eigenvalues(a: [[f64; 3]; 3]) -> [f64; 3] {
    let p1 = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
    let q = (a[0][0] + a[1][1] + a[2][2]) / 3.0;
    if p1 <= 1e-300 {
        let mut d = [a[0][0], a[1][1], a[2][2]];
        d.sort_by(f64::total_cmp);
        return d;
    }
    let p2 = (a[0][0] - q).powi(2) + (a[1][1] - q).powi(2) + (a[2][2] - q).powi(2) + 2.0 * p1;
    let p = (p2 / 6.0).sqrt();
    let b = |i: usize, j: usize| (a[i][j] - if i == j { q } else { 0.0 }) / p;
    let det = b(0, 0) * (b(1, 1) * b(2, 2) - b(1, 2) * b(2, 1)) - b(0, 1) * (b(1, 0) * b(2, 2) - b(1, 2) * b(2, 0))
        + b(0, 2) * (b(1, 0) * b(2, 1) - b(1, 1) * b(2, 0));
    let phi = (det / 2.0).clamp(-1.0, 1.0).acos() / 3.0;
    let hi = q + 2.0 * p * phi.cos();
    let lo = q + 2.0 * p * (phi + 2.0 * std::f64::consts::FRAC_PI_3).cos();
    [lo, 3.0 * q - hi - lo, hi]
}

/// At most `max` of the given vertices, spread evenly: one per cell of a
/// grid whose cell shrinks until the count fits. Cells are visited in sorted
/// key order and each keeps its lowest index, so the choice is deterministic.
/// Also returns the grid cell used (0 when nothing was thinned).
fn thin(points: &[DVec3], idx: &[usize], radius: f64, max: usize) -> (Vec<usize>, f64) {
    if idx.len() <= max {
        return (idx.to_vec(), 0.0);
    }
    let mut cell = radius / 8.0;
    loop {
        // Per cell, the vertex nearest the cell's centre: picking by index
        // instead biases the sample toward one side and shifts the ridge.
        let mut best: FxHashMap<(i64, i64, i64), (f64, usize)> = FxHashMap::default();
        for &i in idx {
            let p = points[i] / cell;
            let k = (p.x.floor() as i64, p.y.floor() as i64, p.z.floor() as i64);
            let centre = DVec3::new(k.0 as f64 + 0.5, k.1 as f64 + 0.5, k.2 as f64 + 0.5);
            let d = p.distance_squared(centre);
            best.entry(k)
                .and_modify(|b| {
                    if d < b.0 || (d == b.0 && i < b.1) {
                        *b = (d, i)
                    }
                })
                .or_insert((d, i));
        }
        if best.len() <= max {
            let mut v: Vec<usize> = best.into_values().map(|b| b.1).collect();
            v.sort_unstable();
            return (v, cell);
        }
        cell *= 1.25;
    }
}

impl Field for PouField {
    fn value(&self, p: DVec3) -> f64 {
        self.value_gradient(p).0
    }

    fn value_gradient(&self, p: DVec3) -> (f64, DVec3) {
        // f = Σ ψⱼ fⱼ / Σ ψⱼ, so ∇f = (Σ ψⱼ∇fⱼ + Σ fⱼ∇ψⱼ − f Σ∇ψⱼ) / Σψⱼ.
        let (mut sw, mut swf) = (0.0, 0.0);
        let (mut sgw, mut sgwf, mut swgf) = (DVec3::ZERO, DVec3::ZERO, DVec3::ZERO);
        for level in &self.levels {
            for (k, d2) in level.index.within(p, level.max_radius) {
                let patch = &self.patches[level.ids[k]];
                let d = d2.sqrt();
                if d >= patch.radius {
                    continue;
                }
                let (w, dw) = wendland(d / patch.radius);
                let gw = if d > 0.0 { (p - patch.centre) * (dw / (d * patch.radius)) } else { DVec3::ZERO };
                let (fj, gj) = patch.fit.value_gradient(p);
                sw += w;
                swf += w * fj;
                sgw += gw;
                sgwf += gw * fj;
                swgf += gj * w;
            }
        }
        if sw <= 0.0 {
            return (f64::NEG_INFINITY, DVec3::ZERO);
        }
        let f = swf / sw;
        (f, (swgf + sgwf - sgw * f) / sw)
    }

    fn resolution(&self, p: DVec3) -> f64 {
        let mut finest = f64::INFINITY;
        for level in &self.levels {
            for (k, d2) in level.index.within(p, level.max_radius) {
                let patch = &self.patches[level.ids[k]];
                if patch.fine && d2 < patch.radius * patch.radius {
                    finest = finest.min(patch.kernel);
                }
            }
        }
        finest
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A capped cylinder's surface points along x, radius 0.25, length 1.5.
    fn cylinder(n_ring: usize, n_len: usize) -> (Vec<DVec3>, Vec<DVec3>) {
        let (mut p, mut n) = (Vec::new(), Vec::new());
        for i in 0..n_len {
            let x = -0.75 + 1.5 * i as f64 / (n_len - 1) as f64;
            for k in 0..n_ring {
                let t = k as f64 / n_ring as f64 * std::f64::consts::TAU;
                p.push(DVec3::new(x, 0.25 * t.cos(), 0.25 * t.sin()));
                n.push(DVec3::new(0.0, t.cos(), t.sin()));
            }
        }
        // Caps as hemispheres.
        for s in [-1.0, 1.0] {
            for a in 1..6 {
                let phi = a as f64 / 6.0 * std::f64::consts::FRAC_PI_2;
                for k in 0..n_ring {
                    let t = k as f64 / n_ring as f64 * std::f64::consts::TAU;
                    let d = DVec3::new(s * phi.sin(), phi.cos() * t.cos(), phi.cos() * t.sin());
                    p.push(DVec3::new(s * 0.75, 0.0, 0.0) + 0.25 * d);
                    n.push(d);
                }
            }
            p.push(DVec3::new(s, 0.0, 0.0));
            n.push(DVec3::new(s, 0.0, 0.0));
        }
        (p, n)
    }

    #[test]
    fn medial_radius_of_a_cylinder_is_its_radius() {
        let (p, n) = cylinder(40, 60);
        let ix = PointIndex::new(&p);
        let r = medial_radii(&p, &n, &ix, 1.0);
        for i in (0..40 * 60).step_by(97) {
            if p[i].x.abs() < 0.4 {
                assert!((r[i] - 0.25).abs() < 0.02, "r = {} at {}", r[i], p[i]);
            }
        }
    }

    #[test]
    fn cross_sections_of_a_cylinder_peak_on_its_axis() {
        let (p, n) = cylinder(40, 60);
        let f =
            PouField::fit(&p, &n, &Default::default(), &PouParams { max_patch_vertices: 200, ..Default::default() })
                .unwrap();
        assert_eq!(f.info.uncovered_vertices, 0);
        for x in [-0.3, 0.0, 0.25] {
            let axis = f.value(DVec3::new(x, 0.0, 0.0));
            for (y, z) in [(0.12, 0.0), (0.0, -0.15), (0.1, 0.1)] {
                let off = f.value(DVec3::new(x, y, z));
                assert!(off < axis, "f = {off} at ({x},{y},{z}) ≥ axis {axis}");
            }
            // Radial gradient points back to the axis.
            let (_, g) = f.value_gradient(DVec3::new(x, 0.1, 0.0));
            assert!(g.y < 0.0, "gradient {g} does not point to the axis");
        }
        assert_eq!(f.value(DVec3::new(0.0, 3.0, 0.0)), f64::NEG_INFINITY);
    }

    /// Surface points of a cylinder along x of radius `r` and length
    /// `len`, about `spacing` apart, with outward normals.
    fn thin_cylinder(r: f64, len: f64, spacing: f64) -> (Vec<DVec3>, Vec<DVec3>) {
        let ring = ((std::f64::consts::TAU * r / spacing).ceil() as usize).max(8);
        let rows = (len / spacing).ceil() as usize + 1;
        let (mut p, mut n) = (Vec::new(), Vec::new());
        for i in 0..rows {
            let x = -0.5 * len + len * i as f64 / (rows - 1) as f64;
            for k in 0..ring {
                let t = (k as f64 + 0.5 * (i % 2) as f64) / ring as f64 * std::f64::consts::TAU;
                p.push(DVec3::new(x, r * t.cos(), r * t.sin()));
                n.push(DVec3::new(0.0, t.cos(), t.sin()));
            }
        }
        (p, n)
    }

    /// A ball of radius 0.3 at the origin (`n_ball` points) with a tail
    /// of (radius, spacing) along x, 0.6 long, centred at `shift`: the
    /// points of each inside the other left out.
    fn ball_with_tail(n_ball: usize, (r, spacing): (f64, f64), shift: DVec3) -> (Vec<DVec3>, Vec<DVec3>) {
        let (tail, tail_n) = thin_cylinder(r, 0.6, spacing);
        let (ball, ball_n) = crate::fibonacci_sphere(n_ball, 0.3);
        let off_tail = |q: DVec3| q.x < 0.2 || (q.y - shift.y).hypot(q.z - shift.z) > 1.5 * r;
        let (mut p, mut n): (Vec<DVec3>, Vec<DVec3>) =
            ball.into_iter().zip(ball_n).filter(|&(q, _)| off_tail(q)).unzip();
        for (q, m) in tail.into_iter().zip(tail_n) {
            if (q + shift).length() > 0.3 {
                p.push(q + shift);
                n.push(m);
            }
        }
        (p, n)
    }

    #[test]
    fn eigenvalues_of_a_rotated_diagonal_matrix() {
        // R diag(1, 4, 9) Rᵀ for a rotation about (1, 2, 2)/3.
        let q = glam::DQuat::from_axis_angle(DVec3::new(1.0, 2.0, 2.0) / 3.0, 0.7);
        let m = glam::DMat3::from_quat(q);
        let a = m * glam::DMat3::from_diagonal(DVec3::new(4.0, 1.0, 9.0)) * m.transpose();
        let rows = [a.row(0).to_array(), a.row(1).to_array(), a.row(2).to_array()];
        let e = symmetric_eigenvalues(rows);
        for (got, want) in e.iter().zip([1.0, 4.0, 9.0]) {
            assert!((got - want).abs() < 1e-9, "{e:?}");
        }
        assert_eq!(symmetric_eigenvalues([[2.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 3.0]]), [-1.0, 2.0, 3.0]);
    }

    #[test]
    fn tubes_and_blobs_are_told_from_sheets() {
        let r = 0.02;
        let (tube, _) = thin_cylinder(r, 0.6, 0.005);
        let ix = PointIndex::new(&tube);
        assert!(is_tube(&tube, &ix, DVec3::ZERO, r), "a cylinder's middle");
        // A plate of half-thickness r: both faces, 0.6 wide.
        let mut plate = Vec::new();
        for i in 0..120 {
            for j in 0..120 {
                for z in [-r, r] {
                    plate.push(DVec3::new(-0.3 + i as f64 * 0.005, -0.3 + j as f64 * 0.005, z));
                }
            }
        }
        let ix = PointIndex::new(&plate);
        assert!(!is_tube(&plate, &ix, DVec3::ZERO, r), "a plate's middle");
        let (ball, _) = crate::fibonacci_sphere(400, r);
        let ix = PointIndex::new(&ball);
        assert!(is_tube(&ball, &ix, DVec3::ZERO, r), "a small ball");
    }

    #[test]
    fn only_a_surrounding_surface_counts_as_a_thin_part() {
        let r = 0.02;
        let (tube, tube_n) = thin_cylinder(r, 0.6, 0.005);
        let ix = PointIndex::new(&tube);
        assert!(surrounded(&tube_n, &ix.within(DVec3::ZERO, TUBE_BALL * r)), "a cylinder's middle");
        // A right-angled edge: two faces meeting along z, normals +x and +y.
        let (mut edge, mut edge_n) = (Vec::new(), Vec::new());
        for i in 0..40 {
            for k in 0..40 {
                let (a, z) = (i as f64 * 0.005, -0.1 + k as f64 * 0.005);
                edge.extend([DVec3::new(0.0, -a, z), DVec3::new(-a, 0.0, z)]);
                edge_n.extend([DVec3::X, DVec3::Y]);
            }
        }
        let ix = PointIndex::new(&edge);
        assert!(!surrounded(&edge_n, &ix.within(DVec3::new(-r, -r, 0.0), TUBE_BALL * r)), "a sharp edge");
        let n = count_thin_points(&tube, &tube_n, &Default::default(), &Default::default());
        assert!(n > tube.len() / 2, "{n} of {} points of a thin tube", tube.len());
        let n = count_thin_points(&edge, &edge_n, &Default::default(), &Default::default());
        assert_eq!(n, 0, "points of a sharp edge");
    }

    #[test]
    fn a_tail_far_thinner_than_the_kernel_peaks_on_its_own_axis() {
        // A ball of radius 0.3 with a tail of radius 0.02 (a fifth of the
        // default RBF radius) along x, sampled as coarsely as a 4k-vertex
        // mesh samples it: a handful of points around.
        let (p, n) = ball_with_tail(2800, (0.02, 0.02), DVec3::new(0.58, 0.0, 0.0));
        let f = PouField::fit(&p, &n, &Default::default(), &Default::default()).unwrap();
        for k in 0..=6 {
            let x = 0.45 + 0.05 * k as f64;
            let axis = f.value(DVec3::new(x, 0.0, 0.0));
            // Above the inward constraints' value, where an ascent counts
            // as converged inside.
            assert!(axis > 1.0, "f = {axis} on the tail's axis at x = {x}");
            for (y, z) in [(0.012, 0.0), (0.0, -0.012), (0.008, 0.008)] {
                let off = f.value(DVec3::new(x, y, z));
                assert!(off < axis, "f = {off} at ({x}, {y}, {z}) ≥ the axis's {axis}");
            }
        }
    }

    #[test]
    fn a_tail_between_the_offset_and_the_floor_rises_on_its_axis() {
        // A ball of radius 0.3 with a tail of radius 0.014 (between the
        // offset and twice it), its axis 0.15 off the ball's centre,
        // sampled as finely as a mesh split to 0.01.
        let (p, n) = ball_with_tail(6000, (0.014, 0.006), DVec3::new(0.55, 0.15, 0.0));
        let f = PouField::fit(&p, &n, &Default::default(), &Default::default()).unwrap();
        let mut lowest = f64::INFINITY;
        for k in 0..=8 {
            let x = 0.45 + 0.04 * k as f64;
            lowest = lowest.min(f.value(DVec3::new(x, 0.15, 0.0)));
        }
        // Clear of the inward constraints' value, below which an ascent
        // counts as escaped: with them at the offset, 0.01 in a tube of
        // 0.014, the axis read 1.08 here and 0.96-1.02 on a meshed tail.
        assert!(lowest > 1.2, "f = {lowest} on the tail's axis");
    }

    #[test]
    fn a_fin_thinner_than_the_normal_offset_peaks_in_its_own_midplane() {
        // A ball of radius 0.3 with a fin along x: a sheet 0.016 thick (its
        // faces at z = ±0.008, under the inward offset of 0.01, so the
        // global field's inner constraints would cross it) and 0.4 wide,
        // reaching 0.5 beyond the ball, sampled 0.01 apart.
        let (ball, ball_n) = crate::fibonacci_sphere(2800, 0.3);
        let h = 0.008;
        let off_fin = |q: DVec3| q.x < 0.2 || q.z.abs() > 0.02 || q.y.abs() > 0.21;
        let (mut p, mut n): (Vec<DVec3>, Vec<DVec3>) =
            ball.into_iter().zip(ball_n).filter(|&(q, _)| off_fin(q)).unzip();
        for i in 0..=60 {
            for j in 0..=40 {
                let (x, y) = (0.2 + 0.01 * i as f64, -0.2 + 0.01 * j as f64);
                if x.hypot(y) > 0.3 {
                    for side in [-1.0, 1.0] {
                        p.push(DVec3::new(x, y, side * h));
                        n.push(DVec3::new(0.0, 0.0, side));
                    }
                }
            }
        }
        let f = PouField::fit(&p, &n, &Default::default(), &Default::default()).unwrap();
        assert!(f.info.thin_patches > 0);
        // The fin's own fit: zero on its faces (the global kernel's reads
        // 0.37 there, its zero set outside the fin) and, in its midplane,
        // above the inward constraints' value, where an ascent counts as
        // converged inside (the global kernel's reads 0.65).
        for x in [0.4, 0.5, 0.6, 0.7] {
            for y in [-0.1, 0.0, 0.1] {
                let mid = f.value(DVec3::new(x, y, 0.0));
                assert!(mid > 1.0, "f = {mid} in the fin's midplane at ({x}, {y})");
                for z in [-h, h] {
                    let face = f.value(DVec3::new(x, y, z));
                    assert!(face.abs() < 0.1, "f = {face} on the fin's face at ({x}, {y}, {z})");
                }
            }
        }
    }

    #[test]
    fn gradient_matches_finite_differences() {
        let (p, n) = cylinder(30, 40);
        let f = PouField::fit(&p, &n, &Default::default(), &Default::default()).unwrap();
        for q in [DVec3::new(0.1, 0.05, -0.02), DVec3::new(-0.5, 0.1, 0.1)] {
            let (_, g) = f.value_gradient(q);
            let fd = crate::central_difference_gradient(&f, q);
            assert!((g - fd).length() < 1e-4 * (1.0 + g.length()), "{g} vs {fd}");
        }
    }
}
