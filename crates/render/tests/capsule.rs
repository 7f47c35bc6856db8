//! Pictures of a real skeleton and field: the shipped capsule through the
//! pipeline (scalable solver, well under a second).

use glam::DVec3;
use rbfskel_pipeline::{self as pipeline, NoProgress, Params, Solver};
use rbfskel_render::{projection_for, render, sample_slice, slice, Axis, Pixmap, RenderOptions, SliceOptions, View};

fn capsule() -> rbfskel_mesh::TriMesh {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/shapes/capsule.off");
    rbfskel_mesh::read(&path).expect("shipped shape").0
}

fn params() -> Params {
    Params::with_solver(Solver::Pou)
}

fn alpha_mask(pm: &Pixmap, min_alpha: u8) -> Vec<bool> {
    pm.pixels().iter().map(|p| p.alpha() >= min_alpha).collect()
}

#[test]
fn capsule_skeleton_lies_inside_its_silhouette() {
    let mesh = capsule();
    let out = pipeline::run(&mesh, &params(), &NoProgress).unwrap();
    let skel = &out.skeleton;
    assert!(skel.edges.len() >= 2, "a skeleton to draw");

    let full = render(&mesh, skel, &RenderOptions::default());
    assert_eq!((full.width(), full.height()), (800, 800));
    let px = full.pixels();
    let non_white = px.iter().filter(|p| (p.red(), p.green(), p.blue()) != (255, 255, 255)).count();
    assert!(non_white > px.len() / 20, "not blank: {non_white} drawn pixels");
    let green = px.iter().filter(|p| p.green() > 120 && p.red() < 60 && p.blue() < 90).count();
    let red = px.iter().filter(|p| p.red() > 180 && p.green() < 60).count();
    assert!(green > 100 && red > 10, "skeleton green ({green}) and maxima red ({red})");

    // The default view of a capsule lying along x shows its full length.
    let proj = projection_for(&mesh, skel, &RenderOptions::default());
    assert_ne!(proj.basis[2].abs().dot(DVec3::X), 1.0, "not looking along the axis");

    for view in View::ALL {
        let layer = |mesh_on: bool| {
            let opts = RenderOptions {
                view: Some(view),
                width: 400,
                height: 400,
                background: [0, 0, 0, 0],
                draw_mesh: mesh_on,
                draw_skeleton: !mesh_on,
                ..Default::default()
            };
            render(&mesh, skel, &opts)
        };
        let silhouette = alpha_mask(&layer(true), 1);
        let strokes = alpha_mask(&layer(false), 128);
        let drawn = strokes.iter().filter(|&&s| s).count();
        let outside = strokes.iter().zip(&silhouette).filter(|(&s, &m)| s && !m).count();
        assert!(drawn > 50, "{view}: skeleton drawn");
        assert!(outside * 100 <= drawn, "{view}: {outside} of {drawn} skeleton pixels outside the silhouette");
        let proj = projection_for(
            &mesh,
            skel,
            &RenderOptions { view: Some(view), width: 400, height: 400, ..Default::default() },
        );
        for &p in &skel.nodes {
            let [x, y] = proj.to_pixel(p);
            let k = y as usize * 400 + x as usize;
            assert!(silhouette[k], "{view}: node {p} projects outside the silhouette");
        }
    }
}

#[test]
fn capsule_slice_is_higher_inside_than_outside() {
    let mesh = capsule();
    let fitted = pipeline::fit_field(&mesh, &params()).unwrap();
    let field = fitted.fitted.field.as_ref();
    let cube = &fitted.prepared.cube;
    let (lo, hi) = cube.bounds();
    let opts = SliceOptions { size: 120, ..Default::default() };
    let grid = sample_slice(field, cube, Axis::Z, 0.0, &opts);
    let value_at = |p: DVec3| {
        let [x, y] = grid.to_pixel(p);
        grid.value(x as u32, y as u32)
    };
    let centre = 0.5 * (lo + hi);
    let inside = value_at(DVec3::new(centre.x, centre.y, 0.0));
    let above = value_at(DVec3::new(centre.x, hi.y + 0.08, 0.0));
    let beside = value_at(DVec3::new(hi.x + 0.05, centre.y, 0.0));
    assert!(inside > 0.0, "inside is positive: {inside}");
    for out in [above, beside] {
        // −∞ (outside every patch) passes; NaN would be a bug and fails.
        assert!(out < inside && out <= 0.0, "outside {out} is not positive, and below inside {inside}");
    }

    let pic = slice(field, cube, Axis::Z, 0.0, 120);
    let luma = |p: DVec3| {
        let [x, y] = grid.to_pixel(p);
        let c = pic.pixel(x as u32, y as u32).unwrap();
        0.3 * c.red() as f64 + 0.59 * c.green() as f64 + 0.11 * c.blue() as f64
    };
    // Viridis is brighter for larger values.
    assert!(luma(DVec3::new(centre.x, centre.y, 0.0)) > luma(DVec3::new(centre.x, hi.y + 0.08, 0.0)) + 30.0);
}
