//! Property tests: the skeleton moves with the shape under rigid motions and
//! uniform scalings, does not depend on how vertices and faces are numbered,
//! and survives every output format.
//!
//! The normalisation into the cube follows the shape (principal axes, box in
//! that frame), so a moved mesh has the same cube coordinates and the same
//! derived parameters up to rounding. The method still amplifies rounding:
//! it stops each ascent at the first step that does not climb, so even a
//! translation alone, which changes cube coordinates only in the last bits,
//! moves the skeleton by up to 0.8% of the bounding-box diagonal on
//! `genus2` and 2.1% on `bent_tube` (30 random translations). Skeletons are
//! therefore compared as point sets, within a tolerance set by that floor.
//! Few cases each and a fixed seed keep the suite fast and reproducible.

mod support;

use glam::{DQuat, DVec3};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use rbfskel_skeleton::io::{read, write, Format};
use rbfskel_skeleton::Skeleton;
use std::collections::HashMap;
use std::sync::OnceLock;
use support::*;

/// The shapes of the motion test and how far, as a fraction of the
/// bounding-box diagonal, each skeleton may move.
///
/// `genus2` (two loops, no free ends): at most 1.1% over 30 random motions
/// and 0.9% over this test's cases, so 1.5%; with the axis-aligned box the
/// normalisation used before, it moved by up to 3.0% and the bound was 3%.
/// `bent_tube` (free ends, which move first): at most 2.1%, the same as
/// under translations alone, so 3%; before, its derived RBF radius changed
/// with the orientation (0.117–0.157 cube units) and its tips moved by up
/// to 3.5%, so it could not be tested at all. `capsule` is left out: its
/// ascents stop anywhere on a flat ridge, 3–9% apart under rounding-level
/// changes.
const MOTION_SHAPES: [(&str, f64); 2] = [("genus2", 0.015), ("bent_tube", 0.03)];

/// The shape of the permutation test: branches with free ends, which are
/// what moves first when anything changes (0.3–0.5% of the diagonal).
const PERMUTATION_SHAPE: &str = "bent_tube";

/// Tolerance of the permutation test, as a fraction of the diagonal.
const PERMUTATION_TOLERANCE: f64 = 0.03;

fn config() -> Config {
    Config { cases: 8, failure_persistence: None, rng_seed: RngSeed::Fixed(0x5eed), ..Config::default() }
}

