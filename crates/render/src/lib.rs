//! Pictures for rbfskel, in pure Rust and without a display: a mesh drawn
//! semi-transparent with its curve skeleton over it ([`render`]), and a
//! colour-coded cross-section of the RBF field ([`slice()`]).
//!
//! Rasterisation is tiny-skia's (antialiased paths with alpha); PNGs are
//! written atomically through [`rbfskel_mesh::write_atomic`], so a picture
//! on disk is always complete.
//!
//! Projection is orthographic: lengths along the screen are true lengths,
//! which is what one wants when judging whether a skeleton is centred.

mod colormap;
mod contour;
mod slice;

pub use colormap::viridis;
pub use contour::{iso_lines, Polyline};
pub use slice::{sample_slice, slice, slice_with, Axis, SliceGrid, SliceOptions};
pub use tiny_skia::Pixmap;

use glam::DVec3;
use rbfskel_mesh::TriMesh;
use rbfskel_skeleton::Skeleton;
use std::io::{self, Write};
use std::path::Path;
use tiny_skia::{Color, FillRule, LineCap, LineJoin, Paint, PathBuilder, Stroke, Transform};

/// Largest picture side accepted: tiny-skia's limit is far above, but a
/// typo in `--size` should not allocate gigabytes.
pub const MAX_SIZE: u32 = 16384;

/// A direction to look at the shape from.
///
/// Each view is a right-handed screen frame `(right, up, toward the
/// viewer)` in the mesh's own coordinates: `front` looks down −z with y up,
/// `side` looks down −x with y up, `top` looks down −y with −z up (x stays
/// to the right, as in `front`), and `iso` looks down −(1, 1, 1) with y as
/// close to up as it can be.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum View {
    /// From +z.
    Front,
    /// From +x.
    Side,
    /// From +y.
    Top,
    /// From (1, 1, 1).
    Iso,
}

impl View {
    /// Every view, in the order [`best_view`] breaks ties.
    pub const ALL: [View; 4] = [View::Front, View::Side, View::Top, View::Iso];

    /// The lower-case name used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            View::Front => "front",
            View::Side => "side",
            View::Top => "top",
            View::Iso => "iso",
        }
    }

    /// The screen frame `[right, up, toward]`, unit vectors with
    /// `right × up = toward`.
    pub fn basis(self) -> [DVec3; 3] {
        match self {
            View::Front => [DVec3::X, DVec3::Y, DVec3::Z],
            View::Side => [-DVec3::Z, DVec3::Y, DVec3::X],
            View::Top => [DVec3::X, -DVec3::Z, DVec3::Y],
            View::Iso => {
                let toward = DVec3::ONE.normalize();
                let up = (DVec3::Y - DVec3::Y.dot(toward) * toward).normalize();
                [up.cross(toward), up, toward]
            }
        }
    }
}

impl std::str::FromStr for View {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        View::ALL
            .into_iter()
            .find(|v| v.name().eq_ignore_ascii_case(s))
            .ok_or_else(|| format!("unknown view {s:?}; expected front, side, top or iso"))
    }
}

impl std::fmt::Display for View {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// How [`render`] draws.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderOptions {
    /// The view; `None` picks [`best_view`].
    pub view: Option<View>,
    /// Picture width in pixels (clamped to 1..=[`MAX_SIZE`]).
    pub width: u32,
    /// Picture height in pixels (clamped to 1..=[`MAX_SIZE`]).
    pub height: u32,
    /// Empty border around the mesh, as a fraction of the smaller side.
    pub margin: f64,
    /// Opacity of one triangle. A closed surface is at least two layers
    /// deep everywhere, so the body reads as `1 − (1 − α)²` or darker
    /// where it folds.
    pub mesh_alpha: f32,
    /// Whether to draw the mesh.
    pub draw_mesh: bool,
    /// Whether to draw the skeleton.
    pub draw_skeleton: bool,
    /// Background, straight (not premultiplied) RGBA.
    pub background: [u8; 4],
    /// Skeleton line width in pixels; `None` scales it with the picture
    /// (a 400th of the smaller side, at least 1.5).
    pub line_width: Option<f32>,
}

impl Default for RenderOptions {
    fn default() -> Self {
        Self {
            view: None,
            width: 800,
            height: 800,
            margin: 0.05,
            mesh_alpha: 0.15,
            draw_mesh: true,
            draw_skeleton: true,
            background: [255, 255, 255, 255],
            line_width: None,
        }
    }
}

/// Skeleton edges: the paper draws skeleton points green.
pub const SKELETON_GREEN: [u8; 3] = [0, 160, 40];
/// Local maxima (the clusters): red in the paper.
pub const MAXIMUM_RED: [u8; 3] = [220, 20, 20];
/// The body's base colour before shading.
const MESH_BLUE: [f64; 3] = [60.0, 100.0, 170.0];

