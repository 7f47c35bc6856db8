//! Surface shrinking (paper §4.1): every vertex climbs the field until the
//! field stops rising.
//!
//! The step is normalised, x ← x + h·∇f/|∇f|, because |∇f| is about 100 at
//! the surface and O(1) inside: a fixed multiple of the raw gradient either
//! overshoots at the surface or crawls inside. The ascent stops at the first
//! step that does not increase f, the paper's own rule; running on to the
//! exact maximum lets points drift along the ridge and clump.

use glam::DVec3;
use rayon::prelude::*;
use rbfskel_field::Field;

/// Parameters of the ascent, in cube units.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct ShrinkParams {
    /// Step length h.
    pub step: f64,
    /// Iteration cap per point.
    pub max_steps: usize,
    /// Smallest final value for a point to count as converged: a point that
    /// stops below the value of the normal constraints never got past the
    /// offset shell into the interior.
    pub min_value: f64,
    /// Step halvings after the first non-increasing step. Each halving
    /// retries from the last accepted point with half the step, which brings
    /// the point within h/2ᵐ of the ridge across it without the long drift
    /// along the ridge that a full ascent produces.
    pub refinements: u32,
    /// Largest turn of the ascent direction away from the direction
    /// travelled so far, degrees (0–180). A point climbing from the surface heads across the
    /// shape; when it reaches the ridge the gradient turns along the ridge,
    /// and following it there only drifts the point toward the ridge's
    /// highest spot, where points of a whole body clump and the branches
    /// attached along it lose their place. 180 never stops on a turn.
    pub max_turn: f64,
    /// The turn rule is judged only once the ascent has travelled more than
    /// this many steps h from its start (dimensionless): before that the
    /// path has no direction of its own, only the local bump's.
    pub turn_after: f64,
    /// Half-width of the box, in cube units, beyond which an ascent counts
    /// as escaped: the mesh itself fits in [−1, 1]³, and an open mesh's
    /// field can rise without bound outside.
    pub escape_box: f64,
}

impl Default for ShrinkParams {
    fn default() -> Self {
        Self {
            step: 0.02,
            max_steps: 2000,
            min_value: 1.0,
            refinements: 3,
            max_turn: 60.0,
            turn_after: 2.0,
            escape_box: 1.5,
        }
    }
}

/// How one ascent ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum Outcome {
    /// Stopped by the rule, inside.
    Converged,
    /// Stopped by the rule, but below [`ShrinkParams::min_value`]: on or
    /// outside the shell.
    Escaped,
    /// Hit the iteration cap.
    Stalled,
    /// The start point had no direction (zero gradient or not a surface
    /// vertex).
    Skipped,
}

/// The result of shrinking a set of points.
#[derive(Clone, Debug)]
pub struct Shrunk {
    /// Final position of each point.
    pub positions: Vec<DVec3>,
    /// Field value there.
    pub values: Vec<f64>,
    /// How each ascent ended.
    pub outcome: Vec<Outcome>,
}

/// Counts of each outcome, for the report.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct ShrinkStats {
    /// Converged inside.
    pub converged: usize,
    /// Ended on or outside the shell.
    pub escaped: usize,
    /// Hit the iteration cap.
    pub stalled: usize,
    /// Not started.
    pub skipped: usize,
}

impl Shrunk {
    /// Counts by outcome.
    pub fn stats(&self) -> ShrinkStats {
        let mut s = ShrinkStats::default();
        for o in &self.outcome {
            match o {
                Outcome::Converged => s.converged += 1,
                Outcome::Escaped => s.escaped += 1,
                Outcome::Stalled => s.stalled += 1,
                Outcome::Skipped => s.skipped += 1,
            }
        }
        s
    }
}

/// The ascent's step over the finest kernel near its start
/// ([`Field::resolution`]), at most: the default step is a fifth of the
/// smallest default kernel (0.02 of 0.1).
pub const STEP_PER_KERNEL: f64 = 0.2;

