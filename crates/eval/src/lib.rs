//! Skeleton quality measures for rbfskel: the paper's Appendix B error,
//! whether the skeleton stays inside the mesh, its topology beside the
//! mesh's, and, for shapes with a known answer, the distance to and coverage
//! of a ground-truth skeleton.
//!
//! Everything is computed in the input mesh's own units (the pipeline
//! returns skeletons in mesh coordinates). Nothing here prints; the CLI
//! shows [`EvalReport::to_text`] or serialises the report.
//!
//! Appendix B in brief (details in [`appendix_b()`]): sample the surface,
//! map each sample `v` to its nearest skeleton point `k`, `ρ(v)` = their
//! distance, `r(k)` = smallest `ρ` mapped to `k`, `e(v) = ρ(v) / r(k)`. The
//! paper reports `rms_e = sqrt(mean(e²))`; because `e ≥ 1` by construction
//! we headline `deviation = sqrt(mean((e − 1)²))`, 0 for a perfectly centred
//! skeleton.

mod appendix_b;
mod sample;
mod segments;
mod truth;

pub use appendix_b::{appendix_b, AppendixB, BIN_STEP};
pub use rbfskel_mesh::inside::{inside_flags, inside_fraction};
pub use sample::{sample_surface, SplitMix64, DEFAULT_SAMPLES};
pub use truth::{compare_truth, Truth, TruthError, TruthReport};

use glam::DVec3;
use rayon::prelude::*;
use rbfskel_mesh::TriMesh;
use rbfskel_skeleton::{GraphStats, Skeleton};
use std::fmt::Write as _;

/// Settings of [`evaluate`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct EvalParams {
    /// Surface samples for Appendix B.
    pub n_samples: usize,
    /// Seed of the surface sampling.
    pub seed: u64,
}

impl Default for EvalParams {
    fn default() -> Self {
        Self { n_samples: DEFAULT_SAMPLES, seed: 0x5EED }
    }
}

/// Spacing of the skeleton points tested for being inside the mesh, as a
/// fraction of the diagonal: edges are tested too, not only nodes.
pub const INSIDE_STEP: f64 = 0.01;

/// The mesh measured against.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct MeshSummary {
    /// Vertices.
    pub vertices: usize,
    /// Triangles.
    pub triangles: usize,
    /// Surface area.
    pub area: f64,
    /// Bounding-box diagonal.
    pub diagonal: f64,
}

/// How much of the skeleton lies inside the mesh.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct InsideReport {
    /// Skeleton points tested: nodes plus points along the edges every
    /// [`INSIDE_STEP`] × diagonal.
    pub points: usize,
    /// Fraction of them inside: winding number above ½
    /// ([`rbfskel_mesh::inside`]).
    pub fraction: f64,
    /// Whether the mesh is closed. If not, inside is still decided by the
    /// winding number, which closes small holes as a user would, but the
    /// solid of a surface with large openings is a matter of judgement.
    pub exact: bool,
}

/// The skeleton's graph topology beside the mesh's surface topology.
///
/// A curve skeleton should have one component per body of the solid (the
/// surface's components, less those that touch or pass through another,
/// and less the open sheets that bound nothing) and, for a closed
/// surface, one independent loop per handle (genus).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct TopologyComparison {
    /// The skeleton's counts.
    pub skeleton: GraphStats,
    /// Mesh connected components.
    pub mesh_components: usize,
    /// Bodies of the solid the surface bounds ([`rbfskel_mesh::bodies::Bodies`]):
    /// components that touch or pass through each other are one, and an
    /// open sheet that bounds nothing (a mask) is none.
    pub mesh_bodies: usize,
    /// Whether every mesh edge is on exactly two triangles.
    pub mesh_closed: bool,
    /// Mesh genus (sum over components; meaningful for closed meshes).
    pub mesh_genus: i64,
    /// Genus of the solid the surface bounds: the surface's where every
    /// body is bounded by one component; a body of several (parts that
    /// touch or pass through each other, a ring of overlapping balls) has
    /// the loops of its solid on a voxel grid ([`solid_genus`]), which its
    /// parts' surfaces do not tell.
    pub solid_genus: i64,
    /// Mesh boundary edges.
    pub mesh_boundary_edges: usize,
    /// Whether the skeleton has a component per body.
    pub components_match: bool,
    /// Whether the skeleton has as many loops as the solid has handles
    /// (`solid_genus`).
    pub loops_match: bool,
}

