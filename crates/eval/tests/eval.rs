//! The measures on hand-built meshes whose answers are known.

use glam::DVec3;
use rbfskel_eval::{
    appendix_b, compare_truth, evaluate, inside_flags, inside_fraction, sample_surface, topology, EvalParams,
    SplitMix64, Truth,
};
use rbfskel_mesh::TriMesh;
use rbfskel_skeleton::Skeleton;
use std::f64::consts::{PI, TAU};

/// A closed surface of revolution about z from a profile of `(z, r)` pairs
/// running from a pole (`r = 0`) to a pole, `n` vertices around, triangles
/// counter-clockwise seen from outside.
fn revolve(profile: &[(f64, f64)], n: usize) -> TriMesh {
    assert!(profile[0].1 == 0.0 && profile[profile.len() - 1].1 == 0.0);
    let rings = profile.len() - 2;
    let mut pos = vec![DVec3::new(0.0, 0.0, profile[0].0)];
    for &(z, r) in &profile[1..profile.len() - 1] {
        for k in 0..n {
            let a = TAU * k as f64 / n as f64;
            pos.push(DVec3::new(r * a.cos(), r * a.sin(), z));
        }
    }
    pos.push(DVec3::new(0.0, 0.0, profile[profile.len() - 1].0));
    let top = pos.len() as u64 - 1;
    let ring = |i: usize, k: usize| (1 + i * n + k % n) as u64;
    let mut tris = Vec::new();
    for k in 0..n {
        tris.push([0, ring(0, k + 1), ring(0, k)]);
        tris.push([top, ring(rings - 1, k), ring(rings - 1, k + 1)]);
    }
    for i in 0..rings - 1 {
        for k in 0..n {
            tris.push([ring(i, k), ring(i, k + 1), ring(i + 1, k + 1)]);
            tris.push([ring(i, k), ring(i + 1, k + 1), ring(i + 1, k)]);
        }
    }
    TriMesh::new(pos, tris).unwrap().0
}

/// A capsule about the z axis: radius `r`, hemisphere centres at `±h`.
fn capsule(r: f64, h: f64, n: usize, m: usize) -> TriMesh {
    let mut profile = Vec::new();
    for j in 0..=m {
        let a = -PI / 2.0 + PI / 2.0 * j as f64 / m as f64;
        profile.push((-h + r * a.sin(), r * a.cos()));
    }
    for j in 0..=m {
        let a = PI / 2.0 * j as f64 / m as f64;
        profile.push((h + r * a.sin(), r * a.cos()));
    }
    profile[0].1 = 0.0;
    let last = profile.len() - 1;
    profile[last].1 = 0.0;
    revolve(&profile, n)
}

/// A cylinder with flat caps (fans around the cap centres).
fn cylinder(r: f64, h: f64, n: usize, m: usize) -> TriMesh {
    let mut profile = vec![(-h, 0.0)];
    profile.extend((0..=m).map(|j| (-h + 2.0 * h * j as f64 / m as f64, r)));
    profile.push((h, 0.0));
    revolve(&profile, n)
}

fn sphere(r: f64, n: usize) -> TriMesh {
    let profile: Vec<(f64, f64)> = (0..=n / 2)
        .map(|j| {
            let a = -PI / 2.0 + PI * j as f64 / (n / 2) as f64;
            (r * a.sin(), if j == 0 || j == n / 2 { 0.0 } else { r * a.cos() })
        })
        .collect();
    revolve(&profile, n)
}

/// A polyline skeleton through `pts`.
fn polyline(pts: &[DVec3]) -> Skeleton {
    Skeleton { nodes: pts.to_vec(), edges: (1..pts.len() as u32).map(|i| [i - 1, i]).collect(), ..Default::default() }
}

fn segment(a: DVec3, b: DVec3, pieces: usize) -> Skeleton {
    polyline(&(0..=pieces).map(|i| a.lerp(b, i as f64 / pieces as f64)).collect::<Vec<_>>())
}

fn ring(big: f64, n: usize) -> Skeleton {
    let mut s = polyline(
        &(0..n)
            .map(|i| DVec3::new(big * (TAU * i as f64 / n as f64).cos(), big * (TAU * i as f64 / n as f64).sin(), 0.0))
            .collect::<Vec<_>>(),
    );
    s.edges.push([0, n as u32 - 1]);
    s.edges.sort();
    s
}