/// An orthographic camera: world point → pixel, with a depth for sorting.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Projection {
    /// Screen frame `[right, up, toward]` (see [`View::basis`]).
    pub basis: [DVec3; 3],
    /// Pixels per world unit.
    pub scale: f64,
    /// Screen coordinates `(right, up)` of the picture's centre.
    pub center: [f64; 2],
    /// Picture size in pixels.
    pub size: [u32; 2],
}

impl Projection {
    /// The camera that fits `points` (seen from `view`) into a `width` ×
    /// `height` picture with `margin` pixels free on every side, centred,
    /// the aspect ratio kept.
    pub fn fit(points: &[DVec3], view: View, width: u32, height: u32, margin: f64) -> Self {
        let basis = view.basis();
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in points {
            for k in 0..2 {
                let s = p.dot(basis[k]);
                lo[k] = lo[k].min(s);
                hi[k] = hi[k].max(s);
            }
        }
        if lo[0] > hi[0] {
            // No points: an arbitrary unit square, so the camera stays finite.
            (lo, hi) = ([-1.0; 2], [1.0; 2]);
        }
        let free = |n: u32| (n as f64 - 2.0 * margin).max(1.0);
        let ext = [(hi[0] - lo[0]).max(1e-12), (hi[1] - lo[1]).max(1e-12)];
        let scale = (free(width) / ext[0]).min(free(height) / ext[1]);
        Self { basis, scale, center: [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])], size: [width, height] }
    }

    /// Pixel coordinates of `p`: x to the right, y down, pixel `(i, j)`
    /// covering `[i, i + 1) × [j, j + 1)`.
    pub fn to_pixel(&self, p: DVec3) -> [f32; 2] {
        let x = 0.5 * self.size[0] as f64 + (p.dot(self.basis[0]) - self.center[0]) * self.scale;
        let y = 0.5 * self.size[1] as f64 - (p.dot(self.basis[1]) - self.center[1]) * self.scale;
        [x as f32, y as f32]
    }

    /// Distance toward the viewer: larger is nearer.
    pub fn depth(&self, p: DVec3) -> f64 {
        p.dot(self.basis[2])
    }
}

/// Length of the skeleton's edges as seen from `view` (foreshortened).
pub fn projected_length(skel: &Skeleton, view: View) -> f64 {
    let d = view.basis()[2];
    skel.edges
        .iter()
        .map(|e| {
            let v = skel.nodes[e[1] as usize] - skel.nodes[e[0] as usize];
            (v - v.dot(d) * d).length()
        })
        .sum()
}

/// The view that shows the most of the skeleton: the largest projected
/// skeleton length (so branches lying along the line of sight, which would
/// collapse to points, count least). A skeleton without edges has no length
/// to compare; then the view with the largest projected mesh area (half the
/// sum of `|n · view| × area` over the triangles: the silhouette's area for
/// a convex body, counted once per layer otherwise) wins. Ties go to the
/// earlier view of [`View::ALL`], so a shape lying in the xy plane is seen
/// from the front.
pub fn best_view(mesh: &TriMesh, skel: &Skeleton) -> View {
    let score = |v: View| -> f64 {
        let len = projected_length(skel, v);
        if len > 0.0 {
            return len;
        }
        let d = v.basis()[2];
        let pos = mesh.positions();
        0.25 * mesh
            .triangles()
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| pos[i as usize]);
                (b - a).cross(c - a).dot(d).abs()
            })
            .sum::<f64>()
    };
    let mut best = View::Front;
    let mut best_score = f64::NEG_INFINITY;
    // Scores within a relative 1e-9 are ties: the views of an axis-aligned
    // skeleton differ only by rounding.
    for v in View::ALL {
        let s = score(v);
        if s > best_score * (1.0 + 1e-9) {
            best = v;
            best_score = s;
        }
    }
    best
}

fn clamp_size(n: u32) -> u32 {
    n.clamp(1, MAX_SIZE)
}

/// The camera [`render`] uses for these options: fitted to the mesh's
/// vertices, so the mesh-only and skeleton-only layers of one shape line up
/// and the skeleton can be checked against the silhouette.
pub fn projection_for(mesh: &TriMesh, skel: &Skeleton, opts: &RenderOptions) -> Projection {
    let (w, h) = (clamp_size(opts.width), clamp_size(opts.height));
    let view = opts.view.unwrap_or_else(|| best_view(mesh, skel));
    let margin = opts.margin.clamp(0.0, 0.45) * w.min(h) as f64;
    Projection::fit(mesh.positions(), view, w, h, margin)
}