/// Topology of `skel` beside that of `mesh` (faced consistently outward,
/// as [`evaluate`] gives it: its bodies are counted by winding numbers).
pub fn topology(mesh: &TriMesh, skel: &Skeleton) -> TopologyComparison {
    let t = mesh.topology();
    let (split, comps) = split_for_bodies(mesh);
    let bodies = rbfskel_mesh::bodies::Bodies::of(&split, &comps);
    let genus = solid_genus(&split, &comps, &bodies, t.genus);
    // A closed mesh has no hole to cap: its bodies are those just found,
    // as in `evaluate`.
    let mesh_bodies = if t.closed { with_skeletons(&bodies) } else { count_bodies(mesh) };
    topology_of(t, mesh_bodies, genus, skel)
}

/// [`topology`] from the mesh's surface topology `t`, its bodies and its
/// solid's genus.
fn topology_of(
    t: rbfskel_mesh::TopologyReport,
    mesh_bodies: usize,
    solid_genus: i64,
    skel: &Skeleton,
) -> TopologyComparison {
    let s = skel.stats();
    TopologyComparison {
        skeleton: s,
        mesh_components: t.components,
        mesh_bodies,
        mesh_closed: t.closed,
        mesh_genus: t.genus,
        solid_genus,
        mesh_boundary_edges: t.boundary_edges,
        components_match: s.components == mesh_bodies,
        loops_match: s.loops as i64 == solid_genus,
    }
}

/// Most vertices of a body whose inscribed radii set [`solid_genus`]'s
/// grid cell: a bound on the cost, enough for its 5th percentile.
const GENUS_RADIUS_SAMPLES: usize = 2000;

/// The share of a body's inscribed radii below its grid cell in
/// [`solid_genus`]: the thin end of its parts, so they are two cells
/// thick, as the pipeline chooses its own grid from its clusters' radii.
const GENUS_RADIUS_SHARE: f64 = 0.05;

/// The genus of the solid `mesh` bounds (`comps` its components, `bodies`
/// its bodies, `surface_genus` its surface's): that where every body is
/// one component. Otherwise each body of one component keeps its capped
/// surface's genus, and each of several gets the loops of its solid on a
/// voxel grid ([`rbfskel_mesh::voxel::SolidGrid`], exact for its cells),
/// the cell the 5th percentile of the inscribed radii at its vertices:
/// the parts' own surfaces say nothing of a handle their union closes.
pub fn solid_genus(
    mesh: &TriMesh,
    comps: &rbfskel_mesh::Components,
    bodies: &rbfskel_mesh::bodies::Bodies,
    surface_genus: i64,
) -> i64 {
    let several = |b: u32| b != u32::MAX && bodies.n_components[b as usize] > 1 && !bodies.sheet[b as usize];
    if !bodies.of_component.iter().any(|&b| several(b)) {
        return surface_genus;
    }
    let et = rbfskel_mesh::EdgeTopology::of(mesh);
    let own: i64 = comps
        .capped_genus(mesh.triangles(), &et)
        .iter()
        .zip(&bodies.of_component)
        .filter(|&(_, &b)| b != u32::MAX && !several(b))
        .map(|(g, _)| g.map_or(0, |g| g as i64))
        .sum();
    let inside = rbfskel_mesh::inside::InsideTest::new(mesh);
    let dist = rbfskel_mesh::spatial::SurfaceDistance::new(mesh);
    let normals = mesh.vertex_normals();
    let diagonal = mesh.diagonal();
    // The vertices of each body of several parts, in one pass: a soup of
    // many such bodies stays linear.
    let mut of_body: Vec<Vec<usize>> = vec![Vec::new(); bodies.count];
    for (v, &b) in bodies.vertex_body.iter().enumerate() {
        if several(b) {
            of_body[b as usize].push(v);
        }
    }
    let mut loops = 0i64;
    for vertices in of_body.iter().filter(|v| !v.is_empty()) {
        let probes: Vec<DVec3> = vertices.iter().map(|&v| mesh.positions()[v]).collect();
        let (lo, hi) = probes.iter().fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(l, h), &p| (l.min(p), h.max(p)));
        let stride = vertices.len().div_ceil(GENUS_RADIUS_SAMPLES).max(1);
        let mut radii: Vec<f64> = vertices
            .par_iter()
            .step_by(stride)
            .filter(|&&v| normals[v] != DVec3::ZERO)
            .map(|&v| dist.inscribed_radius(mesh.positions()[v], normals[v], diagonal))
            .filter(|r| *r > 0.0)
            .collect();
        if radii.is_empty() {
            continue;
        }
        radii.sort_by(f64::total_cmp);
        let cell = radii[((radii.len() - 1) as f64 * GENUS_RADIUS_SHARE) as usize].max(1e-4 * diagonal);
        let grid = rbfskel_mesh::voxel::SolidGrid::new(mesh.positions(), mesh.triangles(), &inside, lo, hi, cell);
        loops += grid.pieces(&probes).iter().filter(|p| !p.probes.is_empty()).map(|p| p.loops as i64).sum::<i64>();
    }
    own + loops
}

