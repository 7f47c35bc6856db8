//! A planar cross-section of a field: colour for the value, the mesh's
//! outline, and the zero level set, which is where the fitted surface
//! really is (and should hug the outline).

use crate::colormap::viridis;
use crate::contour::iso_lines;
use crate::{View, MAX_SIZE};
use glam::DVec3;
use rayon::prelude::*;
use rbfskel_field::Field;
use rbfskel_mesh::TriMesh;
use tiny_skia::{Color, LineCap, LineJoin, Paint, PathBuilder, Pixmap, Shader, Stroke, StrokeDash, Transform};

/// The axis a slice is perpendicular to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Axis {
    /// The plane x = at, seen like [`View::Side`].
    X,
    /// The plane y = at, seen like [`View::Top`].
    Y,
    /// The plane z = at, seen like [`View::Front`].
    Z,
}

impl Axis {
    /// Every axis.
    pub const ALL: [Axis; 3] = [Axis::X, Axis::Y, Axis::Z];

    /// The lower-case name used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Axis::X => "x",
            Axis::Y => "y",
            Axis::Z => "z",
        }
    }

    /// The view looking along this axis, so a slice is oriented like the
    /// render from the same side.
    pub fn view(self) -> View {
        match self {
            Axis::X => View::Side,
            Axis::Y => View::Top,
            Axis::Z => View::Front,
        }
    }

    /// Coordinate `self` of `p`.
    pub fn of(self, p: DVec3) -> f64 {
        match self {
            Axis::X => p.x,
            Axis::Y => p.y,
            Axis::Z => p.z,
        }
    }
}

impl std::str::FromStr for Axis {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Axis::ALL
            .into_iter()
            .find(|a| a.name().eq_ignore_ascii_case(s))
            .ok_or_else(|| format!("unknown axis {s:?}; expected x, y or z"))
    }
}

impl std::fmt::Display for Axis {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// How [`slice_with`] samples and colours.
#[derive(Clone, Debug, PartialEq)]
pub struct SliceOptions {
    /// The picture is `size` × `size` pixels, one field sample per pixel
    /// (clamped to 2..=[`MAX_SIZE`]).
    pub size: u32,
    /// Half the side of the square shown, in the mesh's units; `None`:
    /// 55% of the mesh's larger in-plane extent, so the outline has a
    /// margin.
    pub half_extent: Option<f64>,
    /// Values mapped to the ends of the colormap; `None`: the 1st and 99th
    /// percentiles of the finite samples, so a few extreme values near the
    /// constraints do not flatten the rest.
    pub range: Option<[f64; 2]>,
    /// The level drawn as a dashed white line (the surface: 0).
    pub iso: f64,
}

impl Default for SliceOptions {
    fn default() -> Self {
        Self { size: 800, half_extent: None, range: None, iso: 0.0 }
    }
}

/// The sampled plane: `values[j * size + i]` is the field at the centre of
/// pixel `(i, j)`, row 0 at the top.
#[derive(Clone, Debug, PartialEq)]
pub struct SliceGrid {
    /// Samples per side.
    pub size: u32,
    /// Field values, row-major.
    pub values: Vec<f64>,
    /// The plane's axis.
    pub axis: Axis,
    /// The plane's coordinate along the axis.
    pub at: f64,
    /// In-plane screen directions `[right, up]`.
    pub basis: [DVec3; 2],
    /// Screen coordinates `(right, up)` of the picture's centre.
    pub center: [f64; 2],
    /// Half the side of the square shown.
    pub half_extent: f64,
}

impl SliceGrid {
    /// The point in space at pixel coordinates `(x, y)` (pixel centres at
    /// `i + 0.5`).
    pub fn point(&self, x: f64, y: f64) -> DVec3 {
        let s = self.size as f64;
        let u = self.center[0] + (2.0 * x / s - 1.0) * self.half_extent;
        let v = self.center[1] + (1.0 - 2.0 * y / s) * self.half_extent;
        let n = self.axis.view().basis()[2];
        u * self.basis[0] + v * self.basis[1] + self.at * n
    }

    /// Pixel coordinates of `p` projected onto the plane.
    pub fn to_pixel(&self, p: DVec3) -> [f64; 2] {
        let s = self.size as f64;
        let x = (p.dot(self.basis[0]) - self.center[0]) / self.half_extent;
        let y = (p.dot(self.basis[1]) - self.center[1]) / self.half_extent;
        [0.5 * s * (x + 1.0), 0.5 * s * (1.0 - y)]
    }

