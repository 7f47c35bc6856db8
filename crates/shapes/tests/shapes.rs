//! The shapes' meshes are valid test inputs and their truth is consistent.

use glam::DVec3;
use rbfskel_shapes::{self as shapes, Meshed, Shape, Truth, DEFAULT_VERTICES};
use std::sync::OnceLock;

/// Meshing every shape takes a few seconds, so the tests share one set.
fn meshed() -> &'static [(Shape, Meshed)] {
    static CELL: OnceLock<Vec<(Shape, Meshed)>> = OnceLock::new();
    CELL.get_or_init(|| {
        shapes::all()
            .into_iter()
            .map(|s| {
                let m = s.mesh_with_info(DEFAULT_VERTICES);
                (s, m)
            })
            .collect()
    })
}

/// (name, components, loops, leaves, junctions) as documented on each
/// constructor.
const EXPECTED: [(&str, usize, usize, usize, usize); 8] = [
    ("capsule", 1, 0, 2, 0),
    ("bent_tube", 1, 0, 2, 0),
    ("torus", 1, 1, 0, 0),
    ("octopus", 1, 0, 8, 1),
    ("quadruped", 1, 0, 6, 2),
    ("noisy_quadruped", 1, 0, 6, 2),
    ("hand", 1, 0, 6, 2),
    ("genus2", 1, 2, 0, 2),
];

#[test]
fn meshes_are_closed_manifolds_of_the_truth_genus() {
    for (s, m) in meshed() {
        let topo = m.mesh.topology();
        let truth = s.truth();
        assert!(topo.closed, "{}: {topo:?}", s.name);
        assert_eq!(topo.components, 1, "{}", s.name);
        assert_eq!(topo.genus, truth.loops as i64, "{}", s.name);
        let vol = m.mesh.signed_volume_of(0..m.mesh.triangles().len());
        assert!(vol > 0.0, "{}: normals point inward", s.name);
    }
}

#[test]
fn vertex_counts_are_near_the_target() {
    for (s, m) in meshed() {
        let n = m.mesh.n_vertices() as f64;
        let t = DEFAULT_VERTICES as f64;
        assert!((0.7 * t..=1.3 * t).contains(&n), "{}: {n} vertices", s.name);
    }
}

#[test]
fn vertices_lie_on_the_surface() {
    for (s, m) in meshed() {
        // Noise moves vertices along the mesh normal, which is close to but
        // not exactly the SDF gradient.
        let tol = 0.1 * m.grid_spacing + 1.01 * m.noise_amplitude;
        for &p in m.mesh.positions() {
            let d = s.sdf(p);
            assert!(d.abs() < tol, "{}: vertex {p} at distance {d}", s.name);
        }
        if s.noise.is_none() {
            let worst = m.mesh.positions().iter().map(|&p| s.sdf(p).abs()).fold(0.0, f64::max);
            assert!(worst < 1e-9, "{}: {worst}", s.name);
        } else {
            assert!(m.noise_amplitude > 0.0);
        }
    }
}

#[test]
fn triangles_are_well_shaped_and_face_outward() {
    for (s, m) in meshed() {
        let pos = m.mesh.positions();
        let mut min_angle = f64::INFINITY;
        let mut mean_edge = 0.0;
        for t in m.mesh.triangles() {
            let p = t.map(|v| pos[v as usize]);
            for k in 0..3 {
                let (a, b, c) = (p[k], p[(k + 1) % 3], p[(k + 2) % 3]);
                min_angle = min_angle.min((b - a).angle_between(c - a).to_degrees());
                mean_edge += (b - a).length();
            }
            // Noise can tilt triangles in the sharp crotch between legs past
            // the nearest leg's normal; those are checked against the clean
            // mesh instead.
            if s.noise.is_none() {
                let n = (p[1] - p[0]).cross(p[2] - p[0]).normalize();
                let (_, g) = s.sdf_grad((p[0] + p[1] + p[2]) / 3.0);
                assert!(n.dot(g) > 0.0, "{}: a triangle faces inward", s.name);
            }
        }
        mean_edge /= 3.0 * m.mesh.triangles().len() as f64;
        assert!(min_angle > 15.0, "{}: smallest angle {min_angle}°", s.name);
        // No near-duplicate vertices (they make RBF systems singular).
        for t in m.mesh.triangles() {
            for k in 0..3 {
                let e = pos[t[k] as usize] - pos[t[(k + 1) % 3] as usize];
                assert!(e.length() > 0.05 * mean_edge, "{}: short edge {}", s.name, e.length());
            }
        }
    }
}