/// Longest edge, as a share of the largest extent, beyond which
/// [`count_bodies`] and [`evaluate`] split a soup's edges: 2.5 times finer
/// than the pipeline's `FitParams::max_edge` (0.1 cube units, the largest
/// extent being 2), so that a face crossing into another part leaves no
/// sizeable piece of itself inside the solid's surface (docs/TUNING.md,
/// "The evaluation's solid").
pub const BODY_EDGE_SHARE: f64 = 0.02;

/// The bodies a skeleton should have a component each for: the solid's
/// ([`rbfskel_mesh::bodies::Bodies`]) but the open sheets that bound
/// nothing. As the pipeline does, its holes are capped first (a part open
/// at a cut is a solid, not a sheet), and a mesh of several components
/// with edges longer than [`BODY_EDGE_SHARE`] of its largest extent has
/// them split: parts are joined where a vertex of one lies in another,
/// and two CAD boxes crossing between their corners have none. `mesh` is
/// faced consistently outward, as [`evaluate`] gives it.
pub fn count_bodies(mesh: &TriMesh) -> usize {
    let capped = rbfskel_mesh::cap::cap_holes(mesh);
    let (mesh, comps) = split_for_bodies(capped.mesh.as_ref().unwrap_or(mesh));
    with_skeletons(&rbfskel_mesh::bodies::Bodies::of(&mesh, &comps))
}

/// The bodies but the lone open sheets: those that get a skeleton.
fn with_skeletons(bodies: &rbfskel_mesh::bodies::Bodies) -> usize {
    bodies.count - bodies.sheet.iter().filter(|&&sheet| sheet).count()
}

/// `mesh` with its edges longer than [`BODY_EDGE_SHARE`] of its largest
/// extent split where it has several components (see [`count_bodies`]),
/// and its components: the same surface, on which the bodies are found as
/// the pipeline finds them.
fn split_for_bodies(mesh: &TriMesh) -> (std::borrow::Cow<'_, TriMesh>, rbfskel_mesh::Components) {
    let comps = rbfskel_mesh::Components::of(mesh);
    let (lo, hi) = mesh.bounds();
    let max_len = BODY_EDGE_SHARE * (hi - lo).max_element();
    if comps.count > 1 && rbfskel_mesh::refine::longest_edge(mesh) > max_len {
        let split = rbfskel_mesh::refine::split_long_edges(mesh, max_len);
        let comps = rbfskel_mesh::Components::of(&split);
        (std::borrow::Cow::Owned(split), comps)
    } else {
        (std::borrow::Cow::Borrowed(mesh), comps)
    }
}

