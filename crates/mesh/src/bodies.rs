//! Bodies: the connected parts of the solid, not of the surface.
//!
//! A mesh's connected components are not what a user counts as parts. Two
//! shells that pass through each other (a CAD export, a model built from
//! overlapping primitives) are one solid; so are two that touch. Separate
//! bones are separate. Here two components are one body when a vertex of
//! one lies inside the other by its winding number ([`crate::inside`]) or
//! on its surface (within [`TOUCH`]), and a vertex inside is *buried*: it
//! is inside the solid, not on its boundary, so it says nothing about
//! where the surface of the solid is.
//!
//! Only components whose bounding boxes overlap are tested against each
//! other, each against a winding tree of the other alone, so a mesh of one
//! component (the usual case) costs nothing and a scene of many separate
//! parts little.

use crate::inside::InsideTest;
use crate::union_find::find;
use crate::{Components, TriMesh};
use glam::DVec3;
use rayon::prelude::*;

/// A vertex whose winding number with respect to another component exceeds
/// this is inside that component. Below ½, so that parts which only touch
/// (a vertex on the other's surface, winding ½) count as one body; well
/// above the tree's error (a few thousandths) and the few hundredths by
/// which a vertex just outside a coarse neighbour can read.
pub const INSIDE_OTHER: f64 = 0.4;

/// Parts whose surfaces come within this share of the mesh's diagonal
/// touch: one body. CAD parts that meet face to face share the plane to
/// the rounding of their coordinates (written with 6 to 9 digits); parts
/// that a user counts as separate (bones, the pieces of a scene) stand
/// far more than this apart.
pub const TOUCH: f64 = 1e-5;

/// A triangle whose two sides both have a winding number above this is
/// part of a wall inside the solid. Across a face the winding number steps
/// by one: from 1 to 0 across the solid's boundary, from 1½ to ½ across a
/// wall that parts the inside of one shell (a CAD model's partition
/// between two regions, left when two touching boxes are merged). Just
/// outside a boundary face beside the edge where a wall meets it, the wall
/// adds up to about a quarter (it fills a quarter of the view), so the
/// bar sits between that and the wall's ½.
pub const WALL_SIDE: f64 = 0.4;

/// The triangles of walls inside the solid (see [`WALL_SIDE`]), and their
/// vertices marked as buried but for those on the edges where a wall meets
/// the rest of the surface, which are on the boundary too. Such a wall meets
/// the surface along edges of three or more triangles (`edges` =
/// [`crate::EdgeTopology::of`] the mesh), so a mesh without one is not
/// looked at; empty then. Edges of four count: two shells welded where
/// they touch (a post under a bar, their contact faces on one another)
/// meet there. `solid`: the triangles whose winding numbers are asked,
/// `mesh`'s or a coarser mesh's of the same surface.
fn internal_walls(mesh: &TriMesh, edges: &crate::EdgeTopology, solid: &[[u32; 3]], buried: &mut [bool]) -> Vec<bool> {
    if edges.n_nonmanifold() == 0 {
        return Vec::new();
    }
    let mut on_fold = vec![false; mesh.n_vertices()];
    for (e, &c) in edges.edges.iter().zip(&edges.face_count) {
        if c > 2 {
            on_fold[e[0] as usize] = true;
            on_fold[e[1] as usize] = true;
        }
    }
    let pos = mesh.positions();
    // Probes a quarter of an edge off each face's centroid: well within
    // the exact near field of the winding tree, and short of the next face.
    let off = 0.25 * mesh.mean_edge_length();
    let probes: Vec<DVec3> = mesh
        .triangles()
        .iter()
        .flat_map(|t| {
            let [a, b, c] = t.map(|v| pos[v as usize]);
            let (centre, n) = ((a + b + c) / 3.0, (b - a).cross(c - a).normalize_or_zero());
            [centre + off * n, centre - off * n]
        })
        .collect();
    let w = InsideTest::of_triangles(pos, solid).windings(&probes);
    let wall: Vec<bool> = w.chunks(2).map(|s| s[0] > WALL_SIDE && s[1] > WALL_SIDE).collect();
    for (t, _) in mesh.triangles().iter().zip(&wall).filter(|(_, &w)| w) {
        for &v in t {
            if !on_fold[v as usize] {
                buried[v as usize] = true;
            }
        }
    }
    if wall.iter().any(|&w| w) {
        wall
    } else {
        Vec::new()
    }
}