/// Climbs from one start point.
pub fn ascend(field: &dyn Field, start: DVec3, params: &ShrinkParams) -> (DVec3, f64, Outcome) {
    let mut x = start;
    let (mut fx, mut g) = field.value_gradient(x);
    // Where the field resolves a part finer than the step (a tube fitted
    // at its own thickness), the step follows it: a step across the whole
    // cross-section lands beyond its maximum.
    let step = params.step.min(STEP_PER_KERNEL * field.resolution(start));
    let mut h = step;
    let mut halvings = 0;
    let max_turn_cos = params.max_turn.to_radians().cos();
    let judge = |fx: f64| if fx >= params.min_value { Outcome::Converged } else { Outcome::Escaped };
    for _ in 0..params.max_steps {
        let gl = g.length();
        if !(gl > 0.0 && gl.is_finite()) {
            // Exactly on a critical point (or a broken field): nowhere to go.
            let o = if x == start { Outcome::Skipped } else { judge(fx) };
            return (x, fx, o);
        }
        // The turn is measured against the way travelled so far, not the
        // first gradient: on a noisy scan the gradient at the surface points
        // wherever the local bump does, while the path as a whole heads
        // into the shape. Judged only after `turn_after` full steps, when
        // the path has a direction.
        let travelled = x - start;
        if travelled.length_squared() > params.turn_after * params.turn_after * step * step
            && g.dot(travelled) < max_turn_cos * gl * travelled.length()
        {
            return (x, fx, judge(fx));
        }
        let y = x + g * (h / gl);
        let (fy, gy) = field.value_gradient(y);
        if y.abs().max_element() > params.escape_box {
            // Climbing away from the shape (an open mesh's field can rise
            // without bound outside): the point has left, it has not stalled.
            return (x, fx, Outcome::Escaped);
        }
        if fy > fx {
            x = y;
            fx = fy;
            g = gy;
        } else if halvings < params.refinements {
            halvings += 1;
            h *= 0.5;
        } else {
            return (x, fx, judge(fx));
        }
    }
    (x, fx, Outcome::Stalled)
}

/// Shrinks every start point in parallel; `active[i] == false` skips point i.
/// `progress` is called with the number of points finished, once per chunk.
pub fn shrink(
    field: &dyn Field,
    starts: &[DVec3],
    active: &[bool],
    params: &ShrinkParams,
    progress: &(dyn Fn(usize) + Sync),
) -> Shrunk {
    const CHUNK: usize = 256;
    let results: Vec<(DVec3, f64, Outcome)> = starts
        .par_chunks(CHUNK)
        .zip(active.par_chunks(CHUNK))
        .flat_map_iter(|(ps, act)| {
            let out: Vec<_> = ps
                .iter()
                .zip(act)
                .map(|(&p, &a)| if a { ascend(field, p, params) } else { (p, f64::NAN, Outcome::Skipped) })
                .collect();
            progress(out.len());
            out
        })
        .collect();
    Shrunk {
        positions: results.iter().map(|r| r.0).collect(),
        values: results.iter().map(|r| r.1).collect(),
        outcome: results.iter().map(|r| r.2).collect(),
    }
}

/// Cells of shared ascents, in spacings of the field's sample (see
/// [`shrink_vertices`]): the field resolves nothing finer than its
/// constraint spacing.
pub const SHARED_ASCENT_CELLS: f64 = 2.5;

