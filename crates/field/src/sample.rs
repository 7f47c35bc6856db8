//! The oriented surface sample every field is fitted to.
//!
//! The dense reference fits the paper's constraints at every vertex; the
//! scalable fields fit a thinned sample of fixed spacing, so that the field,
//! and the skeleton, do not change with the scan's resolution. Both start
//! from [`SurfaceSample::of_mesh`].

use glam::DVec3;
use rbfskel_mesh::spatial::grid_groups;
use rbfskel_mesh::TriMesh;

/// Points on the surface with outward unit normals, in cube coordinates,
/// and each point's share of the surface's area vector.
///
/// A point with a zero normal (a vertex on no triangle, or whose triangles
/// cancel) says nothing about the inside: it gets no constraint.
#[derive(Clone, Debug, Default)]
pub struct SurfaceSample {
    /// Positions.
    pub points: Vec<DVec3>,
    /// Outward unit normals (zero where there is none).
    pub normals: Vec<DVec3>,
    /// Each point's share of its triangles' area vectors (a third of each),
    /// unnormalised: what thinning sums, since the area vectors of a patch
    /// of surface sum to a vector fixed by the patch's boundary, and a
    /// scan's jitter, which tilts every unit normal, cancels out of the sum.
    pub area_vectors: Vec<DVec3>,
    /// Mean edge length of the mesh the sample came from: the spacing the
    /// default RBF radius and cluster range follow.
    pub mean_edge: f64,
    /// The finest thinning cell of each point, where a part thinner than
    /// the kernel wants one finer than the sample's spacing
    /// ([`SurfaceSample::with_thin_parts`]); empty where none does.
    pub finest_cell: Vec<f64>,
}

/// Cells of the region round a probe that may be thin whose faces
/// [`SurfaceSample::with_thin`] indexes, in probe cells: the ball it reads
/// is at most twice the floor, well within one.
const NEAR_THIN_CELLS: f64 = 4.0;

/// A triangle on a thin tube gets lattice points only when its longest
/// edge is over this many of the wanted spacings (see `with_thin`): on a
/// coarsely meshed tail a lattice on every triangle changed its sample
/// enough to cost it coverage (`tests/rough_meshes.rs`'s thin tail at
/// 2,500 vertices, 99.0% → 98.6%).
const TUBE_LATTICE_EDGE: f64 = 4.0;

/// Fewest thin probes within [`SHEET_PROBE_REACH`] probe cells of a thin
/// tube's probe, itself among them: a tube is a row of them, a scan's
/// fold a lone one.
const TUBE_PROBES: usize = 2;

/// The grid cells of size `size` that hold some of a few points or touch
/// one that does: a point in none of them is farther than `size` from
/// all those points, which an O(1) lookup tells where a query of the
/// points' kd-tree per point of a large mesh would cost seconds.
struct CellsAround {
    size: f64,
    cells: rustc_hash::FxHashSet<glam::I64Vec3>,
}

impl CellsAround {
    fn new(points: &[DVec3], size: f64) -> Self {
        let cell = |p: DVec3| (p / size).floor().as_i64vec3();
        let cells = points
            .iter()
            .flat_map(|&p| {
                let c = cell(p);
                (0..27).map(move |k| c + glam::I64Vec3::new(k % 3 - 1, k / 3 % 3 - 1, k / 9 - 1))
            })
            .collect();
        Self { size, cells }
    }

    /// Whether `p`'s cell is one of them.
    fn holds(&self, p: DVec3) -> bool {
        self.cells.contains(&(p / self.size).floor().as_i64vec3())
    }
}

/// Which thin parts [`SurfaceSample::with_thin`] samples at their
/// thickness.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ThinKinds {
    /// Sheets thinner than the floor (wings, fins).
    Sheets,
    /// Tubes thinner than the floor (a vessel tree's or a neuron's
    /// finest branches).
    Tubes,
    /// Both.
    Both,
}

