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
    let ball = rbfskel_shapes::Shape {
        name: "ball",
        primitives: vec![rbfskel_shapes::Primitive::sphere(DVec3::ZERO, 1.0)],
        noise: None,
    };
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
