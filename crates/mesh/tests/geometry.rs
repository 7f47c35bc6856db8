//! Normals, orientation and topology of meshes built in code.

mod common;

use common::{cube, icosphere, torus, volume};
use glam::DVec3;
use rbfskel_mesh::TriMesh;

#[test]
fn sphere_vertex_normals_point_radially() {
    let m = icosphere(3);
    for (p, n) in m.positions().iter().zip(m.vertex_normals()) {
        assert!(n.dot(p.normalize()) > 0.99, "normal {n} at {p}");
    }
}

#[test]
fn orient_outward_flips_an_inside_out_mesh() {
    for mut m in [icosphere(2), cube(), torus(24, 12)] {
        let v = volume(&m);
        assert!(v > 0.0);
        m.flip_triangles(|_| true);
        assert!(volume(&m) < 0.0);
        assert_eq!(m.orient_outward(), 1);
        assert!((volume(&m) - v).abs() < 1e-12 * v.abs().max(1.0));
        assert_eq!(m.orient_outward(), 0, "already outward");
    }
}

/// Shells of radius 1, 0.7 and 0.3 about one centre, the middle one facing
/// `middle_in`ward: a hollow ball with a ball loose in its cavity.
fn nested_balls(middle_in: bool) -> TriMesh {
    let ball = |r: f64| icosphere(2).map_positions(|p| r * p);
    let (mut pos, mut tris) = (Vec::new(), Vec::new());
    for (k, m) in [ball(1.0), ball(0.7), ball(0.3)].into_iter().enumerate() {
        let base = pos.len() as u64;
        pos.extend_from_slice(m.positions());
        let flip = k == 1 && middle_in;
        tris.extend(m.triangles().iter().map(|t| {
            let t = t.map(|v| base + u64::from(v));
            if flip {
                [t[0], t[2], t[1]]
            } else {
                t
            }
        }));
    }
    TriMesh::new(pos, tris).unwrap().0
}

#[test]
fn orient_outward_keeps_a_cavity_facing_into_it() {
    let hollow = nested_balls(true);
    let mut m = hollow.clone();
    assert_eq!(m.orient_outward(), 0, "a hollow ball with a ball inside is oriented already");
    assert_eq!(m, hollow);
    // Inside out as a whole: every shell flips back.
    m.flip_triangles(|_| true);
    assert_eq!(m.orient_outward(), 3);
    assert_eq!(m, hollow);
    // Only the outermost inside out: it alone is flipped, and the others
    // keep their orientation relative to it.
    let outer = icosphere(2).triangles().len();
    let mut m = hollow.clone();
    m.flip_triangles(|t| t < outer);
    assert_eq!(m.orient_outward(), 3);
    let mut want = hollow.clone();
    want.flip_triangles(|t| t >= outer);
    assert_eq!(m, want, "the contents follow their container");
}

#[test]
fn a_cavity_bounds_the_solid_and_a_ball_in_it_is_a_body_of_its_own() {
    use rbfskel_mesh::bodies::Bodies;
    use rbfskel_mesh::Components;
    let m = nested_balls(true);
    let comps = Components::of(&m);
    let bodies = Bodies::of(&m, &comps);
    assert_eq!(comps.count, 3);
    assert_eq!(bodies.of_component, [0, 0, 1], "the shell's two walls are one body, the loose ball another");
    assert_eq!(bodies.n_buried(), 0, "a cavity's wall is the solid's boundary");
    // Facing out instead, the middle shell is a part inside the outer
    // one: buried, one body with it; the innermost ball, inside both, too.
    let m = nested_balls(false);
    let bodies = Bodies::of(&m, &Components::of(&m));
    assert_eq!(bodies.of_component, [0, 0, 0]);
    let outer = icosphere(2).n_vertices();
    assert!(bodies.buried[outer..].iter().all(|&b| b) && !bodies.buried[..outer].iter().any(|&b| b));
}

#[test]
fn genus_of_sphere_and_torus() {
    let s = icosphere(2).topology();
    assert_eq!((s.genus, s.components, s.closed), (0, 1, true));
    let c = cube().topology();
    assert_eq!((c.genus, c.closed), (0, true));
    let t = torus(24, 12).topology();
    assert_eq!((t.genus, t.components, t.closed), (1, 1, true));
    assert_eq!(t.boundary_edges, 0);
    assert_eq!(t.nonmanifold_edges, 0);
}

/// `m` without the triangles `drop` picks (vertices kept).
fn punched(m: &rbfskel_mesh::TriMesh, drop: impl Fn(usize) -> bool) -> rbfskel_mesh::TriMesh {
    let tris: Vec<[u64; 3]> =
        m.triangles().iter().enumerate().filter(|(i, _)| !drop(*i)).map(|(_, t)| t.map(u64::from)).collect();
    rbfskel_mesh::TriMesh::new(m.positions().to_vec(), tris).expect("valid").0
}