/// The bodies of a mesh.
#[derive(Clone, Debug)]
pub struct Bodies {
    /// Body of each vertex; `u32::MAX` for a vertex on no triangle.
    pub vertex_body: Vec<u32>,
    /// Body of each mesh component.
    pub of_component: Vec<u32>,
    /// Number of bodies.
    pub count: usize,
    /// Whether each vertex lies inside the solid rather than on its
    /// boundary: inside another component of its body, or on a wall
    /// inside its own ([`WALL_SIDE`]).
    pub buried: Vec<bool>,
    /// Components in each body.
    pub n_components: Vec<usize>,
    /// Whether each triangle is part of a wall inside the solid; empty
    /// when none is.
    pub wall: Vec<bool>,
    /// Pairs of vertices `[a, b]` (`a < b`) of different components that
    /// are neighbours on the solid's surface though no mesh edge joins
    /// them: where a part enters another, each vertex on the rim of its
    /// buried region with the nearest unburied vertex of the part it
    /// enters. A union's surface is its parts' exposed pieces glued along
    /// the curves where they cross, and these pairs stand for the glue: a
    /// limb modelled as a separate shell pushed into a body is joined to
    /// the body wherever a welded one would be by its mesh edges.
    pub seams: Vec<[u32; 2]>,
    /// For each buried vertex, the component of another part that holds
    /// it deepest; `u32::MAX` for the others (and for a wall's vertices,
    /// held by their own component). Empty when nothing is held.
    pub holder: Vec<u32>,
    /// Whether each body is an open sheet that bounds no solid (see
    /// [`open_parts`]): a mask, a chair's seat modelled as one quad. It has
    /// no curve skeleton, and its surface is no boundary of any other
    /// body's solid.
    pub sheet: Vec<bool>,
}

impl Bodies {
    /// The solid's own surface: `mesh` (the mesh these bodies are of)
    /// without the triangles all of whose vertices are buried, which lie
    /// inside another part, and without the walls inside it. `None` when
    /// nothing is buried (the surface is the mesh).
    pub fn solid_surface(&self, mesh: &TriMesh) -> Option<TriMesh> {
        if self.n_buried() == 0 {
            return None;
        }
        let tris: Vec<[u64; 3]> = mesh
            .triangles()
            .iter()
            .enumerate()
            .filter(|(i, t)| {
                !t.iter().all(|&v| self.buried[v as usize]) && !self.wall.get(*i).copied().unwrap_or(false)
            })
            .map(|(_, t)| t)
            .map(|t| t.map(u64::from))
            .collect();
        TriMesh::new(mesh.positions().to_vec(), tris).ok().map(|m| m.0)
    }

    /// Finds the bodies of `mesh`, whose components are `comps`. Labels
    /// are in order of each body's lowest component, so deterministic.
    pub fn of(mesh: &TriMesh, comps: &Components) -> Self {
        Self::of_with_edges(mesh, comps, &crate::EdgeTopology::of(mesh), None)
    }

