//! The normalisation into the cube: a similarity that depends on the shape,
//! not on its orientation, position or scale, nor on isolated vertices; and
//! the degenerate-triangle test at extreme magnitudes.

mod common;

use common::{cube, icosphere, mesh, torus, volume};
use glam::{DMat3, DQuat, DVec3};
use rbfskel_mesh::{InvalidMesh, Normalization, TriMesh};

/// A lopsided blob: distinct principal variances and non-zero third
/// moments, so its frame is determined by the shape alone.
fn blob() -> TriMesh {
    icosphere(2).map_positions(|p| DVec3::new(2.0 * p.x + 0.5 * p.y * p.y, 1.2 * p.y, 0.6 * p.z + 0.3 * p.x * p.x))
}

/// A 3 × 2 × 1 box: distinct variances but symmetric along every axis, so
/// the signs fall to the tie rule.
fn brick() -> TriMesh {
    cube().map_positions(|p| p * DVec3::new(1.5, 1.0, 0.5))
}

fn motions() -> Vec<(DQuat, f64, DVec3)> {
    vec![
        (DQuat::from_axis_angle(DVec3::new(1.0, 2.0, 3.0).normalize(), 0.7), 1.0, DVec3::ZERO),
        (DQuat::from_axis_angle(DVec3::new(-0.3, 0.1, 1.0).normalize(), 2.9), 1e-6, DVec3::new(1e-5, 0.0, -3e-5)),
        (DQuat::from_axis_angle(DVec3::Y, std::f64::consts::PI), 1e6, DVec3::new(1e6, -2e6, 3e6)),
        (DQuat::from_rotation_x(std::f64::consts::FRAC_PI_4) * DQuat::from_rotation_z(0.3), 37.0, DVec3::splat(-5.0)),
    ]
}

fn assert_frame(n: &Normalization) {
    let a = n.axes;
    assert!(a.is_finite() && n.center.is_finite() && n.scale.is_finite() && n.scale > 0.0, "{n:?}");
    assert!((a.transpose() * a).abs_diff_eq(DMat3::IDENTITY, 1e-12), "not orthonormal: {a}");
    assert!((a.determinant() - 1.0).abs() < 1e-12, "not a rotation: {a}");
}

/// Every vertex on a triangle lands in [-1, 1]³, touching ±1 along some axis.
fn assert_fills_cube(m: &TriMesh, n: &Normalization) {
    let c = m.map_positions(|p| n.to_cube(p));
    let (lo, hi) = c.bounds();
    assert!(lo.cmpge(DVec3::splat(-1.0 - 1e-12)).all() && hi.cmple(DVec3::splat(1.0 + 1e-12)).all(), "{lo} {hi}");
    assert!(((hi - lo).max_element() - 2.0).abs() < 1e-12, "{lo} {hi}");
}

#[test]
fn to_cube_and_from_cube_are_inverse() {
    for m in [blob(), brick(), torus(24, 12)] {
        for (q, s, t) in motions() {
            let moved = m.map_positions(|p| q * p * s + t);
            let n = Normalization::of(&moved);
            assert_frame(&n);
            for &p in moved.positions() {
                let back = n.from_cube(n.to_cube(p));
                assert!(back.distance(p) <= 1e-14 * (p.length() + n.scale), "{p} -> {back}");
            }
            for k in -4..=4 {
                let c = DVec3::new(0.3 * k as f64, -0.2, 0.9);
                let back = n.to_cube(n.from_cube(c));
                assert!(back.distance(c) <= 1e-14 * (1.0 + (n.center.length() / n.scale)), "{c} -> {back}");
            }
        }
    }
}

#[test]
fn rotated_moved_and_scaled_meshes_land_on_the_same_cube_coordinates() {
    // The axis-aligned box gave the blob a scale that varied by a quarter
    // with the orientation, and cube coordinates that turned with it.
    for (name, m) in [("blob", blob()), ("brick", brick())] {
        let base = Normalization::of(&m);
        let want = m.map_positions(|p| base.to_cube(p));
        for (q, s, t) in motions() {
            let moved = m.map_positions(|p| q * p * s + t);
            let n = Normalization::of(&moved);
            assert!(
                (n.scale / (base.scale * s) - 1.0).abs() < 1e-12,
                "{name}: scale {} vs {}",
                n.scale,
                base.scale * s
            );
            for (a, &b) in moved.positions().iter().zip(want.positions()) {
                let got = n.to_cube(*a);
                assert!(got.distance(b) < 1e-9, "{name} moved by {q} {s} {t}: {got} vs {b}");
            }
        }
    }
}