/// What [`SurfaceSample::with_thin_parts`] found and added.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct ThinSampling {
    /// Probe points (the sample thinned to a third of the kernel) whose
    /// inscribed ball is thinner than the kernel resolves.
    pub thin_probes: usize,
    /// Points added on the triangles of those parts.
    pub added_points: usize,
    /// The finest spacing of the added points, cube units (0 when none).
    pub finest_spacing: f64,
}

/// Spacing of the points added on a thin part over its inscribed radius:
/// the partition of unity's kernel there is [`crate::PouParams::thin_share`]
/// (3) radii wide, and a kernel wants samples at most two thirds of its
/// width apart (the same ratio as the thin retry's sampling).
pub const THIN_SAMPLE_SPACING: f64 = 2.0;

impl SurfaceSample {
    /// Every vertex of a mesh in cube coordinates, with its area-weighted
    /// normal.
    pub fn of_mesh(cube: &TriMesh) -> Self {
        Self {
            points: cube.positions().to_vec(),
            normals: cube.vertex_normals(),
            area_vectors: area_vectors(cube),
            mean_edge: cube.mean_edge_length(),
            finest_cell: Vec::new(),
        }
    }

    /// The sample of `cube` (this one, its first points the vertices) with
    /// points added on the sheets thinner than the kernel `rbf_radius`
    /// resolves and than `below` (the partition of unity's floor on medial
    /// radii, twice the normal offset), at most `max_points` of them.
    ///
    /// A sheet whose inscribed radius r is under that floor gets a kernel
    /// of its own in the partition of unity, and that kernel needs samples
    /// [`THIN_SAMPLE_SPACING`] r apart; a mesh's vertices are as far apart
    /// as its modeller or scanner left them, often farther than a wing or
    /// a fin is thick. So the surface, not the vertices, is sampled there:
    /// the probes (the sample thinned to a third of the kernel, a count
    /// that does not grow with the mesh's resolution) read the inscribed
    /// radius from the faces (`SurfaceDistance::inscribed_radius`), and
    /// each triangle near a thin probe gets a lattice of points at that
    /// spacing, with its own normal, which thinning then keeps
    /// ([`SurfaceSample::finest_cell`]). Triangles with a corner without a
    /// normal (buried inside another part) get none. Past `max_points` the
    /// spacing is widened until the points fit.
    pub fn with_thin_parts(
        self,
        cube: &TriMesh,
        rbf_radius: f64,
        below: f64,
        max_points: usize,
    ) -> (Self, ThinSampling) {
        self.with_thin(cube, rbf_radius, below, max_points, ThinKinds::Sheets)
    }