#[test]
fn noise_only_moves_vertices() {
    let all = meshed();
    let clean = &all.iter().find(|(s, _)| s.name == "quadruped").unwrap().1.mesh;
    let (s, noisy) = all.iter().find(|(s, _)| s.name == "noisy_quadruped").unwrap();
    let noisy = &noisy.mesh;
    assert_eq!(clean.triangles(), noisy.triangles());
    let amplitude = s.noise.unwrap().amplitude * clean.diagonal();
    let mut moved = 0.0f64;
    for (a, b) in clean.positions().iter().zip(noisy.positions()) {
        moved = moved.max(a.distance(*b));
    }
    assert!(moved <= amplitude * (1.0 + 1e-9) && moved > 0.5 * amplitude);
    let normal = |m: &rbfskel_mesh::TriMesh, t: [u32; 3]| {
        let p = t.map(|v| m.positions()[v as usize]);
        (p[1] - p[0]).cross(p[2] - p[0]).normalize()
    };
    for &t in clean.triangles() {
        assert!(normal(clean, t).dot(normal(noisy, t)) > 0.5, "noise folded a triangle");
    }
    // Reproducible from the seed, different for another seed.
    assert_eq!(&shapes::noisy_quadruped(shapes::DEFAULT_NOISE_SEED).mesh(DEFAULT_VERTICES), noisy);
    assert_ne!(shapes::noisy_quadruped(7).mesh(DEFAULT_VERTICES).positions(), noisy.positions());
}

#[test]
fn meshing_does_not_depend_on_thread_count() {
    let s = shapes::quadruped();
    let run = |threads| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| s.mesh(1200))
    };
    let (a, b) = (run(1), run(3));
    assert_eq!(a, b);
}

#[test]
fn other_targets_work() {
    for (s, target) in [(shapes::torus(), 400), (shapes::genus2(), 6000)] {
        let m = s.mesh(target);
        let topo = m.topology();
        assert!(topo.closed);
        assert_eq!(topo.genus, s.truth().loops as i64);
        let n = m.n_vertices() as f64;
        assert!((0.75 * target as f64..=1.25 * target as f64).contains(&n), "{}: {n}", s.name);
    }
}

#[test]
fn truth_topology_is_as_documented() {
    for (name, components, loops, leaves, junctions) in EXPECTED {
        let t = shapes::by_name(name).unwrap().truth();
        assert_eq!(t.name, name);
        assert_eq!((t.components, t.loops, t.leaves, t.junctions), (components, loops, leaves, junctions), "{name}");
        let g = t.truth_graph();
        assert_eq!((g.components(), g.loops(), g.leaves(), g.junctions()), (components, loops, leaves, junctions));
    }
    assert_eq!(shapes::all().len(), EXPECTED.len());
}

#[test]
fn truth_points_are_inside_with_their_radius() {
    for s in shapes::all() {
        let t = s.truth();
        assert_eq!(t.polylines.len(), t.radius.len());
        for (pl, rl) in t.polylines.iter().zip(&t.radius) {
            assert_eq!(pl.len(), rl.len());
            for w in pl.windows(2) {
                let d = DVec3::from_array(w[0]).distance(DVec3::from_array(w[1]));
                assert!(d <= shapes::TRUTH_SPACING + 1e-12 && d > 0.0, "{}: spacing {d}", s.name);
            }
            for (p, &r) in pl.iter().zip(rl) {
                let d = s.sdf(DVec3::from_array(*p));
                assert!(d < 0.0 && r > 0.0, "{}: {p:?}", s.name);
                assert_eq!(r, -d);
            }
        }
        let (pts, rad) = t.sample_points();
        assert_eq!(pts.len(), rad.len());
        assert!(pts.len() < t.polylines.iter().map(Vec::len).sum::<usize>() || t.polylines.len() == 1);
    }
}