/// A shape, its skeleton and the RBF radius derived for it (cube units),
/// computed once per test binary.
fn baseline(name: &'static str) -> &'static (rbfskel_mesh::TriMesh, Skeleton, f64) {
    type Cell = OnceLock<(rbfskel_mesh::TriMesh, Skeleton, f64)>;
    static GENUS2: Cell = OnceLock::new();
    static BENT_TUBE: Cell = OnceLock::new();
    let cell = match name {
        "genus2" => &GENUS2,
        "bent_tube" => &BENT_TUBE,
        _ => panic!("no baseline cell for {name}"),
    };
    cell.get_or_init(|| {
        let m = shape(name);
        let out = pou(&m);
        (m, out.skeleton, out.report.resolved.rbf_radius)
    })
}

/// A uniformly distributed rotation from three uniform numbers (Shoemake).
fn rotation(u: [f64; 3]) -> DQuat {
    let (a, b) = ((1.0 - u[0]).sqrt(), u[0].sqrt());
    let (t1, t2) = (std::f64::consts::TAU * u[1], std::f64::consts::TAU * u[2]);
    DQuat::from_xyzw(a * t1.sin(), a * t1.cos(), b * t2.sin(), b * t2.cos()).normalize()
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn rigid_motions_and_uniform_scalings_move_the_skeleton_with_the_shape(
        u in prop::array::uniform3(0.0f64..1.0),
        t in prop::array::uniform3(-1000.0f64..1000.0),
        log_scale in -2.0f64..2.0,
    ) {
        let (q, t, s) = (rotation(u), DVec3::from_array(t), 10f64.powf(log_scale));
        let f = |p: DVec3| q * p * s + t;
        for (name, tolerance) in MOTION_SHAPES {
            let (m, base, rbf_radius) = baseline(name);
            let out = pou(&moved(m, f));
            assert_sane(name, &moved(m, f), &out.skeleton);
            // The cube-unit parameters are the shape's, not the pose's.
            let r = out.report.resolved.rbf_radius;
            prop_assert!((r / rbf_radius - 1.0).abs() < 1e-9, "{name}: RBF radius {r} vs {rbf_radius} unmoved");
            let want = moved_skeleton(base, f);
            let d = m.diagonal() * s;
            let h = skeleton_distance(&out.skeleton, &want, 0.005 * d);
            prop_assert!(
                h <= tolerance * d,
                "{name}: Hausdorff {:.4} of the diagonal (rotation {q}, scale {s}, t {t})",
                h / d
            );
        }
        // Loop counts are not compared: a half-turn about an axis in the xy
        // plane, scaled by 10^-0.90376 and moved by (0, 531.4, 312.6), gave
        // `genus2` a third, tiny loop that the unmoved shape does not have
        // (rounding-level changes decide whether a short cycle survives).
    }

    #[test]
    fn vertex_and_face_order_permutations_do_not_change_the_skeleton(seed in any::<u64>()) {
        let (m, base, _) = baseline(PERMUTATION_SHAPE);
        let p = permuted(m, seed);
        let out = pou(&p);
        assert_sane("permuted shape", &p, &out.skeleton);
        let d = m.diagonal();
        let h = skeleton_distance(&out.skeleton, base, 0.005 * d);
        prop_assert!(h <= PERMUTATION_TOLERANCE * d, "Hausdorff {:.4} of the diagonal (seed {seed})", h / d);
        let (got, want) = (out.skeleton.stats(), base.stats());
        prop_assert_eq!((got.components, got.loops), (want.components, want.loops));
    }

    #[test]
    fn every_skeleton_format_round_trips(s in skeleton(false), forest in skeleton(true)) {
        let dir = TempDir::new("props");
        for format in Format::ALL {
            // SWC holds forests only; the others take any graph.
            let s = if format == Format::Swc { &forest } else { &s };
            let path = dir.join(&format!("s.{}", format.extension()));
            write(s, &serde_json::json!({"k": 1}), &path).expect("writes");
            let back = read(&path).expect("reads back");
            assert_round_trip(format, s, &back);
        }
    }
}

#[test]
fn pipeline_skeleton_round_trips_through_every_format() {
    // A tree, so that SWC can hold it too.
    let (_, s, _) = baseline(PERMUTATION_SHAPE);
    let dir = TempDir::new("props");
    for format in Format::ALL {
        let path = dir.join(&format!("s.{}", format.extension()));
        write(s, &serde_json::Value::Null, &path).expect("writes");
        assert_round_trip(format, s, &read(&path).expect("reads back"));
    }
}

/// Checks what `format` promises to keep: everything for JSON; nodes, edges
/// and radii for PLY; nodes and edges for OBJ; for SWC, which renumbers
/// nodes, the same nodes, edges and radii up to numbering.
fn assert_round_trip(format: Format, s: &Skeleton, back: &Skeleton) {
    match format {
        Format::Json => {
            // Bit for bit: the writer prints the shortest decimal that
            // reads back to the same double, and serde_json's
            // `float_roundtrip` feature (on in the workspace) parses it
            // correctly rounded; without it the last bit may differ.
            assert_eq!((back.nodes.len(), back.radius.len()), (s.nodes.len(), s.radius.len()), "json counts");
            for (i, (a, b)) in back.nodes.iter().zip(&s.nodes).enumerate() {
                assert!(
                    a.to_array().map(f64::to_bits) == b.to_array().map(f64::to_bits),
                    "json node {i}: {a:?} vs {b:?}"
                );
            }
            for (i, (a, b)) in back.radius.iter().zip(&s.radius).enumerate() {
                assert!(a.to_bits() == b.to_bits(), "json radius {i}: {a:?} vs {b:?}");
            }
            assert_eq!(
                (&back.edges, &back.is_maximum, &back.correspondence),
                (&s.edges, &s.is_maximum, &s.correspondence),
                "json"
            );
        }
        Format::Obj => assert_eq!((&back.nodes, &back.edges), (&s.nodes, &s.edges), "obj"),
        Format::Ply => {
            assert_eq!((&back.nodes, &back.edges, &back.radius), (&s.nodes, &s.edges, &s.radius), "ply")
        }
        Format::Swc => {
            let key = |p: DVec3| p.to_array().map(f64::to_bits);
            let index: HashMap<_, usize> = s.nodes.iter().enumerate().map(|(i, &p)| (key(p), i)).collect();
            assert_eq!(back.nodes.len(), s.nodes.len(), "swc node count");
            let map: Vec<usize> = back.nodes.iter().map(|&p| index[&key(p)]).collect();
            let mut edges: Vec<[u32; 2]> = back
                .edges
                .iter()
                .map(|e| {
                    let (a, b) = (map[e[0] as usize] as u32, map[e[1] as usize] as u32);
                    [a.min(b), a.max(b)]
                })
                .collect();
            edges.sort_unstable();
            assert_eq!(edges, s.edges, "swc edges");
            for (k, &i) in map.iter().enumerate() {
                assert_eq!(back.radius[k], s.radius[i], "swc radius of node {i}");
            }
        }
    }
}

/// Random skeletons with distinct nodes and normalised edges (what
/// [`Skeleton`] promises); `forest` leaves out cycles so SWC can hold it.
fn skeleton(forest: bool) -> impl Strategy<Value = Skeleton> {
    (1usize..40).prop_flat_map(move |n| {
        let coords = prop::collection::vec(prop::array::uniform3(-1e3f64..1e3), n);
        let parents = prop::collection::vec(prop::option::weighted(0.8, any::<prop::sample::Index>()), n);
        let extra = prop::collection::vec((any::<prop::sample::Index>(), any::<prop::sample::Index>()), 0..n);
        let radius = prop::collection::vec(0.0f64..10.0, n);
        let is_max = prop::collection::vec(any::<bool>(), n);
        let corr = prop::collection::vec(prop::option::of(any::<prop::sample::Index>()), 0..50);
        (coords, parents, extra, radius, is_max, corr).prop_map(move |(c, parents, extra, radius, is_max, corr)| {
            // Distinct nodes, so SWC's renumbering can be undone by position.
            let nodes: Vec<DVec3> =
                c.iter().enumerate().map(|(i, p)| DVec3::from_array(*p) + DVec3::X * (2001.0 * i as f64)).collect();
            let mut edges: Vec<[u32; 2]> = Vec::new();
            for (i, p) in parents.iter().enumerate().skip(1) {
                if let Some(p) = p {
                    edges.push([p.index(i) as u32, i as u32]);
                }
            }
            if !forest {
                for (a, b) in extra {
                    let (a, b) = (a.index(n) as u32, b.index(n) as u32);
                    if a != b {
                        edges.push([a.min(b), a.max(b)]);
                    }
                }
            }
            edges.sort_unstable();
            edges.dedup();
            let correspondence = corr.iter().map(|c| c.map(|c| c.index(n) as u32)).collect();
            Skeleton { nodes, edges, radius, is_maximum: is_max, correspondence }
        })
    })
}

/// The same surface with vertices renumbered, faces reordered and each
/// face's corners rotated (which keeps its orientation), by a permutation
/// drawn from `seed`.
fn permuted(m: &rbfskel_mesh::TriMesh, seed: u64) -> rbfskel_mesh::TriMesh {
    let mut state = seed | 1;
    let mut below = |n: usize| {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state % n as u64) as usize
    };
    let n = m.n_vertices();
    let mut perm: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        perm.swap(i, below(i + 1));
    }
    let mut pos = vec![DVec3::ZERO; n];
    for (old, &new) in perm.iter().enumerate() {
        pos[new] = m.positions()[old];
    }
    let mut tris: Vec<[u32; 3]> = m.triangles().iter().map(|t| t.map(|i| perm[i as usize] as u32)).collect();
    for i in (1..tris.len()).rev() {
        tris.swap(i, below(i + 1));
    }
    for t in &mut tris {
        t.rotate_left(below(3));
    }
    mesh(pos, tris)
}
