//! Replays the fuzzers' committed inputs with the fuzzers' own assertions,
//! so `cargo test` covers them without cargo-fuzz: every seed in
//! `fuzz/corpus/<target>/` and every crash input kept in
//! `fuzz/regressions/<target>/`. Reader targets are named `read_<ext>`; the
//! `pipeline` target's inputs are decoded into tiny meshes.
//!
//! Each crash the fuzzers found also has a test below named after what it
//! guards, asserting the behaviour that replaced the crash.

mod support;

#[path = "../fuzz/src/lib.rs"]
#[allow(dead_code)]
mod fuzz_checks;

use std::path::{Path, PathBuf};
use support::root;

/// Files of `fuzz/<kind>/<target>/`, sorted; none when the folder is absent.
fn inputs(kind: &str, target: &str) -> Vec<PathBuf> {
    let dir = root().join("fuzz").join(kind).join(target);
    let mut v: Vec<PathBuf> = match std::fs::read_dir(&dir) {
        Ok(rd) => rd.map(|e| e.expect("entry").path()).filter(|p| p.is_file()).collect(),
        Err(_) => Vec::new(),
    };
    v.sort();
    v
}

fn bytes(path: &Path) -> Vec<u8> {
    std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

const READERS: [&str; 4] = ["obj", "ply", "off", "stl"];

#[test]
fn reader_seed_corpus_is_valid_and_replays_without_panic() {
    for ext in READERS {
        let seeds = inputs("corpus", &format!("read_{ext}"));
        assert!(seeds.len() >= 3, "fuzz/corpus/read_{ext} has {} seeds", seeds.len());
        for p in seeds {
            let data = bytes(&p);
            fuzz_checks::check_read(&data, ext);
            // Seeds are valid files on purpose: they show the fuzzer the
            // paths past the header checks.
            if let Err(e) = rbfskel_mesh::read_bytes(&data, ext, &p) {
                panic!("seed {} does not read: {e}", p.display());
            }
        }
    }
}

#[test]
fn read_bytes_agrees_with_read_on_every_seed() {
    for ext in READERS {
        for p in inputs("corpus", &format!("read_{ext}")) {
            let from_file = rbfskel_mesh::read(&p).expect("seed reads");
            let from_bytes = rbfskel_mesh::read_bytes(&bytes(&p), ext, &p).expect("seed reads");
            assert_eq!(from_file, from_bytes, "{}", p.display());
        }
    }
    // The extension may carry its dot and any case; none at all is an error.
    let off = bytes(&root().join("fuzz/corpus/read_off/tetra.off"));
    assert!(rbfskel_mesh::read_bytes(&off, ".OFF", Path::new("t")).is_ok());
    let e = rbfskel_mesh::read_bytes(&off, "", Path::new("t")).expect_err("no extension");
    assert!(e.to_string().starts_with("t: no file extension"), "{e}");
}

#[test]
fn reader_regressions_replay_without_panic() {
    for ext in READERS {
        for p in inputs("regressions", &format!("read_{ext}")) {
            fuzz_checks::check_read(&bytes(&p), ext);
        }
    }
}

#[test]
fn pipeline_corpus_and_regressions_replay_without_panic_or_nan() {
    let seeds = inputs("corpus", "pipeline");
    assert!(seeds.len() >= 3, "fuzz/corpus/pipeline has {} seeds", seeds.len());
    for p in seeds.iter().chain(&inputs("regressions", "pipeline")) {
        fuzz_checks::check_pipeline(&bytes(p));
    }
}

#[test]
fn pipeline_seeds_decode_to_meshes() {
    // A seed that no longer decodes (after a change of the decoder) would
    // silently stop exercising the pipeline.
    for p in inputs("corpus", "pipeline") {
        assert!(fuzz_checks::mesh_from_bytes(&bytes(&p)).is_some(), "{} decodes to no mesh", p.display());
    }
}

#[test]
fn regression_ply_sliver_with_subnormal_area_is_dropped() {
    // Binary PLY whose face [2, 6, 3] is a sliver along x with y and z
    // below 1e-300: its cross product at unit size is ~1e-309, non-zero,
    // so it was kept, yet its unit normal does not exist in f64 (the
    // squared length underflows). Found by CI's 60-second fuzzing.
    let p = root().join("fuzz/regressions/read_ply/sliver_with_subnormal_area.ply");
    let (mesh, _) = rbfskel_mesh::read(&p).expect("the other faces make a mesh");
    for t in mesh.triangles() {
        let [a, b, c] = t.map(|i| mesh.positions()[i as usize]);
        assert!(rbfskel_mesh::triangle_has_area([a, b, c]), "{t:?}");
        let k = 1.0 / (b - a).abs().max((c - a).abs()).max_element();
        assert!(((b - a) * k).cross((c - a) * k).try_normalize().is_some(), "no unit normal for {t:?}");
    }
}

#[test]
fn regression_ply_coordinates_whose_areas_overflow_are_refused() {
    // Binary PLY with doubles near 1e252: squared areas overflowed to NaN,
    // which slipped past the zero-area test into the mesh.
    let p = root().join("fuzz/regressions/read_ply/coordinates_1e252_overflow_area.ply");
    let e = rbfskel_mesh::read(&p).expect_err("coordinates beyond 1e50 are refused");
    let msg = e.to_string();
    assert!(msg.contains("coordinate beyond") && msg.contains("vertex 2"), "{msg}");
    // The limit is far beyond real models and applies to every format.
    let off = format!("OFF\n3 1 0\n0 0 0\n1 0 0\n0 {:e} 0\n3 0 1 2\n", 2.0 * rbfskel_mesh::MAX_COORDINATE);
    assert!(rbfskel_mesh::read_bytes(off.as_bytes(), "off", Path::new("big.off")).is_err());
    let off = "OFF\n3 1 0\n0 0 0\n1e40 0 0\n0 1e40 0\n3 0 1 2\n";
    assert!(rbfskel_mesh::read_bytes(off.as_bytes(), "off", Path::new("ok.off")).is_ok());
}

#[test]
fn regression_ascents_leaving_the_bounding_box_count_as_escaped() {
    // Two triangles of an open surface: the scalable field rose away from
    // the sheet and one ascent "converged" 2.2 units outside a mesh 2 units
    // across, becoming a skeleton node far from the shape.
    let p = root().join("fuzz/regressions/pipeline/open_two_triangles_ascent_leaves_bbox");
    let mesh = fuzz_checks::mesh_from_bytes(&bytes(&p)).expect("decodes");
    let (lo, hi) = mesh.bounds();
    let slack = 0.01 * (hi - lo).max_element();
    for solver in [rbfskel_pipeline::Solver::Pou, rbfskel_pipeline::Solver::Dense] {
        if let Ok(out) = support::run_solver(&mesh, solver) {
            for n in &out.skeleton.nodes {
                assert!(
                    n.cmpge(lo - slack).all() && n.cmple(hi + slack).all(),
                    "{solver:?}: node {n} outside {lo}..{hi}"
                );
            }
        }
    }
}

#[test]
fn regression_ascii_ply_list_count_of_1e130_is_truncation_not_overflow() {
    // An ASCII face list count of 3555…5 (131 digits) is integer-valued, so
    // it passed the integrality check and overflowed the size check's
    // multiplication: a panic under overflow checks (the fuzzer, `cargo
    // test` without `--release`); release builds wrapped and still ended in
    // an error, later.
    let p = root().join("fuzz/regressions/read_ply/ascii_list_count_1e130_overflows_fits.ply");
    let e = rbfskel_mesh::read(&p).expect_err("a list longer than the file is refused");
    assert!(e.to_string().contains("truncated"), "{e}");
}

#[test]
fn regression_mesh_without_normals_is_a_clear_error_not_a_dense_panic() {
    // One triangle twice: consistent orientation makes it a triangle and its
    // reverse, every vertex normal cancels, there are no constraints, and
    // the dense fit panicked splitting an empty matrix into rows.
    let p = root().join("fuzz/regressions/pipeline/face_and_its_reverse_no_normals_dense_panics");
    let mesh = fuzz_checks::mesh_from_bytes(&bytes(&p)).expect("decodes");
    assert_eq!(mesh.triangles().len(), 2);
    assert_eq!(mesh.triangles()[0], mesh.triangles()[1]);
    for solver in [rbfskel_pipeline::Solver::Pou, rbfskel_pipeline::Solver::Dense, rbfskel_pipeline::Solver::Auto] {
        let e = support::run_solver(&mesh, solver).expect_err("nothing to fit");
        // A clear error, whichever stage finds there is no solid: with
        // its edges split, the sheet's sub-triangles need not cancel
        // exactly, and then no ascent finds an interior.
        assert!(
            matches!(
                e,
                rbfskel_pipeline::PipelineError::Field(rbfskel_field::FieldError::NoNormals)
                    | rbfskel_pipeline::PipelineError::NothingConverged { .. }
            ),
            "{solver:?}: {e}"
        );
    }
}

#[test]
fn regression_isolated_vertices_next_to_a_node_do_not_make_its_radius_infinite() {
    // One triangle and eight copies of an isolated vertex: the surface
    // distance looked only at the triangles of the 8 nearest vertices, all
    // isolated, and gave the node an infinite radius.
    let p = root().join("fuzz/regressions/pipeline/isolated_vertices_around_node_infinite_radius");
    let mesh = fuzz_checks::mesh_from_bytes(&bytes(&p)).expect("decodes");
    let dist = rbfskel_mesh::spatial::SurfaceDistance::new(&mesh);
    let tri = mesh.triangles()[0].map(|i| mesh.positions()[i as usize]);
    let centroid = (tri[0] + tri[1] + tri[2]) / 3.0;
    for p in mesh.positions().iter().chain([&centroid]) {
        assert!(dist.distance(*p).is_finite(), "distance from {p}");
    }
    assert!(dist.distance(centroid) < 1e-12);
    if let Ok(out) = support::run_solver(&mesh, rbfskel_pipeline::Solver::Pou) {
        assert!(out.skeleton.radius.iter().all(|r| r.is_finite()), "{:?}", out.skeleton.radius);
    }
}

#[test]
fn regression_a_straightened_attachment_never_becomes_a_loop_or_a_duplicate() {
    // An 8-vertex soup whose cluster graph, while attachments were being
    // straightened, briefly held a duplicate link; the junction's
    // neighbours then included the branch's own end, and the link moved
    // onto itself: an edge [5, 5] in the skeleton. Found by CI's fuzzing.
    let p = root().join("fuzz/regressions/pipeline/straightened_link_onto_itself");
    let mesh = fuzz_checks::mesh_from_bytes(&bytes(&p)).expect("decodes");
    let out = support::run_solver(&mesh, rbfskel_pipeline::Solver::Pou).expect("skeletonizes");
    let s = &out.skeleton;
    assert!(s.edges.iter().all(|e| e[0] < e[1]), "{:?}", s.edges);
    assert!(s.edges.windows(2).all(|w| w[0] < w[1]), "duplicate edges");
    fuzz_checks::check_skeleton(&mesh, s);
}

#[test]
fn regression_snakes_stay_near_their_link_on_a_thin_open_sheet() {
    // A 12-vertex open sheet, 0.22 thick and 1.7 wide: the dense field rises
    // outside it, and a snake between two clusters climbed 2.6 away, beyond
    // a diagonal from the mesh's box. Found by CI's fuzzing (seed 1).
    let p = root().join("fuzz/regressions/pipeline/thin_open_sheet_snake_climbs_outside");
    let mesh = fuzz_checks::mesh_from_bytes(&bytes(&p)).expect("decodes");
    fuzz_checks::check_pipeline(&bytes(&p));
    if let Ok(out) = support::run_solver(&mesh, rbfskel_pipeline::Solver::Dense) {
        fuzz_checks::check_skeleton(&mesh, &out.skeleton);
    }
}

#[test]
fn regression_obj_face_vertex_with_a_trailing_slash_is_refused() {
    // A face vertex "7/" (or "4/4/") has an empty trailing index, which is
    // not OBJ; tobj read it as usize::MAX and overflowed on it. Found by
    // CI's 60-second fuzzing.
    let p = root().join("fuzz/regressions/read_obj/face_vertex_with_trailing_slash.obj");
    let err = rbfskel_mesh::read(&p).expect_err("a malformed face vertex");
    let msg = format!("{err:#}");
    assert!(msg.contains("malformed face vertex"), "{msg}");
    assert!(msg.contains("face_vertex_with_trailing_slash.obj"), "the file is named: {msg}");
}