/// Every measure of one skeleton.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct EvalReport {
    /// The mesh.
    pub mesh: MeshSummary,
    /// The settings used.
    pub params: EvalParams,
    /// Appendix B; `None` for a skeleton without nodes.
    pub appendix_b: Option<AppendixB>,
    /// Skeleton inside the mesh; `None` for a skeleton without nodes.
    pub inside: Option<InsideReport>,
    /// Topology of skeleton and mesh.
    pub topology: TopologyComparison,
    /// Ground-truth comparison, when a truth was given.
    pub truth: Option<TruthReport>,
}

/// Measures `skel` (in `mesh`'s coordinates) against `mesh`, and against
/// `truth` when given. Deterministic for given inputs and `params`.
pub fn evaluate(mesh: &TriMesh, skel: &Skeleton, params: EvalParams, truth: Option<&Truth>) -> EvalReport {
    // The solid is the one the pipeline skeletonises: faces wound
    // consistently and outward. Read as given, an inside-out mesh (or one
    // with patches flipped, as exporters leave them) has winding number −1
    // inside, and every point of a good skeleton would count as outside.
    let mut oriented = mesh.clone();
    oriented.orient_consistently();
    oriented.orient_outward();
    let mesh = &oriented;
    // Appendix B measures the solid's surface: where parts pass through
    // each other (a soup), the faces buried inside another part are not on
    // it, and a sample there is far from every inscribed ball.
    // On the split surface where parts cross between their vertices, as
    // the pipeline judges it: of a coarse soup's own triangles, the buried
    // ones are found by too few vertices, and a ragged solid surface left
    // 89% of a right skeleton of 62 crossing cylinders and balls outside.
    let input = mesh;
    let (split, comps) = split_for_bodies(input);
    let mesh = split.as_ref();
    let bodies = rbfskel_mesh::bodies::Bodies::of(mesh, &comps);
    let solid = bodies.solid_surface(mesh);
    let surface = solid.as_ref().unwrap_or(mesh);
    // A skeleton read from a format without radii (OBJ) gets them from the
    // solid's surface, as the pipeline computes them: the junction regions
    // are judged by the radii, so the same skeleton must count the same
    // whatever file it came from.
    let with_radii;
    let skel = if skel.radius.len() == skel.nodes.len() {
        skel
    } else {
        let dist = rbfskel_mesh::spatial::SurfaceDistance::new(surface);
        with_radii = Skeleton { radius: skel.nodes.iter().map(|&p| dist.distance(p)).collect(), ..skel.clone() };
        &with_radii
    };
    let diagonal = mesh.diagonal();
    let samples = sample_surface(surface, params.n_samples, params.seed);
    let appendix_b = appendix_b(skel, &samples, diagonal);
    // A closed mesh has no hole to cap: its bodies are those just found.
    let t = input.topology();
    let mesh_bodies = if t.closed { with_skeletons(&bodies) } else { count_bodies(input) };
    let genus = solid_genus(mesh, &comps, &bodies, t.genus);
    let topology = topology_of(t, mesh_bodies, genus, skel);
    let inside = if skel.nodes.is_empty() {
        None
    } else {
        let pts = skel.sample(INSIDE_STEP * diagonal);
        // Without the walls inside the solid, beside which the winding
        // number is ½ on one side, as the pipeline judges it.
        let judged = if bodies.wall.is_empty() { mesh } else { surface };
        Some(InsideReport { points: pts.len(), fraction: inside_fraction(judged, &pts), exact: topology.mesh_closed })
    };
    EvalReport {
        mesh: MeshSummary {
            vertices: input.n_vertices(),
            triangles: input.triangles().len(),
            area: input.area(),
            diagonal,
        },
        params,
        appendix_b,
        inside,
        topology,
        truth: truth.map(|t| compare_truth(skel, t)),
    }
}

fn yes_no(b: bool) -> &'static str {
    if b {
        "yes"
    } else {
        "no"
    }
}

fn opt(x: Option<usize>) -> String {
    x.map_or_else(|| "?".into(), |x| x.to_string())
}

