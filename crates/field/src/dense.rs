//! The paper's field, solved densely: the small-mesh reference.
//!
//! f(x) = Σⱼ dⱼ w(|x − cⱼ|) + p₀ + p·x with the inverse multiquadric w, and
//! the system of §3.1 with λ on the diagonal (§3.2.3):
//!
//! ```text
//! [ W + Λ  C ] [D]   [H]
//! [ Cᵀ     0 ] [P] = [0]
//! ```
//!
//! W + Λ is symmetric positive definite (the inverse multiquadric is a
//! strictly positive definite kernel and λ > 0), so the saddle-point system
//! is solved through its Schur complement: one Cholesky factorisation of
//! W + Λ and a 4×4 solve for the polynomial.

use crate::kernel::{imq_sum, InverseMultiquadric};
use crate::linalg::Cholesky;
use crate::{Constraints, Field, FieldError, Lambda};
use glam::DVec3;
use rayon::prelude::*;

/// Parameters of the dense fit, in cube units.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct DenseParams {
    /// The RBF radius c of the kernel.
    pub rbf_radius: f64,
    /// λ on the diagonal.
    pub lambda: Lambda,
    /// Largest matrix the solver may allocate, in bytes.
    pub max_matrix_bytes: u64,
}

impl Default for DenseParams {
    fn default() -> Self {
        Self { rbf_radius: 0.1, lambda: Lambda::default(), max_matrix_bytes: 8 << 30 }
    }
}

/// A fitted dense RBF field.
#[derive(Clone, Debug)]
pub struct DenseField {
    kernel: InverseMultiquadric,
    // Structure of arrays: evaluation streams over all centres.
    cx: Vec<f64>,
    cy: Vec<f64>,
    cz: Vec<f64>,
    weight: Vec<f64>,
    poly: [f64; 4],
    /// Largest |f(cᵢ) − hᵢ| over the constraints after the fit.
    pub max_residual: f64,
}

/// Bytes of the dense matrix for `n` constraints.
pub fn matrix_bytes(n: usize) -> u64 {
    (n as u64) * (n as u64) * 8
}