    /// [`Bodies::of`] with the mesh's edges (`edges` =
    /// [`crate::EdgeTopology::of`] `mesh`) already at hand, and, where
    /// `mesh` is a split of a coarser mesh over a prefix of its vertices
    /// ([`crate::CubeMesh::coarse`]), the coarser triangles: the same
    /// surface, so the same winding numbers, from fewer triangles.
    pub fn of_with_edges(
        mesh: &TriMesh,
        comps: &Components,
        edges: &crate::EdgeTopology,
        coarse: Option<&[[u32; 3]]>,
    ) -> Self {
        let solid_triangles = coarse.unwrap_or(mesh.triangles());
        let n = mesh.n_vertices();
        let nc = comps.count;
        let open = open_parts(mesh, comps, edges, solid_triangles);
        let mut buried = vec![false; n];
        let mut parent: Vec<u32> = (0..nc as u32).collect();
        let mut holder = vec![u32::MAX; n];
        let mut seams = Vec::new();
        if nc > 1 {
            let pos = mesh.positions();
            let mut tris_of: Vec<Vec<[u32; 3]>> = vec![Vec::new(); nc];
            for t in solid_triangles {
                tris_of[comps.vertex_label[t[0] as usize] as usize].push(*t);
            }
            let mut verts_of: Vec<Vec<u32>> = vec![Vec::new(); nc];
            let mut bbox = vec![(DVec3::INFINITY, DVec3::NEG_INFINITY); nc];
            for (v, &c) in comps.vertex_label.iter().enumerate() {
                if c != u32::MAX {
                    verts_of[c as usize].push(v as u32);
                    let b = &mut bbox[c as usize];
                    *b = (b.0.min(pos[v]), b.1.max(pos[v]));
                }
            }
            // The winding number of every other component at each vertex,
            // summed: a cavity's wall reads 1 from its shell, a vertex
            // inside a cavity reads 1 − 1 = 0.
            let mut others_winding = vec![0.0f64; n];
            let touch = TOUCH * mesh.diagonal();
            let mut touched: Vec<(u32, u32, f64)> = Vec::new();
            // Boxes grown by the touch distance: parts meeting face to
            // face may stand a rounding apart.
            for b in &mut bbox {
                *b = (b.0 - DVec3::splat(touch), b.1 + DVec3::splat(touch));
            }
            // A sheet that bounds nothing holds and touches nothing.
            let lone = |c: usize| open.as_ref().is_some_and(|o| o.lone[c]);
            for (d, others) in overlapping_boxes(&bbox).into_iter().enumerate() {
                if others.is_empty() || lone(d) {
                    continue;
                }
                let (lo, hi) = bbox[d];
                let test = InsideTest::of_triangles(pos, &tris_of[d]);
                // The parts' vertices outside this one, for the touch test
                // below, which indexes this part's surface once.
                let mut outside: Vec<(usize, Vec<DVec3>)> = Vec::new();
                for c in others.into_iter().filter(|&c| !lone(c)) {
                    let cand: Vec<u32> = verts_of[c]
                        .iter()
                        .copied()
                        .filter(|&v| {
                            let p = pos[v as usize];
                            p.cmpge(lo).all() && p.cmple(hi).all()
                        })
                        .collect();
                    let pts: Vec<DVec3> = cand.iter().map(|&v| pos[v as usize]).collect();
                    let mut on_surface = Vec::new();
                    for ((&v, w), &p) in cand.iter().zip(test.windings(&pts)).zip(&pts) {
                        others_winding[v as usize] += w;
                        if w.abs() > INSIDE_OTHER {
                            touched.push((v, d as u32, w));
                        } else {
                            on_surface.push(p);
                        }
                    }
                    if !on_surface.is_empty() {
                        outside.push((c, on_surface));
                    }
                }
                // A vertex exactly on the other's face reads ½ only in
                // exact arithmetic: on a face's edge or in its plane the
                // solid angle of the face under it is 0 or 2π by the
                // rounding, so it can read 0. Parts that meet face to face
                // (a leg under a seat) are found by distance instead.
                outside.retain(|&(c, _)| find(&mut parent, c as u32) != find(&mut parent, d as u32));
                if let Some(own) = (!outside.is_empty()).then(|| mesh.part(&tris_of[d]).0).flatten() {
                    let dist = crate::spatial::SurfaceDistance::new(&own);
                    for (c, on_surface) in outside {
                        if on_surface.par_iter().any(|&p| dist.distance(p) <= touch) {
                            let (a, b) = (find(&mut parent, c as u32), find(&mut parent, d as u32));
                            parent[a.max(b) as usize] = a.min(b);
                        }
                    }
                }
            }
            // A component facing inward (negative volume: a cavity's
            // wall, as `TriMesh::orient_outward` leaves it inside its
            // shell) has the solid on its back: its vertex is buried only
            // where the others hold it more than one deep.
            let mut tri_ids: Vec<Vec<usize>> = vec![Vec::new(); nc];
            for (t, &c) in comps.triangle_label.iter().enumerate() {
                tri_ids[c as usize].push(t);
            }
            let inward: Vec<bool> =
                tri_ids.into_iter().map(|ids| mesh.signed_volume_of(ids.into_iter()) < 0.0).collect();
            for (v, &w) in others_winding.iter().enumerate() {
                let c = comps.vertex_label[v];
                if c != u32::MAX {
                    buried[v] = w > INSIDE_OTHER + if inward[c as usize] { 1.0 } else { 0.0 };
                }
            }
            // A vertex in the solid of the others joins its component to
            // each part that holds it; one inside a cavity of its shell
            // (the sum below ½) joins none.
            // The part holding each buried vertex deepest.
            let mut deepest = vec![0.0f64; n];
            for &(v, d, w) in &touched {
                if buried[v as usize] && w > deepest[v as usize] {
                    (deepest[v as usize], holder[v as usize]) = (w, d);
                }
            }
            for (v, d, _) in touched {
                if others_winding[v as usize] > INSIDE_OTHER {
                    let c = comps.vertex_label[v as usize];
                    let (a, b) = (find(&mut parent, c), find(&mut parent, d));
                    parent[a.max(b) as usize] = a.min(b);
                }
            }
        }
        if let Some(open) = &open {
            open.join(&mut parent);
        }
        if holder.iter().any(|&h| h != u32::MAX) {
            seams = seams_of(mesh, comps, &buried, &holder);
        } else {
            holder = Vec::new();
        }
        let wall = internal_walls(mesh, edges, solid_triangles, &mut buried);
        let mut label_of_root = vec![u32::MAX; nc];
        let mut of_component = vec![0u32; nc];
        let mut n_components = Vec::new();
        for (c, label) in of_component.iter_mut().enumerate() {
            let r = find(&mut parent, c as u32) as usize;
            if label_of_root[r] == u32::MAX {
                label_of_root[r] = n_components.len() as u32;
                n_components.push(0);
            }
            *label = label_of_root[r];
            n_components[label_of_root[r] as usize] += 1;
        }
        let vertex_body = comps
            .vertex_label
            .iter()
            .map(|&c| if c == u32::MAX { u32::MAX } else { of_component[c as usize] })
            .collect();
        let mut sheet = vec![open.is_some(); n_components.len()];
        for (c, &b) in of_component.iter().enumerate() {
            sheet[b as usize] &= open.as_ref().is_some_and(|o| o.lone[c]);
        }
        Self { vertex_body, of_component, count: n_components.len(), buried, n_components, wall, seams, holder, sheet }
    }