/// Draws `mesh` semi-transparent and `skel` over it: skeleton edges as
/// green lines, nodes that are local maxima (`is_maximum`) as red dots.
///
/// Both must be in the same coordinates (the pipeline returns skeletons in
/// the mesh's). Triangles are sorted back to front by their centroid and
/// each is filled with [`RenderOptions::mesh_alpha`], shaded by
/// `|normal · view|` so the shape reads without a light model; the absolute
/// value makes the shading independent of the triangles' orientation, which
/// a dataset mesh may not have consistently.
pub fn render(mesh: &TriMesh, skel: &Skeleton, opts: &RenderOptions) -> Pixmap {
    let proj = projection_for(mesh, skel, opts);
    let mut pm = Pixmap::new(proj.size[0], proj.size[1]).expect("size clamped to tiny-skia's limits");
    let [r, g, b, a] = opts.background;
    pm.fill(Color::from_rgba8(r, g, b, a));
    if opts.draw_mesh {
        draw_mesh(&mut pm, mesh, &proj, opts.mesh_alpha);
    }
    if opts.draw_skeleton {
        let lw = opts.line_width.unwrap_or_else(|| (proj.size[0].min(proj.size[1]) as f32 / 400.0).max(1.5));
        draw_skeleton(&mut pm, skel, &proj, lw);
    }
    pm
}

fn draw_mesh(pm: &mut Pixmap, mesh: &TriMesh, proj: &Projection, alpha: f32) {
    let pos = mesh.positions();
    let tris = mesh.triangles();
    let toward = proj.basis[2];
    let mut order: Vec<(f64, u32)> = tris
        .iter()
        .enumerate()
        .map(|(i, t)| (t.iter().map(|&v| proj.depth(pos[v as usize])).sum::<f64>(), i as u32))
        .collect();
    order.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
    let mut paint = Paint { anti_alias: true, ..Default::default() };
    let alpha = (alpha.clamp(0.0, 1.0) * 255.0).round() as u8;
    for &(_, i) in &order {
        let [a, b, c] = tris[i as usize].map(|v| pos[v as usize]);
        let n = (b - a).cross(c - a).normalize_or_zero();
        let shade = 0.35 + 0.65 * n.dot(toward).abs();
        let [cr, cg, cb] =
            MESH_BLUE.map(|x| (x * shade + 255.0 * 0.15 * (1.0 - shade)).round().clamp(0.0, 255.0) as u8);
        paint.set_color_rgba8(cr, cg, cb, alpha);
        let mut path = PathBuilder::with_capacity(4, 3);
        let [pa, pb, pc] = [a, b, c].map(|p| proj.to_pixel(p));
        path.move_to(pa[0], pa[1]);
        path.line_to(pb[0], pb[1]);
        path.line_to(pc[0], pc[1]);
        path.close();
        if let Some(path) = path.finish() {
            pm.fill_path(&path, &paint, FillRule::Winding, Transform::identity(), None);
        }
    }
}

fn draw_skeleton(pm: &mut Pixmap, skel: &Skeleton, proj: &Projection, line_width: f32) {
    let px: Vec<[f32; 2]> = skel.nodes.iter().map(|&p| proj.to_pixel(p)).collect();
    // One path for all edges: where edges meet at a node the stroke is
    // drawn once, so joints do not show as blobs.
    let mut path = PathBuilder::new();
    for e in &skel.edges {
        let (a, b) = (px[e[0] as usize], px[e[1] as usize]);
        path.move_to(a[0], a[1]);
        path.line_to(b[0], b[1]);
    }
    let [r, g, b] = SKELETON_GREEN;
    let paint = Paint { shader: tiny_skia::Shader::SolidColor(Color::from_rgba8(r, g, b, 255)), ..Default::default() };
    let stroke =
        Stroke { width: line_width, line_cap: LineCap::Round, line_join: LineJoin::Round, ..Default::default() };
    if let Some(path) = path.finish() {
        pm.stroke_path(&path, &paint, &stroke, Transform::identity(), None);
    }
    let mut dots = PathBuilder::new();
    for (i, p) in px.iter().enumerate() {
        if skel.is_maximum.get(i).copied().unwrap_or(false) {
            dots.push_circle(p[0], p[1], 1.6 * line_width);
        }
    }
    if let Some(dots) = dots.finish() {
        let [r, g, b] = MAXIMUM_RED;
        let fill =
            Paint { shader: tiny_skia::Shader::SolidColor(Color::from_rgba8(r, g, b, 255)), ..Default::default() };
        pm.fill_path(&dots, &fill, FillRule::Winding, Transform::identity(), None);
        // A dark rim keeps a dot visible where it sits on a red-ish or
        // dense part of the body.
        let rim =
            Paint { shader: tiny_skia::Shader::SolidColor(Color::from_rgba8(90, 0, 0, 255)), ..Default::default() };
        let thin = Stroke { width: (0.3 * line_width).max(0.75), ..Default::default() };
        pm.stroke_path(&dots, &rim, &thin, Transform::identity(), None);
    }
}

