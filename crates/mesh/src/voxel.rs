//! The solid's loops from a voxel grid of its winding number.
//!
//! The genus of a body is read from its surface where the surface is a
//! manifold ([`crate::Components::capped_genus`]), and the pipeline glues
//! the exposed pieces of parts that pass through each other. Neither says
//! anything where parts meet in a plane (boxes of a CAD soup side by side,
//! their faces coplanar, corners welded into non-manifold edges): there
//! the surface's Euler characteristic is not the solid's. The solid itself
//! is always at hand, as the cells whose centres have a winding number
//! over ½, and a union of closed cubes has its Betti numbers counted
//! exactly: b₀ by 26-connectivity, b₂ by the bounded 6-connected pieces of
//! the empty cells, χ = V − E + F − C from a table over each lattice
//! vertex's eight cells, and b₁ = b₀ + b₂ − χ.
//!
//! No crate computes the homology of a voxel set from an implicit solid
//! without a dense grid of it; this one asks the winding number only in a
//! band of cells along the surface (marked from a sample of each triangle
//! at half a cell's spacing, so the surface cannot pass between two
//! unmarked neighbours) and once per connected piece of the rest.
//!
//! The grid resolves parts at least about a cell thick; a thinner part
//! breaks up and its loops are lost, so callers choose the cell from the
//! shape's thinnest parts (the skeleton's radii) and use the count where
//! the surface gives none.

use crate::inside::InsideTest;
use crate::union_find::find;
use glam::DVec3;
use rayon::prelude::*;

/// The most cells a grid may have (about 40 MB of bookkeeping): a finer
/// cell is coarsened to fit.
pub const MAX_CELLS: usize = 8_000_000;

/// Pieces of fewer cells than this are noise of the grid (a corner cell
/// across a coplanar seam), not parts: their loops are not counted.
pub const MIN_PIECE_CELLS: usize = 8;

/// How nearly opposite two faces' normals are (minus their cosine, at
/// least) for the faces to be the two sides of a sheet filling a cell
/// between them ([`SolidGrid`]): a sheet's sides are near parallel, a
/// box's edge is at a right angle.
pub const SHEET_FACING: f64 = 0.5;

/// A grid of the solid over a box.
pub struct SolidGrid {
    origin: DVec3,
    cell: f64,
    dims: [usize; 3],
    filled: Vec<bool>,
}

impl SolidGrid {
    /// The solid of `inside` (whose triangles are `triangles`, over
    /// `positions`) on cells of size `cell` (coarsened to at most
    /// [`MAX_CELLS`]) over the box `lo` to `hi`, grown by two cells so that
    /// the border is outside.
    pub fn new(
        positions: &[DVec3],
        triangles: &[[u32; 3]],
        inside: &InsideTest,
        lo: DVec3,
        hi: DVec3,
        cell: f64,
    ) -> Self {
        let extent = (hi - lo).max(DVec3::splat(1e-12));
        let fit = (extent.x * extent.y * extent.z / MAX_CELLS as f64).cbrt();
        let mut cell = cell.max(fit).max(1e-12);
        let dims = loop {
            let d = ((extent / cell).ceil() + 4.0).as_uvec3();
            let d = [d.x as usize, d.y as usize, d.z as usize];
            if d[0] * d[1] * d[2] <= MAX_CELLS + MAX_CELLS / 4 {
                break d;
            }
            cell *= 1.1;
        };
        let origin = lo - DVec3::splat(2.0 * cell);
        let mut grid = Self { origin, cell, dims, filled: vec![false; dims[0] * dims[1] * dims[2]] };
        grid.fill(positions, triangles, inside);
        grid
    }

    fn index(&self, [i, j, k]: [usize; 3]) -> usize {
        (k * self.dims[1] + j) * self.dims[0] + i
    }

    fn coords(&self, c: usize) -> [usize; 3] {
        let (nx, ny) = (self.dims[0], self.dims[1]);
        [c % nx, (c / nx) % ny, c / (nx * ny)]
    }

    fn centre(&self, c: usize) -> DVec3 {
        let [i, j, k] = self.coords(c);
        self.origin + (DVec3::new(i as f64, j as f64, k as f64) + 0.5) * self.cell
    }

    /// The cell holding `p`, if in the grid.
    fn cell_of(&self, p: DVec3) -> Option<[usize; 3]> {
        let q = ((p - self.origin) / self.cell).floor();
        let ok = q.cmpge(DVec3::ZERO).all()
            && (q.x as usize) < self.dims[0]
            && (q.y as usize) < self.dims[1]
            && (q.z as usize) < self.dims[2];
        ok.then_some([q.x as usize, q.y as usize, q.z as usize])
    }