#[test]
fn centred_axis_of_a_capsule_has_small_deviation() {
    let mesh = capsule(0.3, 0.5, 48, 12);
    let samples = sample_surface(&mesh, 20_000, 1);
    let axis = segment(DVec3::new(0.0, 0.0, -0.5), DVec3::new(0.0, 0.0, 0.5), 10);
    let b = appendix_b(&axis, &samples, mesh.diagonal()).unwrap();
    assert!(b.deviation < 0.2, "{b:?}");
    // A faceted tube is only slightly closer than r between vertices.
    assert!(b.deviation < 0.01, "{b:?}");
    assert!(b.rms_e >= 1.0 && b.rms_e < 1.01, "{b:?}");
    assert!((b.mean_rho - 0.3).abs() < 0.003, "{b:?}");
    assert_eq!(b.samples, 20_000);
    assert_eq!(b.used, 20_000);

    // Offset halfway to the surface: ρ ranges over [0.15, 0.45] per bin.
    let off = DVec3::new(0.15, 0.0, 0.0);
    let shifted = segment(DVec3::new(0.0, 0.0, -0.5) + off, DVec3::new(0.0, 0.0, 0.5) + off, 10);
    let s = appendix_b(&shifted, &samples, mesh.diagonal()).unwrap();
    assert!(s.deviation > 0.5, "{s:?}");
    assert!(s.deviation > 20.0 * b.deviation, "{s:?} vs {b:?}");
    assert!(s.max_e > 2.5, "{s:?}");
    assert!(s.rms_e > b.rms_e);
}

#[test]
fn cylinder_axis_beats_an_offset_one() {
    let mesh = cylinder(0.25, 0.6, 40, 10);
    let samples = sample_surface(&mesh, 20_000, 2);
    // Stopping a radius short of the caps, as a medial skeleton does.
    let axis = segment(DVec3::new(0.0, 0.0, -0.35), DVec3::new(0.0, 0.0, 0.35), 7);
    let b = appendix_b(&axis, &samples, mesh.diagonal()).unwrap();
    assert!(b.deviation < 0.2, "{b:?}");
    let off = DVec3::new(0.0, 0.12, 0.0);
    let shifted = segment(DVec3::new(0.0, 0.0, -0.35) + off, DVec3::new(0.0, 0.0, 0.35) + off, 7);
    let s = appendix_b(&shifted, &samples, mesh.diagonal()).unwrap();
    assert!(s.deviation > 2.0 * b.deviation && s.deviation > 0.3, "{s:?} vs {b:?}");
}

#[test]
fn appendix_b_mean_rho_is_the_brute_force_distance() {
    let mesh = TriMesh::torus(1.0, 0.3, 48, 16);
    let samples = sample_surface(&mesh, 3000, 3);
    let skel = ring(1.0, 37);
    let b = appendix_b(&skel, &samples, mesh.diagonal()).unwrap();
    let brute: f64 = samples
        .iter()
        .map(|&p| {
            skel.edges
                .iter()
                .map(|e| {
                    let (a, c) = (skel.nodes[e[0] as usize], skel.nodes[e[1] as usize]);
                    let t = ((p - a).dot(c - a) / (c - a).length_squared()).clamp(0.0, 1.0);
                    p.distance(a.lerp(c, t))
                })
                .fold(f64::INFINITY, f64::min)
        })
        .sum::<f64>()
        / samples.len() as f64;
    assert!((b.mean_rho - brute).abs() < 1e-12, "{} vs {brute}", b.mean_rho);
}

#[test]
fn appendix_b_guards_zero_radius_and_empty_skeletons() {
    let mesh = sphere(1.0, 24);
    let samples = sample_surface(&mesh, 2000, 4);
    // A skeleton node exactly on a sample: that bin's r(k) is 0.
    let skel = Skeleton { nodes: vec![samples[0]], ..Default::default() };
    let b = appendix_b(&skel, &samples, mesh.diagonal()).unwrap();
    assert_eq!(b.skipped_zero_radius, 2000);
    assert_eq!(b.used, 0);
    assert!(b.deviation.is_nan());
    assert!(appendix_b(&Skeleton::default(), &samples, mesh.diagonal()).is_none());
    // A single node at the centre of a sphere: all samples equally far.
    let c = Skeleton { nodes: vec![DVec3::ZERO], ..Default::default() };
    let b = appendix_b(&c, &samples, mesh.diagonal()).unwrap();
    assert!(b.deviation < 0.02, "{b:?}");
}