#[test]
fn genus_of_an_open_surface_counts_its_boundary_loops() {
    // Holes punched far apart (one triangle each) leave the genus of the
    // capped surface: χ drops by one per hole and b rises by one.
    let t = torus(24, 12);
    let n = t.triangles().len();
    for holes in [1usize, 3, 7] {
        let step = n / holes;
        let open = punched(&t, |i| i % step == 0 && i / step < holes);
        let top = open.topology();
        assert!(!top.closed);
        assert_eq!(top.genus, 1, "torus with {holes} holes: {top:?}");
    }
    let s = icosphere(2);
    let open = punched(&s, |i| i % 40 == 0);
    assert_eq!(open.topology().genus, 0, "sphere with holes");
}

#[test]
fn holes_are_capped_for_the_genus_however_large() {
    use rbfskel_mesh::{Components, EdgeTopology};
    let capped = |m: &rbfskel_mesh::TriMesh| Components::of(m).capped_genus(m.triangles(), &EdgeTopology::of(m));
    let t = torus(48, 24);
    assert_eq!(capped(&t), [Some(1)]);
    assert_eq!(capped(&punched(&t, |i| i == 5)), [Some(1)]);
    // Half the outer side cut away: a large opening, still one handle.
    let pos = t.positions();
    let outer = |i: usize| {
        t.triangles()[i].iter().all(|&v| pos[v as usize].truncate().length() > 1.1 && pos[v as usize].x > 0.0)
    };
    assert_eq!(capped(&punched(&t, outer)), [Some(1)]);
    // A ring of the tube cut out: the handle is cut through, none is left.
    let ring = |i: usize| t.triangles()[i].iter().all(|&v| pos[v as usize].x > 0.0 && pos[v as usize].y.abs() < 0.2);
    let cut = punched(&t, ring);
    assert!(!cut.topology().closed);
    assert_eq!(capped(&cut), [Some(0)]);
}

/// A scan's dropout: faces missing at random, many of the holes touching
/// others at a single vertex. Each touch is two holes and two fans of the
/// surface at one vertex, not a handle, so the genus stays the torus's
/// and the sphere's.
#[test]
fn holes_touching_at_a_vertex_add_no_handle() {
    // A deterministic scatter: every triangle whose index hashes low.
    // Some patches are left hanging on the rest by single vertices.
    for share in [4, 8, 12] {
        let dropped = |i: usize| (i as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15) >> 58 < share;
        for (what, mesh, genus) in [("torus", torus(48, 24), 1), ("sphere", icosphere(3), 0)] {
            let open = punched(&mesh, dropped);
            let top = open.topology();
            assert!(top.boundary_edges > 100, "{what}, {share}/64 dropped: {top:?}");
            assert_eq!(top.genus, genus, "{what}, {share}/64 dropped: {top:?}");
        }
    }
    // Two triangles of the torus that share only a vertex, both removed.
    let t = torus(48, 24);
    let tris = t.triangles();
    let (i, j) = (0..tris.len())
        .flat_map(|i| (i + 1..tris.len()).map(move |j| (i, j)))
        .find(|&(i, j)| tris[i].iter().filter(|v| tris[j].contains(v)).count() == 1)
        .expect("two triangles touching at a vertex");
    let bow = punched(&t, |k| k == i || k == j);
    let et = rbfskel_mesh::EdgeTopology::of(&bow);
    let e = rbfskel_mesh::Components::of(&bow).euler(bow.triangles(), &et);
    // Split at the shared vertex into its two fans, the surface has one
    // hole, the two triangles' rims joined through the vertex's copies,
    // and one more vertex: still the torus.
    assert_eq!((e[0].boundary_loops, e[0].chi), (1, -1), "{e:?}");
    assert_eq!(e[0].genus(), 1, "{e:?}");
}

#[test]
fn concatenated_meshes_keep_their_vertices_in_order_and_renumber_the_later_triangles() {
    let a = TriMesh::cuboid(DVec3::ONE);
    let b = TriMesh::cuboid(DVec3::splat(0.5)).map_positions(|p| p + DVec3::X * 3.0);
    let both = TriMesh::concat([&a, &b]);
    assert_eq!(both.positions(), [a.positions(), b.positions()].concat().as_slice());
    let shifted: Vec<[u32; 3]> = b.triangles().iter().map(|t| t.map(|v| v + 8)).collect();
    assert_eq!(both.triangles(), [a.triangles(), shifted.as_slice()].concat().as_slice());
    assert_eq!(both.topology().components, 2);
}