impl DenseField {
    /// Fits the field to the constraints.
    pub fn fit(constraints: &Constraints, params: &DenseParams) -> Result<Self, FieldError> {
        let n = constraints.len();
        let bytes = matrix_bytes(n);
        if bytes > params.max_matrix_bytes {
            return Err(FieldError::TooLarge {
                n_constraints: n,
                needed_gib: bytes as f64 / (1u64 << 30) as f64,
                limit_gib: params.max_matrix_bytes as f64 / (1u64 << 30) as f64,
            });
        }
        let kernel = InverseMultiquadric { c: params.rbf_radius };
        let pts = &constraints.points;
        let mut a = vec![0.0; n * n];
        a.par_chunks_mut(n).enumerate().for_each(|(i, row)| {
            for (j, aij) in row.iter_mut().enumerate().take(i + 1) {
                *aij = kernel.value(pts[i] - pts[j]);
            }
            row[i] += params.lambda.of(constraints.on_surface[i]);
        });
        let ch = Cholesky::factor(a, n).map_err(|pivot| FieldError::Singular { pivot })?;
        // Y = A⁻¹C (four columns), z = A⁻¹H.
        let cols: Vec<Vec<f64>> = (0..5)
            .into_par_iter()
            .map(|k| {
                let mut v: Vec<f64> = match k {
                    0 => vec![1.0; n],
                    1 => pts.iter().map(|p| p.x).collect(),
                    2 => pts.iter().map(|p| p.y).collect(),
                    3 => pts.iter().map(|p| p.z).collect(),
                    _ => constraints.values.clone(),
                };
                ch.solve_in_place(&mut v);
                v
            })
            .collect();
        let cvec = |k: usize, i: usize| match k {
            0 => 1.0,
            1 => pts[i].x,
            2 => pts[i].y,
            _ => pts[i].z,
        };
        // S = Cᵀ A⁻¹ C, rhs = Cᵀ A⁻¹ H.
        let mut s = [[0.0f64; 4]; 4];
        let mut rhs = [0.0f64; 4];
        for r in 0..4 {
            for c in 0..4 {
                s[r][c] = (0..n).map(|i| cvec(r, i) * cols[c][i]).sum();
            }
            rhs[r] = (0..n).map(|i| cvec(r, i) * cols[4][i]).sum();
        }
        // Constraints that all lie in one plane (a patch on the flat end
        // of a finely tessellated pipe's wall, whose normals lie in that
        // plane too) leave the polynomial's slope across the plane
        // undetermined: S is singular. The slope nothing determines is
        // taken as none: the system is solved about the constraints'
        // centroid, where that slope's column is zero, with a ridge far
        // below S's own scale.
        let poly = solve4(s, rhs)
            .or_else(|| {
                let m = pts.iter().copied().sum::<DVec3>() / n.max(1) as f64;
                // The polynomial about m: (1, x − m) = (1, x) T.
                let t = [[1.0, -m.x, -m.y, -m.z], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]];
                let mut centred = [[0.0f64; 4]; 4];
                let mut rhs_c = [0.0f64; 4];
                for r in 0..4 {
                    for c in 0..4 {
                        centred[r][c] = (0..4).map(|i| (0..4).map(|j| t[i][r] * s[i][j] * t[j][c]).sum::<f64>()).sum();
                    }
                    rhs_c[r] = (0..4).map(|i| t[i][r] * rhs[i]).sum();
                }
                let scale = (0..4).map(|k| centred[k][k].abs()).fold(0.0, f64::max);
                for (k, row) in centred.iter_mut().enumerate() {
                    row[k] += POLY_RIDGE * scale;
                }
                let a = solve4(centred, rhs_c)?;
                Some([0, 1, 2, 3].map(|r| (0..4).map(|c| t[r][c] * a[c]).sum()))
            })
            .ok_or(FieldError::Singular { pivot: n })?;
        let weight: Vec<f64> = (0..n).map(|i| cols[4][i] - (0..4).map(|k| cols[k][i] * poly[k]).sum::<f64>()).collect();
        let mut field = Self::from_parts(kernel, pts, weight, poly);
        // The residual includes λ's deliberate smoothing, so it measures
        // approximation, not just solver error; reported, not enforced.
        field.max_residual =
            pts.par_iter().zip(&constraints.values).map(|(&p, &h)| (field.value(p) - h).abs()).reduce(|| 0.0, f64::max);
        Ok(field)
    }

    /// The field Σ weightᵢ w(|x − centreᵢ|) + poly · (1, x): for solvers
    /// that find the same field's weights another way.
    pub(crate) fn from_parts(kernel: InverseMultiquadric, centres: &[DVec3], weight: Vec<f64>, poly: [f64; 4]) -> Self {
        Self {
            kernel,
            cx: centres.iter().map(|p| p.x).collect(),
            cy: centres.iter().map(|p| p.y).collect(),
            cz: centres.iter().map(|p| p.z).collect(),
            weight,
            poly,
            max_residual: 0.0,
        }
    }

    /// Number of RBF centres.
    pub fn n_centres(&self) -> usize {
        self.weight.len()
    }
}

/// A pivot of [`solve4`] below this share of its matrix's largest entry
/// ends the elimination as singular (dimensionless): rounding leaves
/// about 1e-16 of a dependent row.
const SINGULAR_PIVOT: f64 = 1e-13;

/// The ridge [`DenseField::fit`] adds to the polynomial's 4 × 4 system
/// when it is singular, as a share of its largest diagonal entry
/// (dimensionless): far below any slope the constraints do determine.
const POLY_RIDGE: f64 = 1e-10;

/// Gaussian elimination with partial pivoting for the 4×4 polynomial block.
pub(crate) fn solve4(mut a: [[f64; 4]; 4], mut b: [f64; 4]) -> Option<[f64; 4]> {
    let scale = a.iter().flatten().map(|x| x.abs()).fold(0.0, f64::max);
    for col in 0..4 {
        let piv = (col..4).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        // A pivot at rounding level of the matrix is a dependence among
        // its rows, not a number to divide by.
        let usable = a[piv][col].abs() > SINGULAR_PIVOT * scale;
        if !usable {
            return None;
        }
        a.swap(col, piv);
        b.swap(col, piv);
        let pivot_row = a[col];
        for r in col + 1..4 {
            let f = a[r][col] / pivot_row[col];
            for (x, p) in a[r][col..].iter_mut().zip(&pivot_row[col..]) {
                *x -= f * p;
            }
            b[r] -= f * b[col];
        }
    }
    let mut x = [0.0; 4];
    for r in (0..4).rev() {
        let s: f64 = (r + 1..4).map(|c| a[r][c] * x[c]).sum();
        x[r] = (b[r] - s) / a[r][r];
    }
    Some(x)
}