fn random_in_ball(rng: &mut SplitMix64, r: f64) -> DVec3 {
    loop {
        let p = DVec3::new(rng.next_f64(), rng.next_f64(), rng.next_f64()) * 2.0 - DVec3::ONE;
        if p.length() <= 1.0 {
            return p * r;
        }
    }
}

#[test]
fn inside_a_sphere() {
    let mesh = sphere(1.0, 40);
    let axis: Vec<DVec3> = (0..=100).map(|i| DVec3::new(0.0, 0.0, -0.95 + 1.9 * i as f64 / 100.0)).collect();
    assert_eq!(inside_fraction(&mesh, &axis), 1.0);
    let mut rng = SplitMix64::new(5);
    let inner: Vec<DVec3> = (0..1000).map(|_| random_in_ball(&mut rng, 0.98)).collect();
    assert_eq!(inside_fraction(&mesh, &inner), 1.0);
    let outer: Vec<DVec3> = (0..1000)
        .map(|_| {
            let d = random_in_ball(&mut rng, 1.0).normalize();
            d * (1.02 + 2.0 * rng.next_f64())
        })
        .collect();
    assert_eq!(inside_fraction(&mesh, &outer), 0.0);
    // The mesh's own vertices' directions, pulled in or pushed out: queries
    // in line with vertices and edges.
    let along: Vec<DVec3> = mesh.positions().iter().map(|&p| p * 0.9).collect();
    assert_eq!(inside_fraction(&mesh, &along), 1.0);
    let beyond: Vec<DVec3> = mesh.positions().iter().map(|&p| p * 1.1).collect();
    assert_eq!(inside_fraction(&mesh, &beyond), 0.0);
    assert_eq!(inside_fraction(&mesh, &[]), 0.0);
}

#[test]
fn inside_a_torus() {
    let mesh = TriMesh::torus(1.0, 0.3, 64, 24);
    let core: Vec<DVec3> =
        (0..500).map(|i| DVec3::new((TAU * i as f64 / 500.0).cos(), (TAU * i as f64 / 500.0).sin(), 0.0)).collect();
    assert_eq!(inside_fraction(&mesh, &core), 1.0);
    // The hole, the z axis, above and below the tube, and far away.
    let mut out = vec![DVec3::ZERO, DVec3::new(0.5, 0.0, 0.0), DVec3::new(0.0, 0.0, 0.5)];
    out.extend((0..200).map(|i| DVec3::new(0.0, 0.0, -2.0 + 4.0 * i as f64 / 200.0)));
    out.extend(core.iter().map(|&p| p + DVec3::new(0.0, 0.0, 0.35)));
    out.extend(core.iter().map(|&p| p * 1.35));
    out.extend(core.iter().map(|&p| p * 0.65));
    assert_eq!(inside_fraction(&mesh, &out), 0.0);
    let flags = inside_flags(&mesh, &[DVec3::X, DVec3::ZERO]);
    assert_eq!(flags, vec![true, false]);
}