    /// Whether vertex `v` is on a body that is a lone sheet ([`Bodies::sheet`]).
    pub fn on_sheet(&self, v: usize) -> bool {
        self.vertex_body.get(v).is_some_and(|&b| self.sheet.get(b as usize) == Some(&true))
    }

    /// Vertices inside the solid rather than on its boundary.
    pub fn n_buried(&self) -> usize {
        self.buried.iter().filter(|&&b| b).count()
    }
}

/// Cells of the grid that groups open parts, along the mesh's diagonal.
/// The grid tells which parts bound one piece of solid, not its shape: a
/// piece thinner than a cell or two may fall apart, which leaves its
/// panels as separate bodies, as they were without the grid.
pub const OPEN_GRID_CELLS: f64 = 128.0;

/// An open part's side bounds solid where the winding number a cell and a
/// half behind its faces exceeds this on at least half of them. Behind a
/// panel of a closed box the solid reads about 1, less a gap's share;
/// beside a lone flat sheet at most ½, and in the corner of two sheets
/// meeting at a right angle (a seat and its back as two quads) at most ¾,
/// approached only toward the corner.
pub const PANEL_WINDING: f64 = 0.75;

/// Faces of each part whose sides are probed for the solid behind them.
const OPEN_PROBES_PER_PART: usize = 48;

/// The open parts of a mesh (components with boundary edges that capping
/// left open, [`crate::cap::SHEET_SHARE`]), which of them bound solid
/// (panels) and which bound none (lone sheets), and the pieces of solid the
/// panels bound.
///
/// A model built of open panels (a box of six unwelded faces, a car's body
/// panels, a CAD export's patches that meet a rounding apart) bounds a
/// solid by its winding number though no part does alone: no panel holds
/// another's vertices, and none touches the next. Each panel as a body of
/// its own would have a box that is its own plane, and every ascent,
/// climbing off it into the solid, would end outside that box. So the
/// solid of the whole mesh is put on a grid ([`crate::voxel::SolidGrid`],
/// [`OPEN_GRID_CELLS`] along the diagonal), each part is probed a cell and
/// a half off some of its faces (both sides of an open part, behind a
/// closed one), and a panel joins every part probed in the same piece of
/// solid ([`OpenParts::join`]). Closed parts are never joined to each
/// other this way: their contact is decided exactly, and two bones a cell
/// apart stay two.
struct OpenParts {
    /// Per component: open and bounding no solid ([`PANEL_WINDING`]).
    lone: Vec<bool>,
    /// Per piece of solid, the components probed in it (at least one a panel).
    groups: Vec<Vec<u32>>,
}

