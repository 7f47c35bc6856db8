//! Meshes as they come: the test shapes damaged the way scans and
//! downloaded models are (holes, openings, many bodies, overlapping shells,
//! few triangles), each with what a user expects of its skeleton.
//!
//! The clean shapes say whether the method finds the axis; these say
//! whether it survives input that is not a clean, closed, evenly
//! tessellated single body. They are built from the same exact shapes, so
//! the expectations follow from the construction, not from a run.

use crate::{Primitive, Shape};
use glam::DVec3;
use rbfskel_mesh::TriMesh;

/// A damaged mesh and what its skeleton should be.
#[derive(Clone, Debug)]
pub struct Rough {
    /// Name, also the file stem `cargo xtask shapes --rough` writes.
    pub name: String,
    /// What was done to the clean shape.
    pub what: &'static str,
    /// The mesh.
    pub mesh: TriMesh,
    /// The shape it came from, whose truth holds for the topology always
    /// and for distances where [`Rough::same_solid`] says so; `None` for
    /// the low-poly solids, which are not unions of swept spheres and have
    /// no exact skeleton here.
    pub shape: Option<Shape>,
    /// Whether the damage leaves the solid as it was (holes, soups,
    /// retessellation, noise far below the thickness), so that the clean
    /// shape's axis is the one to measure distances and coverage against;
    /// an opening moves a tip, and its distances would measure the cut.
    pub same_solid: bool,
    /// Skeleton components a user expects.
    pub components: usize,
    /// Independent loops a user expects.
    pub loops: usize,
    /// Leaves a user expects.
    pub leaves: usize,
}

/// `count` random creatures ([`crate::creature::creature`], seeds
/// `first..first + count`) meshed with `vertices` vertices: clean closed
/// meshes of shapes drawn from a family rather than picked, each against
/// its exact skeleton.
pub fn creatures(first: u64, count: usize, vertices: usize) -> Vec<Rough> {
    (first..first + count as u64)
        .map(|seed| {
            let shape = crate::creature::creature(seed);
            let truth = shape.truth();
            Rough {
                name: format!("creature_{seed}"),
                what: "a random creature",
                mesh: shape.mesh(vertices),
                shape: Some(shape),
                same_solid: true,
                components: truth.components,
                loops: truth.loops,
                leaves: truth.leaves,
            }
        })
        .collect()
}

/// Removes the triangles with a vertex within `radius` of `at`: a hole
/// (or several, where the ball cuts the surface more than once).
pub fn with_hole(mesh: &TriMesh, at: DVec3, radius: f64) -> TriMesh {
    let pos = mesh.positions();
    let keep = mesh.triangles().iter().filter(|t| t.iter().all(|&v| pos[v as usize].distance(at) > radius));
    rebuild(pos, keep.copied())
}

/// Removes the triangles with a vertex on the far side of the plane
/// through `at` with normal `normal`: a cut that leaves an opening as wide
/// as the part it crosses.
pub fn cut_open(mesh: &TriMesh, at: DVec3, normal: DVec3) -> TriMesh {
    let pos = mesh.positions();
    let keep = mesh.triangles().iter().filter(|t| t.iter().all(|&v| (pos[v as usize] - at).dot(normal) < 0.0));
    rebuild(pos, keep.copied())
}

/// Meshes each primitive of `shape` on its own, `vertices` in all shared by
/// area, and puts the shells in one mesh: a triangle soup whose parts pass
/// through each other, as CAD exports give. Its solid is the shape's.
pub fn soup(shape: &Shape, vertices: usize) -> TriMesh {
    let total: f64 = shape.primitives.iter().map(Primitive::area).sum();
    let parts: Vec<TriMesh> = shape
        .primitives
        .iter()
        .map(|p| {
            let part = Shape { name: "part", primitives: vec![*p], noise: None };
            part.mesh(((vertices as f64 * p.area() / total) as usize).max(64))
        })
        .collect();
    TriMesh::concat(&parts)
}