    /// [`SurfaceSample::with_thin_parts`] for the parts of `kinds`: a tube
    /// under the floor gets its own kernel as a sheet does, and the same
    /// sample at its thickness, where the shared sample has two or three
    /// points round it and no maximum inside.
    pub fn with_thin(
        mut self,
        cube: &TriMesh,
        rbf_radius: f64,
        below: f64,
        max_points: usize,
        kinds: ThinKinds,
    ) -> (Self, ThinSampling) {
        use rayon::prelude::*;
        let thin_share = crate::PouParams::default().thin_share;
        let r_max = (rbf_radius / thin_share).min(below);
        let mut info = ThinSampling::default();
        if max_points == 0 || r_max.is_nan() || r_max <= 0.0 || self.points.len() != cube.n_vertices() {
            return (self, info);
        }
        let probe_cell = rbf_radius / 3.0;
        // Thinned uniformly: the probes are of the mesh as it came.
        let (probes, coherence) = self.thinned_with_coherence(probe_cell);
        let probe_index = rbfskel_mesh::spatial::PointIndex::new(&probes.points);
        // The faces are indexed only near probes that may be thin, with a
        // probe facing back within the floor's reach across (the two sides
        // of a part thinner than a probe cell are probes of one cell): a
        // scan of millions of vertices has few or none, and indexing all
        // of its faces cost a third of a second at 1.66M.
        let near_thin: Vec<DVec3> = (0..probes.len())
            .into_par_iter()
            .filter(|&i| {
                let (p, n) = (probes.points[i], probes.normals[i]);
                probe_index
                    .within(p - r_max * n, probe_cell + r_max)
                    .iter()
                    .any(|&(j, _)| probes.normals[j].dot(n) < -FACING_BACK)
            })
            .map(|i| probes.points[i])
            .collect();
        if near_thin.is_empty() {
            return (self, info);
        }
        let region = CellsAround::new(&near_thin, NEAR_THIN_CELLS * probe_cell);
        let pos = cube.positions();
        let near: Vec<bool> =
            cube.triangles().par_iter().map(|t| t.iter().any(|&v| region.holds(pos[v as usize]))).collect();
        let surface = rbfskel_mesh::spatial::SurfaceDistance::of_part(cube, |t| near[t]);
        // The far face of a sheet is a probe of its own, as large, facing
        // the other way, across the ball (the thinning keeps a cell's two
        // sides apart); on a noisy scan the few triangles turned over in a
        // cell make only a small probe of the other side, or none.
        let faced = |i: usize, r: f64| -> bool {
            let (p, n) = (probes.points[i], probes.normals[i]);
            let area = probes.area_vectors[i].length();
            probe_index.within(p - 2.0 * r * n, probe_cell.max(r)).iter().any(|&(j, _)| {
                probes.normals[j].dot(n) < -FACING_BACK && probes.area_vectors[j].length() > OPPOSITE_AREA * area
            })
        };
        let thin: Vec<(DVec3, f64, DVec3)> = (0..probes.len())
            .into_par_iter()
            .map(|i| (i, probes.points[i], probes.normals[i]))
            .filter_map(|(i, p, n)| {
                // A part is thin where the far side closed the ball: the
                // point it touched lies on the far half of the ball (beyond
                // √2 r from `p`), not beside `p` as at a crease, and on a
                // face turned back against `n`, not a scan's bump turned
                // aside. Nothing thinner than the pou's thinnest sheet is
                // sampled.
                let (r, touched) = surface.inscribed_ball(p, n, r_max);
                let across = touched
                    .is_some_and(|(q, m)| q.distance(p) > std::f64::consts::SQRT_2 * r && m.dot(n) < -FACING_BACK);
                (across && r < r_max * (1.0 - 1e-9) && coherence[i] > SMOOTH_FACE && faced(i, r)).then_some((
                    p,
                    r.max(crate::pou::MIN_SHEET_RADIUS),
                    n,
                ))
            })
            .collect();
        // Sheets, tubes or both (`kinds`). The thin probes of a sheet
        // spread in its plane, those of a tube along a line (round it
        // there is room for two or three): told apart by the middle
        // spread of the thin probes within a few probe cells.
        let index = rbfskel_mesh::spatial::PointIndex::new(&thin.iter().map(|t| t.0).collect::<Vec<_>>());
        let spread = |p: DVec3| -> f64 {
            let near = index.within(p, SHEET_PROBE_REACH * probe_cell);
            if near.len() < 4 {
                return 0.0;
            }
            let mean = near.iter().map(|&(j, _)| thin[j].0).sum::<DVec3>() / near.len() as f64;
            let mut m = [[0.0f64; 3]; 3];
            for &(j, _) in &near {
                let d = (thin[j].0 - mean).to_array();
                for a in 0..3 {
                    for b in 0..3 {
                        m[a][b] += d[a] * d[b] / near.len() as f64;
                    }
                }
            }
            crate::pou::symmetric_eigenvalues(m)[1].max(0.0).sqrt()
        };
        // A tube's thin probes lie in a row, and the mesh's vertices round
        // its ball surround it as a ring: a scan's fold is a lone probe,
        // whose ball the vertices round it, on one side, do not surround.
        let ring = |p: DVec3, r: f64, n: DVec3| -> bool {
            let near = surface.vertices_within(p - r * n, 4.0 * r);
            near.len() >= 4
                && crate::pou::surrounded(&self.normals, &near)
                && crate::pou::spread_like_a_tube(&self.points, &near, r)
        };
        let in_row = |(p, r, n): (DVec3, f64, DVec3)| {
            index.within(p, SHEET_PROBE_REACH * probe_cell).len() >= TUBE_PROBES && ring(p, r, n)
        };
        let keep: Vec<Option<bool>> = thin
            .par_iter()
            .map(|t| {
                let sheet = spread(t.0) > SHEET_PROBE_SPREAD * probe_cell;
                match kinds {
                    ThinKinds::Sheets => sheet,
                    ThinKinds::Tubes => !sheet && in_row(*t),
                    ThinKinds::Both => sheet || in_row(*t),
                }
                .then_some(sheet)
            })
            .collect();
        let thin: Vec<(DVec3, f64, bool)> =
            thin.into_iter().zip(keep).filter_map(|(t, k)| k.map(|sheet| (t.0, t.1, sheet))).collect();
        info.thin_probes = thin.len();
        if thin.is_empty() {
            return (self, info);
        }
        let index = rbfskel_mesh::spatial::PointIndex::new(&thin.iter().map(|t| t.0).collect::<Vec<_>>());
        let pos = cube.positions();
        // Each triangle's wanted spacing: from the thinnest probe within a
        // probe cell of its nearest point to one, so a triangle larger
        // than the cell is reached from its corners and centroid alike.
        // A triangle smaller than a cell of 1.5 probe cells with no corner
        // in a cell beside a thin probe's has none within that reach: the
        // queries are made only for the others (a scan's millions of
        // triangles cost seconds of queries otherwise).
        let reach = 1.5 * probe_cell;
        let around = CellsAround::new(&thin.iter().map(|t| t.0).collect::<Vec<_>>(), reach);
        let wanted: Vec<Option<(f64, bool)>> = cube
            .triangles()
            .par_iter()
            .map(|t| {
                if t.iter().any(|&v| self.normals[v as usize] == DVec3::ZERO) {
                    return None;
                }
                let [a, b, c] = t.map(|v| pos[v as usize]);
                let small = a.distance(b).max(b.distance(c)).max(c.distance(a)) < reach;
                if small && ![a, b, c].iter().any(|&q| around.holds(q)) {
                    return None;
                }
                let (r, sheet) = [a, b, c, (a + b + c) / 3.0]
                    .iter()
                    .flat_map(|&q| index.within(q, 1.5 * probe_cell))
                    .map(|(j, _)| (thin[j].1, thin[j].2))
                    .fold((f64::INFINITY, false), |m, t| if t.0 < m.0 { t } else { m });
                r.is_finite().then_some((THIN_SAMPLE_SPACING * r, sheet))
            })
            .collect();
        // Lattice points of a triangle with longest edge l at spacing s:
        // m = ⌈l / s⌉ divisions, (m + 1)(m + 2)/2 points less the corners.
        // On a tube, only a triangle far longer than the spacing (a
        // cylinder's side from joint to joint) gets a lattice; its
        // vertices sample a triangle not much longer, kept at their cell.
        let divisions = |t: &[u32; 3], (s, sheet): (f64, bool)| -> usize {
            let [a, b, c] = t.map(|v| pos[v as usize]);
            let l = a.distance(b).max(b.distance(c)).max(c.distance(a));
            if !sheet && l <= TUBE_LATTICE_EDGE * s {
                return 1;
            }
            ((l / s).ceil() as usize).max(1)
        };
        let count = |m: usize| (m + 1) * (m + 2) / 2 - 3;
        let estimate: f64 =
            cube.triangles().iter().zip(&wanted).filter_map(|(t, w)| w.map(|s| count(divisions(t, s)) as f64)).sum();
        let widen = if estimate > max_points as f64 { (estimate / max_points as f64).sqrt() } else { 1.0 };
        let mut finest = if self.finest_cell.len() == self.points.len() {
            std::mem::take(&mut self.finest_cell)
        } else {
            vec![f64::INFINITY; self.points.len()]
        };
        let mut finest_spacing = f64::INFINITY;
        for (t, w) in cube.triangles().iter().zip(&wanted) {
            let Some((s, sheet)) = w.map(|(s, sheet)| (s * widen, sheet)) else { continue };
            let mut m = divisions(t, (s, sheet));
            // A widened spacing can still overshoot on a sliver: the cap
            // is the budget's, not a lattice's.
            while info.added_points + count(m) > max_points && m > 1 {
                m /= 2;
            }
            if info.added_points + count(m) > max_points {
                break;
            }
            finest_spacing = finest_spacing.min(s);
            for &v in t {
                finest[v as usize] = finest[v as usize].min(s);
            }
            let [a, b, c] = t.map(|v| pos[v as usize]);
            let area_vector = (b - a).cross(c - a) / 2.0;
            let Some(normal) = area_vector.try_normalize() else { continue };
            let share = area_vector / (count(m) + 3) as f64;
            for i in 0..=m {
                for j in 0..=m - i {
                    let k = m - i - j;
                    if i == m || j == m || k == m {
                        continue;
                    }
                    let q = (a * i as f64 + b * j as f64 + c * k as f64) / m as f64;
                    self.points.push(q);
                    self.normals.push(normal);
                    self.area_vectors.push(share);
                    finest.push(s);
                }
            }
            info.added_points = self.points.len() - cube.n_vertices();
        }
        info.finest_spacing = if finest_spacing.is_finite() { finest_spacing } else { 0.0 };
        self.finest_cell = finest;
        (self, info)
    }