    fn fill(&mut self, pos: &[DVec3], triangles: &[[u32; 3]], inside: &InsideTest) {
        let n = self.filled.len();
        let (lo, hi) = (
            self.origin,
            self.origin + self.cell * DVec3::new(self.dims[0] as f64, self.dims[1] as f64, self.dims[2] as f64),
        );
        // The band: the cells the surface passes through, so that it
        // cannot pass between two cells outside it. Found around a sample
        // of each triangle at half a cell's spacing (every point of the
        // triangle within half a cell of one, so its cell is among the
        // sample's 27), kept where the cell's centre is within half a
        // cell's diagonal of the triangle: a superset of the cells it
        // crosses, about two cells thick rather than the three of all 27.
        let h = self.cell;
        let reach = 0.5 * 3f64.sqrt() * h;
        let mut near_cells: Vec<(usize, u32)> = triangles
            .par_iter()
            .enumerate()
            .flat_map_iter(|(ti, t)| {
                let [a, b, c] = t.map(|v| pos[v as usize]);
                let (tlo, thi) = (a.min(b).min(c), a.max(b).max(c));
                let mut out = Vec::new();
                if tlo.cmple(hi).all() && thi.cmpge(lo).all() {
                    let longest = (b - a).length().max((c - b).length()).max((a - c).length());
                    let steps = (longest / (0.5 * h)).ceil().max(1.0) as usize;
                    let mut near = Vec::new();
                    for i in 0..=steps {
                        for j in 0..=steps - i {
                            let p = a + (b - a) * (i as f64 / steps as f64) + (c - a) * (j as f64 / steps as f64);
                            near.extend(self.cell_of(p));
                        }
                    }
                    near.sort_unstable();
                    near.dedup();
                    let mut around: Vec<usize> = near
                        .iter()
                        .flat_map(|q| (0..27).map(move |d| [q[0] + d % 3, q[1] + d / 3 % 3, q[2] + d / 9]))
                        .filter(|r| r.iter().zip(&self.dims).all(|(&r, &n)| r > 0 && r <= n))
                        .map(|r| self.index([r[0] - 1, r[1] - 1, r[2] - 1]))
                        .collect();
                    around.sort_unstable();
                    around.dedup();
                    out.extend(
                        around
                            .into_iter()
                            .filter(|&cell| {
                                let centre = self.centre(cell);
                                (crate::spatial::closest_point_on_triangle(centre, a, b, c) - centre).length() <= reach
                            })
                            .map(|cell| (cell, ti as u32)),
                    );
                }
                out.into_iter()
            })
            .collect();
        near_cells.par_sort_unstable();
        let mut band_cells: Vec<usize> = near_cells.iter().map(|&(c, _)| c).collect();
        band_cells.dedup();
        let mut band = vec![false; n];
        for &c in &band_cells {
            band[c] = true;
        }
        let w = inside.windings(&band_cells.iter().map(|&c| self.centre(c)).collect::<Vec<_>>());
        for (&c, w) in band_cells.iter().zip(w) {
            self.filled[c] = w > 0.5;
        }
        // A sheet thinner than a cell (an ear, a fin) has few cell centres
        // between its faces, and would read as lace whose holes are loops;
        // a cell holding such a sheet is filled, as a coarser cell would
        // take it whole. A sheet, not a gap between two parts: two faces
        // turned against each other with the point midway between them
        // behind both (in a gap it is in front of both).
        let starts: Vec<usize> = (0..near_cells.len())
            .filter(|&i| i == 0 || near_cells[i].0 != near_cells[i - 1].0)
            .chain([near_cells.len()])
            .collect();
        let sheet: Vec<usize> = starts
            .par_windows(2)
            .filter_map(|w| {
                let group = &near_cells[w[0]..w[1]];
                let cell = group[0].0;
                if self.filled[cell] || group.len() < 2 {
                    return None;
                }
                let centre = self.centre(cell);
                let faces: Vec<(DVec3, DVec3)> = group
                    .iter()
                    .filter_map(|&(_, t)| {
                        let [a, b, c] = triangles[t as usize].map(|v| pos[v as usize]);
                        let n = (b - a).cross(c - a).try_normalize()?;
                        Some((crate::spatial::closest_point_on_triangle(centre, a, b, c), n))
                    })
                    .collect();
                let holds_sheet = faces.iter().enumerate().any(|(i, &(p, m))| {
                    faces[i + 1..].iter().any(|&(q, n)| {
                        let mid = 0.5 * (p + q);
                        m.dot(n) < -SHEET_FACING && (mid - p).dot(m) < 0.0 && (mid - q).dot(n) < 0.0
                    })
                });
                holds_sheet.then_some(cell)
            })
            .collect();
        for c in sheet {
            self.filled[c] = true;
        }
        // The rest: constant on each 6-connected piece, which the surface
        // does not cross.
        let mut parent: Vec<u32> = (0..n as u32).collect();
        self.union_neighbours(&mut parent, |c| !band[c], false);
        let mut value: Vec<Option<bool>> = vec![None; n];
        let mut roots = Vec::new();
        for (c, _) in band.iter().enumerate().filter(|(_, &b)| !b) {
            if find(&mut parent, c as u32) as usize == c {
                roots.push(c);
            }
        }
        let w = inside.windings(&roots.iter().map(|&c| self.centre(c)).collect::<Vec<_>>());
        for (&r, w) in roots.iter().zip(w) {
            value[r] = Some(w > 0.5);
        }
        for (c, _) in band.iter().enumerate().filter(|(_, &b)| !b) {
            let r = find(&mut parent, c as u32) as usize;
            self.filled[c] = value[r].unwrap_or(false);
        }
        // The border is outside, whatever crosses the box.
        for c in 0..n {
            let [i, j, k] = self.coords(c);
            if i == 0 || j == 0 || k == 0 || i + 1 == self.dims[0] || j + 1 == self.dims[1] || k + 1 == self.dims[2] {
                self.filled[c] = false;
            }
        }
    }