#[test]
fn specific_truth_values() {
    let t = shapes::octopus().truth();
    let g = t.truth_graph();
    let hub = g.degrees().iter().position(|&d| d == 8).unwrap();
    assert!(g.nodes[hub].length() < 1e-12);
    // Inside the body the arm's radius is the body's depth.
    assert!((t.radius[0][0] - 0.35).abs() < 1e-12);

    let t = shapes::torus().truth();
    let pl = &t.polylines[0];
    assert_eq!(pl.first(), pl.last());
    for p in pl {
        assert!((DVec3::from_array(*p).length() - 0.75).abs() < 1e-12);
    }
    assert!(t.radius[0].iter().all(|&r| (r - 0.25).abs() < 1e-12));

    let g = shapes::quadruped().truth().truth_graph();
    let mut junctions: Vec<DVec3> =
        g.degrees().iter().zip(&g.nodes).filter(|(&d, _)| d >= 3).map(|(_, &p)| p).collect();
    junctions.sort_by(|a, b| a.x.total_cmp(&b.x));
    assert_eq!(junctions, vec![DVec3::new(-0.4, 0.0, 0.0), DVec3::new(0.4, 0.0, 0.0)]);
    assert!(g.degrees().iter().filter(|&&d| d >= 3).all(|&d| d == 4));
}

fn assert_close(a: &Truth, b: &Truth) {
    assert_eq!(a.name, b.name);
    assert_eq!((a.components, a.loops, a.leaves, a.junctions), (b.components, b.loops, b.leaves, b.junctions));
    assert_eq!(a.polylines.len(), b.polylines.len());
    for (p, q) in a.polylines.iter().flatten().zip(b.polylines.iter().flatten()) {
        assert!(DVec3::from_array(*p).distance(DVec3::from_array(*q)) < 1e-12);
    }
    for (p, q) in a.radius.iter().flatten().zip(b.radius.iter().flatten()) {
        assert!((p - q).abs() < 1e-12);
    }
    assert_eq!(a.truth_graph().edges, b.truth_graph().edges);
}

#[test]
fn truth_json_round_trips() {
    for s in shapes::all() {
        let t = s.truth();
        let back: Truth = serde_json::from_str(&t.to_json()).unwrap();
        assert_close(&t, &back);
        let back: Truth = serde_json::from_str(&serde_json::to_string(&t).unwrap()).unwrap();
        assert_close(&t, &back);
    }
}

#[test]
fn committed_truth_files_are_current() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/shapes");
    for s in shapes::all() {
        let path = dir.join(format!("{}.truth.json", s.name));
        // Absent before the first `cargo xtask shapes`; nothing to compare.
        let Ok(text) = std::fs::read_to_string(&path) else {
            continue;
        };
        let on_disk: Truth = serde_json::from_str(&text).unwrap();
        assert_close(&s.truth(), &on_disk);
    }
}

#[test]
fn off_output_is_well_formed() {
    let (_, m) = &meshed()[0];
    let off = shapes::off_string(&m.mesh);
    let mut lines = off.lines();
    assert_eq!(lines.next(), Some("OFF"));
    let counts = format!("{} {} 0", m.mesh.n_vertices(), m.mesh.triangles().len());
    assert_eq!(lines.next(), Some(counts.as_str()));
    let first: Vec<f64> = lines.next().unwrap().split(' ').map(|x| x.parse().unwrap()).collect();
    assert_eq!(first, m.mesh.positions()[0].to_array());
    assert_eq!(off.lines().count(), 2 + m.mesh.n_vertices() + m.mesh.triangles().len());
    assert!(off.lines().last().unwrap().starts_with("3 "));
}

#[test]
fn the_eared_shape_is_a_closed_sphere_with_a_thin_ear() {
    let s = shapes::eared();
    let t = s.truth();
    assert_eq!((t.components, t.loops, t.leaves, t.junctions), (1, 0, 3, 1));
    let m = s.mesh_with_info(DEFAULT_VERTICES);
    let topo = m.mesh.topology();
    assert!(topo.closed && topo.genus == 0 && topo.components == 1, "{topo:?}");
    // The grid resolved the ear: vertices on both of its faces.
    let ear = |z: f64| m.mesh.positions().iter().any(|p| p.y > 0.5 && (p.z - z).abs() < 1e-3);
    assert!(ear(0.035) && ear(-0.035));
    for p in m.mesh.positions() {
        assert!(s.sdf(*p).abs() < 1e-6, "{p} is off the surface");
    }
}

#[test]
fn names_are_unique_and_found() {
    let all: Vec<Shape> = shapes::all().into_iter().chain(shapes::extra()).collect();
    for s in &all {
        assert_eq!(shapes::by_name(s.name).as_ref(), Some(s));
    }
    let mut names: Vec<_> = all.iter().map(|s| s.name).collect();
    names.sort_unstable();
    names.dedup();
    assert_eq!(names.len(), all.len());
    assert!(shapes::by_name("nope").is_none());
}

