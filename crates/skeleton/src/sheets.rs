//! Plates and flat bars centred across their width.
//!
//! Where a part is a plate or a flat bar (a box, a slab, a board, a wing),
//! the field's maxima do not lie on a curve: the distance to the surface
//! is nearly constant over the part's medial sheet, and the maxima settle
//! along the sheet's rims, where the field rises a little. Linked as they
//! are, they give two rails along a bar's edges or a comb across a wing;
//! centring on the inscribed balls does not move them, since every point
//! of the sheet is a ball's centre. A user expects the part's midline. The
//! extent of the part tells it where the distance cannot: each maximum of
//! a flat part goes to the middle of its chord across the part's width.
//!
//! Written here because no crate measures a solid's chords; they are
//! sphere-traced with the nearest-surface query the pipeline already has.

use glam::DVec3;
use rayon::prelude::*;

/// Where each of `centres` goes to be in the middle of its flat part's
/// width ([`centre_across`]), or `None` to stay. Only a cluster whose ball
/// touches the surface on two opposite sides ([`touching_axis`], of the
/// surface points `near(c, reach)` within reach) moves: a limb's root, a
/// junction or a round tube's axis is not a plate's midline, however its
/// chords fall. And only into the solid (`inside`), no nearer the surface
/// than [`KEEP_DEPTH`] of where it was: a move that would leave the sheet
/// is a chord that misread the part.
pub fn centre_flat(
    centres: &[DVec3],
    near: &(dyn Fn(DVec3, f64) -> Vec<DVec3> + Sync),
    closest: &(dyn Fn(DVec3) -> Option<(DVec3, f64)> + Sync),
    distance: &(dyn Fn(DVec3) -> f64 + Sync),
    inside: &(dyn Fn(DVec3) -> bool + Sync),
    cap: f64,
) -> Vec<Option<DVec3>> {
    centres
        .par_iter()
        .map(|&c| {
            let r = distance(c);
            let normal = touching_axis(c, &near(c, (1.0 + CONTACT_SLACK) * r))?;
            let to = centre_across(c, normal, closest, cap)?;
            (inside(to) && distance(to) >= KEEP_DEPTH * r).then_some(to)
        })
        .collect()
}

/// How deep a moved cluster must stay, as a share of its distance to the
/// surface before the move: on a flat part's sheet the distance hardly
/// changes across the width.
pub const KEEP_DEPTH: f64 = 0.8;

/// Clusters moved onto a flat part's midline within this many cluster
/// ranges of each other are merged: the rims' two rows meet on the
/// midline a little apart, and two nodes there would link as a ladder.
pub const MERGE_RANGES: f64 = 0.3;

/// Chords drawn in the part's plane by [`centre_across`], evenly over a
/// half turn (a chord is drawn both ways). Every 15 degrees: the shortest
/// is then within 7.5 degrees of straight across, and any chord across a
/// strip has its midpoint on the strip's midline, so the slant does not
/// move the result.
const PLANE_CHORDS: usize = 12;

/// Where `p` goes to be in the middle of its part's width, the part being
/// a plate or a flat bar whose faces `p`'s ball touches along `normal`:
/// the midpoint of the shortest chord in the plane across `normal`, where
/// that chord (the width) is clearly longer than the one along `normal`
/// (the thickness) and the chord at right angles to it (the length)
/// clearly longer than the width ([`FLAT_RATIO`]); `None` elsewhere (a
/// square tube, a cube, a square plate: no one way across). A flattened
/// tube is a flat bar too, and its midline is its axis. Chords are
/// sphere-traced with `closest`, none longer than `cap` each way.
pub fn centre_across(
    p: DVec3,
    normal: DVec3,
    closest: &dyn Fn(DVec3) -> Option<(DVec3, f64)>,
    cap: f64,
) -> Option<DVec3> {
    let (_, r0) = closest(p)?;
    let normal = normal.try_normalize()?;
    // Also refuses a NaN distance.
    if r0.is_nan() || r0 <= 0.0 {
        return None;
    }
    let eps = 0.25 * r0;
    // To the surface point the ray came to, along the ray: exact where the
    // ray meets the wall square, where the march itself stops up to `eps`
    // short.
    let end = |u: DVec3| match crate::reach::march(p, u, cap, eps, 64, closest) {
        (_, Some(q)) => (q - p).dot(u).max(0.0),
        (t, None) => t,
    };
    let thickness = end(normal) + end(-normal);
    let (e1, e2) = normal.any_orthonormal_pair();
    let chords: Vec<(DVec3, f64, f64)> = (0..PLANE_CHORDS)
        .map(|k| {
            let a = std::f64::consts::PI * k as f64 / PLANE_CHORDS as f64;
            let u = e1 * a.cos() + e2 * a.sin();
            (u, end(u), end(-u))
        })
        .collect();
    let width = |c: &(DVec3, f64, f64)| c.1 + c.2;
    let k = (0..PLANE_CHORDS).min_by(|&a, &b| width(&chords[a]).total_cmp(&width(&chords[b])))?;
    let across = &chords[k];
    let along = width(&chords[(k + PLANE_CHORDS / 2) % PLANE_CHORDS]);
    let w = width(across);
    if w < FLAT_RATIO * thickness || along < FLAT_RATIO * w || w >= 2.0 * cap {
        return None;
    }
    Some(p + across.0 * (0.5 * (across.1 - across.2)))
}

