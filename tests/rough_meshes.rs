//! Meshes as they come (issue 14): the test shapes with holes (a few and
//! twenty), openings, many bodies of very different sizes, shells that pass
//! through each other, surface noise, and uneven, stretched and sliver
//! tessellations of the same solids (`rbfskel_shapes::rough::all`). Each
//! must give the skeleton a user expects of the solid, not of the surface's
//! defects: one component per body, no loop the solid does not have, a
//! branch per limb, every point inside, every input vertex mapped.

use rbfskel_eval::{compare_truth, evaluate, EvalParams};
use rbfskel_pipeline::{run, NoProgress, Params};
use rbfskel_shapes::rough;

/// Above the dense solver's range, so the scalable default runs, as it
/// does on most meshes users have.
const VERTICES: usize = 4000;

#[test]
fn every_rough_mesh_gives_the_skeleton_of_its_solid() {
    let mut failures = Vec::new();
    for r in rough::all(VERTICES) {
        let out = run(&r.mesh, &Params::default(), &NoProgress).unwrap_or_else(|e| panic!("{}: {e}", r.name));
        let s = out.skeleton.stats();
        let got = (s.components, s.loops, s.leaves);
        let want = (r.components, r.loops, r.leaves);
        if got != want {
            failures.push(format!("{} ({}): components, loops, leaves {got:?}, expected {want:?}", r.name, r.what));
        }
        let eval = evaluate(&r.mesh, &out.skeleton, EvalParams { n_samples: 2000, seed: 1 }, None);
        let inside = eval.inside.expect("a skeleton with nodes").fraction;
        if inside < 1.0 {
            failures.push(format!("{}: {:.1}% of the skeleton inside", r.name, 100.0 * inside));
        }
        let unmapped = out.skeleton.correspondence.iter().filter(|c| c.is_none()).count();
        // Vertices left on no triangle by a hole map to nothing, and say so.
        let loose = r.mesh.n_vertices() - referenced(&r.mesh);
        if unmapped != loose {
            failures.push(format!("{}: {unmapped} vertices unmapped, {loose} on no triangle", r.name));
        }
        // Holes and overlaps leave the solid as it was: its truth holds.
        if let (true, Some(shape)) = (r.same_solid, &r.shape) {
            // The eval reads truths as files do, from their JSON.
            let truth = rbfskel_eval::Truth::from_json(&shape.truth().to_json()).expect("a shape's truth parses");
            let t = compare_truth(&out.skeleton, &truth);
            if t.mean_dist_r > 0.08 || t.coverage < 0.95 {
                failures.push(format!(
                    "{}: mean distance {:.3} r, coverage {:.1}% against the clean shape's axis",
                    r.name,
                    t.mean_dist_r,
                    100.0 * t.coverage
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// In the dense solver's range too: a tail a fifth of the kernel thick gets
/// no maximum of its own in one global field, so `auto` takes the
/// partition of unity, whose patch on the tail follows its thickness.
#[test]
fn a_thin_tail_below_the_scalable_range_gets_its_own_branch() {
    let shape = rough::thin_tailed();
    for vertices in [1500, 2500] {
        let out = run(&shape.mesh(vertices), &Params::default(), &NoProgress).expect("runs");
        assert_eq!(out.report.fit.solver, rbfskel_field::Solver::Pou, "at {vertices} vertices");
        assert!(out.report.warnings.iter().all(|w| !w.contains("memory")), "{:?}", out.report.warnings);
        let truth = rbfskel_eval::Truth::from_json(&shape.truth().to_json()).expect("a shape's truth parses");
        let t = compare_truth(&out.skeleton, &truth);
        assert_eq!(out.skeleton.stats().leaves, 6, "at {vertices} vertices");
        assert!(t.coverage >= 0.99, "coverage {:.3} at {vertices} vertices", t.coverage);
    }
}

/// A ring far thinner than the shared field resolves, beside a large ball:
/// the shared run draws it as a segment (two leaves, no loop), so it is
/// run again on its own scale, where it gets its loop.
#[test]
fn a_thin_ring_beside_a_large_body_keeps_its_loop() {
    use glam::DVec3;
    use rbfskel_shapes::{Primitive, Shape};
    let shape = Shape {
        name: "ball_and_ring",
        primitives: vec![
            Primitive::sphere(DVec3::new(-0.5, 0.0, 0.0), 0.45),
            Primitive::circle(DVec3::new(0.5, 0.0, 0.0), DVec3::X, DVec3::Y, 0.1, 0.02),
        ],
        noise: None,
    };
    let out = run(&shape.mesh(3000), &Params::default(), &NoProgress).expect("runs");
    let s = out.skeleton.stats();
    assert_eq!((s.components, s.loops, s.leaves), (2, 1, 0), "components, loops, leaves");
}

/// A hollow ball (its inner wall facing inward, into the cavity) is a
/// shell: the cavity is no part of the solid, the skeleton stays in the
/// wall, with no loop (a shell has none), and the eval sees the cavity too.
/// Given wholly inside out, it is the same solid.
#[test]
fn a_hollow_ball_keeps_its_cavity() {
    use glam::DVec3;
    let (outer, inner) = (rough::ball(DVec3::ZERO, 1.0).mesh(2500), rough::ball(DVec3::ZERO, 0.7).mesh(1500));
    let hollow = rough::nested(&outer, &inner, true);
    let mut inside_out = hollow.clone();
    inside_out.flip_triangles(|_| true);
    for (name, mesh) in [("hollow", hollow), ("inside out", inside_out)] {
        let out = run(&mesh, &Params::default(), &NoProgress).unwrap_or_else(|e| panic!("{name}: {e}"));
        let s = out.skeleton.stats();
        assert_eq!((s.components, s.loops), (1, 0), "{name}: {s:?}");
        let depth = |p: &DVec3| p.length();
        let (lo, hi) =
            out.skeleton.nodes.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), p| (lo.min(depth(p)), hi.max(depth(p))));
        assert!(lo > 0.7 && hi < 1.0, "{name}: nodes {lo:.3}..{hi:.3} from the centre, the wall is 0.7..1");
        let eval = evaluate(&mesh, &out.skeleton, EvalParams { n_samples: 2000, seed: 1 }, None);
        assert_eq!(eval.inside.expect("nodes").fraction, 1.0, "{name}");
        // A point in the cavity is outside the solid, for the eval too.
        let centre = rbfskel_skeleton::Skeleton { nodes: vec![DVec3::ZERO], ..Default::default() };
        let at_centre = evaluate(&mesh, &centre, EvalParams { n_samples: 200, seed: 1 }, None);
        assert_eq!(at_centre.inside.expect("a node").fraction, 0.0, "{name}: the cavity counted as solid");
    }
}

/// A double layer (a copy of the surface just inside it, facing out, as a
/// scan of both sides of a skin gives) bounds no more than the outer
/// surface: the capsule's own axis, with no loops between the layers.
#[test]
fn a_double_layer_gives_the_outer_surfaces_skeleton() {
    let capsule = rbfskel_shapes::capsule();
    let outer = capsule.mesh(3000);
    let inner = outer.map_positions(|p| 0.97 * p);
    let out = run(&rough::nested(&outer, &inner, false), &Params::default(), &NoProgress).expect("runs");
    let s = out.skeleton.stats();
    assert_eq!((s.components, s.loops, s.leaves), (1, 0, 2), "{s:?}");
    let truth = rbfskel_eval::Truth::from_json(&capsule.truth().to_json()).expect("a shape's truth parses");
    let t = compare_truth(&out.skeleton, &truth);
    assert!(t.mean_dist_r < 0.08 && t.coverage > 0.95, "mean {:.3} r, coverage {:.3}", t.mean_dist_r, t.coverage);
}

/// A scan noisier than its edges are long (noise of 1.5 mean edges):
/// the field follows the noise and most ascents stop on its bumps, so the
/// run is done again on the surface smoothed, and gives the quadruped's
/// skeleton, all of it in one piece, with a warning that says so.
#[test]
fn a_scan_noisier_than_its_edges_is_smoothed_and_gives_its_skeleton() {
    let quad = rbfskel_shapes::quadruped();
    let clean = run(&quad.mesh(6000), &Params::default(), &NoProgress).expect("runs").skeleton.stats();
    let noisy = rough::jittered(&quad.mesh(6000), 1.5, 3);
    let out = run(&noisy, &Params::default(), &NoProgress).expect("runs");
    assert!(out.report.warnings.iter().any(|w| w.contains("once smoothed")), "{:?}", out.report.warnings);
    let s = out.skeleton.stats();
    assert_eq!((s.components, s.loops), (1, 0), "{s:?}");
    assert!(s.leaves.abs_diff(clean.leaves) <= 1, "{} leaves, {} clean", s.leaves, clean.leaves);
    let truth = rbfskel_eval::Truth::from_json(&quad.truth().to_json()).expect("a shape's truth parses");
    let t = compare_truth(&out.skeleton, &truth);
    // The smoothed surface is not the clean one: its legs wander by the
    // noise, a fair share of their radius, so the bar is looser than the
    // clean shapes' 0.1 r. Without the retry: 8 nodes in 2 components.
    assert!(t.coverage > 0.95 && t.mean_dist_r < 0.25, "mean {:.3} r, coverage {:.3}", t.mean_dist_r, t.coverage);
}

fn referenced(mesh: &rbfskel_mesh::TriMesh) -> usize {
    let mut used = vec![false; mesh.n_vertices()];
    for t in mesh.triangles() {
        for &v in t {
            used[v as usize] = true;
        }
    }
    used.iter().filter(|&&u| u).count()
}

/// A sheet (here a spherical cap, as a mask or a one-sided scan) encloses
/// no volume: the run says so rather than draw lines through empty space.
#[test]
fn an_open_sheet_is_refused_as_enclosing_no_volume() {
    use glam::DVec3;
    let ball = rough::ball(DVec3::ZERO, 1.0);
    for vertices in [3000, 12000] {
        let cap = rough::cut_open(&ball.mesh(vertices), DVec3::new(0.0, 0.6, 0.0), -DVec3::Y);
        assert!(!cap.topology().closed);
        match run(&cap, &Params::default(), &NoProgress) {
            Err(e @ rbfskel_pipeline::PipelineError::NoVolume { .. }) => {
                assert!(e.to_string().contains("encloses no volume"), "{e}")
            }
            Err(e) => panic!("{vertices}: another error: {e}"),
            Ok(out) => panic!("{vertices}: a skeleton of {} nodes for a sheet", out.skeleton.nodes.len()),
        }
    }
}

/// A cup (a capsule cut through its middle: the opening is a tenth of the
/// closed surface) is a solid with an opening, not a sheet: its hole is
/// capped, and its skeleton is the closed half-capsule's axis, inside it.
#[test]
fn a_cup_is_capped_and_gives_its_axis() {
    use glam::DVec3;
    let capsule = rbfskel_shapes::capsule();
    for vertices in [2000, 8000] {
        let cup = rough::cut_open(&capsule.mesh(vertices), DVec3::ZERO, DVec3::X);
        assert!(!cup.topology().closed);
        let out = run(&cup, &Params::default(), &NoProgress).expect("a cup skeletonizes");
        let s = out.skeleton.stats();
        assert_eq!((s.components, s.loops, s.leaves), (1, 0, 2), "{vertices}: {s:?}");
        assert!(out.report.warnings.iter().any(|w| w.contains("capped 1 hole")), "{:?}", out.report.warnings);
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for p in &out.skeleton.nodes {
            // Within a radius (0.25) of the flat cap the medial axis fans
            // out toward its rim, and a skeleton's end may follow it.
            let off = (p.y * p.y + p.z * p.z).sqrt();
            assert!(p.x > -0.25 || off < 0.05, "{vertices}: node {p} is {off} off the axis");
            (lo, hi) = (lo.min(p.x), hi.max(p.x));
        }
        // The half-capsule's axis runs from x = -0.75 to the cut at 0.
        assert!(lo < -0.6 && hi < 0.05 && hi > -0.35, "{vertices}: the skeleton spans {lo}..{hi}");
        let rep =
            rbfskel_eval::evaluate(&cup, &out.skeleton, rbfskel_eval::EvalParams { n_samples: 2000, seed: 1 }, None);
        assert_eq!(rep.inside.expect("has nodes").fraction, 1.0);
    }
}

/// Two boxes merged along a shared face, as a CAD model of two regions
/// is exported: a wall inside the bar they make. The wall is no part of the
/// solid's boundary, and the skeleton is the bar's axis, as without it.
#[test]
fn a_wall_inside_the_solid_is_not_its_surface() {
    let walled = rough::walled_bar();
    assert!(walled.topology().nonmanifold_edges > 0);
    let out = run(&walled, &Params::default(), &NoProgress).expect("a walled bar skeletonizes");
    let s = out.skeleton.stats();
    assert_eq!((s.components, s.loops, s.leaves, s.junctions), (1, 0, 2, 0), "{s:?}");
    for p in &out.skeleton.nodes {
        assert!(p.y.abs() < 0.03 && p.z.abs() < 0.03, "node {p} off the axis");
    }
}

/// A body under the minimum size (here a chip a two-hundredth of the
/// scene across, as a scanner's debris) gets one node at its centroid and
/// is counted; a larger one beside it gets a skeleton of its own.
#[test]
fn a_body_below_the_minimum_size_is_one_node_at_its_centroid() {
    use glam::DVec3;
    use rbfskel_shapes::{Primitive, Shape};
    let scene = Shape {
        name: "capsules",
        primitives: vec![
            Primitive::capsule(DVec3::new(-0.8, 0.0, 0.0), DVec3::new(0.2, 0.0, 0.0), 0.15),
            Primitive::capsule(DVec3::new(0.5, 0.3, 0.0), DVec3::new(0.8, 0.3, 0.0), 0.05),
        ],
        noise: None,
    }
    .mesh(VERTICES);
    let (chip_centre, half) = (DVec3::new(0.6, -0.4, 0.1), 0.004);
    let mut pos = scene.positions().to_vec();
    let mut tris: Vec<[u64; 3]> = scene.triangles().iter().map(|t| t.map(u64::from)).collect();
    let base = pos.len() as u64;
    let chip = rbfskel_mesh::TriMesh::cuboid(DVec3::splat(half));
    pos.extend(chip.positions().iter().map(|&p| chip_centre + p));
    tris.extend(chip.triangles().iter().map(|t| t.map(|v| base + u64::from(v))));
    let mesh = rbfskel_mesh::TriMesh::new(pos, tris).expect("a valid scene").0;
    let out = run(&mesh, &Params::default(), &NoProgress).expect("the scene skeletonizes");
    assert_eq!(out.report.n_bodies, 3);
    assert_eq!(out.report.n_bodies_below_minimum, 1);
    let s = out.skeleton.stats();
    assert_eq!((s.components, s.loops, s.leaves), (3, 0, 4), "{s:?}");
    let chip: Vec<_> = out.skeleton.correspondence[base as usize..].to_vec();
    let node = chip[0].expect("the chip's vertices are mapped");
    assert!(chip.iter().all(|&c| c == Some(node)), "{chip:?}");
    assert!(out.skeleton.edges.iter().all(|e| !e.contains(&node)), "the chip's node stands alone");
    let at = out.skeleton.nodes[node as usize];
    assert!(at.distance(chip_centre) < 1e-9, "the chip's node at {at}, its centroid at {chip_centre}");
}

/// Appendix B measures the solid's surface: the faces of a soup buried
/// inside another part are not on it. The crossing capsules as two shells
/// and as one surface give about the same deviation.
#[test]
fn a_soups_deviation_is_measured_on_its_solids_surface() {
    let cross = rbfskel_shapes::rough::cross();
    let deviation = |mesh: &rbfskel_mesh::TriMesh| {
        let out = run(mesh, &Params::default(), &NoProgress).expect("the cross skeletonizes");
        let eval = evaluate(mesh, &out.skeleton, EvalParams { n_samples: 4000, seed: 1 }, None);
        eval.appendix_b.expect("samples reach the skeleton").deviation
    };
    let (soup, whole) = (deviation(&rough::soup(&cross, VERTICES)), deviation(&cross.mesh(VERTICES)));
    assert!(soup < 0.2 && (soup - whole).abs() < 0.1, "deviation {soup} as a soup, {whole} as one surface");
}

/// The scene's tori are a few snake spacings round: drawn by chords at the
/// global spacing, a ring was an octagon cut inside its axis by up to a
/// fifth of its tube radius. The skeleton's points on each ring, sampled by
/// length, stay within a seventh of the tube radius of its axis circle on
/// average (0.12 at worst; 0.17 with the bends drawn by chords).
#[test]
fn the_scenes_small_tori_are_drawn_on_their_axis_circles() {
    use rbfskel_shapes::Primitive;
    // The scene's ten tori alone, where they are in it.
    let mut shape = rbfskel_shapes::rough::scene();
    shape.primitives.retain(|p| matches!(p, Primitive::Arc { .. }));
    let mesh = shape.mesh(1500);
    let out = run(&mesh, &Params::default(), &NoProgress).expect("runs");
    let points = out.skeleton.sample(0.002 * mesh.diagonal());
    let mut worst = 0.0f64;
    for p in &shape.primitives {
        let Primitive::Arc { center, u, v, arc_radius, radius, .. } = *p else { continue };
        let normal = u.cross(v).normalize();
        let off: Vec<f64> = points
            .iter()
            .filter(|q| q.distance(center) < arc_radius + 2.0 * radius)
            .map(|&q| {
                let d = q - center;
                let h = d.dot(normal);
                ((d - h * normal).length() - arc_radius).hypot(h) / radius
            })
            .collect();
        assert!(!off.is_empty(), "no skeleton at the torus at {center}");
        let mean = off.iter().sum::<f64>() / off.len() as f64;
        worst = worst.max(mean);
    }
    assert!(worst < 0.14, "a torus drawn {worst:.3} tube radii off its axis on average");
}

/// Compact parts (an 8-vertex cube, a tetrahedron) too small for the
/// shared field but above the minimum size are a point each, at their
/// centroid, as a tetrahedron is on its own, and so is the large ball,
/// whose skeleton stays within its middle; an elongated one beside them
/// (a 4:1 bar) still gets its own run and a segment.
#[test]
fn compact_small_parts_are_a_point_each_and_an_elongated_one_a_segment() {
    use glam::DVec3;
    use rbfskel_mesh::TriMesh;
    let ball = rough::ball(DVec3::ZERO, 0.5).mesh(2000);
    let at = |m: TriMesh, c: DVec3| m.map_positions(|p| p + c);
    let tetra = TriMesh::new(
        vec![DVec3::new(1., 1., 1.), DVec3::new(1., -1., -1.), DVec3::new(-1., 1., -1.), DVec3::new(-1., -1., 1.)],
        vec![[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]],
    )
    .unwrap()
    .0
    .map_positions(|p| 0.02 * p);
    let (cube_at, tetra_at) = (DVec3::new(0.8, 0.0, 0.0), DVec3::new(0.0, 0.8, 0.0));
    let parts = [
        ball,
        at(TriMesh::cuboid(DVec3::splat(0.02)), cube_at),
        at(tetra, tetra_at),
        at(TriMesh::cuboid(DVec3::new(0.1, 0.025, 0.025)), DVec3::new(0.0, -0.8, 0.0)),
    ];
    let mesh = TriMesh::concat(parts.iter());
    let out = run(&mesh, &Params::default(), &NoProgress).expect("runs");
    assert_eq!(out.report.n_bodies, 4);
    assert_eq!(out.report.n_bodies_compact, 3, "{:?}", out.report);
    let s = out.skeleton.stats();
    assert_eq!((s.components, s.loops), (4, 0), "{s:?}");
    let in_ball: Vec<_> = out.skeleton.nodes.iter().filter(|p| p.length() < 0.5).collect();
    assert!(in_ball.len() == 1 && in_ball[0].length() < 0.01, "the ball is its centre: {in_ball:?}");
    for c in [cube_at, tetra_at] {
        let near: Vec<_> = out.skeleton.nodes.iter().filter(|p| p.distance(c) < 0.1).collect();
        assert_eq!(near.len(), 1, "one node for the part at {c}: {near:?}");
        assert!(near[0].distance(c) < 1e-9, "the node {} is not the centroid {c}", near[0]);
    }
    // The bar: a segment along its length.
    let bar: Vec<DVec3> = out.skeleton.nodes.iter().copied().filter(|p| (p.y + 0.8).abs() < 0.1).collect();
    let (lo, hi) = bar.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| (l.min(p.x), h.max(p.x)));
    assert!(bar.len() >= 2 && hi - lo > 0.08, "the bar's skeleton spans {lo}..{hi}");
}

/// A vessel tree as a boolean union gives it (`data/hard/vessel_tree.ply`,
/// manifold3d: 32 tips, tubes from radius 0.05 down to 0.016, each
/// cylinder's sides single triangles from fork to fork): a leaf per tip,
/// every tube covered. The surface distance read from the triangles round
/// the nearest vertices was twice the true one in the middle of those
/// tubes; a reach traced with it stepped out through the wall and read
/// 2 cube units, and the strand rule's ball of that size ate the tree down
/// to one path (2 leaves, 21% coverage). Its thinner tubes, thinned to
/// the mesh's mean edge (its slivers'), kept two or three sample points
/// round their rings: 781 of its 15,710 ascents escaped and 98.1% of it
/// was covered, at 0.096 r; sampled at their own thickness, none escapes.
#[test]
fn a_vessel_tree_of_long_triangles_keeps_a_branch_per_tip() {
    let (out, t) = run_hard("vessel_tree");
    let s = out.skeleton.stats();
    assert_eq!((s.components, s.loops), (1, 0), "{s:?}");
    assert!((31..=34).contains(&s.leaves), "{} leaves for 33", s.leaves);
    assert!(t.coverage >= 0.99, "coverage {:.3}", t.coverage);
    assert!(t.mean_dist_r <= 0.085, "mean distance {:.3} r", t.mean_dist_r);
    let escaped = out.report.shrink.escaped as f64 / out.report.n_sample_vertices as f64;
    assert!(escaped < 0.01, "{:.1}% of the ascents escaped", 100.0 * escaped);
}

/// A neuron as a boolean union gives it (`data/hard/neuron.ply`: a soma
/// and five dendrites of three forks, tips of radius 0.0084, each
/// cylinder's sides single triangles): one body, so one skeleton, with a
/// leaf per tip. The field has no maximum over stretches of the finest
/// dendrites, and the clusters on either side of such a gap were joined
/// only by straight segments, none of which stays inside round a fork:
/// the skeleton came in 3 pieces (92.6% coverage).
#[test]
fn a_neuron_whose_finest_dendrites_the_field_misses_is_one_skeleton() {
    let (out, t) = run_hard("neuron");
    let s = out.skeleton.stats();
    assert_eq!((s.components, s.loops), (1, 0), "{s:?}");
    assert!((37..=43).contains(&s.leaves), "{} leaves for 40", s.leaves);
    assert!(t.coverage >= 0.95, "coverage {:.3}", t.coverage);
}

/// Tentacles tapering to a tip of radius 0.0064 (a sixteenth of the
/// field's floor), as a boolean union of capsules gives them: their
/// clusters stop where the field no longer resolves them, halfway down
/// (coverage 70%), and each leaf is traced on along the inscribed balls'
/// centres to its tip, past the steps where one capsule meets a thinner.
#[test]
fn tentacles_thinner_than_the_field_are_traced_to_their_tips() {
    let (out, t) = run_hard("tentacles");
    let s = out.skeleton.stats();
    assert_eq!((s.components, s.loops, s.leaves), (1, 0, 4), "{s:?}");
    assert!(t.coverage >= 0.98, "coverage {:.3}", t.coverage);
    assert!(t.mean_dist_r <= 0.1, "mean distance {:.3} r", t.mean_dist_r);
}

/// A table as CAD exports it: round legs whose sides are single slivers
/// from the floor to the top. Split to the legs' thickness, the field had
/// a maximum at a leg's wall here and there, and the skeleton ran out to
/// the wall and back (10 leaves); such clusters now go to the centre of
/// the inscribed ball they sit in.
#[test]
fn a_tables_sliver_legs_have_their_skeleton_on_their_axes() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/hard/table_round_legs.obj");
    let (mesh, _) = rbfskel_mesh::read(&path).expect("the shipped mesh reads");
    let out = run(&mesh, &Params::default(), &NoProgress).expect("runs");
    let s = out.skeleton.stats();
    assert_eq!((s.components, s.loops), (1, 0), "{s:?}");
    // Four legs, and the top's corners the clean-up may keep.
    assert!((4..=6).contains(&s.leaves), "{} leaves", s.leaves);
    // Legs of radius 0.04 at (±0.7, ±0.4), from z = -0.5 up into the top
    // (0.47 to 0.53).
    for (x, y) in [(0.7, 0.4), (0.7, -0.4), (-0.7, 0.4), (-0.7, -0.4)] {
        let on_leg: Vec<f64> = out
            .skeleton
            .nodes
            .iter()
            .filter(|p| (p.x - x).abs() < 0.1 && (p.y - y).abs() < 0.1 && p.z < 0.4)
            .map(|p| (p.x - x).hypot(p.y - y))
            .collect();
        assert!(on_leg.len() >= 5, "the leg at ({x}, {y}) has {} nodes", on_leg.len());
        let worst = on_leg.iter().copied().fold(0.0, f64::max);
        assert!(worst < 0.01, "a node of the leg at ({x}, {y}) is {worst:.3} from its axis (radius 0.04)");
    }
}

/// The run on `data/hard/NAME.ply` with the defaults, and its skeleton
/// against `NAME.truth.json`.
fn run_hard(name: &str) -> (rbfskel_pipeline::Output, rbfskel_eval::TruthReport) {
    let (_, out, t) = run_hard_mesh(name);
    (out, t)
}

/// [`run_hard`], with the mesh read.
fn run_hard_mesh(name: &str) -> (rbfskel_mesh::TriMesh, rbfskel_pipeline::Output, rbfskel_eval::TruthReport) {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/hard");
    let (mesh, _) = rbfskel_mesh::read(&root.join(format!("{name}.ply"))).expect("the shipped mesh reads");
    let out = run(&mesh, &Params::default(), &NoProgress).expect("runs");
    let json = std::fs::read_to_string(root.join(format!("{name}.truth.json"))).expect("its truth reads");
    let truth = rbfskel_eval::Truth::from_json(&json).expect("its truth parses");
    let t = compare_truth(&out.skeleton, &truth);
    (mesh, out, t)
}

/// A tail a fifth of the normal offset thick (radius 0.003 on a ball of
/// 0.3; 0.004 cube units, the offset 0.01): its patches follow its
/// thickness, its sample is kept at it, and the ascents there step at a
/// fifth of its kernel, so it keeps its branch to the end. With the
/// patches' radii floored at twice the offset, the tail's field had no
/// maximum inside and the skeleton was the ball's centre alone.
#[test]
fn a_tail_thinner_than_the_normal_offset_keeps_its_branch() {
    use glam::DVec3;
    let ball = rough::ball(DVec3::ZERO, 0.3);
    let tail = rbfskel_mesh::refine::split_long_edges(&rough::prism(16, 0.003, 0.5), 0.01)
        .map_positions(|p| p + DVec3::new(0.7, 0.0, 0.0));
    let mesh = rbfskel_mesh::TriMesh::concat([&ball.mesh(3000), &tail]);
    let out = run(&mesh, &Params::default(), &NoProgress).expect("runs");
    let s = out.skeleton.stats();
    assert_eq!((s.components, s.loops, s.leaves), (1, 0, 2), "{s:?}");
    let nodes = &out.skeleton.nodes;
    assert!(nodes.iter().any(|p| p.x > 1.1), "the branch stops short of the tail's end");
    for x in [0.4, 0.6, 0.8, 1.0] {
        let near = nodes.iter().any(|p| (p.x - x).abs() < 0.03 && p.y.hypot(p.z) < 0.006);
        assert!(near, "no node on the tail's axis at x = {x}");
    }
}

#[test]
fn a_thin_walled_pipe_is_a_loop_not_a_comb_over_its_wall() {
    // Its wall's medial sheet curves round the axis: straight rays across
    // it leave through a face, the sheet's reach read short and every
    // spur over the wall looked long beside it (40 leaves).
    let m = rough::pipe(0.4, 0.46, 1.2, 64);
    let out = run(&m, &Params::default(), &NoProgress).expect("a pipe has a skeleton");
    let s = out.skeleton.stats();
    assert_eq!((s.components, s.loops, s.leaves), (1, 1, 0), "{s:?}");
    let eval = evaluate(&m, &out.skeleton, EvalParams { n_samples: 2000, seed: 1 }, None);
    assert_eq!(eval.inside.expect("a skeleton with nodes").fraction, 1.0);
}

/// Shapes nobody tuned on: random creatures (`rbfskel_shapes::creature`,
/// a body with two to six limbs, thick and thin, some with knees, some
/// off the body's ends) keep a branch per limb and a junction per place
/// limbs leave the body, inside, on the axis.
#[test]
fn random_creatures_get_a_branch_per_limb() {
    let mut failures = Vec::new();
    for r in rough::creatures(0, 12, VERTICES) {
        let out = run(&r.mesh, &Params::default(), &NoProgress).unwrap_or_else(|e| panic!("{}: {e}", r.name));
        let shape = r.shape.as_ref().expect("a creature has its shape");
        let truth = rbfskel_eval::Truth::from_json(&shape.truth().to_json()).expect("a shape's truth parses");
        let t = compare_truth(&out.skeleton, &truth);
        let s = out.skeleton.stats();
        let got = (s.components, s.loops, s.leaves, s.junctions);
        let want = (1, 0, r.leaves, t.truth_junctions.expect("the truth counts its junctions"));
        if got != want {
            failures.push(format!("{}: components, loops, leaves, junctions {got:?}, expected {want:?}", r.name));
        }
        let inside = evaluate(&r.mesh, &out.skeleton, EvalParams { n_samples: 2000, seed: 1 }, None)
            .inside
            .expect("a skeleton with nodes")
            .fraction;
        if inside < 1.0 || t.mean_dist_r > 0.08 || t.coverage < rbfskel_shapes::creature::COVERAGE_BAR {
            failures.push(format!(
                "{}: {:.1}% inside, mean distance {:.3} r, coverage {:.1}%",
                r.name,
                100.0 * inside,
                t.mean_dist_r,
                100.0 * t.coverage
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// A tail as a boolean union exports it (`data/hard/sliver_tail.ply`): a
/// 16-sided cylinder of radius 0.012 on a 32-segment ball of 0.3, each
/// side one sliver from the ball to the tip, all one surface. Thinner than
/// twice the offset and with strips a fifth of its radius wide, it was
/// left unsplit as a sheet's rim would be, had no vertex along it, and the
/// skeleton was the ball's centre alone (coverage 12%).
#[test]
fn a_tail_of_slivers_keeps_its_branch() {
    let (out, t) = run_hard("sliver_tail");
    let s = out.skeleton.stats();
    assert_eq!((s.components, s.loops, s.leaves), (1, 0, 2), "{s:?}");
    assert!(t.coverage >= 0.99, "coverage {:.3}", t.coverage);
    assert!(t.mean_dist_r <= 0.05, "mean distance {:.3} r", t.mean_dist_r);
}

/// A stick figure as a boolean union exports it
/// (`data/hard/stick_figure.ply`): a ball of radius 0.25 with four legs and
/// a neck of 24 slivers each, radius 0.015, meeting the ball off its
/// centre. The field does not resolve the limbs near the crease: the neck
/// and a leg were pieces of their own that no straight segment could join
/// to the ball's centre (2 components), and the links from the centre to
/// the legs grazed the crease, their snakes pulled to the skin and out
/// (97.1% inside). The limbs' axes, continued into the ball, join them.
#[test]
fn a_stick_figures_limbs_join_its_body_inside() {
    let (mesh, out, t) = run_hard_mesh("stick_figure");
    let s = out.skeleton.stats();
    assert_eq!((s.components, s.loops, s.leaves), (1, 0, 5), "{s:?}");
    let eval = evaluate(&mesh, &out.skeleton, EvalParams { n_samples: 2000, seed: 1 }, None);
    assert_eq!(eval.inside.expect("a skeleton with nodes").fraction, 1.0);
    assert!(t.coverage >= 0.97, "coverage {:.3}", t.coverage);
    assert!(t.mean_dist_r <= 0.08, "mean distance {:.3} r", t.mean_dist_r);
}