    /// Joins each cell passing `keep` to its earlier neighbours passing it:
    /// the 13 of 26-connectivity, or the 3 of 6-connectivity. Roots are
    /// the lowest index of each piece.
    fn union_neighbours(&self, parent: &mut [u32], keep: impl Fn(usize) -> bool, full: bool) {
        let [nx, ny, nz] = self.dims;
        let mut offsets: Vec<[i64; 3]> = Vec::new();
        for dz in -1i64..=1 {
            for dy in -1i64..=1 {
                for dx in -1i64..=1 {
                    let earlier = (dz, dy, dx) < (0, 0, 0);
                    let face = dx.abs() + dy.abs() + dz.abs() == 1;
                    if earlier && (full || face) {
                        offsets.push([dx, dy, dz]);
                    }
                }
            }
        }
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let c = self.index([i, j, k]);
                    if !keep(c) {
                        continue;
                    }
                    for o in &offsets {
                        let (x, y, z) = (i as i64 + o[0], j as i64 + o[1], k as i64 + o[2]);
                        if x < 0 || y < 0 || z < 0 || x >= nx as i64 || y >= ny as i64 || z >= nz as i64 {
                            continue;
                        }
                        let d = self.index([x as usize, y as usize, z as usize]);
                        if keep(d) {
                            let (a, b) = (find(parent, c as u32), find(parent, d as u32));
                            parent[a.max(b) as usize] = a.min(b);
                        }
                    }
                }
            }
        }
    }

    /// Whether the solid fills the cell holding `p`.
    pub fn is_filled(&self, p: DVec3) -> bool {
        self.cell_of(p).is_some_and(|q| self.filled[self.index(q)])
    }

    /// The solid's pieces (26-connected, of at least [`MIN_PIECE_CELLS`]
    /// cells): for each, its loops (first Betti number) and the points of
    /// `probes` in or beside it (by index), so a caller can tell whose
    /// piece it is.
    pub fn pieces(&self, probes: &[DVec3]) -> Vec<SolidPiece> {
        let n = self.filled.len();
        let mut parent: Vec<u32> = (0..n as u32).collect();
        self.union_neighbours(&mut parent, |c| self.filled[c], true);
        self.union_neighbours(&mut parent, |c| !self.filled[c], false);
        let root: Vec<u32> = (0..n as u32).map(|c| find(&mut parent, c)).collect();
        // Per filled piece: cells, 8χ (from each lattice vertex's eight
        // cells), cavities.
        let mut piece_of_root = vec![u32::MAX; n];
        let mut pieces: Vec<(usize, i64, i64)> = Vec::new();
        for (c, &r) in root.iter().enumerate() {
            if self.filled[c] {
                let r = r as usize;
                if piece_of_root[r] == u32::MAX {
                    piece_of_root[r] = pieces.len() as u32;
                    pieces.push((0, 0, 0));
                }
                pieces[piece_of_root[r] as usize].0 += 1;
            }
        }
        let table = euler_table();
        let [nx, ny, nz] = self.dims;
        for k in 1..nz {
            for j in 1..ny {
                for i in 1..nx {
                    let mut config = 0usize;
                    let mut any = usize::MAX;
                    for bit in 0..8 {
                        let c = self.index([i - 1 + (bit & 1), j - 1 + (bit >> 1 & 1), k - 1 + (bit >> 2)]);
                        if self.filled[c] {
                            config |= 1 << bit;
                            any = c;
                        }
                    }
                    if config != 0 {
                        pieces[piece_of_root[root[any] as usize] as usize].1 += table[config];
                    }
                }
            }
        }
        // A cavity (an empty piece off the border) belongs to the piece
        // that encloses it: the one beside its first cell, lowest along
        // the scan's slowest axis, whose neighbour before it is filled.
        let outside = root[0];
        let mut seen = vec![false; n];
        for c in 0..n {
            let r = root[c];
            if !self.filled[c] && r != outside && !seen[r as usize] {
                seen[r as usize] = true;
                let [i, j, k] = self.coords(c);
                let below = self.index([i, j, k - 1]);
                if self.filled[below] {
                    pieces[piece_of_root[root[below] as usize] as usize].2 += 1;
                }
            }
        }
        // The probes each piece holds.
        let mut held: Vec<Vec<usize>> = vec![Vec::new(); pieces.len()];
        for (p, &x) in probes.iter().enumerate() {
            let Some(q) = self.cell_of(x) else { continue };
            let mut found = None;
            'around: for dz in 0..3 {
                for dy in 0..3 {
                    for dx in 0..3 {
                        let r = [q[0] + dx, q[1] + dy, q[2] + dz];
                        if r.iter().zip(&self.dims).any(|(&r, &d)| r == 0 || r > d) {
                            continue;
                        }
                        let c = self.index([r[0] - 1, r[1] - 1, r[2] - 1]);
                        if self.filled[c] {
                            found = Some(piece_of_root[root[c] as usize]);
                            if (dx, dy, dz) == (1, 1, 1) {
                                break 'around;
                            }
                        }
                    }
                }
            }
            if let Some(f) = found {
                held[f as usize].push(p);
            }
        }
        pieces
            .into_iter()
            .zip(held)
            .filter(|((cells, _, _), _)| *cells >= MIN_PIECE_CELLS)
            .map(|((cells, chi8, cavities), probes)| {
                let chi = chi8 / 8;
                SolidPiece {
                    cells,
                    loops: usize::try_from(1 + cavities - chi).unwrap_or(0),
                    cavities: cavities as usize,
                    probes,
                }
            })
            .collect()
    }
}