/// Shrinks the vertices of a mesh: `points` with their `normals` (a vertex
/// without one is skipped) and the mesh component of each.
///
/// With `shared_cell`, vertices closer than it and the ascent step (same
/// component and normal octant) share one ascent, which bounds the cost by
/// the surface area rather than the vertex count; without, every vertex
/// climbs on its own. `progress` is told the number of ascents when they
/// start, then how many finished, chunk by chunk.
///
/// A solid's skeleton lies inside its bounding box, and each component is
/// a solid of its own: an ascent that ends outside its component's box
/// (padded by a step) followed a spurious rise (an open or flat mesh, or a
/// part below the field's resolution, has no interior to stop in), so it
/// counts as escaped.
pub fn shrink_vertices(
    field: &dyn Field,
    points: &[DVec3],
    normals: &[DVec3],
    component: &[u32],
    shared_cell: Option<f64>,
    params: &ShrinkParams,
    progress: (&dyn Fn(usize), &(dyn Fn(usize) + Sync)),
) -> Shrunk {
    let (start, progress) = progress;
    let active: Vec<bool> = normals.iter().map(|n| *n != DVec3::ZERO).collect();
    let mut shrunk = match shared_cell {
        None => {
            start(points.len());
            shrink(field, points, &active, params, progress)
        }
        Some(cell) => {
            let octant = |n: DVec3| (n.x > 0.0) as u32 | ((n.y > 0.0) as u32) << 1 | ((n.z > 0.0) as u32) << 2;
            // The octant keeps the two sides of a thin sheet apart.
            let (group, reps) = rbfskel_mesh::spatial::grid_groups(
                points,
                |i| component[i].wrapping_mul(8) | octant(normals[i]),
                params.step.max(cell),
            );
            let starts: Vec<DVec3> = reps.iter().map(|&i| points[i]).collect();
            let act: Vec<bool> = reps.iter().map(|&i| active[i]).collect();
            start(starts.len());
            let s = shrink(field, &starts, &act, params, progress);
            let mut out = Shrunk {
                positions: group.iter().map(|&g| s.positions[g as usize]).collect(),
                values: group.iter().map(|&g| s.values[g as usize]).collect(),
                outcome: group.iter().map(|&g| s.outcome[g as usize]).collect(),
            };
            for (o, a) in out.outcome.iter_mut().zip(&active) {
                if !a {
                    *o = Outcome::Skipped;
                }
            }
            out
        }
    };
    escape_beyond_boxes(&mut shrunk, points, component, params.step);
    shrunk
}

/// Marks converged ascents that ended outside their component's bounding
/// box, padded by `slack`, as escaped.
fn escape_beyond_boxes(shrunk: &mut Shrunk, points: &[DVec3], component: &[u32], slack: f64) {
    let n_components = component.iter().filter(|&&c| c != u32::MAX).map(|&c| c as usize + 1).max().unwrap_or(0);
    let mut boxes = vec![(DVec3::INFINITY, DVec3::NEG_INFINITY); n_components];
    for (p, &c) in points.iter().zip(component) {
        if let Some(b) = boxes.get_mut(c as usize) {
            *b = (b.0.min(*p), b.1.max(*p));
        }
    }
    let slack = DVec3::splat(slack);
    for ((o, p), &c) in shrunk.outcome.iter_mut().zip(&shrunk.positions).zip(component) {
        let inside =
            boxes.get(c as usize).is_some_and(|&(lo, hi)| p.cmpge(lo - slack).all() && p.cmple(hi + slack).all());
        if *o == Outcome::Converged && !inside {
            *o = Outcome::Escaped;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A capsule's "distance to the surface" as a field: its maximum ridge is
    /// the axis segment, so ascents must end on the axis.
    struct CapsuleDepth;
    impl Field for CapsuleDepth {
        fn value(&self, p: DVec3) -> f64 {
            let q = DVec3::new(p.x.clamp(-0.5, 0.5), 0.0, 0.0);
            0.3 - (p - q).length()
        }
        fn value_gradient(&self, p: DVec3) -> (f64, DVec3) {
            let q = DVec3::new(p.x.clamp(-0.5, 0.5), 0.0, 0.0);
            let d = p - q;
            (0.3 - d.length(), -d.normalize_or_zero())
        }
    }

    #[test]
    fn ascents_on_a_capsule_depth_field_end_on_the_axis() {
        let params = ShrinkParams { min_value: 0.0, ..Default::default() };
        for k in 0..20 {
            let t = k as f64 * 0.31;
            let start = DVec3::new(-0.4 + 0.04 * k as f64, 0.3 * t.cos(), 0.3 * t.sin());
            let (x, _, o) = ascend(&CapsuleDepth, start, &params);
            assert_eq!(o, Outcome::Converged);
            let off_axis = (x.y * x.y + x.z * x.z).sqrt();
            assert!(off_axis <= params.step, "ended {off_axis} from the axis");
            assert!((x.x - start.x).abs() < 1e-9, "no drift along the axis on a flat ridge");
        }
    }
}
