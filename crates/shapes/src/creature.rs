//! Random creatures: a body with limbs, drawn from a seed, each with its
//! exact skeleton.
//!
//! The fixed shapes are the ones the method was tuned on; a rule fitted to
//! them may hold for them alone. These are drawn from a family instead
//! (body length and thickness, how many limbs and where, limb thickness
//! from a fifth of the body's to a tail a tenth of it, knees, limbs off the
//! body's ends), so a test or `cargo xtask quality --creatures N` samples
//! shapes nobody looked at while tuning.
//!
//! A draw is kept only where the primitives' axes are the solid's curve
//! skeleton, as for the fixed shapes: limbs part before they leave the body
//! (two limbs fused outside it would fork where they part, not on the
//! body's axis), a knee's second segment stays clear of the body and of
//! other limbs, junctions on the body are either one point or at least 1.5
//! body radii apart (closer ones would be one junction of higher degree
//! for any skeletonizer), and a body's end past its last junction runs on
//! for at least 2 body radii, clearly a limb and not a bump
//! (docs/TUNING.md, "Random creatures").

use crate::rng::{next_u64, uniform};
use crate::{Primitive, Shape};
use glam::DVec3;

/// The coverage a creature's skeleton is held to against its truth
/// (`tests/rough_meshes.rs`, `cargo xtask quality`), below the clean
/// shapes' 99%: the truth runs each limb's axis straight on to the body's
/// axis, while where a limb leaves at a slant the solid's own medial axis
/// bends, so coverage here is a bar for a missing stretch, not for the
/// junctions' shape (docs/TUNING.md, "Random creatures").
pub const COVERAGE_BAR: f64 = 0.9;

/// A random creature for `seed`: one body (a capsule, or a ball with limbs
/// from its centre) and two to six limbs, some with a knee. Deterministic
/// in the seed.
pub fn creature(seed: u64) -> Shape {
    let mut s = seed.wrapping_mul(0x2545_F491_4F6C_DD1D) ^ 0xC0FF_EE00_5EED;
    // Draws are rejected until one has every property the module doc
    // lists; some seed always succeeds within the cap in practice, and the
    // fallback keeps the function total.
    for _ in 0..1000 {
        if let Some(p) = draw(&mut s) {
            return Shape { name: "creature", primitives: p, noise: None };
        }
    }
    crate::octopus()
}

fn range(s: &mut u64, a: f64, b: f64) -> f64 {
    a + (b - a) * uniform(s)
}

/// A unit vector at an angle in `[lo, hi]` radians from `axis`, at a
/// random azimuth about it.
fn cone(s: &mut u64, axis: DVec3, lo: f64, hi: f64) -> DVec3 {
    let angle = range(s, lo, hi);
    let (u, v) = axis.any_orthonormal_pair();
    let phi = range(s, 0.0, std::f64::consts::TAU);
    (axis * angle.cos() + (u * phi.cos() + v * phi.sin()) * angle.sin()).normalize()
}

/// One limb: its segments (one, or two with a knee) and radius.
struct Limb {
    segments: Vec<(DVec3, DVec3)>,
    radius: f64,
}

