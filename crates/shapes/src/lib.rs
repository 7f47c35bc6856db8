//! Test shapes with known curve skeletons.
//!
//! Each [`Shape`] is a union of swept spheres ([`Primitive`]s: capsules and
//! tubes around circular arcs), so its curve skeleton is known exactly: the
//! primitives' axis curves, joined where they meet ([`Shape::truth`]). Tests
//! of the skeletonizer mesh a shape ([`Shape::mesh`]) and compare what comes
//! out with that truth.
//!
//! Meshing extracts the zero set of the exact signed distance with
//! marching tetrahedra on a grid finer than asked for, then collapses edges
//! down to the requested vertex count and improves triangle shapes, keeping
//! every vertex on the exact surface. The result is closed, manifold,
//! oriented outward, of the shape's genus, and deterministic (independent of
//! the number of threads).

pub mod creature;
mod off;
mod primitive;
mod remesh;
mod rng;
pub mod rough;
mod tetra;
mod truth;

pub use off::{off_string, write_atomic, write_off};
pub use primitive::Primitive;
pub use truth::{Truth, TruthEdge, TruthGraph, TRUTH_SPACING};

use glam::DVec3;
use rbfskel_mesh::TriMesh;

/// Vertex count of the committed meshes in `data/shapes`: small enough for
/// the dense RBF solver.
pub const DEFAULT_VERTICES: usize = 2500;

/// Above this many vertices [`Shape::mesh`] splits a quarter-size mesh
/// instead of meshing directly.
pub const SUBDIVIDE_ABOVE: usize = 50_000;

/// Seed of the noisy shape returned by [`all`] and [`by_name`].
pub const DEFAULT_NOISE_SEED: u64 = 1;

/// Random displacement of the mesh vertices along their normals.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Noise {
    /// Seed of the deterministic generator.
    pub seed: u64,
    /// Largest displacement as a fraction of the mesh's bounding-box
    /// diagonal; displacements are uniform in `[−a, a]`.
    pub amplitude: f64,
}

/// A test shape: a union of swept spheres with a name.
#[derive(Clone, Debug, PartialEq)]
pub struct Shape {
    /// Name, also the file stem in `data/shapes`.
    pub name: &'static str,
    /// The primitives whose union is the solid.
    pub primitives: Vec<Primitive>,
    /// Noise applied to the mesh (not to [`Shape::sdf`] or the truth).
    pub noise: Option<Noise>,
}

/// A mesh with the parameters it was made with.
#[derive(Clone, Debug)]
pub struct Meshed {
    /// The mesh.
    pub mesh: TriMesh,
    /// Spacing of the extraction grid. Vertices lie on the exact surface to
    /// rounding, far closer than this, unless noise was added.
    pub grid_spacing: f64,
    /// Edge length aimed at for the requested vertex count.
    pub target_edge: f64,
    /// Largest noise displacement in model units (0 without noise).
    pub noise_amplitude: f64,
}

impl Shape {
    /// Signed distance to the union's surface: the minimum over primitives
    /// of the distance to the axis minus the radius. Exact outside and on
    /// the surface; inside it is minus the depth in the deepest primitive.
    pub fn sdf(&self, p: DVec3) -> f64 {
        self.primitives.iter().map(|q| q.sdf(p)).fold(f64::INFINITY, f64::min)
    }

    /// [`Shape::sdf`] and its gradient (the nearest primitive's outward
    /// normal).
    pub fn sdf_grad(&self, p: DVec3) -> (f64, DVec3) {
        self.primitives.iter().map(|q| q.sdf_grad(p)).fold((f64::INFINITY, DVec3::ZERO), |best, x| {
            if x.0 < best.0 {
                x
            } else {
                best
            }
        })
    }

