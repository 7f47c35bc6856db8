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
    /// The shape it came from, whose truth holds where the damage leaves
    /// the solid as it was (holes, soups, remeshing), and for the
    /// topology where it does not (an opening moves a tip).
    pub shape: Shape,
    /// Skeleton components a user expects.
    pub components: usize,
    /// Independent loops a user expects.
    pub loops: usize,
    /// Leaves a user expects.
    pub leaves: usize,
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
    let (mut pos, mut tris) = (Vec::new(), Vec::new());
    for p in &shape.primitives {
        let part = Shape { name: "part", primitives: vec![*p], noise: None };
        let n = ((vertices as f64 * p.area() / total) as usize).max(64);
        let m = part.mesh(n);
        let base = pos.len() as u64;
        pos.extend_from_slice(m.positions());
        tris.extend(m.triangles().iter().map(|t| t.map(|v| base + u64::from(v))));
    }
    TriMesh::new(pos, tris).expect("meshed parts are valid").0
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

/// The rough set at about `vertices` vertices per mesh, in a fixed order.
pub fn all(vertices: usize) -> Vec<Rough> {
    let octopus = crate::octopus();
    let octo = octopus.mesh(vertices);
    // Small holes where arms meet the body and on the body's top: each
    // perimeter a few percent of the diagonal, as a scanner's missed spots.
    let holed = [v(0.0, 0.35, 0.0), v(0.3, -0.12, 0.0), v(-0.2, -0.1, 0.25)]
        .into_iter()
        .fold(octo, |m, at| with_hole(&m, at, 0.06));
    let genus2 = crate::genus2();
    let g2 = with_hole(&genus2.mesh(vertices), v(0.0, 0.5, 0.1), 0.05);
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
    vec![
        Rough {
            name: "octopus_holed".into(),
            what: "three small holes",
            mesh: holed,
            shape: octopus,
            components: 1,
            loops: 0,
            leaves: 8,
        },
        Rough {
            name: "genus2_holed".into(),
            what: "a small hole on a bar",
            mesh: g2,
            shape: genus2,
            components: 1,
            loops: 2,
            leaves: 0,
        },
        Rough {
            name: "capsule_open".into(),
            what: "one end cut off",
            mesh: open,
            shape: capsule,
            components: 1,
            loops: 0,
            leaves: 2,
        },
        Rough {
            name: "quadruped_feet_cut".into(),
            what: "all four feet cut off",
            mesh: quad_open,
            shape: quad.clone(),
            components: 1,
            loops: 0,
            leaves: 6,
        },
        Rough {
            name: "quadruped_uneven".into(),
            what: "its front half 16 times as densely tessellated as its back",
            mesh: uneven,
            shape: quad,
            components: 1,
            loops: 0,
            leaves: 6,
        },
        Rough {
            name: "bones".into(),
            what: "eight separate bodies, three of them small",
            mesh: bones.mesh(vertices),
            shape: bones,
            components: 8,
            loops: 0,
            leaves: 14,
        },
        Rough {
            name: "cross_soup".into(),
            what: "two shells passing through each other",
            mesh: soup(&cross, vertices),
            shape: cross,
            components: 1,
            loops: 0,
            leaves: 4,
        },
        Rough {
            name: "thin_tailed".into(),
            what: "a tail a fifth of the field's resolution thick",
            mesh: tailed.mesh(vertices),
            shape: tailed,
            components: 1,
            loops: 0,
            leaves: 6,
        },
    ]
}

/// Meshes as they come that the method does not yet meet, for `cargo xtask
/// shapes --rough` to write beside [`all`] (and not in its tests): each is
/// what the next piece of work is measured on. None at present.
pub fn unmet(_vertices: usize) -> Vec<Rough> {
    Vec::new()
}
