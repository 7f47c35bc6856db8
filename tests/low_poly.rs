//! Low-poly solids (issue 14): a box of 8 vertices, an 8-sided cylinder,
//! a triangular prism and a tetrahedron. Their few vertices alone do not
//! sample the surface finely enough for the field; the pipeline splits
//! their long edges (the same surface) and must find the skeleton a user
//! expects, with the vertex map still one entry per input vertex.

use glam::DVec3;
use rbfskel_mesh::TriMesh;
use rbfskel_pipeline::{run, NoProgress, Output, Params};

fn skeletonize(mesh: &TriMesh) -> Output {
    run(mesh, &Params::default(), &NoProgress).expect("a low-poly solid skeletonizes")
}

/// Checks what every solid's skeleton must satisfy and returns it.
fn sane(what: &str, mesh: &TriMesh, out: &Output) {
    let s = out.skeleton.stats();
    assert_eq!((s.components, s.loops), (1, 0), "{what}: {s:?}");
    assert_eq!(out.skeleton.correspondence.len(), mesh.n_vertices(), "{what}: one entry per input vertex");
    assert!(out.skeleton.correspondence.iter().all(Option::is_some), "{what}: every vertex maps to a node");
    let rep = rbfskel_eval::evaluate(mesh, &out.skeleton, rbfskel_eval::EvalParams { n_samples: 2000, seed: 1 }, None);
    assert_eq!(rep.inside.expect("has nodes").fraction, 1.0, "{what}: inside");
}

/// How many of the skeleton's samples (every 0.01) lie within `half` of
/// the middle along x, and the farthest of them from the x axis.
fn off_the_x_axis(out: &Output, half: f64) -> (usize, f64) {
    let middle: Vec<DVec3> = out.skeleton.sample(0.01).into_iter().filter(|p| p.x.abs() < half).collect();
    (middle.len(), middle.iter().map(|p| p.y.hypot(p.z)).fold(0.0, f64::max))
}

#[test]
fn a_tetrahedron_gives_a_point_at_its_centre() {
    let v = DVec3::new;
    let t = TriMesh::new(
        vec![v(1., 1., 1.), v(1., -1., -1.), v(-1., 1., -1.), v(-1., -1., 1.)],
        vec![[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]],
    )
    .unwrap()
    .0;
    let out = skeletonize(&t);
    sane("tetrahedron", &t, &out);
    // The inscribed sphere of this tetrahedron has radius 1/√3 ≈ 0.577.
    for p in &out.skeleton.nodes {
        assert!(p.length() < 0.1, "node {p} off the centre");
    }
}

#[test]
fn low_poly_prisms_give_their_axis() {
    for (what, n, r) in [("8-sided cylinder", 8, 0.3), ("triangular prism", 3, 0.35)] {
        let m = rbfskel_shapes::rough::prism(n, r, 1.0);
        let out = skeletonize(&m);
        sane(what, &m, &out);
        assert_eq!(out.skeleton.stats().leaves, 2, "{what}: a segment");
        let inradius = r * (std::f64::consts::PI / n as f64).cos();
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for p in &out.skeleton.nodes {
            let off = (p.y * p.y + p.z * p.z).sqrt();
            assert!(off < 0.2 * inradius, "{what}: node {p} is {off} off the axis");
            (lo, hi) = (lo.min(p.x), hi.max(p.x));
        }
        assert!(hi - lo > 1.2, "{what}: the skeleton spans {lo}..{hi} of -1..1");
    }
}

/// A cube and a cylinder as tall as it is wide: their skeleton is the
/// point at their centre, as a tetrahedron's is. The field's maxima lie
/// on a shell inside their faces, and linked they gave a tangle of about
/// a hundred nodes across half the solid. A 2:1:1 box is not compact and
/// keeps a skeleton of its own.
#[test]
fn a_cube_and_a_squat_cylinder_give_a_point_at_their_centre() {
    let squat = rbfskel_shapes::rough::prism(8, 0.5, 0.5);
    for (what, m) in [("cube", TriMesh::cuboid(DVec3::splat(0.5))), ("squat cylinder", squat)] {
        let out = skeletonize(&m);
        sane(what, &m, &out);
        assert_eq!(out.skeleton.nodes.len(), 1, "{what}: a point, not {} nodes", out.skeleton.nodes.len());
        assert!(out.skeleton.nodes[0].length() < 1e-9, "{what}: {} is not the centre", out.skeleton.nodes[0]);
        assert_eq!(out.report.n_bodies_compact, 1, "{what}");
    }
    let bar = TriMesh::cuboid(DVec3::new(1.0, 0.5, 0.5));
    let out = skeletonize(&bar);
    assert!(out.skeleton.nodes.len() > 1 && out.report.n_bodies_compact == 0, "a 2:1:1 box is no point");
}