/// Splits every edge with both ends where `dense` holds at its midpoint,
/// moved onto the shape's exact surface, `times` times over: a patch up to
/// 4^times as dense as the rest, joined to it without cracks (a triangle
/// with one or two edges split is cut into two or three), as a scan that
/// lingered over one side gives.
pub fn densified(shape: &Shape, mesh: &TriMesh, dense: impl Fn(DVec3) -> bool, times: usize) -> TriMesh {
    let mut mesh = mesh.clone();
    for _ in 0..times {
        let mut pos = mesh.positions().to_vec();
        let mut mid: std::collections::HashMap<[u32; 2], u32> = std::collections::HashMap::new();
        let mut split = |a: u32, b: u32, pos: &mut Vec<DVec3>| -> Option<u32> {
            let (pa, pb) = (pos[a as usize], pos[b as usize]);
            if !(dense(pa) && dense(pb)) {
                return None;
            }
            let key = [a.min(b), a.max(b)];
            Some(*mid.entry(key).or_insert_with(|| {
                let m = 0.5 * (pa + pb);
                let (d, g) = shape.sdf_grad(m);
                pos.push(m - d * g);
                pos.len() as u32 - 1
            }))
        };
        let mut tris: Vec<[u64; 3]> = Vec::new();
        for t in mesh.triangles() {
            let m = [0, 1, 2].map(|k| split(t[k], t[(k + 1) % 3], &mut pos));
            let v = |x: u32| u64::from(x);
            match m.iter().filter(|x| x.is_some()).count() {
                0 => tris.push(t.map(v)),
                3 => {
                    let [ab, bc, ca] = m.map(|x| v(x.expect("split")));
                    let [a, b, c] = t.map(v);
                    tris.extend([[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
                }
                _ => {
                    // Rotate so that the edge from corner 0 to 1 is split.
                    let k = (0..3).find(|&k| m[k].is_some() && (m[(k + 2) % 3].is_none())).unwrap_or(0);
                    let (a, b, c) = (v(t[k]), v(t[(k + 1) % 3]), v(t[(k + 2) % 3]));
                    let ab = v(m[k].expect("split"));
                    match m[(k + 1) % 3] {
                        None => tris.extend([[a, ab, c], [ab, b, c]]),
                        Some(bc) => {
                            let bc = v(bc);
                            tris.extend([[a, ab, c], [ab, b, bc], [ab, bc, c]]);
                        }
                    }
                }
            }
        }
        mesh = TriMesh::new(pos, tris).expect("splitting keeps a valid mesh valid").0;
    }
    mesh
}

fn rebuild(pos: &[DVec3], tris: impl Iterator<Item = [u32; 3]>) -> TriMesh {
    let tris: Vec<[u64; 3]> = tris.map(|t| t.map(u64::from)).collect();
    TriMesh::new(pos.to_vec(), tris).expect("a subset of a valid mesh's triangles is valid").0
}

/// `mesh` without about `per_64` in 64 of its triangles, picked by a
/// fixed hash of their index: a scan's dropout, many of the holes touching
/// others at single vertices.
pub fn dropout(mesh: &TriMesh, per_64: u64) -> TriMesh {
    let keep = mesh
        .triangles()
        .iter()
        .enumerate()
        .filter(|(i, _)| (*i as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15) >> 58 >= per_64)
        .map(|(_, t)| *t);
    rebuild(mesh.positions(), keep)
}

/// `mesh` with the triangles on the side of the plane through `at` that
/// `normal` points to moved onto vertices of their own, `gap` along
/// `normal` (unit): two open halves whose rims lie a hair apart, as an
/// export that did not weld a seam leaves them (a gap above the readers'
/// welding tolerance, 10⁻⁷ of the diagonal, survives reading). The solid
/// is the mesh's.
pub fn unwelded(mesh: &TriMesh, at: DVec3, normal: DVec3, gap: f64) -> TriMesh {
    let pos = mesh.positions();
    let n = pos.len() as u64;
    let beyond = |t: &[u32; 3]| t.iter().map(|&v| (pos[v as usize] - at).dot(normal)).sum::<f64>() > 0.0;
    let tris: Vec<[u64; 3]> =
        mesh.triangles().iter().map(|t| t.map(|v| u64::from(v) + if beyond(t) { n } else { 0 })).collect();
    let doubled: Vec<DVec3> = pos.iter().copied().chain(pos.iter().map(|&p| p + gap * normal)).collect();
    TriMesh::new(doubled, tris).expect("a re-indexed valid mesh is valid").0
}

/// `outer` with a copy of `inner` inside it as a component of its own,
/// facing inward (`cavity`: the inner wall of a hollow part, which bounds
/// the solid from inside) or outward as `outer` does (a double-layer scan,
/// a shell left inside a solid, whose solid is `outer`'s).
pub fn nested(outer: &TriMesh, inner: &TriMesh, cavity: bool) -> TriMesh {
    let mut both = TriMesh::concat([outer, inner]);
    if cavity {
        let k = outer.triangles().len();
        both.flip_triangles(|t| t >= k);
    }
    both
}

/// A 2 × 0.4 × 0.4 bar of two boxes merged along their shared face, the
/// face kept: a wall inside the solid, meeting its surface along four edges
/// of three triangles each, as a CAD model of two regions is exported.
/// Twelve vertices (a low-poly solid).
pub fn walled_bar() -> TriMesh {
    // Corners at x = -1, 0, 1 (index 4i + 2j + k for y, z = ∓0.2).
    let corner = |i: usize, j: usize, k: usize| 4 * i + 2 * j + k;
    let pos: Vec<DVec3> = (0..12)
        .map(|n| v((n / 4) as f64 - 1.0, 0.4 * ((n / 2) % 2) as f64 - 0.2, 0.4 * (n % 2) as f64 - 0.2))
        .collect();
    let mut tris: Vec<[u64; 3]> = Vec::new();
    // A quad as two triangles, wound to face `out` (either way for the wall).
    let mut quad = |q: [usize; 4], out: DVec3| {
        let [a, b, c, d] = q.map(|i| i as u64);
        if (pos[q[1]] - pos[q[0]]).cross(pos[q[2]] - pos[q[0]]).dot(out) >= 0.0 {
            tris.extend([[a, b, c], [a, c, d]]);
        } else {
            tris.extend([[a, c, b], [a, d, c]]);
        }
    };
    for (i, out) in [(0, -DVec3::X), (2, DVec3::X), (1, DVec3::X)] {
        quad([corner(i, 0, 0), corner(i, 1, 0), corner(i, 1, 1), corner(i, 0, 1)], out);
    }
    for i in 0..2 {
        for (j, out) in [(0, -DVec3::Y), (1, DVec3::Y)] {
            quad([corner(i, j, 0), corner(i + 1, j, 0), corner(i + 1, j, 1), corner(i, j, 1)], out);
        }
        for (k, out) in [(0, -DVec3::Z), (1, DVec3::Z)] {
            quad([corner(i, 0, k), corner(i + 1, 0, k), corner(i + 1, 1, k), corner(i, 1, k)], out);
        }
    }
    TriMesh::new(pos, tris).expect("a walled bar is valid").0
}

fn v(x: f64, y: f64, z: f64) -> DVec3 {
    DVec3::new(x, y, z)
}

/// Separate bodies of very different sizes, none touching: a foot's bones,
/// a scene of parts; the smallest are a fifth of the shared field's
/// resolution thick. Skeleton: one segment per capsule, one point per
/// sphere.
pub fn bones() -> Shape {
    Shape {
        name: "bones",
        primitives: vec![
            Primitive::capsule(v(-0.9, 0.0, 0.0), v(-0.1, 0.0, 0.0), 0.16),
            Primitive::capsule(v(0.15, -0.3, 0.0), v(0.85, -0.1, 0.0), 0.1),
            Primitive::capsule(v(0.15, 0.25, 0.0), v(0.7, 0.45, 0.1), 0.06),
            Primitive::capsule(v(-0.6, 0.45, 0.0), v(-0.2, 0.5, 0.0), 0.05),
            Primitive::sphere(v(-0.45, -0.45, 0.0), 0.12),
            // Small bones, thinner than the shared field resolves.
            Primitive::capsule(v(0.2, 0.7, 0.0), v(0.32, 0.75, 0.0), 0.012),
            Primitive::capsule(v(0.6, 0.7, 0.0), v(0.7, 0.65, 0.0), 0.01),
            Primitive::capsule(v(-0.1, -0.6, 0.0), v(0.15, -0.65, 0.0), 0.035),
        ],
        noise: None,
    }
}

/// Two capsules crossing at right angles, a plus sign: meshed as one
/// surface it is a clean shape; as two shells ([`soup`]) it is the
/// overlapping-parts case. Skeleton: 4 leaves, 1 junction.
pub fn cross() -> Shape {
    Shape {
        name: "cross",
        primitives: vec![
            Primitive::capsule(v(-0.8, 0.0, 0.0), v(0.8, 0.0, 0.0), 0.15),
            Primitive::capsule(v(0.0, -0.8, 0.0), v(0.0, 0.8, 0.0), 0.15),
        ],
        noise: None,
    }
}

/// [`crate::quadruped`] with a tail a fifth as thick as the field's
/// default resolution (radius 0.02 in a 2-unit animal): thin parts a scan
/// of a real animal has. Skeleton: the quadruped's, 6 leaves.
pub fn thin_tailed() -> Shape {
    let mut q = crate::quadruped();
    q.name = "thin_tailed";
    *q.primitives.last_mut().expect("the quadruped has a tail") =
        Primitive::capsule(v(-0.5, 0.0, 0.0), v(-1.0, 0.2, 0.0), 0.02);
    q
}

/// Punches `count` holes into `mesh`, their radii taken in turn from
/// `radii`, at vertices drawn from `seed`: many small holes of varied
/// sizes, as a scan with missed spots all over gives. A hole is only put
/// where the part it is on is at least twice as thick as the hole is wide
/// and no other part is within its diameter (so it opens one patch of one
/// limb, never a limb's whole cross-section or a crease between parts), and
/// apart from every other hole by their radii and three mean edges (so no
/// two merge). Each hole removes the triangles with a vertex within its
/// radius of its centre, so it is at least the centre's one-ring.
///
/// # Panics
/// If `radii` is empty or the mesh has no room for `count` such holes.
pub fn with_holes(shape: &Shape, mesh: &TriMesh, count: usize, radii: &[f64], seed: u64) -> TriMesh {
    assert!(!radii.is_empty(), "with_holes needs hole radii");
    let pos = mesh.positions();
    let edge = mean_edge(mesh);
    let mut state = seed;
    let mut holes: Vec<(DVec3, f64)> = Vec::with_capacity(count);
    for i in 0..count {
        let rho = radii[i % radii.len()];
        let fits = |p: DVec3, holes: &[(DVec3, f64)]| {
            // The part the point is on is the primitive nearest to it.
            let mut sdf: Vec<(f64, f64)> = shape.primitives.iter().map(|q| (q.sdf(p), q.radius())).collect();
            sdf.sort_by(|a, b| a.0.abs().total_cmp(&b.0.abs()));
            let thick = sdf[0].1 >= 2.0 * rho;
            let alone = sdf.iter().skip(1).all(|&(d, _)| d > 2.0 * rho);
            thick && alone && holes.iter().all(|&(c, r)| c.distance(p) > rho + r + 3.0 * edge)
        };
        let at = (0..100_000)
            .map(|_| pos[(crate::rng::next_u64(&mut state) % pos.len() as u64) as usize])
            .find(|&p| fits(p, &holes))
            .unwrap_or_else(|| panic!("no room for hole {} of radius {rho}", i + 1));
        holes.push((at, rho));
    }
    let keep = mesh
        .triangles()
        .iter()
        .filter(|t| t.iter().all(|&v| holes.iter().all(|&(c, r)| pos[v as usize].distance(c) > r)));
    rebuild(pos, keep.copied())
}

fn mean_edge(mesh: &TriMesh) -> f64 {
    let pos = mesh.positions();
    let sum: f64 = mesh
        .triangles()
        .iter()
        .map(|t| (0..3).map(|k| pos[t[k] as usize].distance(pos[t[(k + 1) % 3] as usize])).sum::<f64>())
        .sum();
    sum / (3 * mesh.triangles().len()).max(1) as f64
}

/// `mesh` with every vertex moved by Gaussian noise of `sigma` mean edge
/// lengths along each axis (Box–Muller over a fixed seed): a noisy scan,
/// whose triangles fold over each other where the noise exceeds an edge.
pub fn jittered(mesh: &TriMesh, sigma: f64, seed: u64) -> TriMesh {
    let s = sigma * mean_edge(mesh);
    let mut state = seed;
    let mut gauss = || {
        let (u, v) = (crate::rng::uniform(&mut state).max(1e-300), crate::rng::uniform(&mut state));
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    };
    let moved: Vec<DVec3> = mesh.positions().iter().map(|&p| p + s * DVec3::new(gauss(), gauss(), gauss())).collect();
    let tris: Vec<[u64; 3]> = mesh.triangles().iter().map(|t| t.map(u64::from)).collect();
    TriMesh::new(moved, tris).expect("moved vertices keep a valid mesh valid").0
}

/// Thirty separate bodies on a 6 × 5 grid, none touching: spheres,
/// capsules in five directions and tori in three planes, in turn, each
/// scaled by 0.6 to 1 (so the thinnest are a quarter of the thickest): a
/// scene of parts, as an assembly exported whole gives. Skeleton: 30
/// components; a point per sphere, a segment per capsule (20 leaves), a
/// circle per torus (10 loops).
pub fn scene() -> Shape {
    let dirs = [DVec3::X, DVec3::Y, DVec3::Z, v(1.0, 1.0, 0.0).normalize(), v(1.0, 0.0, 1.0).normalize()];
    let planes = [(DVec3::X, DVec3::Y), (DVec3::X, DVec3::Z), (DVec3::Y, DVec3::Z)];
    let mut primitives = Vec::with_capacity(30);
    for k in 0..30usize {
        let (row, col) = (k / 6, k % 6);
        // Every body fits in a ball of radius 0.145 about its centre, and
        // centres are 0.36 apart: gaps of at least 0.07.
        let c = v(-0.9 + 0.36 * col as f64, -0.72 + 0.36 * row as f64, 0.08 * ((k * 5 % 3) as f64 - 1.0));
        let s = 0.6 + 0.4 * ((k * 7 % 10) as f64 / 9.0);
        primitives.push(match k % 3 {
            0 => Primitive::sphere(c, 0.13 * s),
            1 => {
                let d = dirs[(k / 3) % dirs.len()] * 0.1 * s;
                Primitive::capsule(c - d, c + d, 0.045 * s)
            }
            _ => {
                let (a, b) = planes[(k / 3) % planes.len()];
                Primitive::circle(c, a, b, 0.095 * s, 0.04 * s)
            }
        });
    }
    Shape { name: "scene", primitives, noise: None }
}

/// [`crate::hand`] with every vertex moved along its normal by up to 0.2%
/// of the bounding-box diagonal (about a tenth of a finger's radius): a
/// scan's noise on a shape with thin parts. The solid and truth are the
/// clean hand's.
pub fn noisy_hand() -> Shape {
    Shape { name: "noisy_hand", noise: Some(crate::Noise { seed: 1, amplitude: 0.002 }), ..crate::hand() }
}

/// Meshes `shape` with about `vertices` vertices whose triangles are
/// stretched by `stretch` (per axis) against an even mesh: the surface is
/// meshed evenly in coordinates divided by `stretch` and mapped back, then
/// every vertex is put onto the exact surface. A stretch of (10, 1, 1)
/// gives triangles ten times as long along x as across, as a scanner that
/// sweeps one way or a lattice-based mesher gives; the solid is the
/// shape's.
///
/// # Panics
/// If a stretch is not positive or the shape has no primitives.
pub fn stretched(shape: &Shape, vertices: usize, stretch: DVec3) -> TriMesh {
    assert!(stretch.min_element() > 0.0, "stretches must be positive");
    let target = vertices.max(16);
    // In the squeezed coordinates q = p / stretch, the shape's distance
    // over its gradient's length is a distance to first order, which is all
    // the remesher's projection and normal checks need.
    let field = |q: DVec3| {
        let (d, g) = shape.sdf_grad(q * stretch);
        let gq = g * stretch;
        let l = gq.length();
        if l > 0.0 {
            (d / l, gq / l)
        } else {
            (d, DVec3::ZERO)
        }
    };
    let f = |q: DVec3| field(q).0;
    let (lo, hi) = shape.bounds();
    let (lo, hi) = (lo / stretch - 0.01, hi / stretch + 0.01);
    // The thinnest part in the squeezed coordinates needs three cells.
    let r_min = shape.primitives.iter().map(Primitive::radius).fold(f64::INFINITY, f64::min);
    let mut h = r_min / stretch.max_element() / 3.0;
    let genus = shape.truth().loops as i64;
    loop {
        let (pos, tris) = crate::tetra::extract(&f, lo, hi, h);
        if pos.len() < target + target / 2 && h > 1e-4 {
            h *= 0.7;
            continue;
        }
        let mut r = crate::remesh::Remesher::new(&field, pos, tris);
        r.decimate(target);
        r.improve(6);
        let (pos, tris) = r.finish();
        let pos: Vec<DVec3> = pos
            .into_iter()
            .map(|q| {
                let mut p = q * stretch;
                for _ in 0..3 {
                    let (d, g) = shape.sdf_grad(p);
                    p -= d * g;
                }
                p
            })
            .collect();
        let tris: Vec<[u64; 3]> = tris.iter().map(|t| t.map(u64::from)).collect();
        let mesh = TriMesh::new(pos, tris).expect("remeshing keeps triangles valid").0;
        if mesh.topology().genus == genus || h < 1e-4 {
            return mesh;
        }
        h *= 0.7;
    }
}

/// A capsule along x from `−half_length` to `half_length` of radius
/// `radius` as CAD exports tessellate it: `around` vertices on each of the
/// two rings where the cylinder meets the caps and nothing between them, so
/// the cylinder is one band of slivers as long as the capsule and
/// `2π·radius/around` wide; each cap is rings of latitude about as far
/// apart as their vertices, closed by a fan at the pole. Every vertex is on
/// the exact surface.
///
/// # Panics
/// If `around` is below 3.
pub fn sliver_capsule(half_length: f64, radius: f64, around: usize) -> TriMesh {
    assert!(around >= 3, "a ring needs three vertices");
    let rings = (around / 4).max(2);
    let mut pos = Vec::new();
    // Ring j of a cap, j = 0 at the equator; the pole alone at j = rings.
    let mut cap = |side: f64| -> Vec<Vec<u64>> {
        (0..=rings)
            .map(|j| {
                let phi = std::f64::consts::FRAC_PI_2 * j as f64 / rings as f64;
                let n = if j == rings { 1 } else { around };
                (0..n)
                    .map(|k| {
                        let a = std::f64::consts::TAU * k as f64 / around as f64;
                        let (s, c) = (phi.sin(), phi.cos());
                        pos.push(v(side * (half_length + radius * s), radius * c * a.cos(), radius * c * a.sin()));
                        pos.len() as u64 - 1
                    })
                    .collect()
            })
            .collect()
    };
    let (east, west) = (cap(1.0), cap(-1.0));
    let mut tris = Vec::new();
    // Outward for the +x cap and the cylinder with rings counterclockwise
    // about +x; the −x cap is its mirror image, so its triangles turn over.
    let band = |inner: &[u64], outer: &[u64], flip: bool, tris: &mut Vec<[u64; 3]>| {
        let n = inner.len();
        for k in 0..n {
            let k2 = (k + 1) % n;
            let mut quad = if outer.len() == 1 {
                vec![[inner[k], inner[k2], outer[0]]]
            } else {
                vec![[inner[k], inner[k2], outer[k2]], [inner[k], outer[k2], outer[k]]]
            };
            if flip {
                quad.iter_mut().for_each(|t| t.swap(1, 2));
            }
            tris.extend(quad);
        }
    };
    for j in 0..rings {
        band(&east[j], &east[j + 1], false, &mut tris);
        band(&west[j], &west[j + 1], true, &mut tris);
    }
    band(&west[0], &east[0], false, &mut tris);
    TriMesh::new(pos, tris).expect("a sliver capsule is valid").0
}

/// A vessel tree: a trunk of radius 0.06 forking `depth` times, each
/// child 0.794 as thick (Murray's law, 2^(−1/3)) and 0.8 as long as its
/// parent, 35° either side of it, each fork's plane turned 90° from its
/// parent's (as arteries branch), so no branch meets another. Capsules,
/// so its truth is the segments: 2^depth tips and the trunk's end.
pub fn vessel_tree(depth: u32) -> Shape {
    fn grow(p: &mut Vec<Primitive>, a: DVec3, d: DVec3, side: DVec3, r: f64, len: f64, depth: u32) {
        let b = a + d * len;
        p.push(Primitive::capsule(a, b, r));
        if depth == 0 {
            return;
        }
        let (cos, sin) = (35f64.to_radians().cos(), 35f64.to_radians().sin());
        for s in [1.0, -1.0] {
            let nd = (cos * d + s * sin * side).normalize();
            // The next fork's plane holds the child and the normal of this one.
            let next = d.cross(side).normalize();
            grow(p, b, nd, next, r * 0.794, len * 0.8, depth - 1);
        }
    }
    let mut primitives = Vec::new();
    grow(&mut primitives, v(0.0, 0.0, -1.0), DVec3::Z, DVec3::X, 0.06, 0.6, depth);
    Shape { name: "vessel_tree", primitives, noise: None }
}

/// `shape`, a union of capsules, as a model built from primitives is
/// exported: each capsule a [`sliver_capsule`] of its own (`around`
/// vertices round), placed on its axis, all of them passing through each
/// other as separate shells. Nearly every vertex is on a cap; the
/// cylinders between are long slivers, and the parts meet nowhere along a
/// mesh edge.
///
/// # Panics
/// If a primitive is not a capsule with two distinct ends.
pub fn sliver_soup(shape: &Shape, around: usize) -> TriMesh {
    let parts: Vec<TriMesh> = shape
        .primitives
        .iter()
        .map(|p| {
            let Primitive::Capsule { a, b, radius } = *p else { panic!("{}: only capsules", shape.name) };
            assert!(a != b, "{}: a ball is no sliver capsule", shape.name);
            let turn = glam::DQuat::from_rotation_arc(DVec3::X, (b - a).normalize());
            sliver_capsule(0.5 * a.distance(b), radius, around).map_positions(|q| 0.5 * (a + b) + turn * q)
        })
        .collect();
    TriMesh::concat(&parts)
}

/// A bar along x (half extents 1.5 × 0.2 × 0.2, a box of 12 triangles) and
/// a ring of slivers ([`sliver_torus`], radius 0.6, tube 0.15) standing in
/// the xz plane around its middle, passing through the bar at x = ±0.6:
/// two separate shells whose union has two handles (the ring's upper and
/// lower arcs, each closed by the bar between the crossings).
pub fn ring_through_bar() -> TriMesh {
    let bar = TriMesh::cuboid(v(1.5, 0.2, 0.2));
    let stand = glam::DQuat::from_rotation_x(std::f64::consts::FRAC_PI_2);
    let ring = sliver_torus(0.6, 0.15, 32, 12).map_positions(|q| stand * q);
    nested(&bar, &ring, false)
}

/// A bar along x (half extents 1.5 × 0.2 × 0.2) resting on a post (0.2 ×
/// 0.2 × 1 half extents) below its middle, two boxes with their edges
/// split to 0.1, the post's top face lying on the bar's bottom face, the
/// vertices they share welded as a reader welds them: one component whose
/// two contact faces lie on one another inside the solid, meeting the
/// rest along edges of four triangles (a T, as an assembly is exported).
pub fn post_under_bar() -> TriMesh {
    let bar = rbfskel_mesh::refine::split_long_edges(&TriMesh::cuboid(v(1.5, 0.2, 0.2)), 0.1);
    let post = rbfskel_mesh::refine::split_long_edges(&TriMesh::cuboid(v(0.2, 0.2, 1.0)), 0.1)
        .map_positions(|p| p - v(0.0, 0.0, 1.2));
    let both = nested(&bar, &post, false);
    let faces: Vec<[i64; 3]> = both.triangles().iter().map(|t| t.map(i64::from)).collect();
    rbfskel_mesh::from_arrays(both.positions().to_vec(), &faces).expect("two boxes are a valid mesh").mesh
}

/// A ball: a swept sphere of zero length, meshed by [`Shape::mesh`].
pub fn ball(centre: DVec3, radius: f64) -> Shape {
    Shape { name: "ball", primitives: vec![Primitive::sphere(centre, radius)], noise: None }
}

/// A ball of radius 1 (meshed with about `vertices` vertices) with a
/// 24-sided [`prism`] of radius 0.15 and length 4 through its centre:
/// two shells, the prism's sides slivers as long as it is, whose union's
/// skeleton is the prism's axis.
pub fn skewer(vertices: usize) -> TriMesh {
    nested(&ball(DVec3::ZERO, 1.0).mesh(vertices), &prism(24, 0.15, 2.0), false)
}

/// A torus around the z axis (radii `big` and `small`) as CAD exports
/// tessellate a revolved part: `rings` rings of `around` vertices each,
/// evenly round the big circle, joined by bands of slivers as long as a
/// `1/rings` turn. Every vertex is on the exact surface; the flat bands cut
/// inside it by at most `big·(1 − cos(π/rings))`, so the solid is the
/// torus to within that. Unlike [`sliver_capsule`]'s straight band, these
/// follow a curved axis, which no two far-apart rings pin down alone.
///
/// # Panics
/// If `rings` or `around` is below 3.
pub fn sliver_torus(big: f64, small: f64, rings: usize, around: usize) -> TriMesh {
    assert!(rings >= 3 && around >= 3, "rings of three vertices, three rings at least");
    TriMesh::torus(big, small, rings, around)
}

/// A pipe along z as a CAD export gives it: walls from radius `inner` to
/// `outer`, `height` long, `sections` quads round, each wall (outer,
/// inner, the two rims) a single band of long triangles. A solid of genus
/// 1 whose medial sheet curves round the axis.
///
/// # Panics
/// If `sections` is below 3 or the radii are not 0 < `inner` < `outer`.
pub fn pipe(inner: f64, outer: f64, height: f64, sections: usize) -> TriMesh {
    assert!(sections >= 3 && 0.0 < inner && inner < outer, "a pipe needs three sections and a wall");
    let mut p = Vec::new();
    for (r, z) in [(outer, -0.5), (outer, 0.5), (inner, -0.5), (inner, 0.5)] {
        for k in 0..sections {
            let a = std::f64::consts::TAU * k as f64 / sections as f64;
            p.push(v(r * a.cos(), r * a.sin(), z * height));
        }
    }
    let at = |ring: usize, k: usize| (ring * sections + k % sections) as u64;
    let mut t = Vec::new();
    let mut quad = |a: u64, b: u64, c: u64, d: u64| {
        t.push([a, b, c]);
        t.push([a, c, d]);
    };
    for k in 0..sections {
        // Outer wall, inner wall, top and bottom rims, all facing out of
        // the wall.
        quad(at(0, k), at(0, k + 1), at(1, k + 1), at(1, k));
        quad(at(2, k), at(3, k), at(3, k + 1), at(2, k + 1));
        quad(at(1, k), at(1, k + 1), at(3, k + 1), at(3, k));
        quad(at(0, k), at(2, k), at(2, k + 1), at(0, k + 1));
    }
    TriMesh::new(p, t).expect("a pipe is valid").0
}

/// An `n`-sided prism along x from `−half_length` to `half_length` with
/// circumradius `radius`, its ends fans from one corner: the fewest
/// triangles that make the solid, as a low-poly model has.
///
/// # Panics
/// If `n` is below 3.
pub fn prism(n: usize, radius: f64, half_length: f64) -> TriMesh {
    assert!(n >= 3, "a prism needs three sides");
    let mut p = Vec::new();
    for x in [-half_length, half_length] {
        for k in 0..n {
            let a = std::f64::consts::TAU * k as f64 / n as f64;
            p.push(v(x, radius * a.cos(), radius * a.sin()));
        }
    }
    let n = n as u64;
    let mut t = Vec::new();
    for k in 0..n {
        let k2 = (k + 1) % n;
        t.push([k, k2, n + k]);
        t.push([k2, n + k2, n + k]);
    }
    for k in 1..n - 1 {
        t.push([0, k + 1, k]);
        t.push([n, n + k, n + k + 1]);
    }
    TriMesh::new(p, t).expect("a prism is valid").0
}

/// Low-poly solids as rough members (an 8-vertex box, an 8-sided
/// cylinder, a triangular prism, a tetrahedron, a plate thinner than the
/// field's default resolution, a ladder of boxes), so that the quality table
/// has their rows (and a chair whose seat and back are single quads, four
/// bodies); `tests/low_poly.rs` checks their skeletons' geometry.
/// They are not unions of swept spheres, so they carry no truth: a user
/// expects one component without loops (the ladder: one loop between each
/// pair of rungs), a segment along the long axis of the elongated ones and
/// a point for the tetrahedron.
pub fn low_poly() -> Vec<Rough> {
    let tetra = TriMesh::new(
        vec![v(1.0, 1.0, 1.0), v(1.0, -1.0, -1.0), v(-1.0, 1.0, -1.0), v(-1.0, -1.0, 1.0)],
        vec![[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]],
    )
    .expect("a tetrahedron is valid")
    .0;
    let member = |name: &str, what, mesh, leaves| Rough {
        name: name.into(),
        what,
        mesh,
        shape: None,
        same_solid: true,
        components: 1,
        loops: 0,
        leaves,
    };
    vec![
        member("box_8", "a box of 8 vertices, 2 × 1 × 0.5", TriMesh::cuboid(v(1.0, 0.5, 0.25)), 2),
        member("cylinder_8", "an 8-sided cylinder of 16 vertices", prism(8, 0.3, 1.0), 2),
        member("prism_3", "a triangular prism of 6 vertices", prism(3, 0.35, 1.0), 2),
        member("tetrahedron", "a regular tetrahedron of 4 vertices", tetra, 0),
        member("cube_8", "a cube of 8 vertices: a point at its centre", TriMesh::cuboid(v(0.5, 0.5, 0.5)), 0),
        member(
            "cylinder_12_long",
            "a 12-sided cylinder 15 times as long as wide, each side one sliver",
            prism(12, 0.08, 1.2),
            2,
        ),
        member("bar_walled", "two boxes merged along a shared face, the face kept inside", walled_bar(), 2),
        member("plate_8", "a plate of 8 vertices, 2 × 1 × 0.02", TriMesh::cuboid(v(1.0, 0.5, 0.01)), 4),
        Rough {
            loops: 4,
            ..member("ladder", "two rails and five rungs, 8-vertex boxes pushed into each other", ladder(), 4)
        },
        Rough {
            components: 4,
            ..member(
                "sheet_chair",
                "four 8-vertex box legs under a seat and a back that are single quads, bounding no solid",
                sheet_chair(),
                8,
            )
        },
        Rough { loops: 5, ..member("wheel", "a rim, a hub and five spokes pushed into both, 7 shells", wheel(), 0) },
        Rough {
            loops: 1,
            ..member(
                "pipe_64",
                "a pipe of radii 0.4 and 0.46, 1.2 long, 64 sections, each wall one band of slivers",
                pipe(0.4, 0.46, 1.2, 64),
                0,
            )
        },
        Rough {
            loops: 2,
            ..member(
                "shelf",
                "two sides and three boards, 8-vertex boxes meeting face to face, corners welded",
                shelf(),
                0,
            )
        },
    ]
}

/// A ladder as a CAD export gives it: two rails 2 long and 0.06 square and
/// five rungs 0.05 square, each an 8-vertex box pushed into the rails (a
/// soup of 7 shells whose union has 4 handles). The bars are thinner than
/// the field's kernel and their faces are single slivers: the low-poly
/// case of thin parts (`rbfskel_mesh::refine::split_to_thickness`).
/// Skeleton: 1 component, 4 loops, 4 leaves (the rails' ends).
pub fn ladder() -> TriMesh {
    let bar = |half: DVec3, at: DVec3| TriMesh::cuboid(half).map_positions(move |p| p + at);
    let mut parts = vec![bar(v(0.03, 0.03, 1.0), v(-0.35, 0.0, 0.0)), bar(v(0.03, 0.03, 1.0), v(0.35, 0.0, 0.0))];
    for k in 0..5 {
        parts.push(bar(v(0.35, 0.025, 0.025), v(0.0, 0.0, LADDER_RUNGS_FROM + LADDER_RUNG_STEP * k as f64)));
    }
    TriMesh::concat(parts.iter())
}

/// A shelf as a CAD export gives it: two sides 2 tall, 0.6 deep and 0.15
/// thick, and three boards between them (bottom, middle, top) as 8-vertex
/// boxes that meet the sides face to face, their ends in the sides' inner
/// faces and the outer boards flush with the sides' ends, the coincident
/// corners welded into shared vertices (as a reader's weld leaves them:
/// edges of four triangles there). Its surface tells no genus; its solid has
/// 2 handles, one between each pair of boards.
/// Skeleton: 1 component, 2 loops.
pub fn shelf() -> TriMesh {
    let (side, depth, board) = (0.15, 0.3, 0.075);
    let mut boxes =
        vec![(v(-1.0, -depth, -1.0), v(-1.0 + side, depth, 1.0)), (v(1.0 - side, -depth, -1.0), v(1.0, depth, 1.0))];
    for z in [-1.0 + board, 0.0, 1.0 - board] {
        boxes.push((v(-1.0 + side, -depth, z - board), v(1.0 - side, depth, z + board)));
    }
    let mut positions: Vec<DVec3> = Vec::new();
    let mut triangles = Vec::new();
    let index_of = |p: DVec3, positions: &mut Vec<DVec3>| {
        positions.iter().position(|&q| q == p).unwrap_or_else(|| {
            positions.push(p);
            positions.len() - 1
        }) as u64
    };
    for (lo, hi) in boxes {
        let board = TriMesh::box_between(lo, hi);
        let ids: Vec<u64> = board.positions().iter().map(|&p| index_of(p, &mut positions)).collect();
        triangles.extend(board.triangles().iter().map(|t| t.map(|k| ids[k as usize])));
    }
    TriMesh::new(positions, triangles).expect("a shelf of boxes is valid").0
}

/// A wheel as a CAD export gives it, 7 shells pushed into each other: a
/// rim (a torus of radii 0.8 and 0.06 around z, 64 rings of 16), a hub (a
/// 16-sided prism of radius 0.15 along z, 0.12 thick) and five spokes,
/// 8-vertex boxes 0.05 square from inside the hub to the rim's outer side. Its
/// solid has 5 handles, one between each pair of spokes.
/// Skeleton: 1 component, 5 loops.
pub fn wheel() -> TriMesh {
    let mut parts = vec![sliver_torus(0.8, 0.06, 64, 16)];
    parts.push(prism(16, 0.15, 0.06).map_positions(|p| v(p.z, p.y, p.x)));
    for k in 0..5 {
        let a = std::f64::consts::TAU * k as f64 / 5.0 + 0.3;
        let (c, s) = (a.cos(), a.sin());
        let spoke = TriMesh::cuboid(v(0.4, 0.025, 0.025))
            .map_positions(|p| p + v(0.45, 0.0, 0.0))
            .map_positions(move |p| v(c * p.x - s * p.y, s * p.x + c * p.y, p.z));
        parts.push(spoke);
    }
    TriMesh::concat(parts.iter())
}

/// Height of [`ladder`]'s lowest rung.
pub const LADDER_RUNGS_FROM: f64 = -0.8;
/// Spacing of [`ladder`]'s rungs.
pub const LADDER_RUNG_STEP: f64 = 0.4;

/// The rough set at about `vertices` vertices per mesh, in a fixed order.
pub fn all(vertices: usize) -> Vec<Rough> {
    let vessel = vessel_tree(4);
    let octopus = crate::octopus();
    let octo = octopus.mesh(vertices);
    let octopus_clean = octo.clone();
    // Twenty holes, the widest three times the narrowest, spread over the
    // body and the arms.
    let many = with_holes(&octopus, &octo, 20, &HOLE_RADII, 7);
    // Small holes where arms meet the body and on the body's top: each
    // perimeter a few percent of the diagonal, as a scanner's missed spots.
    let holed = [v(0.0, 0.35, 0.0), v(0.3, -0.12, 0.0), v(-0.2, -0.1, 0.25)]
        .into_iter()
        .fold(octo, |m, at| with_hole(&m, at, 0.06));
    let genus2 = crate::genus2();
    let genus2_clean = genus2.mesh(vertices);
    let g2 = with_hole(&genus2_clean, v(0.0, 0.5, 0.1), 0.05);
    let capsule = crate::capsule();
    // Cut through the cylinder, not the cap: the opening is the whole
    // cross-section, as a scan cut at the neck or the base.
    let open = cut_open(&capsule.mesh(vertices), v(0.5, 0.0, 0.0), DVec3::X);
    let quad = crate::quadruped();
    let quad_open = cut_open(&quad.mesh(vertices), v(0.0, -0.6, 0.0), -DVec3::Y);
    let bones = bones();
    let cross = cross();
    // Half the quadruped (its front, x > 0) 16 times as dense as the rest.
    let uneven = densified(&quad, &quad.mesh(vertices / 4), |p| p.x > 0.0, 2);
    let tailed = thin_tailed();
    let noisy = noisy_hand();
    let torus = crate::torus();
    // The capsule's own dimensions, with about `vertices` vertices on its
    // caps: a ring of n vertices per cap row and n/4 rows per cap.
    let around = ((2 * vertices) as f64).sqrt().round() as usize;
    vec![
        Rough {
            name: "octopus_holed".into(),
            what: "three small holes",
            mesh: holed,
            shape: Some(octopus.clone()),
            same_solid: true,
            components: 1,
            loops: 0,
            leaves: 8,
        },
        Rough {
            name: "genus2_holed".into(),
            what: "a small hole on a bar",
            mesh: g2,
            shape: Some(genus2),
            same_solid: true,
            components: 1,
            loops: 2,
            leaves: 0,
        },
        Rough {
            name: "capsule_open".into(),
            what: "one end cut off",
            mesh: open,
            shape: Some(capsule.clone()),
            same_solid: false,
            components: 1,
            loops: 0,
            leaves: 2,
        },
        Rough {
            name: "quadruped_feet_cut".into(),
            what: "all four feet cut off",
            mesh: quad_open,
            shape: Some(quad.clone()),
            same_solid: false,
            components: 1,
            loops: 0,
            leaves: 6,
        },
        Rough {
            name: "quadruped_uneven".into(),
            what: "its front half 16 times as densely tessellated as its back",
            mesh: uneven,
            shape: Some(quad),
            same_solid: true,
            components: 1,
            loops: 0,
            leaves: 6,
        },
        Rough {
            name: "bones".into(),
            what: "eight separate bodies, three of them small",
            mesh: bones.mesh(vertices),
            shape: Some(bones),
            same_solid: true,
            components: 8,
            loops: 0,
            leaves: 14,
        },
        Rough {
            name: "cross_soup".into(),
            what: "two shells passing through each other",
            mesh: soup(&cross, vertices),
            shape: Some(cross),
            same_solid: true,
            components: 1,
            loops: 0,
            leaves: 4,
        },
        Rough {
            name: "thin_tailed".into(),
            what: "a tail a fifth of the field's resolution thick",
            mesh: tailed.mesh(vertices),
            shape: Some(tailed),
            same_solid: true,
            components: 1,
            loops: 0,
            leaves: 6,
        },
        Rough {
            name: "octopus_many_holes".into(),
            what: "twenty holes of varied sizes on the body and arms",
            mesh: many,
            shape: Some(octopus),
            same_solid: true,
            components: 1,
            loops: 0,
            leaves: 8,
        },
        Rough {
            name: "noisy_hand".into(),
            what: "surface noise up to 0.2% of the diagonal",
            mesh: noisy.mesh(vertices),
            shape: Some(noisy),
            same_solid: true,
            components: 1,
            loops: 0,
            leaves: 6,
        },
        Rough {
            name: "torus_stretched".into(),
            what: "triangles ten times as long along x as across",
            mesh: stretched(&torus, vertices, v(10.0, 1.0, 1.0)),
            shape: Some(torus.clone()),
            same_solid: true,
            components: 1,
            loops: 1,
            leaves: 0,
        },
        Rough {
            name: "torus_slivers".into(),
            what: "sixteen rings round the torus joined by slivers, as CAD exports of a revolved part give",
            mesh: sliver_torus(0.75, 0.25, 16, vertices / 16),
            shape: Some(crate::torus()),
            same_solid: true,
            components: 1,
            loops: 1,
            leaves: 0,
        },
        Rough {
            name: "capsule_cup".into(),
            what: "cut through its middle: a cup whose mouth is a tenth of its closed surface",
            mesh: cut_open(&capsule.mesh(vertices), v(0.0, 0.0, 0.0), DVec3::X),
            shape: Some(capsule.clone()),
            same_solid: false,
            components: 1,
            loops: 0,
            leaves: 2,
        },
        Rough {
            name: "torus_dropout".into(),
            what: "a sixteenth of its faces dropped, holes touching at vertices",
            mesh: dropout(&torus.mesh(vertices), 4),
            shape: Some(torus.clone()),
            same_solid: true,
            components: 1,
            loops: 1,
            leaves: 0,
        },
        Rough {
            name: "genus2_seam".into(),
            what: "its x > 0 half on vertices of its own, 1e-5 off: an unwelded seam",
            mesh: unwelded(&genus2_clean, v(0.0, 0.0, 0.0), DVec3::X, 1e-5),
            shape: Some(crate::genus2()),
            same_solid: true,
            components: 1,
            loops: 2,
            leaves: 0,
        },
        Rough {
            name: "ring_through_bar".into(),
            what: "a ring of slivers through a 12-triangle bar, two shells whose union has two handles",
            mesh: ring_through_bar(),
            shape: None,
            same_solid: false,
            components: 1,
            loops: 2,
            leaves: 2,
        },
        Rough {
            name: "post_under_bar".into(),
            what: "a bar on a post, two boxes welded where they touch, their contact faces left inside",
            mesh: post_under_bar(),
            shape: None,
            same_solid: false,
            components: 1,
            loops: 0,
            leaves: 3,
        },
        Rough {
            name: "vessel_sliver_soup".into(),
            what:
                "a vessel tree of 16 tips, each segment a shell of slivers between fine caps, overlapping at the forks",
            mesh: sliver_soup(&vessel, (((vertices / 31) as f64) * 2.0).sqrt().round().max(8.0) as usize),
            shape: Some(vessel.clone()),
            same_solid: true,
            components: 1,
            loops: 0,
            leaves: 17,
        },
        Rough {
            name: "skewer".into(),
            what: "a 24-sided prism of slivers through a ball, two shells",
            mesh: skewer(vertices),
            shape: None,
            same_solid: false,
            components: 1,
            loops: 0,
            leaves: 2,
        },
        Rough {
            name: "octopus_panels".into(),
            what: "eight open panels, one per octant, unwelded and 0.4% apart: a model of patches",
            mesh: panelled(&octopus_clean, PANEL_GAP),
            shape: Some(crate::octopus()),
            same_solid: true,
            components: 1,
            loops: 0,
            leaves: 8,
        },
        Rough {
            name: "genus2_panels".into(),
            what: "eight open panels, one per octant, unwelded and 0.4% apart",
            mesh: panelled(&genus2_clean, PANEL_GAP),
            shape: Some(crate::genus2()),
            same_solid: true,
            components: 1,
            loops: 2,
            leaves: 0,
        },
        Rough {
            name: "capsule_slivers".into(),
            what: "a cylinder of slivers as long as the capsule, as CAD exports give",
            mesh: sliver_capsule(0.75, 0.25, around),
            shape: Some(capsule),
            same_solid: true,
            components: 1,
            loops: 0,
            leaves: 2,
        },
    ]
}

/// A closed mesh as a model of open panels: its triangles grouped by the
/// octant of their centroids about the mean vertex, each group a shell of
/// its own (the seams unwelded) shrunk toward its own centre by `gap` of
/// its size, so that no reader's weld joins the panels again. Car bodies
/// and CAD patches come this way: no panel bounds anything alone, their
/// union the solid. The panels that hold a whole limb are cups, which
/// capping closes; the others stay open.
pub fn panelled(mesh: &TriMesh, gap: f64) -> TriMesh {
    let pos = mesh.positions();
    let mean = pos.iter().sum::<DVec3>() / pos.len().max(1) as f64;
    let mut groups: Vec<Vec<[u32; 3]>> = vec![Vec::new(); 8];
    for t in mesh.triangles() {
        let c = t.iter().map(|&k| pos[k as usize]).sum::<DVec3>() / 3.0 - mean;
        groups[usize::from(c.x > 0.0) | usize::from(c.y > 0.0) << 1 | usize::from(c.z > 0.0) << 2].push(*t);
    }
    let parts: Vec<TriMesh> = groups
        .iter()
        .filter_map(|g| mesh.part(g).0)
        .map(|p| {
            let centre = p.positions().iter().sum::<DVec3>() / p.n_vertices() as f64;
            p.map_positions(|q| centre + (q - centre) * (1.0 - gap))
        })
        .collect();
    TriMesh::concat(parts.iter())
}

/// A chair as a downloaded model often has it: four legs, 8-vertex boxes
/// 0.08 square and 0.8 long, standing under a seat and a back that are
/// single quads (one-sided, no thickness) meeting at the seat's back edge,
/// the legs' tops on the seat. The seat and back bound no solid; the legs
/// are four bodies. Skeleton: 4 components (a segment along each leg),
/// nothing on the sheets.
pub fn sheet_chair() -> TriMesh {
    let sheet = TriMesh::new(
        vec![
            v(-0.5, -0.5, 0.0),
            v(0.5, -0.5, 0.0),
            v(0.5, 0.5, 0.0),
            v(-0.5, 0.5, 0.0),
            v(0.5, 0.5, 0.8),
            v(-0.5, 0.5, 0.8),
        ],
        vec![[0, 1, 2], [0, 2, 3], [3, 2, 4], [3, 4, 5]],
    )
    .expect("two quads are valid")
    .0;
    let mut parts = vec![sheet];
    for (x, y) in [(-0.4, -0.4), (0.4, -0.4), (-0.4, 0.4), (0.4, 0.4)] {
        parts.push(TriMesh::cuboid(v(0.04, 0.04, 0.4)).map_positions(move |p| p + v(x, y, -0.4)));
    }
    TriMesh::concat(parts.iter())
}

/// How far [`panelled`]'s panels are drawn apart in the rough set, of
/// each panel's size: well above any reader's weld (1e-7 of the diagonal)
/// and the bodies' touch (1e-5), below a cell of the grid that joins them.
pub const PANEL_GAP: f64 = 0.004;

/// Radii of [`with_holes`]'s holes in the rough set, the widest three
/// times the narrowest: the narrowest is under a mean edge at 4,000
/// vertices (a hole of one vertex's triangles), and twenty of them take
/// 2–3% of the octopus's area at 4,000 to 40,000 vertices, inside the
/// issue's 0.5–10%.
const HOLE_RADII: [f64; 5] = [0.015, 0.025, 0.035, 0.045, 0.03];

/// Meshes as they come that the method does not yet meet, for `cargo xtask
/// shapes --rough` to write beside [`all`] (and not in its tests): each is
/// what the next piece of work is measured on.
///
/// - `scene`: every body gets its component and the topology is met, but
///   at 4,000 vertices the mean distance to the axes is above the bar
///   (0.100 r; met at 40,000). Its balls are no longer run again on their
///   own scale (`own_scale::ROUND_SHARE`): 16 s → 1.8 s, the same nodes'
///   count and distances (`docs/TUNING.md`).
/// - `quadruped_sliver_soup`: one component, no loop, every point inside;
///   at 4,000 vertices it now meets its bars too (6 leaves, mean 0.075 r,
///   coverage 97%, since pou patches whose constraints lie in one plane
///   are fitted without the slope across it), but it is not yet measured
///   at the other sizes. It had 7 leaves (a second path down a front leg)
///   and a mean of 0.114 r.
pub fn unmet(vertices: usize) -> Vec<Rough> {
    let scene = scene();
    vec![
        Rough {
            name: "scene".into(),
            what: "thirty separate spheres, capsules and tori of varied size",
            mesh: scene.mesh(vertices),
            shape: Some(scene),
            same_solid: true,
            components: 30,
            loops: 10,
            leaves: 20,
        },
        Rough {
            name: "quadruped_sliver_soup".into(),
            what: "each capsule a shell of its own, of slivers between fine caps, all passing through each other",
            mesh: sliver_soup(&crate::quadruped(), (((vertices / 8) as f64) * 2.0).sqrt().round() as usize),
            shape: Some(crate::quadruped()),
            same_solid: true,
            components: 1,
            loops: 0,
            leaves: 6,
        },
    ]
}