impl OpenParts {
    /// Joins each group's components.
    fn join(&self, parent: &mut [u32]) {
        for g in &self.groups {
            for &c in &g[1..] {
                let (a, b) = (find(parent, g[0]), find(parent, c));
                parent[a.max(b) as usize] = a.min(b);
            }
        }
    }
}

/// [`OpenParts`] of `mesh`; `None` when every part is closed.
fn open_parts(
    mesh: &TriMesh,
    comps: &Components,
    edges: &crate::EdgeTopology,
    solid_triangles: &[[u32; 3]],
) -> Option<OpenParts> {
    let nc = comps.count;
    let mut open = vec![false; nc];
    for (e, &c) in edges.edges.iter().zip(&edges.face_count) {
        if c == 1 {
            open[comps.vertex_label[e[0] as usize] as usize] = true;
        }
    }
    if !open.iter().any(|&o| o) {
        return None;
    }
    let pos = mesh.positions();
    let cell = mesh.diagonal() / OPEN_GRID_CELLS;
    let test = InsideTest::of_triangles(pos, solid_triangles);
    let mut faces_of: Vec<Vec<usize>> = vec![Vec::new(); nc];
    for (t, &c) in comps.triangle_label.iter().enumerate() {
        faces_of[c as usize].push(t);
    }
    // Probes: (component, side), side 0 behind the faces, 1 in front.
    let (mut probes, mut whose) = (Vec::new(), Vec::new());
    for (c, faces) in faces_of.iter().enumerate() {
        let stride = faces.len().div_ceil(OPEN_PROBES_PER_PART).max(1);
        for &t in faces.iter().step_by(stride) {
            let [a, b, d] = mesh.triangles()[t].map(|v| pos[v as usize]);
            let n = (b - a).cross(d - a).normalize_or_zero();
            let centre = (a + b + d) / 3.0;
            for side in 0..1 + usize::from(open[c]) {
                probes.push(centre + if side == 0 { -1.5 } else { 1.5 } * cell * n);
                whose.push((c, side));
            }
        }
    }
    let w = test.windings(&probes);
    let mut count = vec![[(0usize, 0usize); 2]; nc];
    for (&(c, side), &w) in whose.iter().zip(&w) {
        let k = &mut count[c][side];
        (k.0, k.1) = (k.0 + 1, k.1 + usize::from(w > PANEL_WINDING));
    }
    let bounds = |c: usize, side: usize| count[c][side].0 > 0 && 2 * count[c][side].1 >= count[c][side].0;
    let lone: Vec<bool> = (0..nc).map(|c| open[c] && !bounds(c, 0) && !bounds(c, 1)).collect();
    let mut groups = Vec::new();
    if (0..nc).any(|c| open[c] && !lone[c]) && nc > 1 {
        let (lo, hi) = mesh.bounds();
        let grid = crate::voxel::SolidGrid::new(pos, solid_triangles, &test, lo, hi, cell);
        // Only probes in solid: a panel's outer side reads 0, a closed
        // part's inside 1.
        let solid_probe = |i: usize| {
            let (c, side) = whose[i];
            !lone[c] && w[i] > if open[c] { PANEL_WINDING } else { 0.5 } && (!open[c] || bounds(c, side))
        };
        let kept: Vec<usize> = (0..probes.len()).filter(|&i| solid_probe(i)).collect();
        let at: Vec<DVec3> = kept.iter().map(|&i| probes[i]).collect();
        for piece in grid.pieces(&at) {
            let mut parts: Vec<u32> = piece.probes.iter().map(|&p| whose[kept[p]].0 as u32).collect();
            parts.sort_unstable();
            parts.dedup();
            if parts.len() > 1 && parts.iter().any(|&c| open[c as usize]) {
                groups.push(parts);
            }
        }
    }
    Some(OpenParts { lone, groups })
}

