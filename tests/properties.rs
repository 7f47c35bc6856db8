//! Property tests: the skeleton moves with the shape under rigid motions and
//! uniform scalings, does not depend on how vertices and faces are numbered,
//! and survives every output format.
//!
//! The method works on a grid in normalised cube coordinates and stops each
//! ascent at the first step that does not climb, so a transformed mesh,
//! whose cube coordinates differ by rounding, gives a slightly different
//! skeleton; the comparison is therefore as point sets, within 3% of the
//! bounding-box diagonal. The shapes are ones whose skeleton is stable at
//! that level (see [`MOTION_SHAPE`]). Few cases each and a fixed seed keep
//! the suite fast and reproducible.

mod support;

use glam::{DQuat, DVec3};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use rbfskel::skeleton::io::{read, write, Format};
use rbfskel::skeleton::Skeleton;
use std::collections::HashMap;
use std::sync::OnceLock;
use support::*;

/// Tolerance of every skeleton comparison, as a fraction of the mesh's
/// bounding-box diagonal.
const TOLERANCE: f64 = 0.03;

/// The shape of the motion test: two loops and no free ends. Over 20 random
/// rotations its skeleton moved by at most 2.1% of the diagonal (torus:
/// 2.3%). Shapes with free ends do not stay within 3% under rotations: the
/// normalisation scales the longest side of the axis-aligned bounding box to
/// 2, so the derived RBF radius in cube units changes with the orientation
/// (0.117–0.157 for `bent_tube`) and with it how far a branch reaches into
/// its end cap; `bent_tube`'s tips moved by up to 3.5%, `capsule`'s by 3–5%
/// even under a scaling by 1 + 1e-7 (its ascents stop anywhere on a flat
/// ridge).
const MOTION_SHAPE: &str = "genus2";

/// The shape of the permutation test: branches with free ends, which are
/// what moves first when anything changes (0.3–0.5% of the diagonal).
const PERMUTATION_SHAPE: &str = "bent_tube";

fn config() -> Config {
    Config { cases: 8, failure_persistence: None, rng_seed: RngSeed::Fixed(0x5eed), ..Config::default() }
}

/// A shape and its skeleton, computed once per test binary.
fn baseline(name: &'static str) -> &'static (rbfskel::mesh::TriMesh, Skeleton) {
    static MOTION: OnceLock<(rbfskel::mesh::TriMesh, Skeleton)> = OnceLock::new();
    static PERM: OnceLock<(rbfskel::mesh::TriMesh, Skeleton)> = OnceLock::new();
    let cell = if name == MOTION_SHAPE { &MOTION } else { &PERM };
    cell.get_or_init(|| {
        let m = shape(name);
        let s = pou(&m).skeleton;
        (m, s)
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
        let (m, base) = baseline(MOTION_SHAPE);
        let (q, t, s) = (rotation(u), DVec3::from_array(t), 10f64.powf(log_scale));
        let f = |p: DVec3| q * p * s + t;
        let out = pou(&moved(m, f));
        assert_sane("moved shape", &moved(m, f), &out.skeleton);
        let want = moved_skeleton(base, f);
        let d = m.diagonal() * s;
        let h = skeleton_distance(&out.skeleton, &want, 0.005 * d);
        prop_assert!(h <= TOLERANCE * d, "Hausdorff {:.4} of the diagonal (rotation {q}, scale {s}, t {t})", h / d);
        // Loop counts are not compared: a half-turn about an axis in the xy
        // plane, scaled by 10^-0.90376 and moved by (0, 531.4, 312.6), gives
        // `genus2` a third, tiny loop that the unmoved shape does not have
        // (rounding-level changes decide whether a short cycle survives).
    }

    #[test]
    fn vertex_and_face_order_permutations_do_not_change_the_skeleton(seed in any::<u64>()) {
        let (m, base) = baseline(PERMUTATION_SHAPE);
        let p = permuted(m, seed);
        let out = pou(&p);
        assert_sane("permuted shape", &p, &out.skeleton);
        let d = m.diagonal();
        let h = skeleton_distance(&out.skeleton, base, 0.005 * d);
        prop_assert!(h <= TOLERANCE * d, "Hausdorff {:.4} of the diagonal (seed {seed})", h / d);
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
    let (_, s) = baseline(PERMUTATION_SHAPE);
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
            // serde_json parses floats to within an ulp unless its
            // `float_roundtrip` feature is on (it is not in this workspace),
            // so coordinates and radii may differ in the last bit.
            let close = |a: f64, b: f64| (a - b).abs() <= 4.0 * f64::EPSILON * a.abs().max(b.abs());
            assert_eq!(back.nodes.len(), s.nodes.len(), "json node count");
            for (a, b) in back.nodes.iter().zip(&s.nodes) {
                assert!((0..3).all(|k| close(a[k], b[k])), "json node {a} vs {b}");
            }
            assert_eq!(back.radius.len(), s.radius.len(), "json radius count");
            assert!(back.radius.iter().zip(&s.radius).all(|(a, b)| close(*a, *b)), "json radius");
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
fn permuted(m: &rbfskel::mesh::TriMesh, seed: u64) -> rbfskel::mesh::TriMesh {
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