#[test]
fn large_targets_are_split_onto_the_surface() {
    let s = shapes::torus();
    let target = shapes::SUBDIVIDE_ABOVE + shapes::SUBDIVIDE_ABOVE / 5;
    let m = s.mesh(target);
    let topo = m.topology();
    assert!(topo.closed);
    assert_eq!((topo.components, topo.genus), (1, 1));
    let n = m.n_vertices() as f64;
    assert!((0.75 * target as f64..=1.25 * target as f64).contains(&n), "{n}");
    let worst = m.positions().iter().map(|&p| s.sdf(p).abs()).fold(0.0, f64::max);
    assert!(worst < 1e-9, "{worst}");
}

#[test]
fn axes_that_cross_join_at_the_crossing() {
    let t = rbfskel_shapes::rough::cross().truth();
    assert_eq!((t.components, t.loops, t.leaves, t.junctions), (1, 0, 4, 1));
    // Parallel and skew axes do not meet.
    let apart = rbfskel_shapes::Shape {
        name: "apart",
        primitives: vec![
            rbfskel_shapes::Primitive::capsule(glam::DVec3::new(-1.0, 0.0, 0.0), glam::DVec3::new(1.0, 0.0, 0.0), 0.1),
            rbfskel_shapes::Primitive::capsule(glam::DVec3::new(0.0, -1.0, 0.5), glam::DVec3::new(0.0, 1.0, 0.5), 0.1),
        ],
        noise: None,
    };
    assert_eq!(apart.truth().components, 2);
}

/// Boundary loops of a mesh, over all its components.
fn holes(m: &rbfskel_mesh::TriMesh) -> i64 {
    let et = rbfskel_mesh::EdgeTopology::of(m);
    rbfskel_mesh::Components::of(m).euler(m.triangles(), &et).iter().map(|c| c.boundary_loops).sum()
}

#[test]
fn many_holes_are_separate_and_of_the_issues_sizes() {
    let octopus = shapes::octopus();
    for vertices in [4000, 40000] {
        let clean = octopus.mesh(vertices);
        let holed = shapes::rough::with_holes(&octopus, &clean, 20, &[0.015, 0.025, 0.035, 0.045, 0.03], 7);
        assert_eq!(holes(&holed), 20, "{vertices}: one boundary loop per hole");
        // Issue 14: 0.5% to 10% of the area in all.
        let lost = 1.0 - holed.area() / clean.area();
        assert!((0.005..=0.1).contains(&lost), "{vertices}: {:.2}% of the area removed", 100.0 * lost);
        let topo = holed.topology();
        assert_eq!((topo.components, topo.genus), (1, 0));
    }
}

#[test]
fn the_scene_is_thirty_bodies_none_touching() {
    let scene = shapes::rough::scene();
    let t = scene.truth();
    assert_eq!((t.components, t.loops, t.leaves), (30, 10, 20));
    // Every point of a primitive is within its radius of its axis and the
    // distance is 1-Lipschitz, so the least distance of another's surface
    // from its axis, less its radius, bounds the gap between them.
    for (i, p) in scene.primitives.iter().enumerate() {
        for (j, q) in scene.primitives.iter().enumerate().filter(|&(j, _)| j != i) {
            let axis = (0..=100).map(|k| q.sdf(p.axis_point(k as f64 / 100.0)));
            let gap = axis.fold(f64::INFINITY, f64::min) - p.radius();
            assert!(gap > 0.05, "bodies {i} and {j} are {gap} apart");
        }
    }
    let m = scene.mesh(4000);
    assert_eq!(m.topology().components, 30);
}