impl Field for DenseField {
    fn value(&self, p: DVec3) -> f64 {
        let c2 = self.kernel.c * self.kernel.c;
        let s = imq_sum::<false>(p, c2, &self.cx, &self.cy, &self.cz, &self.weight).0;
        s + self.poly[0] + self.poly[1] * p.x + self.poly[2] * p.y + self.poly[3] * p.z
    }

    fn value_gradient(&self, p: DVec3) -> (f64, DVec3) {
        let c2 = self.kernel.c * self.kernel.c;
        let (s, g) = imq_sum::<true>(p, c2, &self.cx, &self.cy, &self.cz, &self.weight);
        let v = s + self.poly[0] + self.poly[1] * p.x + self.poly[2] * p.y + self.poly[3] * p.z;
        (v, g + DVec3::new(self.poly[1], self.poly[2], self.poly[3]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::sphere_constraints;
    use crate::ConstraintParams;

    #[test]
    fn interpolates_its_constraints_when_lambda_is_small() {
        let c = sphere_constraints(300);
        let f = DenseField::fit(&c, &DenseParams { lambda: Lambda { surf: 1e-9, ex: 1e-9 }, ..Default::default() })
            .unwrap();
        for (p, h) in c.points.iter().zip(&c.values) {
            assert!((f.value(*p) - h).abs() < 1e-4, "f = {} at a constraint with h = {h}", f.value(*p));
        }
    }

    #[test]
    fn constraints_in_one_plane_fit_without_the_slope_across_it() {
        // A patch on a pipe's flat end, its vertices on the rim's two
        // circles with the walls' radial normals: every constraint lies in
        // the plane x = 0.5, and nothing fixes the linear part's slope in
        // x (before, a singular system and no skeleton at all).
        let mut pos = Vec::new();
        let mut nrm = Vec::new();
        for (r, out) in [(0.46, 1.0), (0.4, -1.0)] {
            for k in 0..12 {
                let a = 0.3 + 0.05 * k as f64;
                pos.push(DVec3::new(0.5, r * a.cos(), r * a.sin()));
                nrm.push(DVec3::new(0.0, a.cos(), a.sin()) * out);
            }
        }
        let c = Constraints::from_vertices(&pos, &nrm, &ConstraintParams::default());
        assert!(c.points.iter().all(|p| p.x == 0.5));
        let f = DenseField::fit(&c, &DenseParams { rbf_radius: 0.066, ..Default::default() })
            .expect("a plane of constraints fits");
        for (p, h) in c.points.iter().zip(&c.values) {
            assert!((f.value(*p) - h).abs() < 0.2, "f = {} at a constraint with h = {h}", f.value(*p));
        }
        // The undetermined slope is taken as none.
        let (_, g) = f.value_gradient(DVec3::new(0.5, 0.3, 0.2));
        assert!(g.is_finite() && g.x.abs() < 1e-3, "{g}");
    }

    #[test]
    fn gradient_matches_finite_differences() {
        let c = sphere_constraints(200);
        let f = DenseField::fit(&c, &DenseParams::default()).unwrap();
        for p in [DVec3::new(0.1, -0.2, 0.3), DVec3::new(0.5, 0.1, -0.4), DVec3::ZERO] {
            let (_, g) = f.value_gradient(p);
            let fd = crate::central_difference_gradient(&f, p);
            assert!((g - fd).length() < 1e-5 * (1.0 + g.length()), "{g} vs {fd}");
        }
    }

    #[test]
    fn sphere_field_peaks_at_the_centre() {
        let c = sphere_constraints(400);
        let f = DenseField::fit(&c, &DenseParams::default()).unwrap();
        let centre = f.value(DVec3::ZERO);
        for p in [DVec3::X * 0.3, DVec3::Y * -0.4, DVec3::new(0.2, 0.2, 0.2)] {
            assert!(f.value(p) < centre, "f({p}) = {} ≥ f(0) = {centre}", f.value(p));
        }
        assert!(f.value(DVec3::X * 1.5) < 0.0, "outside must be negative");
    }

    #[test]
    fn refuses_a_matrix_above_the_memory_limit_with_its_figures() {
        let c = sphere_constraints(100);
        let err = DenseField::fit(&c, &DenseParams { max_matrix_bytes: 1000, ..Default::default() }).unwrap_err();
        assert!(matches!(err, FieldError::TooLarge { n_constraints: 200, .. }), "{err}");
        assert!(err.to_string().contains("200 constraints"), "{err}");
    }
}