#[test]
fn an_eight_vertex_box_gives_a_segment_along_its_long_axis() {
    let b = TriMesh::cuboid(DVec3::new(1.0, 0.5, 0.25));
    let out = skeletonize(&b);
    sane("box", &b, &out);
    assert_eq!(out.skeleton.stats().leaves, 2, "a segment");
    let extent = |f: fn(&DVec3) -> f64| {
        let v: Vec<f64> = out.skeleton.nodes.iter().map(f).collect();
        v.iter().copied().fold(f64::NEG_INFINITY, f64::max) - v.iter().copied().fold(f64::INFINITY, f64::min)
    };
    let (ex, ey, ez) = (extent(|p| p.x), extent(|p| p.y), extent(|p| p.z));
    // Along x and flat in the box's thin direction; its middle on the
    // long axis (the medial sheet's rims gave a chain wandering over 0.44
    // of the width 1.0), the ends forking towards the corners as a
    // rectangle's medial axis does.
    assert!(ex > 1.0 && ex > 2.5 * ey && ex > 10.0 * ez, "extents {ex} {ey} {ez}");
    let (n, off) = off_the_x_axis(&out, 0.4);
    assert!(n > 0 && off < 0.05, "the middle strays {off} from the long axis");
    assert!(out.report.n_sample_vertices > 100 * b.n_vertices(), "its long edges were split");
}

/// A bar 3 × 1 × 0.5 of 8 vertices, triangulated as trimesh writes a box
/// (other diagonals than `TriMesh::cuboid`'s): its maxima lie on the two
/// rims of its medial sheet, and linked as they were they gave two rails
/// 0.36 apart, joined at one end. A user expects one segment on the axis.
#[test]
fn a_bar_gives_one_segment_on_its_axis_not_two_rails() {
    let v = DVec3::new;
    let (x, y, z) = (1.5, 0.5, 0.25);
    let corners = (0..8)
        .map(|k| v(if k & 4 != 0 { x } else { -x }, if k & 2 != 0 { y } else { -y }, if k & 1 != 0 { z } else { -z }));
    let faces = vec![
        [1, 3, 0],
        [4, 1, 0],
        [0, 3, 2],
        [2, 4, 0],
        [1, 7, 3],
        [5, 1, 4],
        [5, 7, 1],
        [3, 7, 2],
        [6, 4, 2],
        [2, 7, 6],
        [6, 5, 4],
        [7, 5, 6],
    ];
    let bar = TriMesh::new(corners.collect(), faces).expect("a box").0;
    let out = skeletonize(&bar);
    sane("bar", &bar, &out);
    assert_eq!(out.skeleton.stats().leaves, 2, "a segment");
    // Its middle two thirds on the axis; the ends may fork towards the
    // corners, as a rectangle's medial axis does.
    let (n, off) = off_the_x_axis(&out, 1.0);
    assert!(n > 0 && off < 0.05, "the middle strays {off} from the axis (rails are 0.18 off)");
    let points = out.skeleton.sample(0.01);
    let span = |f: fn(&DVec3) -> f64| points.iter().map(f).fold(f64::NEG_INFINITY, f64::max);
    assert!(span(|p| p.x) > 0.8 && span(|p| -p.x) > 0.8, "it runs the bar's length");
}

/// A long thin low-poly cylinder: its caps are finely fanned (a median edge
/// under `max_edge`, so it is fitted as given), but each side is one sliver
/// the whole length, and the field finds nothing along them. The run
/// resamples it and tries again rather than fail.
#[test]
fn a_long_thin_low_poly_cylinder_gives_its_axis() {
    let m = rbfskel_shapes::rough::prism(12, 0.08, 1.2);
    let out = skeletonize(&m);
    sane("long 12-sided cylinder", &m, &out);
    assert_eq!(out.skeleton.stats().leaves, 2, "a segment");
    assert!(out.report.n_sample_vertices > m.n_vertices(), "resampled");
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in &out.skeleton.nodes {
        let off = (p.y * p.y + p.z * p.z).sqrt();
        assert!(off < 0.02, "node {p} is {off} off the axis");
        (lo, hi) = (lo.min(p.x), hi.max(p.x));
    }
    assert!(hi - lo > 1.6, "the skeleton spans {lo}..{hi} of -1.2..1.2");
}