    /// Axis-aligned bounds `(min, max)` of the solid.
    pub fn bounds(&self) -> (DVec3, DVec3) {
        self.primitives
            .iter()
            .map(Primitive::bounds)
            .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), (a, b)| (lo.min(a), hi.max(b)))
    }

    /// Sum of the primitives' areas: an overestimate of the surface area
    /// (overlaps count twice), good enough to choose a grid spacing.
    pub fn estimated_area(&self) -> f64 {
        self.primitives.iter().map(Primitive::area).sum()
    }

    /// Meshes the surface with about `target_vertices` vertices (exactly,
    /// unless the shape's thinnest part cannot be coarsened that far).
    ///
    /// # Panics
    /// If the shape has no primitives.
    pub fn mesh(&self, target_vertices: usize) -> TriMesh {
        self.mesh_with_info(target_vertices).mesh
    }

    /// Like [`Shape::mesh`], also reporting the grid spacing and target edge
    /// length used. Targets below 16 vertices are raised to 16.
    ///
    /// # Panics
    /// If the shape has no primitives.
    pub fn mesh_with_info(&self, target_vertices: usize) -> Meshed {
        assert!(!self.primitives.is_empty(), "shape {} has no primitives", self.name);
        let target = target_vertices.max(16);
        // Edge collapse on a grid fine enough for hundreds of thousands of
        // vertices takes minutes; above this size a quarter-size mesh is
        // split 1 → 4 and its new vertices projected onto the exact surface,
        // which keeps triangle shapes and costs seconds.
        if target > SUBDIVIDE_ABOVE {
            let coarse = self.clean().mesh_with_info(target / 4);
            let mesh = self.split_and_project(&coarse.mesh);
            let mut fine = Meshed { mesh, target_edge: 0.5 * coarse.target_edge, ..coarse };
            fine.noise_amplitude = self.add_noise(&mut fine.mesh);
            return fine;
        }
        // An equilateral mesh has twice as many triangles as vertices, so
        // area ≈ V · (√3/2) · edge².
        let target_edge = (self.estimated_area() / (0.5 * 3f64.sqrt() * target as f64)).sqrt();
        let r_min = self.primitives.iter().map(Primitive::radius).fold(f64::INFINITY, f64::min);
        // Finer than the target so collapses can pick good vertices, and at
        // least three cells across the thinnest tube so the grid cannot break
        // it apart or fuse neighbours.
        let mut h = (0.5 * target_edge).min(r_min / 3.0);
        let (lo, hi) = self.bounds();
        let f = |p: DVec3| self.sdf(p);
        let genus = self.truth().loops as i64;
        let mut mesh = loop {
            let (pos, tris) = loop {
                let (pos, tris) = tetra::extract(&f, lo, hi, h);
                if pos.len() >= target + target / 2 || h < 1e-3 * target_edge {
                    break (pos, tris);
                }
                h *= 0.7;
            };
            let field = |p: DVec3| self.sdf_grad(p);
            let mut r = remesh::Remesher::new(&field, pos, tris);
            r.decimate(target);
            r.improve(6);
            let (pos, tris) = r.finish();
            let tris: Vec<[u64; 3]> = tris.iter().map(|t| t.map(u64::from)).collect();
            let (mesh, _) = TriMesh::new(pos, tris).expect("remeshing keeps triangles valid");
            // Parts that diverge from one point (fingers) leave a gap
            // narrower than the grid near where they part, which the grid
            // can bridge into a handle: such a mesh is not of the solid's
            // topology, so mesh again on a finer grid.
            if mesh.topology().genus == genus || h < 1e-3 * target_edge {
                break mesh;
            }
            h *= 0.7;
        };
        let noise_amplitude = self.add_noise(&mut mesh);
        Meshed { mesh, grid_spacing: h, target_edge, noise_amplitude }
    }

    /// This shape without its noise.
    fn clean(&self) -> Shape {
        Shape { noise: None, ..self.clone() }
    }

    /// Moves every vertex along its normal by this shape's noise, if any;
    /// returns the largest displacement.
    fn add_noise(&self, mesh: &mut TriMesh) -> f64 {
        let Some(noise) = self.noise else { return 0.0 };
        let amplitude = noise.amplitude * mesh.diagonal();
        let normals = mesh.vertex_normals();
        let mut state = noise.seed;
        let mut pos = mesh.positions().to_vec();
        for (p, n) in pos.iter_mut().zip(&normals) {
            *p += *n * amplitude * (2.0 * rng::uniform(&mut state) - 1.0);
        }
        let tris = mesh.triangles().iter().map(|t| t.map(u64::from)).collect();
        *mesh = TriMesh::new(pos, tris).expect("noise keeps coordinates finite").0;
        amplitude
    }

    /// Splits every triangle into four at its edge midpoints and moves the
    /// new vertices onto the zero set of the exact distance.
    fn split_and_project(&self, mesh: &TriMesh) -> TriMesh {
        let mut pos = mesh.positions().to_vec();
        let mut midpoint = std::collections::HashMap::new();
        let mut mid = |a: u32, b: u32, pos: &mut Vec<DVec3>| -> u64 {
            *midpoint.entry((a.min(b), a.max(b))).or_insert_with(|| {
                let mut p = 0.5 * (pos[a as usize] + pos[b as usize]);
                // The distance is exact near the surface, so each step lands
                // on it up to curvature; three are far below rounding here.
                for _ in 0..3 {
                    let (d, g) = self.sdf_grad(p);
                    p -= d * g;
                }
                pos.push(p);
                (pos.len() - 1) as u64
            })
        };
        let mut tris = Vec::with_capacity(4 * mesh.triangles().len());
        for t in mesh.triangles() {
            let [a, b, c] = *t;
            let (ab, bc, ca) = (mid(a, b, &mut pos), mid(b, c, &mut pos), mid(c, a, &mut pos));
            let (a, b, c) = (u64::from(a), u64::from(b), u64::from(c));
            tris.extend([[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
        }
        TriMesh::new(pos, tris).expect("splitting keeps triangles valid").0
    }

    /// The known curve skeleton: the primitives' axes, split where one
    /// axis ends on another, joined through degree-2 joints into branches.
    pub fn truth(&self) -> Truth {
        truth::truth_of(self)
    }
}

fn v(x: f64, y: f64, z: f64) -> DVec3 {
    DVec3::new(x, y, z)
}

/// A single capsule along x: segment (−0.75, 0, 0)–(0.75, 0, 0), radius
/// 0.25. Skeleton: that segment (2 leaves).
pub fn capsule() -> Shape {
    Shape {
        name: "capsule",
        primitives: vec![Primitive::capsule(v(-0.75, 0.0, 0.0), v(0.75, 0.0, 0.0), 0.25)],
        noise: None,
    }
}

/// A tube of radius 0.15 around the half circle of radius 0.7 about the
/// origin in the xy plane (angles 0..π, so y ≥ 0), with round caps.
/// Skeleton: the half circle (2 leaves).
pub fn bent_tube() -> Shape {
    Shape {
        name: "bent_tube",
        primitives: vec![Primitive::arc(DVec3::ZERO, DVec3::X, DVec3::Y, 0.7, std::f64::consts::PI, 0.15)],
        noise: None,
    }
}

/// A torus around the z axis, R = 0.75, r = 0.25. Skeleton: the circle of
/// radius 0.75 in the xy plane (1 loop, no leaves or junctions).
pub fn torus() -> Shape {
    Shape {
        name: "torus",
        primitives: vec![Primitive::circle(DVec3::ZERO, DVec3::X, DVec3::Y, 0.75, 0.25)],
        noise: None,
    }
}

/// A ball of radius 0.35 at the origin with eight arms (capsules of radius
/// 0.07) from the centre to tips 1.1 away, every 45° around the y axis and
/// tilted 25° below the xz plane (y is up).
///
/// Skeleton: eight segments from the centre (1 junction of degree 8, 8
/// leaves); inside the body the arms' axes run on to the centre.
pub fn octopus() -> Shape {
    let tilt = 25f64.to_radians();
    let mut primitives = vec![Primitive::sphere(DVec3::ZERO, 0.35)];
    for k in 0..8 {
        let a = k as f64 * std::f64::consts::FRAC_PI_4;
        let dir = v(tilt.cos() * a.cos(), -tilt.sin(), tilt.cos() * a.sin());
        primitives.push(Primitive::capsule(DVec3::ZERO, 1.1 * dir, 0.07));
    }
    Shape { name: "octopus", primitives, noise: None }
}

/// A four-legged animal facing +x with y up: body (−0.5,0,0)–(0.5,0,0)
/// radius 0.2; legs of radius 0.07 from the body axis at x = ±0.4 to feet at
/// (±0.4, −0.7, ±0.3), splayed so that the two legs of a pair part
/// (y ≈ −0.16) before they leave the body (y = −0.2): legs still fused below
/// the body would fork there, and the true curve skeleton of the solid would
/// not be the primitives' axes that the truth is made of; neck
/// (0.5,0,0)–(0.75,0.35,0) radius 0.09; head (0.75,0.35,0)–(0.95,0.35,0)
/// radius 0.12; tail (−0.5,0,0)–(−0.95,0.15,0) radius 0.04.
///
/// Skeleton: 2 junctions of degree 4 at (±0.4, 0, 0), where a pair of legs
/// leaves the body axis; 6 leaves (4 feet, the tail tip, the head tip at
/// (0.95, 0.35, 0)). Body end to neck and neck to head are degree-2 joints,
/// so the branches are: tail tip → (−0.4,0,0) through (−0.5,0,0); the body
/// between the junctions; (0.4,0,0) → head tip through the neck; four legs.
pub fn quadruped() -> Shape {
    let mut primitives = vec![Primitive::capsule(v(-0.5, 0.0, 0.0), v(0.5, 0.0, 0.0), 0.2)];
    for x in [0.4, -0.4] {
        for z in [0.3, -0.3] {
            primitives.push(Primitive::capsule(v(x, 0.0, 0.0), v(x, -0.7, z), 0.07));
        }
    }
    primitives.push(Primitive::capsule(v(0.5, 0.0, 0.0), v(0.75, 0.35, 0.0), 0.09));
    primitives.push(Primitive::capsule(v(0.75, 0.35, 0.0), v(0.95, 0.35, 0.0), 0.12));
    primitives.push(Primitive::capsule(v(-0.5, 0.0, 0.0), v(-0.95, 0.15, 0.0), 0.04));
    Shape { name: "quadruped", primitives, noise: None }
}

/// [`quadruped`] with every mesh vertex moved along its normal by a uniform
/// random amount of at most 0.3% of the bounding-box diagonal, reproducible
/// from `seed`. The SDF and truth are the clean quadruped's.
pub fn noisy_quadruped(seed: u64) -> Shape {
    Shape { name: "noisy_quadruped", noise: Some(Noise { seed, amplitude: 0.003 }), ..quadruped() }
}

/// A "日"-like frame in the xy plane of tubes of radius 0.1: horizontal bars
/// at y = ±0.5 from x = −0.8 to 0.8 and vertical bars at x = −0.8, 0, 0.8,
/// so two holes (genus 2).
///
/// Skeleton: 2 junctions of degree 3 at (0, ±0.5); the corners are
/// degree-2 joints. Three branches between the junctions (left, middle,
/// right), so 2 loops and no leaves.
pub fn genus2() -> Shape {
    let mut primitives = Vec::new();
    for y in [0.5, -0.5] {
        primitives.push(Primitive::capsule(v(-0.8, y, 0.0), v(0.8, y, 0.0), 0.1));
    }
    for x in [-0.8, 0.0, 0.8] {
        primitives.push(Primitive::capsule(v(x, -0.5, 0.0), v(x, 0.5, 0.0), 0.1));
    }
    Shape { name: "genus2", primitives, noise: None }
}

/// Every shape, in a fixed order (the noisy one with
/// [`DEFAULT_NOISE_SEED`]).
pub fn all() -> Vec<Shape> {
    vec![capsule(), bent_tube(), torus(), octopus(), quadruped(), noisy_quadruped(DEFAULT_NOISE_SEED), hand(), genus2()]
}

/// An open hand in the xy plane, fingers up: a forearm stub
/// (0,−0.9,0)–(0,−0.55,0) of radius 0.15; a palm (0,−0.55,0)–(0,0.1,0) of
/// radius 0.2; four fingers of radius 0.05 from (0,0.1,0) to tips at
/// (±0.25, 0.8, 0) and (±0.68, 0.6, 0), spread so that neighbours part
/// before they leave the palm; a thumb of radius 0.06 from (0,−0.42,0) to
/// (−0.62,−0.1,0), far enough below the fingers that the two branching
/// regions stay apart.
///
/// Skeleton: a junction of degree 5 at (0,0.1,0) (palm and four fingers)
/// and one of degree 3 at (0,−0.42,0) (the thumb); the wrist (0,−0.55,0) is
/// a degree-2 joint; 6 leaves (four fingertips, the thumb tip, the forearm's
/// end at (0,−0.9,0)).
pub fn hand() -> Shape {
    let top = v(0.0, 0.1, 0.0);
    let mut primitives = vec![
        Primitive::capsule(v(0.0, -0.9, 0.0), v(0.0, -0.55, 0.0), 0.15),
        Primitive::capsule(v(0.0, -0.55, 0.0), top, 0.2),
    ];
    for tip in [v(-0.68, 0.6, 0.0), v(-0.25, 0.8, 0.0), v(0.25, 0.8, 0.0), v(0.68, 0.6, 0.0)] {
        primitives.push(Primitive::capsule(top, tip, 0.05));
    }
    primitives.push(Primitive::capsule(v(0.0, -0.42, 0.0), v(-0.62, -0.1, 0.0), 0.06));
    Shape { name: "hand", primitives, noise: None }
}

/// A capsule body with one ear: a thin plate standing up from it, like
/// the armadillo's ears. Body (−0.6,0,0)–(0.6,0,0) of radius 0.25; the ear
/// a [`Primitive::Slab`] from the body's axis at the origin up to
/// (0,0.75,0), lying in the xy plane (normal z), 0.36 wide and 0.07
/// thick (half width 0.18, radius 0.035).
///
/// Skeleton: 1 junction of degree 3 at the origin; 3 leaves (the body's two
/// ends and the ear's tip at (0,0.75,0)). The ear stands mid-body, so
/// that the body's two branches are each 2.4 body radii long, clearly
/// limbs by the spur rule (1.5 radii).
///
/// Not in [`all`]: inside the ear the inscribed balls are 0.035 in radius
/// while the curve skeleton is the plate's midline, so the per-radius bars
/// of the quality table mean little there. It is for tests of what a
/// sheet does to the skeleton (one ear, one leaf, at every resolution).
pub fn eared() -> Shape {
    Shape {
        name: "eared",
        primitives: vec![
            Primitive::capsule(v(-0.6, 0.0, 0.0), v(0.6, 0.0, 0.0), 0.25),
            Primitive::slab(v(0.0, 0.0, 0.0), v(0.0, 0.75, 0.0), DVec3::Z, 0.18, 0.035),
        ],
        noise: None,
    }
}

/// Shapes [`by_name`] knows besides [`all`], for particular tests.
pub fn extra() -> Vec<Shape> {
    vec![eared()]
}

/// The shape called `name` (as in [`Shape::name`]) in [`all`] or
/// [`extra`], if any.
pub fn by_name(name: &str) -> Option<Shape> {
    all().into_iter().chain(extra()).find(|s| s.name == name)
}