/// How much longer a part's chord across its width must be than across
/// its thickness, and along it than across its width, for
/// [`centre_across`] to centre a point by its width.
pub const FLAT_RATIO: f64 = 1.5;

/// Contacts within this share of the ball's radius beyond it count as
/// touching it, for [`touching_axis`].
pub const CONTACT_SLACK: f64 = 0.1;

/// The axis along which the ball at `centre` touches the surface, where it
/// touches as a plate's does: at two opposite spots, not round a ring (a
/// round tube's, a limb's root) or on three or more sides (a junction's, a
/// blob's); `None` elsewhere. `near` are the surface points within
/// `(1 + CONTACT_SLACK)` of its radius. Told by the directions to them: a
/// plate's run along one line, both ways.
pub fn touching_axis(centre: DVec3, near: &[DVec3]) -> Option<DVec3> {
    let dirs: Vec<DVec3> = near.iter().filter_map(|&q| (q - centre).try_normalize()).collect();
    if dirs.len() < 4 {
        return None;
    }
    // The main axis of the directions: the mean of their outer products is
    // dominated by it; power iteration from the first direction finds it,
    // and since the outer products ignore the sign both poles count.
    let n = dirs.len() as f64;
    let mut axis = dirs[0];
    for _ in 0..16 {
        let next: DVec3 = dirs.iter().map(|&u| u * u.dot(axis)).sum::<DVec3>() / n;
        axis = next.try_normalize().unwrap_or(axis);
    }
    let along = dirs.iter().map(|u| u.dot(axis).powi(2)).sum::<f64>() / n;
    let (plus, minus) = dirs.iter().fold((0, 0), |(p, m), u| if u.dot(axis) > 0.0 { (p + 1, m) } else { (p, m + 1) });
    (along >= 0.8 && plus.min(minus) > 0).then_some(axis)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The nearest point of the box `[-h, h]` from inside it.
    fn box_closest(h: DVec3) -> impl Fn(DVec3) -> Option<(DVec3, f64)> {
        move |p: DVec3| {
            let gaps = [h.x - p.x.abs(), h.y - p.y.abs(), h.z - p.z.abs()];
            let k = (0..3).min_by(|&a, &b| gaps[a].total_cmp(&gaps[b]))?;
            let mut q = p;
            q[k] = h[k].copysign(p[k]);
            Some((q, gaps[k].max(0.0)))
        }
    }

    #[test]
    fn a_flat_bars_rim_point_goes_to_its_midline() {
        let closest = box_closest(DVec3::new(1.5, 0.5, 0.25));
        let to = centre_across(DVec3::new(0.3, 0.19, 0.0), DVec3::Z, &closest, 4.0).expect("a flat bar");
        assert!(to.y.abs() < 0.02 && (to.x - 0.3).abs() < 0.02 && to.z.abs() < 0.02, "{to}");
    }

    #[test]
    fn a_slanted_bars_rim_point_goes_to_its_midline() {
        // The same bar turned 35 degrees about its thickness: the chords
        // in its plane no longer include one straight across.
        let turn = glam::DQuat::from_rotation_z(35f64.to_radians());
        let straight = box_closest(DVec3::new(1.5, 0.5, 0.25));
        let closest = move |p: DVec3| straight(turn.inverse() * p).map(|(q, d)| (turn * q, d));
        let to = centre_across(turn * DVec3::new(0.3, 0.19, 0.0), DVec3::Z, &closest, 4.0).expect("a flat bar");
        let back = turn.inverse() * to;
        assert!(back.y.abs() < 0.02 && back.z.abs() < 0.02, "{back}");
    }

    #[test]
    fn a_ball_between_two_faces_touches_along_their_normal_and_a_tubes_does_not() {
        let ring: Vec<DVec3> = (0..16)
            .map(|k| {
                let a = k as f64 * std::f64::consts::TAU / 16.0;
                DVec3::new(0.0, a.cos(), a.sin())
            })
            .collect();
        assert_eq!(touching_axis(DVec3::ZERO, &ring), None, "a round tube's ball touches round a ring");
        let faces: Vec<DVec3> = [-1.0, 1.0]
            .iter()
            .flat_map(|&z| [DVec3::new(0.05, 0.0, z), DVec3::new(-0.05, 0.02, z), DVec3::new(0.0, -0.04, z)])
            .collect();
        let axis = touching_axis(DVec3::ZERO, &faces).expect("two faces");
        assert!(axis.dot(DVec3::Z).abs() > 0.99, "{axis}");
        let one_side: Vec<DVec3> =
            faces.iter().filter(|p| p.z > 0.0).copied().chain([DVec3::new(0.0, 0.01, 1.0)]).collect();
        assert_eq!(touching_axis(DVec3::ZERO, &one_side), None, "a wall on one side only");
    }

    #[test]
    fn a_square_tube_a_cube_and_a_square_plate_are_left_alone() {
        for h in [DVec3::new(1.5, 0.3, 0.3), DVec3::splat(1.0), DVec3::new(1.0, 1.0, 0.1)] {
            let closest = box_closest(h);
            assert_eq!(centre_across(DVec3::new(0.1, 0.05, 0.0), DVec3::Z, &closest, 4.0), None, "{h}");
        }
    }
}
