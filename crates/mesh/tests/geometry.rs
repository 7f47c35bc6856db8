//! Normals, orientation and topology of meshes built in code.

mod common;

use common::{cube, icosphere, torus, volume};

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