/// Encodes `pixmap` as PNG into `path` atomically: a reader sees the old
/// file or the complete new picture, never a torn one.
pub fn save_png(path: &Path, pixmap: &Pixmap) -> io::Result<()> {
    let bytes = pixmap.encode_png().map_err(io::Error::other)?;
    rbfskel_mesh::write_atomic(path, |w| w.write_all(&bytes))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn box_mesh(sx: f64, sy: f64, sz: f64) -> TriMesh {
        TriMesh::cuboid(DVec3::new(sx, sy, sz))
    }

    #[test]
    fn bases_are_right_handed_and_orthonormal() {
        for v in View::ALL {
            let [r, u, t] = v.basis();
            assert!((r.cross(u) - t).length() < 1e-12, "{v}");
            for a in [r, u, t] {
                assert!((a.length() - 1.0).abs() < 1e-12);
            }
            assert!(r.dot(u).abs() < 1e-12 && u.dot(t).abs() < 1e-12);
            assert_eq!(v.name().parse::<View>().unwrap(), v);
        }
    }

    #[test]
    fn best_view_avoids_looking_along_the_skeleton() {
        let mesh = box_mesh(0.2, 0.2, 1.0);
        // A skeleton along z collapses to a point from the front.
        let skel = Skeleton {
            nodes: vec![DVec3::new(0.0, 0.0, -0.8), DVec3::new(0.0, 0.0, 0.8)],
            edges: vec![[0, 1]],
            ..Default::default()
        };
        assert_eq!(best_view(&mesh, &skel), View::Side);
        // Without edges the projected area decides: front sees only the
        // 0.4 × 0.4 end, iso sees all three faces.
        assert_eq!(best_view(&mesh, &Skeleton::default()), View::Iso);
        let flat = box_mesh(1.0, 0.5, 0.1);
        assert_eq!(best_view(&flat, &Skeleton::default()), View::Front);
    }

    #[test]
    fn projection_keeps_the_mesh_inside_the_margin() {
        let mesh = box_mesh(1.0, 0.5, 0.3);
        for v in View::ALL {
            let p = Projection::fit(mesh.positions(), v, 200, 100, 10.0);
            for &q in mesh.positions() {
                let [x, y] = p.to_pixel(q);
                assert!((9.99..=190.01).contains(&x) && (9.99..=90.01).contains(&y), "{v}: {x} {y}");
            }
        }
        // Front: +x is right and +y is up (smaller pixel y).
        let p = Projection::fit(mesh.positions(), View::Front, 200, 200, 0.0);
        assert!(p.to_pixel(DVec3::X)[0] > p.to_pixel(-DVec3::X)[0]);
        assert!(p.to_pixel(DVec3::Y)[1] < p.to_pixel(-DVec3::Y)[1]);
    }

    #[test]
    fn render_draws_body_skeleton_and_maxima() {
        let mesh = box_mesh(1.0, 0.3, 0.3);
        let skel = Skeleton {
            nodes: vec![DVec3::new(-0.7, 0.0, 0.0), DVec3::ZERO, DVec3::new(0.7, 0.0, 0.0)],
            edges: vec![[0, 1], [1, 2]],
            is_maximum: vec![true, false, true],
            ..Default::default()
        };
        let opts = RenderOptions { width: 200, height: 120, ..Default::default() };
        let pm = render(&mesh, &skel, &opts);
        assert_eq!((pm.width(), pm.height()), (200, 120));
        let proj = projection_for(&mesh, &skel, &opts);
        let at = |p: DVec3| {
            let [x, y] = proj.to_pixel(p);
            pm.pixel(x as u32, y as u32).unwrap()
        };
        let mid = at(DVec3::new(0.35, 0.0, 0.0));
        assert!(mid.green() > 120 && mid.red() < 60, "skeleton line is green: {mid:?}");
        let end = at(DVec3::new(0.7, 0.0, 0.0));
        assert!(end.red() > 150 && end.green() < 80, "maximum is red: {end:?}");
        let body = at(DVec3::new(0.0, 0.2, 0.0));
        assert!(body.blue() > body.red() && body.red() < 250, "body is tinted: {body:?}");
        let corner = pm.pixel(1, 1).unwrap();
        assert_eq!((corner.red(), corner.green(), corner.blue()), (255, 255, 255));
    }

    #[test]
    fn save_png_round_trips() {
        let dir = std::env::temp_dir().join(format!("rbfskel-render-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("box.png");
        let pm = render(
            &box_mesh(1.0, 1.0, 1.0),
            &Skeleton::default(),
            &RenderOptions { width: 32, height: 16, ..Default::default() },
        );
        save_png(&path, &pm).unwrap();
        let back = Pixmap::load_png(&path).unwrap();
        assert_eq!((back.width(), back.height()), (32, 16));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