#[test]
fn inside_an_axis_aligned_box_on_its_lattice() {
    // A unit cube split into a 4×4×4 lattice of quads: queries on the
    // lattice lines are in line with many vertices and edges.
    let n = 4;
    let mut pos = Vec::new();
    let mut tris = Vec::new();
    let mut face = |o: DVec3, u: DVec3, v: DVec3| {
        let base = pos.len() as u64;
        for i in 0..=n {
            for j in 0..=n {
                pos.push(o + u * (i as f64 / n as f64) + v * (j as f64 / n as f64));
            }
        }
        let id = |i: u64, j: u64| base + i * (n as u64 + 1) + j;
        for i in 0..n as u64 {
            for j in 0..n as u64 {
                tris.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                tris.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
    };
    let (x, y, z) = (DVec3::X, DVec3::Y, DVec3::Z);
    face(DVec3::ZERO, y, x);
    face(z, x, y);
    face(DVec3::ZERO, x, z);
    face(y, z, x);
    face(DVec3::ZERO, z, y);
    face(x, y, z);
    // Welding is the mesh reader's job; the faces here share positions but
    // not indices, which ray parity does not mind.
    let mesh = TriMesh::new(pos, tris).unwrap().0;
    let mut inside = Vec::new();
    let mut outside = Vec::new();
    for i in 0..=8 {
        for j in 0..=8 {
            for k in 0..=8 {
                let p = DVec3::new(i as f64, j as f64, k as f64) / 8.0;
                if (1..8).contains(&i) && (1..8).contains(&j) && (1..8).contains(&k) {
                    inside.push(p);
                }
                outside.push(p * 1.5 - DVec3::splat(0.25) + DVec3::new(2.0, 0.0, 0.0));
            }
        }
    }
    assert_eq!(inside_fraction(&mesh, &inside), 1.0);
    assert_eq!(inside_fraction(&mesh, &outside), 0.0);
}

#[test]
fn inside_an_open_sphere_is_approximately_right() {
    let closed = sphere(1.0, 40);
    let mut tris: Vec<[u64; 3]> = closed.triangles().iter().map(|t| t.map(u64::from)).collect();
    tris.remove(tris.len() / 2);
    let open = TriMesh::new(closed.positions().to_vec(), tris).unwrap().0;
    assert!(!open.topology().closed);
    let mut rng = SplitMix64::new(6);
    let inner: Vec<DVec3> = (0..1000).map(|_| random_in_ball(&mut rng, 0.95)).collect();
    assert!(inside_fraction(&open, &inner) > 0.99);
}

fn line_truth(a: DVec3, b: DVec3, r: f64) -> Truth {
    let n = ((b - a).length() / 0.01).ceil() as usize;
    Truth {
        name: "line".into(),
        polylines: vec![(0..=n).map(|i| a.lerp(b, i as f64 / n as f64).to_array()).collect()],
        radius: vec![vec![r; n + 1]],
        components: Some(1),
        loops: Some(0),
        leaves: Some(2),
        junctions: Some(0),
    }
}

fn truth_skeleton(t: &Truth) -> Skeleton {
    let mut s = Skeleton::default();
    for line in &t.polylines {
        let base = s.nodes.len() as u32;
        s.nodes.extend(line.iter().map(|p| DVec3::from_array(*p)));
        s.edges.extend((1..line.len() as u32).map(|j| [base + j - 1, base + j]));
    }
    s
}

#[test]
fn truth_against_itself_half_of_itself_and_an_offset() {
    // An L: two polylines meeting at a corner.
    let mut t = line_truth(DVec3::ZERO, DVec3::X, 0.1);
    let leg = line_truth(DVec3::X, DVec3::new(1.0, 0.6, 0.0), 0.1);
    t.polylines.extend(leg.polylines);
    t.radius.extend(leg.radius);
    let same = truth_skeleton(&t);
    let r = compare_truth(&same, &t);
    assert!(r.mean_dist_r < 1e-9 && r.max_dist_r < 1e-9, "{r:?}");
    assert_eq!(r.coverage, 1.0);
    assert_eq!(r.components_match, Some(false), "the two legs are not joined by an edge");

    let t = line_truth(DVec3::ZERO, DVec3::X, 0.1);
    let r = compare_truth(&truth_skeleton(&t), &t);
    assert_eq!((r.coverage, r.components_match, r.loops_match), (1.0, Some(true), Some(true)));
    assert!(r.step <= 0.025);

    let half = segment(DVec3::ZERO, DVec3::new(0.5, 0.0, 0.0), 3);
    let r = compare_truth(&half, &t);
    // Covered up to 0.5 plus half a radius beyond the end.
    assert!((r.coverage - 0.5).abs() < 0.07, "{r:?}");
    assert!(r.mean_dist_r < 1e-9);

    let off = segment(DVec3::new(0.0, 0.05, 0.0), DVec3::new(1.0, 0.05, 0.0), 4);
    let r = compare_truth(&off, &t);
    assert!((r.mean_dist_r - 0.5).abs() < 1e-9 && (r.max_dist_r - 0.5).abs() < 1e-9, "{r:?}");
    assert!(r.coverage > 0.99, "exactly half a radius away still counts: {r:?}");
    let far = segment(DVec3::new(0.0, 0.2, 0.0), DVec3::new(1.0, 0.2, 0.0), 4);
    let r = compare_truth(&far, &t);
    assert_eq!(r.coverage, 0.0);
    assert!((r.mean_dist_r - 2.0).abs() < 0.05, "{r:?}");
    let r = compare_truth(&Skeleton::default(), &t);
    assert_eq!(r.coverage, 0.0);
    assert!(r.mean_dist_r.is_nan());
}

#[test]
fn truth_json_tolerates_extra_and_missing_fields() {
    let t = Truth::from_json(
        r#"{"name": "x", "polylines": [[[0,0,0],[1,0,0]]], "radius": [[0.1, 0.2]], "loops": 0, "future": {"a": 1}}"#,
    )
    .unwrap();
    assert_eq!(t.loops, Some(0));
    assert_eq!(t.components, None);
    let r = compare_truth(&segment(DVec3::ZERO, DVec3::X, 1), &t);
    assert_eq!(r.components_match, None);
    assert_eq!(r.loops_match, Some(true));
    assert!(Truth::from_json(r#"{"polylines": [[[0,0,0],[1,0,0]]], "radius": [[0.1]]}"#).is_err());
    assert!(Truth::from_json(r#"{"polylines": [[[0,0,0]]]}"#).is_err());
    assert!(Truth::from_json("[").is_err());
}

#[test]
fn surface_samples_are_seeded_area_weighted_and_on_the_surface() {
    let mesh = sphere(1.0, 32);
    let a = sample_surface(&mesh, 5000, 9);
    assert_eq!(a, sample_surface(&mesh, 5000, 9));
    assert_ne!(a, sample_surface(&mesh, 5000, 10));
    let inscribed = (PI / 32.0).cos().powi(2);
    assert!(a.iter().all(|p| p.length() <= 1.0 + 1e-12 && p.length() >= inscribed - 1e-12));
    // Two triangles, areas 1 and 3: a quarter of the points on the first.
    let pos = vec![
        DVec3::ZERO,
        DVec3::new(2.0, 0.0, 0.0),
        DVec3::new(0.0, 1.0, 0.0),
        DVec3::new(0.0, 0.0, 1.0),
        DVec3::new(6.0, 0.0, 1.0),
        DVec3::new(0.0, 1.0, 1.0),
    ];
    let two = TriMesh::new(pos, vec![[0, 1, 2], [3, 4, 5]]).unwrap().0;
    let s = sample_surface(&two, 40_000, 1);
    let first = s.iter().filter(|p| p.z == 0.0).count() as f64 / s.len() as f64;
    assert!((first - 0.25).abs() < 0.01, "{first}");
    // Uniform within a triangle: the half nearer the hypotenuse gets its share.
    assert!(s.iter().all(|p| p.x >= 0.0 && p.y >= 0.0));
}

#[test]
fn evaluate_bundles_everything() {
    let mesh = TriMesh::torus(1.0, 0.3, 48, 16);
    let skel = ring(1.0, 40);
    let truth = Truth {
        name: "torus".into(),
        polylines: vec![(0..=628)
            .map(|i| {
                let a = TAU * i as f64 / 628.0;
                [a.cos(), a.sin(), 0.0]
            })
            .collect()],
        radius: vec![vec![0.3; 629]],
        components: Some(1),
        loops: Some(1),
        leaves: Some(0),
        junctions: Some(0),
    };
    let params = EvalParams { n_samples: 5000, seed: 3 };
    let rep = evaluate(&mesh, &skel, params, Some(&truth));
    assert_eq!(rep.mesh.triangles, 48 * 16 * 2);
    assert!(rep.topology.mesh_closed);
    assert_eq!(rep.topology.mesh_genus, 1);
    assert!(rep.topology.loops_match && rep.topology.components_match);
    let b = rep.appendix_b.as_ref().unwrap();
    assert!(b.deviation < 0.2, "{b:?}");
    assert_eq!(rep.inside.as_ref().unwrap().fraction, 1.0);
    let tr = rep.truth.as_ref().unwrap();
    assert_eq!(tr.coverage, 1.0);
    assert!(tr.mean_dist_r < 0.02, "{tr:?}");
    assert_eq!((tr.components_match, tr.loops_match), (Some(true), Some(true)));
    assert_eq!(rep, evaluate(&mesh, &skel, params, Some(&truth)), "deterministic");

    let text = rep.to_text();
    assert!(text.contains("deviation = sqrt(mean((e-1)^2))"), "{text}");
    assert!(text.contains("rms e"), "{text}");
    assert!(text.contains("100.0% of"), "{text}");
    assert!(text.contains("truth \"torus\""), "{text}");
    let json = serde_json::to_value(&rep).unwrap();
    assert_eq!(json["topology"]["skeleton"]["loops"], 1);
    assert!(json["appendix_b"]["deviation"].as_f64().unwrap() < 0.2);

    // A skeleton that misses the loop and leaves the mesh.
    let mut broken = skel.clone();
    broken.edges.pop();
    broken.nodes[5] = DVec3::new(3.0, 3.0, 3.0);
    let rep = evaluate(&mesh, &broken, params, None);
    assert!(!rep.topology.loops_match);
    assert!(rep.inside.unwrap().fraction < 1.0);
    assert!(rep.truth.is_none());
    let t = topology(&mesh, &Skeleton::default());
    assert!(!t.components_match);
    let empty = evaluate(&mesh, &Skeleton::default(), params, None);
    assert!(empty.appendix_b.is_none() && empty.inside.is_none());
    assert!(empty.to_text().contains("empty skeleton"));
}

/// A million triangles with a thousand queries: the acceleration grid must
/// keep this to well under a second (3M triangles took 1.7 s on 2 cores).
#[test]
fn inside_on_a_million_triangles_is_fast() {
    let mesh = sphere(1.0, 1000);
    assert!(mesh.triangles().len() > 990_000);
    let mut rng = SplitMix64::new(8);
    let mut pts: Vec<DVec3> = (0..1000).map(|_| random_in_ball(&mut rng, 0.99)).collect();
    pts.extend((0..1000).map(|_| random_in_ball(&mut rng, 1.0).normalize() * 1.01));
    let t = std::time::Instant::now();
    let flags = inside_flags(&mesh, &pts);
    let took = t.elapsed();
    assert!(flags[..1000].iter().all(|&b| b) && flags[1000..].iter().all(|&b| !b));
    // Generous: the machine is shared; a brute-force scan would take minutes.
    assert!(took.as_secs_f64() < 15.0, "{took:?}");
}

/// An inside-out mesh, wholly or in patches (as exporters leave them), is
/// the same solid: the report judges the skeleton against it as the
/// pipeline does, not against a winding of −1.
#[test]
fn a_flipped_mesh_bounds_the_same_solid() {
    let mesh = capsule(0.3, 0.5, 48, 12);
    let axis = segment(DVec3::new(0.0, 0.0, -0.5), DVec3::new(0.0, 0.0, 0.5), 10);
    let flip = |keep: &dyn Fn(usize) -> bool| {
        let tris: Vec<[u64; 3]> = mesh
            .triangles()
            .iter()
            .enumerate()
            .map(|(i, t)| {
                let t = t.map(u64::from);
                if keep(i) {
                    t
                } else {
                    [t[0], t[2], t[1]]
                }
            })
            .collect();
        TriMesh::new(mesh.positions().to_vec(), tris).unwrap().0
    };
    let reference = evaluate(&mesh, &axis, EvalParams::default(), None);
    for m in [flip(&|_| false), flip(&|i| i % 3 != 0)] {
        let r = evaluate(&m, &axis, EvalParams::default(), None);
        assert_eq!(r.inside.as_ref().unwrap().fraction, 1.0, "{:?}", r.inside);
        assert_eq!(r.appendix_b, reference.appendix_b);
        assert!(r.topology.mesh_closed);
    }
}

/// Components are judged against the solid's bodies: two boxes passing
/// through each other (a CAD soup) are one body and want one skeleton
/// component; set apart they are two.
#[test]
fn a_soup_of_crossing_parts_is_one_body_and_wants_one_component() {
    let bar = |lo: DVec3, hi: DVec3| TriMesh::box_between(lo, hi);
    let crossing = TriMesh::concat([
        &bar(DVec3::new(-1.0, -0.1, -0.1), DVec3::new(1.0, 0.1, 0.1)),
        &bar(DVec3::new(-0.1, -1.0, -0.1), DVec3::new(0.1, 1.0, 0.1)),
    ]);
    let cross = Skeleton {
        nodes: vec![
            DVec3::new(-0.9, 0.0, 0.0),
            DVec3::ZERO,
            DVec3::new(0.9, 0.0, 0.0),
            DVec3::new(0.0, -0.9, 0.0),
            DVec3::new(0.0, 0.9, 0.0),
        ],
        edges: vec![[0, 1], [1, 2], [1, 3], [1, 4]],
        ..Default::default()
    };
    let t = topology(&crossing, &cross);
    assert_eq!((t.mesh_components, t.mesh_bodies), (2, 1));
    assert!(t.components_match, "{t:?}");

    let apart = TriMesh::concat([
        &bar(DVec3::new(-1.0, -0.1, -0.1), DVec3::new(1.0, 0.1, 0.1)),
        &bar(DVec3::new(-1.0, 0.9, -0.1), DVec3::new(1.0, 1.1, 0.1)),
    ]);
    let t = topology(&apart, &segment(DVec3::new(-0.9, 0.0, 0.0), DVec3::new(0.9, 0.0, 0.0), 4));
    assert_eq!((t.mesh_components, t.mesh_bodies), (2, 2));
    assert!(!t.components_match, "one component for two bodies");

    // A capsule cut open across a quarter of its surface (a hemisphere
    // gone, as a scan leaves a base) is still a body; a lone square sheet
    // is none.
    let ball = capsule(0.5, 0.5, 24, 8);
    let kept: Vec<[u32; 3]> =
        ball.triangles().iter().filter(|t| t.iter().any(|&v| ball.positions()[v as usize].z < 0.5)).copied().collect();
    let (cut, _) = ball.part(&kept);
    let t = topology(&cut.expect("the capsule less its end"), &Skeleton::default());
    assert_eq!((t.mesh_closed, t.mesh_bodies), (false, 1));
    let sheet =
        TriMesh::new(vec![DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y], vec![[0, 1, 2], [0, 2, 3]])
            .expect("a square")
            .0;
    assert_eq!(topology(&sheet, &Skeleton::default()).mesh_bodies, 0);
}

#[test]
fn a_ring_of_overlapping_balls_has_the_genus_of_their_union() {
    // Ten balls, each a closed surface of genus 0, overlapping round a
    // circle: one body whose solid has a handle, as a CAD soup's parts
    // close one between them. The surfaces say genus 0; the solid's loop
    // is the skeleton's.
    let balls: Vec<TriMesh> = (0..10)
        .map(|i| {
            let a = TAU * i as f64 / 10.0;
            sphere(0.35, 24).map_positions(|p| p + DVec3::new(a.cos(), a.sin(), 0.0))
        })
        .collect();
    let mesh = TriMesh::concat(&balls);
    let rep = evaluate(&mesh, &ring(1.0, 60), EvalParams { n_samples: 2000, seed: 1 }, None);
    let t = &rep.topology;
    assert_eq!((t.mesh_components, t.mesh_bodies, t.mesh_genus, t.solid_genus), (10, 1, 0, 1), "{t:?}");
    assert!(t.loops_match && t.components_match);
    assert!(rep.to_text().contains("genus 0 (the solid's: 1)"), "{}", rep.to_text());
    // Apart, they are ten balls and no loop.
    let apart: Vec<TriMesh> =
        (0..10).map(|i| sphere(0.2, 24).map_positions(|p| p + DVec3::new(i as f64, 0.0, 0.0))).collect();
    let t = topology(&TriMesh::concat(&apart), &Skeleton::default());
    assert_eq!((t.mesh_bodies, t.solid_genus), (10, 0));
}