impl EvalReport {
    /// A human-readable summary, several lines, ending in a newline.
    pub fn to_text(&self) -> String {
        let mut s = String::new();
        let m = &self.mesh;
        let t = &self.topology;
        let k = &t.skeleton;
        let _ = writeln!(
            s,
            "mesh: {} vertices, {} triangles, area {:.6}, diagonal {:.6}",
            m.vertices, m.triangles, m.area, m.diagonal
        );
        let _ = writeln!(
            s,
            "  topology: {} component(s), {} bod{}, {}, genus {}{}",
            t.mesh_components,
            t.mesh_bodies,
            if t.mesh_bodies == 1 { "y" } else { "ies" },
            if t.mesh_closed {
                "closed".to_string()
            } else {
                format!("open ({} boundary edges)", t.mesh_boundary_edges)
            },
            t.mesh_genus,
            if t.solid_genus == t.mesh_genus { String::new() } else { format!(" (the solid's: {})", t.solid_genus) }
        );
        let _ = writeln!(
            s,
            "skeleton: {} nodes, {} edges, {} component(s), {} loop(s), {} leaves, {} junctions",
            k.nodes, k.edges, k.components, k.loops, k.leaves, k.junctions
        );
        let _ = writeln!(
            s,
            "  components match bodies: {}; loops match genus: {}",
            yes_no(t.components_match),
            yes_no(t.loops_match)
        );
        match &self.appendix_b {
            Some(b) => {
                let _ = writeln!(
                    s,
                    "Appendix B ({} surface samples, seed {}, bins every {:.3e}):",
                    b.samples, self.params.seed, b.bin_step
                );
                let _ = writeln!(
                    s,
                    "  deviation = sqrt(mean((e-1)^2)) = {:.4}   (e = rho/r(k) >= 1; 0 is perfectly centred)",
                    b.deviation
                );
                let _ = writeln!(s, "  rms e     = sqrt(mean(e^2))     = {:.4}   (the paper's figure)", b.rms_e);
                let rel = if m.diagonal > 0.0 { 100.0 * b.mean_rho / m.diagonal } else { f64::NAN };
                let _ = writeln!(s, "  mean rho = {:.6} ({:.2}% of diagonal), max e = {:.3}", b.mean_rho, rel, b.max_e);
                if b.skipped_zero_radius > 0 {
                    let _ = writeln!(
                        s,
                        "  {} sample(s) skipped: their skeleton point touches the surface (r(k) = 0)",
                        b.skipped_zero_radius
                    );
                }
            }
            None => {
                let _ = writeln!(s, "Appendix B: not computed (empty skeleton)");
            }
        }
        if let Some(i) = &self.inside {
            let _ = writeln!(
                s,
                "inside: {:.1}% of {} skeleton points are inside the mesh{}",
                100.0 * i.fraction,
                i.points,
                if i.exact { "" } else { " (the mesh is open: inside by winding number)" }
            );
        }
        if let Some(r) = &self.truth {
            let name = if r.name.is_empty() { String::new() } else { format!(" \"{}\"", r.name) };
            let _ = writeln!(s, "truth{name}:");
            let _ = writeln!(
                s,
                "  distance / local radius: mean {:.4}, max {:.4}; coverage {:.1}% (within 0.5 r)",
                r.mean_dist_r,
                r.max_dist_r,
                100.0 * r.coverage
            );
            let mark = |m: Option<bool>| m.map_or("", |m| if m { " (match)" } else { " (MISMATCH)" });
            let _ = writeln!(
                s,
                "  components {} vs truth {}{}; loops {} vs {}{}; leaves {} vs {}; junctions {} vs {}",
                r.skeleton_stats.components,
                opt(r.truth_components),
                mark(r.components_match),
                r.skeleton_stats.loops,
                opt(r.truth_loops),
                mark(r.loops_match),
                r.skeleton_stats.leaves,
                opt(r.truth_leaves),
                r.skeleton_stats.junctions,
                opt(r.truth_junctions)
            );
        }
        s
    }
}
