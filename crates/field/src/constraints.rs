//! Interpolation constraints of the paper's §3.1: every vertex with h = 0
//! and an inward normal constraint v − k·n with h = 1.

use glam::DVec3;

/// How the constraints are made, in cube units.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct ConstraintParams {
    /// Inward offset of the normal constraints (the paper's k = 0.01).
    pub offset: f64,
    /// Value at the normal constraints (the paper's 1.0).
    pub inner_value: f64,
}

impl Default for ConstraintParams {
    fn default() -> Self {
        Self { offset: 0.01, inner_value: 1.0 }
    }
}

/// The regularisation λ added to the diagonal of the RBF system, one value
/// per kind of constraint (§3.1). It must be positive: with λ = 0 the
/// kernel's width beside the 0.01 spacing of each surface/normal pair makes
/// the system nearly singular, and the field blows up between them.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Lambda {
    /// λ for surface (h = 0) constraints.
    pub surf: f64,
    /// λ for normal (h = 1) and depth constraints.
    pub ex: f64,
}

impl Default for Lambda {
    fn default() -> Self {
        Self { surf: 0.1, ex: 0.1 }
    }
}

impl Lambda {
    /// λ for a constraint of this kind.
    pub fn of(&self, on_surface: bool) -> f64 {
        if on_surface {
            self.surf
        } else {
            self.ex
        }
    }
}

/// A set of points with target values, and the kind of each (surface or
/// exterior/normal) so that λ can differ between them.
#[derive(Clone, Debug, Default)]
pub struct Constraints {
    /// Positions in cube coordinates.
    pub points: Vec<DVec3>,
    /// Target value at each point.
    pub values: Vec<f64>,
    /// True for a surface (h = 0) constraint, false for a normal constraint.
    pub on_surface: Vec<bool>,
}

impl Constraints {
    /// Surface and normal constraints for the given vertices; vertices with a
    /// zero normal (on no triangle) get no constraint at all, since a surface
    /// value without a direction says nothing about the inside.
    pub fn from_vertices(positions: &[DVec3], normals: &[DVec3], params: &ConstraintParams) -> Self {
        let mut c = Self::default();
        for (&p, &n) in positions.iter().zip(normals) {
            if n == DVec3::ZERO {
                continue;
            }
            c.points.push(p);
            c.values.push(0.0);
            c.on_surface.push(true);
            c.points.push(p - params.offset * n);
            c.values.push(params.inner_value);
            c.on_surface.push(false);
        }
        c
    }

    /// Number of constraints.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }
}