    /// The sample of pixel `(i, j)`.
    pub fn value(&self, i: u32, j: u32) -> f64 {
        self.values[(j * self.size + i) as usize]
    }
}

/// Samples `field` on the plane `axis = at`, framed around `mesh` (both in
/// the field's coordinates: the pipeline's cube), rows in parallel.
pub fn sample_slice(field: &dyn Field, mesh: &TriMesh, axis: Axis, at: f64, opts: &SliceOptions) -> SliceGrid {
    let size = opts.size.clamp(2, MAX_SIZE);
    let [right, up, _] = axis.view().basis();
    let (lo, hi) = mesh.bounds();
    let corners = [lo, hi];
    let span = |d: DVec3| {
        let (a, b) = (corners[0].dot(d), corners[1].dot(d));
        (a.min(b), a.max(b))
    };
    let (ur, vr) = (span(right), span(up));
    let half = opts.half_extent.filter(|h| *h > 0.0 && h.is_finite()).unwrap_or_else(|| {
        let h = 0.55 * (ur.1 - ur.0).max(vr.1 - vr.0);
        if h > 0.0 {
            h
        } else {
            1.0
        }
    });
    let mut grid = SliceGrid {
        size,
        values: vec![0.0; (size * size) as usize],
        axis,
        at,
        basis: [right, up],
        center: [0.5 * (ur.0 + ur.1), 0.5 * (vr.0 + vr.1)],
        half_extent: half,
    };
    let frame = grid.clone();
    grid.values.par_chunks_mut(size as usize).enumerate().for_each(|(j, row)| {
        for (i, v) in row.iter_mut().enumerate() {
            *v = field.value(frame.point(i as f64 + 0.5, j as f64 + 0.5));
        }
    });
    grid
}

/// [`slice_with`] at `size` × `size` pixels and default colouring.
pub fn slice(field: &dyn Field, mesh: &TriMesh, axis: Axis, at: f64, size: u32) -> Pixmap {
    slice_with(field, mesh, axis, at, &SliceOptions { size, ..Default::default() })
}

/// Grey for samples where the field is undefined (NaN, or −∞ outside every
/// patch of the scalable field).
pub const UNDEFINED_GREY: [u8; 3] = [150, 150, 150];

/// A cross-section of `field` through the plane `axis = at`: the value in
/// viridis (undefined values grey), `mesh`'s outline in the plane as black
/// lines, and the level `opts.iso` as a dashed white line. `mesh` must be
/// in the field's coordinates (the pipeline's cube mesh).
pub fn slice_with(field: &dyn Field, mesh: &TriMesh, axis: Axis, at: f64, opts: &SliceOptions) -> Pixmap {
    let grid = sample_slice(field, mesh, axis, at, opts);
    draw_slice(&grid, mesh, opts)
}

/// The colour range of a grid's finite values, see [`SliceOptions::range`].
pub(crate) fn auto_range(values: &[f64]) -> [f64; 2] {
    let mut finite: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
    if finite.is_empty() {
        return [0.0, 1.0];
    }
    let n = finite.len();
    let q = |f: &mut Vec<f64>, p: f64| {
        let k = ((n - 1) as f64 * p).round() as usize;
        *f.select_nth_unstable_by(k, f64::total_cmp).1
    };
    let lo = q(&mut finite, 0.01);
    let hi = q(&mut finite, 0.99);
    if hi > lo {
        [lo, hi]
    } else {
        [lo - 0.5, lo + 0.5]
    }
}

fn draw_slice(grid: &SliceGrid, mesh: &TriMesh, opts: &SliceOptions) -> Pixmap {
    let size = grid.size;
    let mut pm = Pixmap::new(size, size).expect("size clamped to tiny-skia's limits");
    let [lo, hi] = opts.range.unwrap_or_else(|| auto_range(&grid.values));
    let span = if hi > lo { hi - lo } else { 1.0 };
    // Opaque pixels: premultiplied and straight RGBA are the same bytes.
    for (px, &v) in pm.data_mut().chunks_exact_mut(4).zip(&grid.values) {
        let c = if v.is_finite() { viridis((v - lo) / span) } else { UNDEFINED_GREY };
        px.copy_from_slice(&[c[0], c[1], c[2], 255]);
    }
    let scale = (size as f32 / 800.0).max(0.5);

    let mut outline = PathBuilder::new();
    let pos = mesh.positions();
    for t in mesh.triangles() {
        let p = t.map(|v| pos[v as usize]);
        // Vertices exactly on the plane count as above it, so an edge lying
        // in the plane gives no crossing instead of a doubled one.
        let s = p.map(|q| grid.axis.of(q) - grid.at);
        let mut cut = Vec::with_capacity(2);
        for k in 0..3 {
            let (a, b) = (k, (k + 1) % 3);
            if (s[a] >= 0.0) != (s[b] >= 0.0) {
                let t = s[a] / (s[a] - s[b]);
                cut.push(grid.to_pixel(p[a] + (p[b] - p[a]) * t));
            }
        }
        if let [a, b] = cut[..] {
            outline.move_to(a[0] as f32, a[1] as f32);
            outline.line_to(b[0] as f32, b[1] as f32);
        }
    }
    if let Some(path) = outline.finish() {
        let paint = Paint { shader: Shader::SolidColor(Color::BLACK), ..Default::default() };
        let stroke = Stroke {
            width: (1.6 * scale).max(1.5),
            line_cap: LineCap::Round,
            line_join: LineJoin::Round,
            ..Default::default()
        };
        pm.stroke_path(&path, &paint, &stroke, Transform::identity(), None);
    }

    let lines = iso_lines(&grid.values, size as usize, size as usize, opts.iso);
    let mut iso = PathBuilder::new();
    for l in &lines {
        // Grid sample (i, j) sits at the centre of pixel (i, j).
        let px = |p: [f64; 2]| ((p[0] + 0.5) as f32, (p[1] + 0.5) as f32);
        let (x, y) = px(l.points[0]);
        iso.move_to(x, y);
        for &p in &l.points[1..] {
            let (x, y) = px(p);
            iso.line_to(x, y);
        }
        if l.closed {
            iso.close();
        }
    }
    if let Some(path) = iso.finish() {
        let paint = Paint { shader: Shader::SolidColor(Color::WHITE), ..Default::default() };
        let stroke = Stroke {
            width: (1.6 * scale).max(1.5),
            line_join: LineJoin::Round,
            dash: StrokeDash::new(vec![7.0 * scale, 5.0 * scale], 0.0),
            ..Default::default()
        };
        pm.stroke_path(&path, &paint, &stroke, Transform::identity(), None);
    }
    pm
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 1 − |p|² / r²: positive inside a sphere of radius r.
    struct Ball(f64);
    impl Field for Ball {
        fn value(&self, p: DVec3) -> f64 {
            if p.length() > 1.5 * self.0 {
                return f64::NEG_INFINITY;
            }
            1.0 - p.length_squared() / (self.0 * self.0)
        }
        fn value_gradient(&self, p: DVec3) -> (f64, DVec3) {
            (self.value(p), -2.0 * p / (self.0 * self.0))
        }
    }

    fn octahedron(r: f64) -> TriMesh {
        let p = vec![DVec3::X * r, -DVec3::X * r, DVec3::Y * r, -DVec3::Y * r, DVec3::Z * r, -DVec3::Z * r];
        let t = vec![[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]];
        TriMesh::new(p, t).unwrap().0
    }

    #[test]
    fn grid_frame_round_trips_and_samples_the_plane() {
        let mesh = octahedron(0.8);
        for axis in Axis::ALL {
            let g = sample_slice(&Ball(0.8), &mesh, axis, 0.1, &SliceOptions { size: 64, ..Default::default() });
            let p = g.point(10.5, 40.5);
            assert!((axis.of(p) - 0.1).abs() < 1e-12);
            let back = g.to_pixel(p);
            assert!((back[0] - 10.5).abs() < 1e-9 && (back[1] - 40.5).abs() < 1e-9);
            assert!((g.value(32, 32) - Ball(0.8).value(g.point(32.5, 32.5))).abs() < 1e-12);
            assert_eq!(axis.name().parse::<Axis>().unwrap(), axis);
        }
    }

    #[test]
    fn picture_shows_inside_outline_iso_and_undefined() {
        let mesh = octahedron(0.8);
        let opts = SliceOptions { size: 200, half_extent: Some(1.5), ..Default::default() };
        let grid = sample_slice(&Ball(0.8), &mesh, Axis::Z, 0.0, &opts);
        let pm = slice_with(&Ball(0.8), &mesh, Axis::Z, 0.0, &opts);
        let px = |p: DVec3| {
            let [x, y] = grid.to_pixel(p);
            pm.pixel(x as u32, y as u32).unwrap()
        };
        let centre = px(DVec3::new(0.05, 0.05, 0.0));
        assert!(centre.green() > 180 && centre.red() > 180, "high values are yellow: {centre:?}");
        let corner = pm.pixel(0, 0).unwrap();
        assert_eq!([corner.red(), corner.green(), corner.blue()], UNDEFINED_GREY);
        // The octahedron's outline at z = 0 is the square |x| + |y| = 0.8.
        let [ex, ey] = grid.to_pixel(DVec3::new(0.4, 0.4, 0.0));
        let darkest = (-1..=1)
            .flat_map(|dx| (-1..=1).map(move |dy| (dx, dy)))
            .map(|(dx, dy)| {
                let c = pm.pixel((ex as i32 + dx) as u32, (ey as i32 + dy) as u32).unwrap();
                c.red().max(c.green()).max(c.blue())
            })
            .min()
            .unwrap();
        assert!(darkest < 40, "outline is black: {darkest}");
        // Somewhere on the circle r = 0.8 the dashed line is white.
        let white = (0..360).filter(|&k| {
            let a = (k as f64).to_radians();
            let c = px(DVec3::new(0.8 * a.cos(), 0.8 * a.sin(), 0.0));
            c.red() > 230 && c.green() > 230 && c.blue() > 230
        });
        assert!(white.count() > 40);
    }

    #[test]
    fn auto_range_ignores_outliers_and_undefined() {
        let mut v: Vec<f64> = (0..1000).map(|i| i as f64 / 999.0).collect();
        v.push(1e9);
        v.push(f64::NEG_INFINITY);
        v.push(f64::NAN);
        let [lo, hi] = auto_range(&v);
        assert!((0.0..0.02).contains(&lo) && hi > 0.98 && hi <= 1.0, "{lo} {hi}");
        assert_eq!(auto_range(&[f64::NAN]), [0.0, 1.0]);
    }
}