fn draw(s: &mut u64) -> Option<Vec<Primitive>> {
    let ball = uniform(s) < 0.25;
    let big = range(s, 0.14, 0.26);
    let half = if ball { 0.0 } else { range(s, 2.0, 4.5) * big };
    let (ba, bb) = (DVec3::new(-half, 0.0, 0.0), DVec3::new(half, 0.0, 0.0));
    let body = Primitive::capsule(ba, bb, big);
    let body_sdf = |p: DVec3| body.sdf(p);
    let n_limbs = 2 + (next_u64(s) % 5) as usize;
    // Where limbs leave the body's axis: the ball's centre, or stations
    // along the capsule's axis (a pair of legs shares one), each at least
    // 1.5 body radii from the next and 2 from an end it does not take, or
    // the end itself.
    let mut stations: Vec<(DVec3, DVec3)> = Vec::new(); // (point, axis direction there or 0)
    if ball {
        stations.push((DVec3::ZERO, DVec3::ZERO));
    } else {
        for (end, dir) in [(ba, -DVec3::X), (bb, DVec3::X)] {
            if uniform(s) < 0.4 {
                stations.push((end, dir));
            }
        }
        let tries = 1 + (next_u64(s) % 3) as usize;
        for _ in 0..tries {
            let x = range(s, -half + 2.0 * big, half - 2.0 * big);
            let p = DVec3::new(x, 0.0, 0.0);
            if stations.iter().all(|(q, d)| *d != DVec3::ZERO || (p - *q).length() >= 1.5 * big) {
                stations.push((p, DVec3::ZERO));
            }
        }
        // An end not taken is a leaf: it must lie 2 body radii beyond the
        // nearest station.
        let mid: Vec<f64> = stations.iter().filter(|(_, d)| *d == DVec3::ZERO).map(|(p, _)| p.x).collect();
        if mid.is_empty() {
            return None;
        }
        for (end, dir) in [(ba, -DVec3::X), (bb, DVec3::X)] {
            let taken = stations.iter().any(|(q, d)| *q == end && *d == dir);
            let nearest = mid.iter().map(|x| (x - end.x).abs()).fold(f64::INFINITY, f64::min);
            if !taken && nearest < 2.0 * big {
                return None;
            }
        }
    }
    let mut limbs: Vec<Limb> = Vec::new();
    let mut used = vec![0usize; stations.len()];
    let mut attempts = 0;
    while limbs.len() < n_limbs && attempts < 60 {
        attempts += 1;
        let k = (next_u64(s) % stations.len() as u64) as usize;
        let (at, end_dir) = stations[k];
        // An end continues the body (a neck, a tail) once; a middle station
        // takes one limb or a pair; the ball takes them all.
        let cap = if ball {
            n_limbs
        } else if end_dir != DVec3::ZERO {
            1
        } else {
            2
        };
        if used[k] >= cap {
            continue;
        }
        let thin = uniform(s) < 0.3;
        let r = big * if thin { range(s, 0.12, 0.22) } else { range(s, 0.22, 0.5) };
        let dir = if ball {
            cone(s, DVec3::Y, 0.0, std::f64::consts::PI)
        } else if end_dir != DVec3::ZERO {
            cone(s, end_dir, 0.0, 50f64.to_radians())
        } else {
            cone(s, DVec3::X, 55f64.to_radians(), 125f64.to_radians())
        };
        let out = range(s, (4.0 * r).max(0.7 * big), 2.8 * big);
        let tip = at + dir * (big + out);
        let mut segments = vec![(at, tip)];
        if uniform(s) < 0.4 {
            let bend = cone(s, dir, 25f64.to_radians(), 70f64.to_radians());
            let len = range(s, (4.0 * r).max(0.5 * big), 1.6 * big);
            segments.push((tip, tip + bend * len));
        }
        let limb = Limb { segments, radius: r };
        if fits(&limb, &limbs, &body_sdf, big) {
            limbs.push(limb);
            used[k] += 1;
        }
    }
    if limbs.len() < 2 || used.contains(&0) {
        return None;
    }
    let mut prims = vec![body];
    for l in &limbs {
        for &(a, b) in &l.segments {
            prims.push(Primitive::capsule(a, b, l.radius));
        }
    }
    Some(prims)
}

/// Points along a limb's axis, every tenth of its radius.
fn axis_points(l: &Limb) -> Vec<DVec3> {
    let mut out = Vec::new();
    for &(a, b) in &l.segments {
        let n = ((b - a).length() / (0.1 * l.radius)).ceil().max(1.0) as usize;
        out.extend((0..=n).map(|i| a.lerp(b, i as f64 / n as f64)));
    }
    out
}

/// Whether `limb` keeps the truth exact beside the body and `others`.
fn fits(limb: &Limb, others: &[Limb], body_sdf: &dyn Fn(DVec3) -> f64, big: f64) -> bool {
    let pts = axis_points(limb);
    let r = limb.radius;
    // The tip is clear of the body by a limb's length: a stub shorter than
    // that is a bump, not a branch.
    let tip = pts.last().copied().unwrap_or_default();
    if body_sdf(tip) < 3.0 * r {
        return false;
    }
    // Once out of the body the limb stays out: a knee that turns back in
    // would fuse with it.
    let first_out = pts.iter().position(|&p| body_sdf(p) > r);
    if let Some(i) = first_out {
        if pts[i..].iter().any(|&p| body_sdf(p) <= 0.5 * r) {
            return false;
        }
    }
    for o in others {
        let opts = axis_points(o);
        let gap = r + o.radius + 0.5 * r.min(o.radius);
        for &p in &pts {
            let d = opts.iter().map(|&q| (p - q).length()).fold(f64::INFINITY, f64::min);
            // Near each other only deep in the body, where both axes run
            // to a shared station.
            if d < gap && body_sdf(p) > -(r + o.radius).max(0.3 * big) {
                return false;
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn creatures_are_deterministic_varied_trees() {
        let mut leaves = std::collections::BTreeSet::new();
        for seed in 0..40 {
            let a = creature(seed);
            assert_eq!(a, creature(seed));
            assert!(a.primitives.len() >= 3, "seed {seed}");
            let t = a.truth();
            assert_eq!((t.components, t.loops), (1, 0), "seed {seed}");
            assert!(t.leaves >= 2, "seed {seed}");
            leaves.insert(t.leaves);
        }
        assert!(leaves.len() >= 4, "leaf counts drawn: {leaves:?}");
    }
}