#[test]
fn a_stretched_mesh_is_on_the_surface_with_long_triangles() {
    let torus = shapes::torus();
    let mesh = shapes::rough::stretched(&torus, 4000, DVec3::new(10.0, 1.0, 1.0));
    let topo = mesh.topology();
    assert!(topo.closed);
    assert_eq!((topo.components, topo.genus), (1, 1));
    let worst = mesh.positions().iter().map(|&p| torus.sdf(p).abs()).fold(0.0, f64::max);
    assert!(worst < 1e-9, "{worst}");
    // Where the surface runs along x (its normal across x), edges run
    // along x far more than in an even mesh of the same torus.
    let along = |m: &rbfskel_mesh::TriMesh| {
        let p = m.positions();
        let (mut x, mut yz) = (0.0, 0.0);
        for t in m.triangles() {
            let [a, b, c] = t.map(|v| p[v as usize]);
            if (b - a).cross(c - a).normalize().x.abs() > 0.2 {
                continue;
            }
            for k in 0..3 {
                let d = p[t[k] as usize] - p[t[(k + 1) % 3] as usize];
                x += d.x.abs();
                yz += d.y.hypot(d.z);
            }
        }
        x / yz
    };
    let (stretched, even) = (along(&mesh), along(&torus.mesh(4000)));
    assert!(stretched > 5.0 * even, "x over yz edge extent {stretched} against {even} evenly");
}

#[test]
fn a_sliver_capsule_is_closed_on_the_surface_and_made_of_slivers() {
    let mesh = shapes::rough::sliver_capsule(0.75, 0.25, 89);
    let topo = mesh.topology();
    assert!(topo.closed);
    assert_eq!((topo.components, topo.genus), (1, 0));
    let capsule = shapes::capsule();
    let worst = mesh.positions().iter().map(|&p| capsule.sdf(p).abs()).fold(0.0, f64::max);
    assert!(worst < 1e-12, "{worst}");
    // Outward: the divergence theorem gives the capsule's volume.
    let vol = mesh.signed_volume_of(0..mesh.triangles().len());
    let p = mesh.positions();
    let exact = std::f64::consts::PI * 0.25f64.powi(2) * (1.5 + 4.0 / 3.0 * 0.25);
    assert!((vol - exact).abs() < 0.01 * exact, "{vol} against {exact}");
    let longest = mesh
        .triangles()
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| p[v as usize]);
            let l = (b - a).length().max((c - b).length()).max((a - c).length());
            l * l / (b - a).cross(c - a).length()
        })
        .fold(0.0, f64::max);
    assert!(longest > 50.0, "longest edge over height {longest}");
}

#[test]
fn the_low_poly_members_are_closed_solids_without_truth_but_the_sheet_chair() {
    for r in shapes::rough::low_poly() {
        let topo = r.mesh.topology();
        if r.name == "sheet_chair" {
            // Open by design: a seat and a back of one quad each (6
            // boundary edges) over four closed box legs.
            assert!(r.shape.is_none() && topo.boundary_edges == 6 && topo.components == 5, "{topo:?}");
            continue;
        }
        // No hole; the walled bar's wall meets its surface along edges of
        // three triangles, the shelf's welded corners are edges of four:
        // no other member has such an edge.
        assert!(r.shape.is_none() && topo.boundary_edges == 0, "{}", r.name);
        assert_eq!(topo.closed, !["bar_walled", "shelf"].contains(&r.name.as_str()), "{}", r.name);
        // The ladder and the wheel are soups: seven closed shells, one
        // solid (the wheel's rim a torus).
        let shells = if ["ladder", "wheel"].contains(&r.name.as_str()) { 7 } else { 1 };
        if r.name == "shelf" {
            // Welded where boxes meet: its surface is non-manifold, and
            // its 5 boxes are 2 surface components (the sides joined by the
            // outer boards' corners, the middle board apart).
            assert_eq!(topo.components, 2);
            continue;
        }
        // The wheel's rim is a torus, and the pipe one piece of genus 1.
        let genus = if ["wheel", "pipe_64"].contains(&r.name.as_str()) { 1 } else { 0 };
        assert_eq!((topo.components, topo.genus), (shells, genus), "{}", r.name);
    }
}

#[test]
fn a_sliver_torus_is_closed_on_the_surface_and_outward() {
    let mesh = shapes::rough::sliver_torus(0.75, 0.25, 16, 250);
    let topo = mesh.topology();
    assert!(topo.closed);
    assert_eq!((topo.components, topo.genus), (1, 1));
    let torus = shapes::torus();
    let worst = mesh.positions().iter().map(|&p| torus.sdf(p).abs()).fold(0.0, f64::max);
    assert!(worst < 1e-12, "{worst}");
    let vol = mesh.signed_volume_of(0..mesh.triangles().len());
    // 2π²Rr², less what the flat bands cut off (a few percent).
    let exact = 2.0 * std::f64::consts::PI.powi(2) * 0.75 * 0.25f64.powi(2);
    assert!(vol > 0.95 * exact && vol < exact, "{vol} against {exact}");
}