/// One connected piece of a [`SolidGrid`]'s solid.
#[derive(Clone, Debug)]
pub struct SolidPiece {
    /// Its cells.
    pub cells: usize,
    /// Its independent loops: the genus of a solid without cavities.
    pub loops: usize,
    /// The cavities it encloses.
    pub cavities: usize,
    /// The indices of the probes in or beside it.
    pub probes: Vec<usize>,
}

/// 8 × the Euler characteristic each lattice vertex adds, by which of its
/// eight cells (bit x + 2y + 4z) are filled: the vertex itself, less half
/// of each of its six edges, plus a quarter of each of its twelve faces,
/// less an eighth of each cube, since an edge has two vertices, a face
/// four and a cube eight.
fn euler_table() -> [i64; 256] {
    let mut table = [0i64; 256];
    for (config, entry) in table.iter_mut().enumerate() {
        if config == 0 {
            continue;
        }
        let has = |x: usize, y: usize, z: usize| config >> (x + 2 * y + 4 * z) & 1 == 1;
        let any = |f: &dyn Fn(usize, usize, usize) -> bool| {
            (0..8).any(|b| {
                let (x, y, z) = (b & 1, b >> 1 & 1, b >> 2);
                f(x, y, z) && has(x, y, z)
            })
        };
        let mut edges = 0;
        let mut faces = 0;
        for axis in 0..3 {
            for side in 0..2 {
                // The edge along `axis` on `side`: the cells on that side.
                if any(&|x, y, z| [x, y, z][axis] == side) {
                    edges += 1;
                }
            }
            for other in axis + 1..3 {
                for sa in 0..2 {
                    for sb in 0..2 {
                        // The face spanned by `axis` and `other` on those
                        // sides: the two cells beside it.
                        if any(&|x, y, z| [x, y, z][axis] == sa && [x, y, z][other] == sb) {
                            faces += 1;
                        }
                    }
                }
            }
        }
        let cubes = config.count_ones() as i64;
        *entry = 8 - 4 * edges + 2 * faces - cubes;
    }
    table
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::TriMesh;

    fn loops_of(mesh: &TriMesh, cell: f64) -> Vec<usize> {
        let inside = InsideTest::new(mesh);
        let (lo, hi) = mesh.bounds();
        SolidGrid::new(mesh.positions(), mesh.triangles(), &inside, lo, hi, cell)
            .pieces(&[])
            .iter()
            .map(|p| p.loops)
            .collect()
    }

    #[test]
    fn a_box_has_no_loop_and_a_frame_of_boxes_side_by_side_has_one() {
        assert_eq!(loops_of(&TriMesh::cuboid(DVec3::new(1.0, 0.5, 0.2)), 0.05), [0]);
        // Four bars meeting end to face in one plane, a soup with
        // coplanar faces, whose surface tells no genus.
        let bar = TriMesh::box_between;
        let frame = TriMesh::concat(&[
            bar(DVec3::new(-1.0, -1.0, -0.1), DVec3::new(1.0, -0.8, 0.1)),
            bar(DVec3::new(-1.0, 0.8, -0.1), DVec3::new(1.0, 1.0, 0.1)),
            bar(DVec3::new(-1.0, -0.8, -0.1), DVec3::new(-0.8, 0.8, 0.1)),
            bar(DVec3::new(0.8, -0.8, -0.1), DVec3::new(1.0, 0.8, 0.1)),
        ]);
        assert_eq!(loops_of(&frame, 0.05), [1]);
        // Two frames apart: two pieces of a loop each.
        let two = TriMesh::concat(&[frame.clone(), frame.map_positions(|p| p + DVec3::new(3.0, 0.0, 0.0))]);
        assert_eq!(loops_of(&two, 0.05), [1, 1]);
    }

    #[test]
    fn a_torus_has_one_loop_at_a_cell_under_its_tube_radius_and_a_genus_two_solid_two() {
        // A torus of radii 1 and 0.2, 64 × 16 quads.
        let torus = |at: DVec3| TriMesh::torus(1.0, 0.2, 64, 16).map_positions(|p| p + at);
        assert_eq!(loops_of(&torus(DVec3::ZERO), 0.14), [1]);
        // Two tori overlapping: one solid of genus 2.
        let two = TriMesh::concat(&[torus(DVec3::ZERO), torus(DVec3::new(1.9, 0.0, 0.0))]);
        assert_eq!(loops_of(&two, 0.14), [2]);
    }

    #[test]
    fn a_hollow_box_counts_its_cavity_not_a_loop() {
        let outer = TriMesh::cuboid(DVec3::ONE);
        let inner = TriMesh::cuboid(DVec3::splat(0.5));
        let mut inner_tris = inner.triangles().to_vec();
        for t in &mut inner_tris {
            t.swap(1, 2);
        }
        let inner =
            TriMesh::new(inner.positions().to_vec(), inner_tris.iter().map(|t| t.map(u64::from)).collect()).unwrap().0;
        let hollow = TriMesh::concat(&[outer, inner]);
        let inside = InsideTest::new(&hollow);
        let (lo, hi) = hollow.bounds();
        let pieces = SolidGrid::new(hollow.positions(), hollow.triangles(), &inside, lo, hi, 0.1)
            .pieces(&[DVec3::ZERO, DVec3::new(0.75, 0.0, 0.0)]);
        assert_eq!(pieces.len(), 1);
        assert_eq!((pieces[0].loops, pieces[0].cavities), (0, 1));
        // The centre is in the cavity, beside no filled cell; the wall's
        // middle is in the piece.
        assert_eq!(pieces[0].probes, [1]);
    }

    #[test]
    fn a_plate_thinner_than_a_cell_is_one_piece_without_loops() {
        // Tilted against the grid, a plate a fraction of a cell thick has
        // cell centres between its faces in a pattern full of holes; read
        // as they fall, they are lace whose every hole is a loop.
        let turn = glam::DQuat::from_euler(glam::EulerRot::XYZ, 0.31, 0.47, 0.12);
        for thickness in [0.2, 0.5, 0.8] {
            let cell = 0.05;
            let plate = TriMesh::cuboid(DVec3::new(0.8, 0.6, 0.5 * thickness * cell)).map_positions(|p| turn * p);
            let pieces = loops_of(&plate, cell);
            assert_eq!(pieces, [0], "a plate {thickness} cells thick");
        }
    }

    #[test]
    fn the_euler_table_counts_one_for_a_single_cube_and_a_solid_block() {
        let t = euler_table();
        // A lone cube: each of its 8 vertices sees one cell, and they add
        // up to χ = 1.
        assert_eq!((0..8).map(|b| t[1 << b]).sum::<i64>(), 8);
        // Any vertex inside a solid block sees all eight: it adds nothing.
        assert_eq!(t[255], 0);
    }
}