    /// The sample with a thinning cell of [`TUBE_CELL`] radii (at least
    /// [`MIN_TUBE_CELL`]) at each point whose `radius` (one per point, or
    /// fewer: the rest keep theirs) is finite: the vertices of a thin tube
    /// whose inscribed radius the mesh's split measured
    /// (`rbfskel_mesh::refine::split_to_thickness_marked`). Thinned at the
    /// sample's spacing, a tube thinner than it keeps two or three points
    /// round its ring and the field no maximum inside; at these cells,
    /// about eight. The resolution follows the tube's thickness; elsewhere
    /// the cells stay the spacing.
    pub fn with_tube_cells(mut self, radius: &[f64]) -> Self {
        if !radius.iter().any(|r| r.is_finite()) {
            return self;
        }
        if self.finest_cell.len() != self.points.len() {
            self.finest_cell = vec![f64::INFINITY; self.points.len()];
        }
        for (cell, &r) in self.finest_cell.iter_mut().zip(radius) {
            if r.is_finite() {
                *cell = cell.min((TUBE_CELL * r).max(MIN_TUBE_CELL));
            }
        }
        self
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Points that have a normal, and so give constraints.
    pub fn n_oriented(&self) -> usize {
        self.normals.iter().filter(|n| **n != DVec3::ZERO).count()
    }

    /// The sample thinned to cells of `spacing`: one stand-in per cell and
    /// side of the surface (so the two sides of a thin sheet stay apart),
    /// at the mean of its members, with the normal of their summed area
    /// vectors. Points without a normal are left out.
    ///
    /// The mean, not one member: on a scan whose vertices jitter by more
    /// than the normal offset k, a single vertex and its offset point put
    /// bumps, and false maxima, into the field just under the surface; the
    /// mean averages the jitter out, and on a clean mesh it lies within
    /// spacing²/(8·radius) of the surface, far below k.
    pub fn thinned(&self, spacing: f64) -> SurfaceSample {
        // Points on a part thinner than the kernel keep their own, finer
        // cells: a level per halving, each thinned on its own and the
        // levels put side by side, coarsest first.
        let level = |i: usize| -> u32 {
            let fine = self.finest_cell.get(i).copied().unwrap_or(f64::INFINITY);
            if fine < spacing {
                ((spacing / fine).log2().ceil() as u32).min(MAX_LEVELS)
            } else {
                0
            }
        };
        let levels: Vec<u32> = (0..self.len()).map(level).collect();
        let deepest = levels.iter().copied().max().unwrap_or(0);
        if deepest == 0 {
            return self.thinned_uniformly(spacing);
        }
        let mut out = SurfaceSample { mean_edge: self.mean_edge, ..Default::default() };
        for l in 0..=deepest {
            let ids: Vec<usize> = (0..self.len()).filter(|&i| levels[i] == l).collect();
            if ids.is_empty() {
                continue;
            }
            let part = SurfaceSample {
                points: ids.iter().map(|&i| self.points[i]).collect(),
                normals: ids.iter().map(|&i| self.normals[i]).collect(),
                area_vectors: ids.iter().map(|&i| self.area_vectors[i]).collect(),
                mean_edge: self.mean_edge,
                finest_cell: Vec::new(),
            };
            let t = part.thinned_uniformly(spacing / f64::from(1u32 << l));
            out.points.extend(t.points);
            out.normals.extend(t.normals);
            out.area_vectors.extend(t.area_vectors);
        }
        out
    }

    /// [`SurfaceSample::thinned`] with one cell for every point.
    fn thinned_uniformly(&self, spacing: f64) -> SurfaceSample {
        self.thinned_with_coherence(spacing).0
    }

    /// [`SurfaceSample::thinned_uniformly`] and each stand-in's coherence:
    /// the length of its members' summed area vectors over the sum of
    /// their lengths, 1 on a smooth face, far less where a scan's noise
    /// turns its triangles every way.
    fn thinned_with_coherence(&self, spacing: f64) -> (SurfaceSample, Vec<f64>) {
        let side = self.surface_sides(spacing);
        let (group, reps) = grid_groups(&self.points, |i| side[i], spacing);
        let mut nsum = vec![DVec3::ZERO; reps.len()];
        let mut lsum = vec![0.0f64; reps.len()];
        let mut psum = vec![(DVec3::ZERO, 0u32); reps.len()];
        for (i, &g) in group.iter().enumerate() {
            nsum[g as usize] += self.area_vectors[i];
            lsum[g as usize] += self.area_vectors[i].length();
            psum[g as usize].0 += self.points[i];
            psum[g as usize].1 += 1;
        }
        let kept: Vec<usize> = (0..reps.len()).filter(|&g| nsum[g] != DVec3::ZERO).collect();
        let points = kept.iter().map(|&g| psum[g].0 / f64::from(psum[g].1)).collect();
        let normals = kept.iter().map(|&g| nsum[g].normalize_or_zero()).collect();
        let area_vectors = kept.iter().map(|&g| nsum[g]).collect();
        let coherence = kept.iter().map(|&g| nsum[g].length() / lsum[g]).collect();
        (SurfaceSample { points, normals, area_vectors, mean_edge: self.mean_edge, finest_cell: Vec::new() }, coherence)
    }

    /// Which side of the surface each point is on within its grid cell
    /// (cell size `cell`): 0 or 1, and 2 for a point without a normal.
    ///
    /// The sides are told apart by the sign of each point's area vector
    /// against the cell's summed area vector, not by the octant of its unit
    /// normal: on a noisy scan the unit normals of one cell point into
    /// several octants, which would split the cell into groups with
    /// contradictory normals a few thousandths apart, while the two sides
    /// of a thin sheet, whose normals are opposite, still part.
    fn surface_sides(&self, cell: f64) -> Vec<u32> {
        let no_normal = |i: usize| self.normals[i] == DVec3::ZERO;
        let (cell_of, cells) = grid_groups(&self.points, |i| u32::from(no_normal(i)), cell);
        let mut cell_sum = vec![DVec3::ZERO; cells.len()];
        for (i, &c) in cell_of.iter().enumerate() {
            cell_sum[c as usize] += self.area_vectors[i];
        }
        (0..self.len())
            .map(|i| {
                if no_normal(i) {
                    2
                } else {
                    u32::from(self.area_vectors[i].dot(cell_sum[cell_of[i] as usize]) < 0.0)
                }
            })
            .collect()
    }
}

/// Least cosine between a thin probe's normal, reversed, and that of the
/// face across that closed its inscribed ball: the two faces of a sheet are
/// near parallel, a scan's bumps that cut into a ball under the surface are
/// turned aside (the smoothed noisy quadruped of `tests/rough_meshes.rs`
/// had 147 probes on bumps without it, docs/TUNING.md).
const FACING_BACK: f64 = 0.8;

/// Thinning cell on a thin tube, in inscribed radii
/// ([`SurfaceSample::with_tube_cells`]): about eight cells round its ring.
pub const TUBE_CELL: f64 = 0.78;

/// The finest thinning cell [`SurfaceSample::with_tube_cells`] gives, cube
/// units: the thinnest sheet the partition of unity fits
/// ([`crate::pou::MIN_SHEET_RADIUS`]).
const MIN_TUBE_CELL: f64 = 0.002;

/// Least coherence of a thin probe's cell (its members' summed area
/// vectors over the sum of their lengths): a face of a sheet is smooth
/// over a probe cell, a scan whose noise folds it over reads far less
/// (the jittered quadruped of `tests/rough_meshes.rs`, docs/TUNING.md).
const SMOOTH_FACE: f64 = 0.9;

/// Least area of the probe across a sheet over the probe's own: a sheet's
/// two faces are as large in each cell, the side of a noisy scan's cell
/// that its turned-over triangles make is a small share of it.
const OPPOSITE_AREA: f64 = 0.5;

/// Reach, in probe cells, of the thin probes that tell a sheet from a tube
/// in [`SurfaceSample::with_thin_parts`]: a few cells, so a sheet shows its
/// plane and a tube's ring of two or three probes shows no width.
const SHEET_PROBE_REACH: f64 = 3.0;

/// Middle spread (square root of the middle eigenvalue of their
/// covariance), in probe cells, above which the thin probes round a probe
/// lie on a sheet: probes one cell apart over a disc of three cells spread
/// about 1.5 cells each way in its plane, those round a tube under the
/// floor radius (under 0.6 cells wide) at most about 0.4.
const SHEET_PROBE_SPREAD: f64 = 0.6;

/// Halvings of the thinning cell a thin part may ask for: 2⁸ finer than
/// the sample's spacing is far below any kernel the fit makes.
const MAX_LEVELS: u32 = 8;

/// Each vertex's share of its triangles' area vectors (a third of each),
/// unnormalised.
fn area_vectors(mesh: &TriMesh) -> Vec<DVec3> {
    let pos = mesh.positions();
    let mut out = vec![DVec3::ZERO; pos.len()];
    for t in mesh.triangles() {
        let [a, b, c] = t.map(|v| pos[v as usize]);
        let n = (b - a).cross(c - a) / 6.0;
        for &v in t {
            out[v as usize] += n;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube_mesh() -> TriMesh {
        TriMesh::cuboid(DVec3::splat(0.5))
    }

    #[test]
    fn a_thin_tube_marked_with_its_radius_keeps_its_ring_when_thinned() {
        // A tube of radius 0.005 sampled by rings of 16 points 0.004
        // apart: thinned to 0.025 it keeps two or three points a ring;
        // with its radius marked, about eight or more.
        let (r, rows, ring) = (0.005, 50, 16);
        let mut s = SurfaceSample::default();
        for i in 0..rows {
            for k in 0..ring {
                let a = std::f64::consts::TAU * k as f64 / ring as f64;
                let n = DVec3::new(0.0, a.cos(), a.sin());
                s.points.push(DVec3::new(0.004 * i as f64, 0.0, 0.0) + r * n);
                s.normals.push(n);
                s.area_vectors.push(n * 1e-6);
            }
        }
        let per_ring = |t: &SurfaceSample| t.len() as f64 / (0.004 * rows as f64 / 0.025).max(1.0);
        let coarse = s.thinned(0.025);
        let marked = s.clone().with_tube_cells(&vec![r; s.len()]);
        let fine = marked.thinned(0.025);
        assert!(per_ring(&coarse) <= 4.0, "{} a ring unmarked", per_ring(&coarse));
        assert!(fine.len() >= 2 * coarse.len(), "{} points marked, {} not", fine.len(), coarse.len());
        // Unmarked points keep the spacing's cells.
        let unmarked = s.clone().with_tube_cells(&vec![f64::INFINITY; s.len()]);
        assert_eq!(unmarked.thinned(0.025).len(), coarse.len());
    }

    #[test]
    fn area_vectors_of_a_closed_surface_sum_to_zero_and_point_out() {
        let s = SurfaceSample::of_mesh(&cube_mesh());
        let sum: DVec3 = s.area_vectors.iter().sum();
        assert!(sum.length() < 1e-12, "{sum}");
        for (p, a) in s.points.iter().zip(&s.area_vectors) {
            assert!(a.dot(*p) > 0.0, "area vector {a} at {p} points inward");
        }
    }

    #[test]
    fn only_a_sheet_thinner_than_the_floor_gets_points_on_its_faces() {
        let split = |m: &TriMesh| rbfskel_mesh::refine::split_long_edges(m, 0.1);
        // A plate 0.008 thick, its vertices 0.1 apart: 12 times its thickness.
        let plate = split(&TriMesh::cuboid(DVec3::new(0.5, 0.5, 0.004)));
        let (s, info) = SurfaceSample::of_mesh(&plate).with_thin_parts(&plate, 0.1, 0.02, 100_000);
        assert!(info.thin_probes > 0 && info.added_points > 1000, "{info:?}");
        assert!((info.finest_spacing - 0.008).abs() < 1e-3, "{info:?}");
        for (p, n) in s.points[plate.n_vertices()..].iter().zip(&s.normals[plate.n_vertices()..]) {
            let on_face = (p.z.abs() - 0.004).abs() < 1e-9 && n.z.abs() > 0.999;
            let on_rim = (p.x.abs() - 0.5).abs() < 1e-9 || (p.y.abs() - 0.5).abs() < 1e-9;
            assert!(on_face || on_rim, "added point {p} with normal {n} is on no face");
        }
        // Thinning keeps the finer points' own cells.
        let plain = SurfaceSample::of_mesh(&plate).thinned(0.03).len();
        assert!(s.thinned(0.03).len() > 4 * plain, "{} vs {plain}", s.thinned(0.03).len());
        // The budget holds, by a wider spacing.
        let (_, capped) = SurfaceSample::of_mesh(&plate).with_thin_parts(&plate, 0.1, 0.02, 500);
        assert!(capped.added_points <= 500 && capped.finest_spacing > 0.05, "{capped:?}");
        // A thick box, and a plate thicker than the floor: nothing added.
        for thick in [split(&TriMesh::cuboid(DVec3::splat(0.5))), split(&TriMesh::cuboid(DVec3::new(0.5, 0.5, 0.03)))] {
            let (_, info) = SurfaceSample::of_mesh(&thick).with_thin_parts(&thick, 0.1, 0.02, 100_000);
            assert_eq!(info.added_points, 0, "{info:?}");
        }
    }

    #[test]
    fn thinning_one_cell_per_side_keeps_opposite_sides_apart() {
        // Two parallel squares 0.01 apart facing away from each other: a
        // thin sheet. Cells of 10 hold both, but the sides must not merge.
        let mut p = Vec::new();
        let mut t = Vec::new();
        for (z, flip) in [(0.0, true), (0.01, false)] {
            let o = p.len() as u64;
            p.extend([
                DVec3::new(0.0, 0.0, z),
                DVec3::new(1.0, 0.0, z),
                DVec3::new(0.0, 1.0, z),
                DVec3::new(1.0, 1.0, z),
            ]);
            if flip {
                t.extend([[o, o + 2, o + 1], [o + 1, o + 2, o + 3]]);
            } else {
                t.extend([[o, o + 1, o + 2], [o + 1, o + 3, o + 2]]);
            }
        }
        let mesh = TriMesh::new(p, t).expect("valid").0;
        let thin = SurfaceSample::of_mesh(&mesh).thinned(10.0);
        assert_eq!(thin.len(), 2);
        assert!(thin.normals[0].dot(thin.normals[1]) < -0.99, "{:?}", thin.normals);
    }
}