/// The seams of [`Bodies::seams`]: each unburied vertex on a mesh edge to
/// a buried one (`holder` the part holding that one) paired with the
/// nearest unburied vertex of the holder, deduplicated and sorted.
fn seams_of(mesh: &TriMesh, comps: &Components, buried: &[bool], holder: &[u32]) -> Vec<[u32; 2]> {
    let mut rim: Vec<(u32, u32)> = Vec::new();
    for t in mesh.triangles() {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            for (u, v) in [(a, b), (b, a)] {
                if !buried[u as usize] && buried[v as usize] && holder[v as usize] != u32::MAX {
                    rim.push((holder[v as usize], u));
                }
            }
        }
    }
    rim.sort_unstable();
    rim.dedup();
    let pos = mesh.positions();
    let mut exposed_of: Vec<Vec<u32>> = vec![Vec::new(); comps.count];
    let mut needed = vec![false; comps.count];
    for &(d, _) in &rim {
        needed[d as usize] = true;
    }
    for (v, &c) in comps.vertex_label.iter().enumerate() {
        if c != u32::MAX && needed[c as usize] && !buried[v] {
            exposed_of[c as usize].push(v as u32);
        }
    }
    let mut seams: Vec<[u32; 2]> = rim
        .chunk_by(|x, y| x.0 == y.0)
        .flat_map(|group| {
            let exposed = &exposed_of[group[0].0 as usize];
            let index = crate::spatial::PointIndex::new(&exposed.iter().map(|&v| pos[v as usize]).collect::<Vec<_>>());
            group
                .iter()
                .filter_map(|&(_, u)| index.nearest(pos[u as usize]).map(|(k, _)| (u, exposed[k])))
                .map(|(u, w)| [u.min(w), u.max(w)])
                .collect::<Vec<_>>()
        })
        .collect();
    seams.sort_unstable();
    seams.dedup();
    seams
}

