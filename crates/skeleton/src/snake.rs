//! Snakes (paper §4.3, Appendix A): each link between two clusters becomes
//! an active contour whose sample points move only in the plane
//! perpendicular to the link, until its energy stops falling.
//!
//! For a link from `a` to `b` of length L with m interior samples
//! p₁…pₘ (p₀ = a and pₘ₊₁ = b fixed), the energy is
//!
//! ```text
//! E = α/ℓ² Σᵢ₌₀..ₘ |pᵢ₊₁ − pᵢ|²  +  β/ℓ² Σᵢ₌₁..ₘ |pᵢ₋₁ − 2pᵢ + pᵢ₊₁|²  −  γ Σᵢ₌₁..ₘ f(pᵢ)/f_ref
//! ```
//!
//! with ℓ = L/(m+1) the rest spacing and f_ref = max(|f(a)|, |f(b)|, 1).
//! Stretch (α) keeps the snake short, bending (β) keeps it smooth, and the
//! external term (γ) pulls it up the field toward the ridge. Dividing by ℓ²
//! and by f_ref makes the balance independent of the mesh's scale and of the
//! field's magnitude: bending a chord onto an arc of angle θ costs about
//! θ²/8 per sample in stretch, while moving a sample onto the ridge gains
//! its relative rise in f, so with the default α = β = 1, γ = 10 a snake
//! follows a curved ridge and ignores ripples of a few per cent of f.
//!
//! Minimisation is projected gradient descent with a backtracking step,
//! which stops when no step of at least `min_step`·ℓ (10⁻⁴ℓ) lowers the
//! energy.

use glam::{DMat3, DVec3};
use rbfskel_field::Field;

/// Weights and limits of the snake, see the module docs for the energy.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct SnakeParams {
    /// Stretch weight α.
    pub alpha: f64,
    /// Bending weight β.
    pub beta: f64,
    /// Field (external) weight γ.
    pub gamma: f64,
    /// Target spacing of the sample points, cube units.
    pub spacing: f64,
    /// Iteration cap.
    pub max_iterations: usize,
    /// First step of the descent, in rest spacings ℓ: a quarter keeps the
    /// first trial inside the ridge's neighbourhood on a short link.
    pub first_step: f64,
    /// Growth of the step after an accepted one (dimensionless, capped at
    /// ℓ): the descent speeds up on a smooth climb and backtracks by
    /// halving otherwise.
    pub step_growth: f64,
    /// The descent stops when no step of at least this many rest spacings
    /// lowers the energy (dimensionless): finer moves change no output.
    pub min_step: f64,
    /// Largest offset of a sample from its link, in link lengths: a point
    /// farther from its link than that no longer follows the ridge between
    /// the two clusters, it is climbing a field that rises outside a thin
    /// or open shape.
    pub max_offset: f64,
}

impl Default for SnakeParams {
    fn default() -> Self {
        Self {
            alpha: 1.0,
            beta: 1.0,
            gamma: 10.0,
            spacing: 0.03,
            max_iterations: 200,
            first_step: 0.25,
            step_growth: 1.5,
            min_step: 1e-4,
            max_offset: 0.5,
        }
    }
}

/// Appendix A's rotation: the matrix M that takes plane coordinates
/// `(pₓ, p_y, 0)` into world coordinates in the plane whose normal is `n`
/// (M·z = n). Rotation about the axis z × n by the angle between z and n.
pub fn plane_rotation(n: DVec3) -> DMat3 {
    let n = n.normalize();
    let cos = n.z.clamp(-1.0, 1.0);
    let axis = DVec3::new(-n.y, n.x, 0.0);
    let s = axis.length(); // sin Φ
    if s < 1e-12 {
        // n is ±z: the paper's axis vanishes; any rotation taking z to n works.
        return if cos > 0.0 { DMat3::IDENTITY } else { DMat3::from_diagonal(DVec3::new(1.0, -1.0, -1.0)) };
    }
    let (x, y, z) = (axis.x / s, axis.y / s, axis.z / s);
    let c1 = 1.0 - cos;
    // Rows as printed in Appendix A, the general Rodrigues form.
    DMat3::from_cols(
        DVec3::new(x * x + cos * (1.0 - x * x), x * y * c1 + z * s, z * x * c1 - y * s),
        DVec3::new(x * y * c1 - z * s, y * y + cos * (1.0 - y * y), z * y * c1 + x * s),
        DVec3::new(z * x * c1 + y * s, y * z * c1 - x * s, z * z + cos * (1.0 - z * z)),
    )
}