#[test]
fn a_paper_thin_plate_gives_its_midline_forking_to_the_corners() {
    // 2 × 1 × 0.02 in 8 vertices: a hundredth of the field's default
    // resolution thick, so every ascent leaves it until the field is fitted
    // again at its thickness (the thin retry). Its medial axis is a sheet
    // whose curve skeleton is the rectangle's: a midline along the long
    // axis, forking at each end toward the corners.
    let m = TriMesh::cuboid(DVec3::new(1.0, 0.5, 0.01));
    let out = skeletonize(&m);
    sane("plate", &m, &out);
    assert_eq!(out.skeleton.stats().leaves, 4, "plate: {:?}", out.skeleton.stats());
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in &out.skeleton.nodes {
        assert!(p.z.abs() < 0.005, "plate: node {p} off the mid-plane");
        if p.x.abs() < 0.4 {
            assert!(p.y.abs() < 0.1, "plate: node {p} off the midline");
        }
        (lo, hi) = (lo.min(p.x), hi.max(p.x));
    }
    assert!(hi - lo > 1.6, "plate: the skeleton spans {lo}..{hi} of -1..1");
}

#[test]
fn a_thin_plate_beside_a_ball_gets_its_own_skeleton_and_no_failure_warning() {
    // Two bodies: the shared field resolves the ball and not the plate,
    // which is run again on its own and, failing there as a whole, at its
    // thickness; the shared run's failures on it then say nothing about
    // the skeleton.
    let plate = TriMesh::cuboid(DVec3::new(1.0, 0.5, 0.01));
    let ball = rbfskel_shapes::rough::ball(DVec3::new(2.2, 0.0, 0.0), 0.5).mesh(1500);
    let m = TriMesh::concat([&plate, &ball]);
    let out = skeletonize(&m);
    let s = out.skeleton.stats();
    assert_eq!((s.components, s.loops, s.leaves), (2, 0, 4), "{s:?}");
    for p in out.skeleton.nodes.iter().filter(|p| p.x < 1.1) {
        assert!(p.z.abs() < 0.005 && p.y.abs() < 0.5, "plate: node {p} off its mid-plane");
    }
    let ball_nodes: Vec<_> = out.skeleton.nodes.iter().filter(|p| p.x > 1.6).collect();
    assert!(!ball_nodes.is_empty() && ball_nodes.iter().all(|p| p.distance(DVec3::new(2.2, 0.0, 0.0)) < 0.1));
    let w = &out.report.warnings;
    assert!(!w.iter().any(|w| w.contains("did not converge")), "{w:?}");
}

#[test]
fn a_fin_thinner_than_the_normal_offset_gets_its_own_branch() {
    // A capsule with a fin 0.006 thick (under the normal offset of 0.01
    // once in the cube) pushed into it, as a CAD export gives it: two
    // shells, the fin an 8-vertex box. Its vertices, even with its long
    // edges split, lie 15 times farther apart than it is thick: without
    // points sampled on its faces at its thickness
    // (`SurfaceSample::with_thin_parts`) its ascents left it and it had
    // no branch.
    let capsule = rbfskel_shapes::Shape {
        name: "capsule",
        primitives: vec![rbfskel_shapes::Primitive::capsule(
            DVec3::new(-0.75, 0.0, 0.0),
            DVec3::new(0.75, 0.0, 0.0),
            0.25,
        )],
        noise: None,
    }
    .mesh(2500);
    let fin = TriMesh::cuboid(DVec3::new(0.3, 0.003, 0.4)).map_positions(|p| p + DVec3::new(0.0, 0.0, 0.55));
    let m = TriMesh::concat([&capsule, &fin]);
    let mut params = Params::default();
    params.fit.thin_sample_max_points = rbfskel_field::fit::THIN_SAMPLE_MAX_POINTS;
    let out = run(&m, &params, &NoProgress).expect("runs");
    let s = out.skeleton.stats();
    assert_eq!((s.components, s.loops), (1, 0), "{s:?}");
    let in_fin: Vec<DVec3> = out.skeleton.nodes.iter().copied().filter(|p| p.z > 0.35).collect();
    assert!(in_fin.iter().any(|p| p.z > 0.7), "no branch reaches into the fin: {in_fin:?}");
    for p in &in_fin {
        assert!(p.y.abs() < 0.003 && p.x.abs() < 0.3 && p.z < 0.95, "node {p} off the fin's mid-plane");
    }
    let rep = rbfskel_eval::evaluate(&m, &out.skeleton, rbfskel_eval::EvalParams { n_samples: 2000, seed: 1 }, None);
    assert!(rep.inside.expect("has nodes").fraction > 0.999, "inside");
    assert!(out.report.thin_sampling.added_points > 0, "{:?}", out.report.thin_sampling);
}