/// For each component, the other components whose boxes overlap its box,
/// ascending. A sweep along x: the boxes sorted by their low x, each
/// compared with those whose low x is not past its high x.
pub(crate) fn overlapping_boxes(bbox: &[(DVec3, DVec3)]) -> Vec<Vec<usize>> {
    let mut order: Vec<usize> = (0..bbox.len()).collect();
    order.sort_by(|&a, &b| bbox[a].0.x.total_cmp(&bbox[b].0.x).then(a.cmp(&b)));
    let pairs: Vec<(usize, usize)> = order
        .par_iter()
        .enumerate()
        .flat_map_iter(|(k, &a)| {
            let order = &order;
            order[k + 1..]
                .iter()
                .take_while(move |&&b| bbox[b].0.x <= bbox[a].1.x)
                .filter(move |&&b| bbox[a].0.cmple(bbox[b].1).all() && bbox[b].0.cmple(bbox[a].1).all())
                .map(move |&b| (a, b))
        })
        .collect();
    let mut out = vec![Vec::new(); bbox.len()];
    for (a, b) in pairs {
        out[a].push(b);
        out[b].push(a);
    }
    for o in &mut out {
        o.sort_unstable();
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn join(parts: &[TriMesh]) -> TriMesh {
        let (mut pos, mut tris) = (Vec::new(), Vec::new());
        for m in parts {
            let base = pos.len() as u64;
            pos.extend_from_slice(m.positions());
            tris.extend(m.triangles().iter().map(|t| t.map(|v| base + u64::from(v))));
        }
        TriMesh::new(pos, tris).unwrap().0
    }

    fn boxed(half: DVec3, at: DVec3) -> TriMesh {
        // Split so that the overlap has vertices in it, as the method's
        // resampling gives.
        crate::refine::split_long_edges(&TriMesh::cuboid(half), 0.2).map_positions(|p| p + at)
    }

    #[test]
    fn a_part_pushed_into_another_is_seamed_to_it_along_the_crossing() {
        // A thin bar pushed half into a thicker box from its +x face.
        let mesh = join(&[
            boxed(DVec3::new(0.5, 0.5, 0.5), DVec3::ZERO),
            boxed(DVec3::new(0.6, 0.12, 0.12), DVec3::new(0.8, 0.03, 0.02)),
        ]);
        let comps = Components::of(&mesh);
        let bodies = Bodies::of(&mesh, &comps);
        assert_eq!(bodies.count, 1);
        assert!(!bodies.seams.is_empty());
        let pos = mesh.positions();
        for &[a, b] in &bodies.seams {
            let (ca, cb) = (comps.vertex_label[a as usize], comps.vertex_label[b as usize]);
            assert_ne!(ca, cb, "a seam joins two parts");
            assert!(!bodies.buried[a as usize] && !bodies.buried[b as usize], "both ends on the solid's surface");
            // Both ends near the face x = 0.5 the bar crosses, within an
            // edge of it.
            for p in [pos[a as usize], pos[b as usize]] {
                assert!((p.x - 0.5).abs() <= 0.21, "{p} is not at the crossing");
            }
        }
        for (v, &h) in bodies.holder.iter().enumerate() {
            assert_eq!(h != u32::MAX, bodies.buried[v], "a buried vertex has its holder, an exposed one none");
        }
        // Apart, nothing is held and nothing is seamed.
        let apart = join(&[
            boxed(DVec3::new(0.5, 0.5, 0.5), DVec3::ZERO),
            boxed(DVec3::new(0.6, 0.12, 0.12), DVec3::new(2.0, 0.0, 0.0)),
        ]);
        let b = Bodies::of(&apart, &Components::of(&apart));
        assert!(b.seams.is_empty() && b.holder.is_empty());
    }

    #[test]
    fn overlapping_shells_are_one_body_and_separate_ones_are_not() {
        // Halves chosen so that no vertex lies on another box's face, where
        // the winding is ½ and either answer would be right.
        let long = DVec3::new(1.0, 0.15, 0.15);
        let mesh = join(&[
            boxed(long, DVec3::ZERO),
            boxed(DVec3::new(0.25, 1.0, 0.25), DVec3::ZERO),
            boxed(long, DVec3::new(0.0, 3.0, 0.0)),
            // Inside the first box's end, wholly: one body with it.
            boxed(DVec3::splat(0.1), DVec3::new(0.8, 0.0, 0.0)),
            // Near the first, apart from it.
            boxed(DVec3::splat(0.1), DVec3::new(1.25, 0.35, 0.0)),
        ]);
        let comps = Components::of(&mesh);
        assert_eq!(comps.count, 5);
        let bodies = Bodies::of(&mesh, &comps);
        assert_eq!(bodies.count, 3);
        assert_eq!(bodies.of_component, [0, 0, 1, 0, 2]);
        assert_eq!(bodies.n_components, [3, 1, 1]);
        // Buried: the parts of each crossing bar inside the other, and the
        // whole small box inside the first.
        let pos = mesh.positions();
        for (v, &b) in bodies.buried.iter().enumerate() {
            let p = pos[v];
            let c = comps.vertex_label[v];
            let strictly = |h: DVec3| p.abs().cmplt(h).all();
            let closed = |h: DVec3| p.abs().cmple(h).all();
            let (first, second) = (long, DVec3::new(0.25, 1.0, 0.25));
            let other = match c {
                0 => Some(second),
                1 | 3 => Some(first),
                _ => None,
            };
            // On the other's surface (winding ½) either answer is right.
            if other.is_some_and(|h| closed(h) && !strictly(h)) {
                continue;
            }
            let want = other.is_some_and(strictly);
            assert_eq!(b, want, "vertex {v} at {p} of component {c}");
        }
    }

    #[test]
    fn one_component_is_one_body_with_nothing_buried() {
        let mesh = boxed(DVec3::ONE, DVec3::ZERO);
        let bodies = Bodies::of(&mesh, &Components::of(&mesh));
        assert_eq!((bodies.count, bodies.n_buried()), (1, 0));
    }

    #[test]
    fn parts_that_only_touch_face_to_face_are_one_body() {
        // A seat on four legs, 8-vertex boxes that meet face to face (no
        // part enters another) with coordinates as a CAD export writes
        // them, and a box a hair under the seat, a body of its own. The
        // seat's triangles run its bottom face's diagonal under two legs'
        // corners, where the winding number is 0 or ½ by the rounding.
        let h = 0.449_999_99;
        let seat: Vec<DVec3> = (0..8)
            .map(|i| {
                DVec3::new(
                    if i & 4 == 0 { -h } else { h },
                    if i & 2 == 0 { -h } else { h },
                    if i & 1 == 0 { -0.03 } else { 0.03 },
                )
            })
            .collect();
        let seat_tris: [[u64; 3]; 12] = [
            [1, 0, 4],
            [2, 4, 0],
            [1, 3, 0],
            [3, 1, 5],
            [3, 2, 0],
            [3, 7, 2],
            [5, 4, 6],
            [5, 1, 4],
            [6, 4, 2],
            [7, 6, 2],
            [7, 3, 5],
            [7, 5, 6],
        ];
        let mut parts = vec![TriMesh::new(seat, seat_tris.to_vec()).unwrap().0];
        // Corners exactly at `lo` and `hi`, as the file has them.
        let leg = TriMesh::box_between;
        let (a, b) = (0.430_000_01, 0.37);
        for (sx, sy) in [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)] {
            let (x0, x1) = if sx < 0.0 { (-a, -b) } else { (b, a) };
            let (y0, y1) = if sy < 0.0 { (-a, -b) } else { (b, a) };
            parts.push(leg(DVec3::new(x0, y0, -0.829_999_98), DVec3::new(x1, y1, -0.03)));
        }
        parts.push(leg(DVec3::new(-0.1, -0.1, -0.5), DVec3::new(0.1, 0.1, -0.0301)));
        let mesh = TriMesh::concat(&parts);
        let comps = Components::of(&mesh);
        assert_eq!(comps.count, 6);
        let bodies = Bodies::of(&mesh, &comps);
        assert_eq!(bodies.of_component, [0, 0, 0, 0, 0, 1]);
    }

    /// A box's six faces as separate open panels, each drawn toward its
    /// own centre by `gap` of its size.
    fn box_panels(gap: f64) -> TriMesh {
        let cube = boxed(DVec3::new(1.0, 0.5, 0.25), DVec3::ZERO);
        let pos = cube.positions();
        let mut faces: Vec<Vec<[u32; 3]>> = vec![Vec::new(); 6];
        for t in cube.triangles() {
            let [a, b, c] = t.map(|v| pos[v as usize]);
            let n = (b - a).cross(c - a);
            let axis = n.abs().max_position();
            faces[2 * axis + usize::from(n[axis] > 0.0)].push(*t);
        }
        let panels: Vec<TriMesh> = faces
            .iter()
            .map(|f| {
                let p = cube.part(f).0.unwrap();
                let centre = p.positions().iter().sum::<DVec3>() / p.n_vertices() as f64;
                p.map_positions(|q| centre + (q - centre) * (1.0 - gap))
            })
            .collect();
        TriMesh::concat(&panels)
    }

    #[test]
    fn open_panels_that_close_a_box_between_them_are_one_body() {
        // 0.4% apart: no panel holds or touches another.
        let mesh = box_panels(0.004);
        let comps = Components::of(&mesh);
        assert_eq!(comps.count, 6);
        let bodies = Bodies::of(&mesh, &comps);
        assert_eq!(bodies.count, 1, "{:?}", bodies.of_component);
        assert_eq!(bodies.sheet, [false]);
        assert_eq!(bodies.n_buried(), 0);
    }

    #[test]
    fn a_single_quad_on_a_box_is_a_sheet_and_joins_nothing() {
        // A seat modelled as one quad, the box's top face in its plane and
        // under it: touching, but a sheet bounds no solid to share.
        let quad = TriMesh::new(
            vec![
                DVec3::new(-1.0, -1.0, 0.25),
                DVec3::new(1.0, -1.0, 0.25),
                DVec3::new(1.0, 1.0, 0.25),
                DVec3::new(-1.0, 1.0, 0.25),
            ],
            vec![[0, 1, 2], [0, 2, 3]],
        )
        .unwrap()
        .0;
        let mesh = join(&[boxed(DVec3::new(0.25, 0.25, 0.25), DVec3::ZERO), quad.clone()]);
        let comps = Components::of(&mesh);
        let bodies = Bodies::of(&mesh, &comps);
        assert_eq!(bodies.count, 2);
        assert_eq!(bodies.sheet, [false, true]);
        // And alone it is a sheet too.
        assert_eq!(Bodies::of(&quad, &Components::of(&quad)).sheet, [true]);
    }
}