/// Runs one snake from `a` to `b` and returns its interior points (possibly
/// none, for a link shorter than the spacing).
pub fn run(field: &dyn Field, a: DVec3, b: DVec3, params: &SnakeParams) -> Vec<DVec3> {
    let len = a.distance(b);
    let m = ((len / params.spacing).round() as usize).saturating_sub(1);
    if m == 0 {
        return Vec::new();
    }
    let rest = len / (m + 1) as f64;
    let rot = plane_rotation(b - a);
    // Plane basis: the rotated x and y axes span the plane ⟂ to the link.
    let (ex, ey) = (rot.x_axis, rot.y_axis);
    let anchors: Vec<DVec3> = (1..=m).map(|i| a.lerp(b, i as f64 / (m + 1) as f64)).collect();
    let f_ref = field.value(a).abs().max(field.value(b).abs()).max(1.0);
    let w_ext = params.gamma;
    let inv_l2 = 1.0 / (rest * rest);

    let point = |uv: &[(f64, f64)], i: usize| -> DVec3 {
        if i == 0 {
            a
        } else if i == m + 1 {
            b
        } else {
            let (u, v) = uv[i - 1];
            anchors[i - 1] + ex * u + ey * v
        }
    };
    let energy = |uv: &[(f64, f64)]| -> (f64, Vec<DVec3>, Vec<(f64, DVec3)>) {
        let pts: Vec<DVec3> = (0..m + 2).map(|i| point(uv, i)).collect();
        let fg: Vec<(f64, DVec3)> = pts[1..=m].iter().map(|&p| field.value_gradient(p)).collect();
        let mut e = 0.0;
        for w in pts.windows(2) {
            e += params.alpha * inv_l2 * w[0].distance_squared(w[1]);
        }
        for w in pts.windows(3) {
            e += params.beta * inv_l2 * (w[0] - 2.0 * w[1] + w[2]).length_squared();
        }
        e -= w_ext * fg.iter().map(|(f, _)| f / f_ref).sum::<f64>();
        (e, pts, fg)
    };
    let mut uv = vec![(0.0, 0.0); m];
    let (mut e, mut pts, mut fg) = energy(&uv);
    let mut step = params.first_step * rest;
    for _ in 0..params.max_iterations {
        // ∂E/∂pᵢ in world coordinates, then projected on the plane.
        let mut grad = vec![DVec3::ZERO; m];
        for i in 1..=m {
            let mut g = params.alpha * inv_l2 * 2.0 * (2.0 * pts[i] - pts[i - 1] - pts[i + 1]);
            for j in i.saturating_sub(1).max(1)..=(i + 1).min(m) {
                let bj = pts[j - 1] - 2.0 * pts[j] + pts[j + 1];
                let coef = if j == i { -2.0 } else { 1.0 };
                g += params.beta * inv_l2 * 2.0 * coef * bj;
            }
            g -= w_ext * fg[i - 1].1 / f_ref;
            grad[i - 1] = g;
        }
        let dir: Vec<(f64, f64)> = grad.iter().map(|g| (-g.dot(ex), -g.dot(ey))).collect();
        let gmax = dir.iter().map(|d| d.0.hypot(d.1)).fold(0.0, f64::max);
        if gmax == 0.0 || !gmax.is_finite() {
            break;
        }
        let mut moved = false;
        while step > params.min_step * rest {
            // Projected onto offsets of at most `max_offset` of the link's
            // length (see SnakeParams).
            let max_offset = params.max_offset * len;
            let trial: Vec<(f64, f64)> = uv
                .iter()
                .zip(&dir)
                .map(|(p, d)| {
                    let (u, v) = (p.0 + step * d.0 / gmax, p.1 + step * d.1 / gmax);
                    let r = u.hypot(v);
                    if r > max_offset {
                        (u * max_offset / r, v * max_offset / r)
                    } else {
                        (u, v)
                    }
                })
                .collect();
            let (et, pt, ft) = energy(&trial);
            if et < e {
                uv = trial;
                e = et;
                pts = pt;
                fg = ft;
                step = (step * params.step_growth).min(rest);
                moved = true;
                break;
            }
            step *= 0.5;
        }
        if !moved {
            break;
        }
    }
    pts[1..=m].to_vec()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn appendix_a_rotation_is_orthonormal_and_takes_z_to_the_link() {
        let dirs = [
            DVec3::new(1.0, 2.0, 3.0),
            DVec3::new(-0.3, 0.1, -0.9),
            DVec3::X,
            DVec3::Y,
            DVec3::Z,
            -DVec3::Z,
            DVec3::new(1e-14, 0.0, -1.0),
        ];
        for d in dirs {
            let m = plane_rotation(d);
            let mtm = m.transpose() * m;
            assert!(mtm.abs_diff_eq(DMat3::IDENTITY, 1e-12), "MᵀM = {mtm} for {d}");
            assert!((m.determinant() - 1.0).abs() < 1e-12);
            assert!((m * DVec3::Z).abs_diff_eq(d.normalize(), 1e-12), "Mz = {} for {d}", m * DVec3::Z);
        }
    }

    /// Depth inside a torus-like ring of radius 1 in the xy plane.
    struct Ring;
    impl Field for Ring {
        fn value(&self, p: DVec3) -> f64 {
            self.value_gradient(p).0
        }
        fn value_gradient(&self, p: DVec3) -> (f64, DVec3) {
            let q = DVec3::new(p.x, p.y, 0.0).normalize() * 1.0;
            let d = p - q;
            (0.3 - d.length(), -d.normalize_or_zero())
        }
    }

    #[test]
    fn a_chord_of_a_curved_ridge_moves_toward_the_ridge() {
        let (a, b) = (DVec3::new(1.0, 0.0, 0.0), DVec3::new(0.0, 1.0, 0.0));
        let params = SnakeParams { spacing: 0.1, ..Default::default() };
        let pts = run(&Ring, a, b, &params);
        assert!(pts.len() >= 10);
        let chord_gap = 1.0 - a.lerp(b, 0.5).length();
        let mid = pts[pts.len() / 2];
        let gap = (1.0 - mid.length()).abs();
        assert!(gap < 0.5 * chord_gap, "snake midpoint {gap} from the ridge, chord {chord_gap}");
        for (i, p) in pts.iter().enumerate() {
            let t = (i + 1) as f64 / (pts.len() + 1) as f64;
            let along = (*p - a).dot((b - a).normalize());
            assert!((along - t * a.distance(b)).abs() < 1e-9, "sample {i} left its plane");
        }
    }
}