#[test]
fn a_low_poly_ladder_gives_a_loop_between_each_pair_of_rungs() {
    // Two rails and five rungs, each an 8-vertex box pushed into the rails
    // (a CAD export's soup): the bars are a fortieth of the ladder tall,
    // thinner than the field's kernel, and their faces, even split to
    // `max_edge`, have vertices only along the bars' edges, so the field
    // had no maximum inside the rungs (no loop, 8 leaves). Split to their
    // thickness, each rung gets its link and the ladder its four loops.
    use rbfskel_shapes::rough::{ladder, LADDER_RUNGS_FROM, LADDER_RUNG_STEP};
    let m = ladder();
    let out = skeletonize(&m);
    let s = out.skeleton.stats();
    assert_eq!((s.components, s.loops), (1, 4), "{s:?}");
    let rep = rbfskel_eval::evaluate(&m, &out.skeleton, rbfskel_eval::EvalParams { n_samples: 2000, seed: 1 }, None);
    assert!(rep.inside.expect("has nodes").fraction > 0.999, "inside");
    // Every rung is crossed by the skeleton near its middle.
    for k in 0..5 {
        let z = LADDER_RUNGS_FROM + LADDER_RUNG_STEP * k as f64;
        let near = out.skeleton.nodes.iter().any(|p| p.x.abs() < 0.1 && (p.z - z).abs() < 0.025 && p.y.abs() < 0.025);
        assert!(near, "no node in rung {k}");
    }
}

#[test]
fn a_shelf_of_boxes_meeting_face_to_face_keeps_the_loops_of_its_solid() {
    // Two sides and three boards, 8-vertex boxes meeting in planes with
    // their corners welded (edges of four triangles): the surface's Euler
    // characteristic says nothing of the solid's handles, and without a
    // bound the boards' cluster graph kept 129 loops. The solid's grid
    // gives its 2, and the skeleton keeps them.
    let m = rbfskel_shapes::rough::shelf();
    let out = skeletonize(&m);
    let s = out.skeleton.stats();
    assert_eq!((s.components, s.loops), (1, 2), "{s:?}");
    assert_eq!(out.report.n_bodies, 1);
    let rep = rbfskel_eval::evaluate(&m, &out.skeleton, rbfskel_eval::EvalParams { n_samples: 2000, seed: 1 }, None);
    assert!(rep.inside.expect("has nodes").fraction > 0.999, "inside");
    // Each board is crossed near its middle.
    for z in [-0.925, 0.0, 0.925] {
        let near = out.skeleton.nodes.iter().any(|p| p.x.abs() < 0.2 && (p.z - z).abs() < 0.075 && p.y.abs() < 0.3);
        assert!(near, "no node in the board at z = {z}");
    }
}

#[test]
fn a_wheel_of_shells_pushed_into_each_other_keeps_a_loop_between_each_pair_of_spokes() {
    // A rim, a hub and five spokes, 7 shells (a CAD export's soup). The
    // genus of the parts' exposed pieces glued along their cuts said 3
    // (the spokes' ends buried near the rim tube's outer side): the
    // solid's grid counts its 5, and a soup's bound is the larger.
    let m = rbfskel_shapes::rough::wheel();
    let out = skeletonize(&m);
    let s = out.skeleton.stats();
    assert_eq!((s.components, s.loops), (1, 5), "{s:?}");
    let rep = rbfskel_eval::evaluate(&m, &out.skeleton, rbfskel_eval::EvalParams { n_samples: 2000, seed: 1 }, None);
    assert!(rep.inside.expect("has nodes").fraction > 0.999, "inside");
}

#[test]
fn a_seat_and_back_modelled_as_single_quads_get_no_skeleton_and_join_no_legs() {
    // Four box legs stand under a seat and a back that are one-sided quads
    // (as downloaded models have them): the quads bound no solid, so the
    // legs are four bodies, each a segment along its own axis, and nothing
    // is drawn through the empty space under the seat. The legs touch the
    // seat; joined through it, they were one component with links curving
    // between their tops, a fifth of the skeleton outside.
    let m = rbfskel_shapes::rough::sheet_chair();
    let out = skeletonize(&m);
    let s = out.skeleton.stats();
    assert_eq!((s.components, s.loops, s.leaves), (4, 0, 8), "{s:?}");
    assert!(out.report.warnings.iter().any(|w| w.contains("open sheet")), "{:?}", out.report.warnings);
    for p in &out.skeleton.nodes {
        let on_leg = (p.x.abs() - 0.4).abs() < 0.04 && (p.y.abs() - 0.4).abs() < 0.04 && (-0.8..=0.0).contains(&p.z);
        assert!(on_leg, "{p} is on no leg");
    }
    // The sheet's own vertices (the first six) map to nothing; every leg's do.
    let mapped = |v: usize| out.skeleton.correspondence[v].is_some();
    assert!((0..6).all(|v| !mapped(v)) && (6..m.n_vertices()).all(mapped));
    // The sheets alone are refused as enclosing no volume.
    let sheets = m.part(&m.triangles()[..4]).0.expect("the quads");
    assert!(matches!(
        run(&sheets, &Params::default(), &NoProgress),
        Err(rbfskel_pipeline::PipelineError::NoVolume { .. })
    ));
}