#[test]
fn principal_axes_come_by_decreasing_extent_and_keep_faces_outward() {
    let n = Normalization::of(&brick());
    assert_frame(&n);
    let c = brick().map_positions(|p| n.to_cube(p));
    let (lo, hi) = c.bounds();
    let ext = hi - lo;
    assert!((ext - DVec3::new(2.0, 4.0 / 3.0, 2.0 / 3.0)).abs().max_element() < 1e-12, "{ext}");
    for m in [blob(), brick(), torus(24, 12)] {
        let n = Normalization::of(&m);
        let c = m.map_positions(|p| n.to_cube(p));
        assert!(volume(&c) > 0.0, "a reflection turned the faces inward");
        assert_fills_cube(&m, &n);
    }
}

#[test]
fn degenerate_spreads_give_a_valid_frame() {
    // Equal variances (a cube, a sphere), a flat sheet with a round
    // spread, and a sliver of a triangle: any frame is right, but it must be
    // a rotation, finite, and fit the mesh into the cube.
    let v = DVec3::new;
    let square = mesh(vec![v(0., 0., 0.), v(1., 0., 0.), v(1., 1., 0.), v(0., 1., 0.)], &[[0, 1, 2], [0, 2, 3]]);
    let sliver = mesh(vec![v(0., 0., 0.), v(1., 0., 0.), v(2., 1e-12, 0.)], &[[0, 1, 2]]);
    let single = mesh(vec![v(1e6, 1e6, 1e6), v(1e6 + 1.0, 1e6, 1e6), v(1e6, 1e6, 1e6 + 1.0)], &[[0, 1, 2]]);
    for m in [cube(), icosphere(3), square, sliver, single] {
        let n = Normalization::of(&m);
        assert_frame(&n);
        assert_fills_cube(&m, &n);
    }
    assert!(Normalization::of_points(&[]).is_none());
    assert!(Normalization::of_points(&[DVec3::ONE; 3]).is_none());
    assert!(Normalization::of_points(&[DVec3::ZERO, DVec3::new(f64::NAN, 0.0, 0.0)]).is_none());
    // Two points: collinear, still a rotation.
    let n = Normalization::of_points(&[DVec3::ZERO, DVec3::new(1.0, 2.0, 3.0)]).expect("two points");
    assert_frame(&n);
}

#[test]
fn isolated_vertices_do_not_change_the_normalization() {
    // A stray vertex 1e6 away used to shrink the mesh to a point.
    let m = blob();
    let tris: Vec<[u32; 3]> = m.triangles().to_vec();
    let mut pos = m.positions().to_vec();
    pos.push(DVec3::new(1e6, -3e5, 2e6));
    pos.insert(0, DVec3::splat(-7e5));
    let tris: Vec<[u32; 3]> = tris.iter().map(|t| t.map(|i| i + 1)).collect();
    let stray = mesh(pos, &tris);
    assert_eq!(Normalization::of(&stray), Normalization::of(&m));
}

#[test]
fn extreme_coordinates_judge_triangles_by_shape_not_magnitude() {
    let v = DVec3::new;
    let tris = vec![[0u64, 1, 2], [0, 1, 3]];
    for s in [1e-300, 1e-170, 1e-100, 1.0, 1e100, 1e160, 1e300] {
        // Triangle 0 is real; triangle 1 is exactly flat (3 = 2 · 1).
        let pos = vec![v(0., 0., 0.), v(1., 0.5, 0.25) * s, v(0., 1., 0.) * s, v(2., 1., 0.5) * s];
        let (m, dropped) = TriMesh::new(pos, tris.clone()).unwrap_or_else(|e| panic!("scale {s:e}: {e}"));
        assert_eq!((m.triangles().len(), dropped), (1, 1), "scale {s:e}");
    }
    // Coordinates near ±f64::MAX whose differences overflow.
    let big = f64::MAX * 0.9;
    let pos = vec![v(-big, -big, 0.), v(big, -big, 0.), v(0., big, 0.), v(big, big, 0.)];
    let (m, dropped) = TriMesh::new(pos, vec![[0, 1, 2], [0, 3, 3], [0, 1, 1]]).expect("one real triangle");
    assert_eq!((m.triangles().len(), dropped), (1, 2));
    let pos = vec![v(-big, -big, -big), v(0., 0., 0.), v(big, big, big)];
    assert_eq!(TriMesh::new(pos, vec![[0, 1, 2]]), Err(InvalidMesh::AllDegenerate(1)));
}
