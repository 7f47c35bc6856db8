//! The clean-up's rules on small hand-built graphs.

use super::*;
use crate::connect::ClusterGraph;

/// A ring of `n` clusters of radius 1 around the z axis, linked in order.
fn ring(n: u32) -> (Vec<DVec3>, Vec<[u32; 2]>) {
    let c = (0..n)
        .map(|i| {
            let t = i as f64 / n as f64 * std::f64::consts::TAU;
            DVec3::new(t.cos(), t.sin(), 0.0)
        })
        .collect();
    (c, (0..n).map(|i| [i.min((i + 1) % n), i.max((i + 1) % n)]).collect())
}

#[test]
fn loops_beyond_the_genus_are_cut_shortest_first() {
    // Two rings sharing node 0: a big one (the real handle) and a small
    // one that is still longer than the short-cycle rule catches.
    let big = 40u32;
    let (mut c, mut links) = ring(big);
    let small = 12u32;
    for i in 1..small {
        let t = i as f64 / small as f64 * std::f64::consts::TAU;
        c.push(DVec3::new(1.0 + 0.3 - 0.3 * t.cos(), 0.0, 0.3 * t.sin()));
    }
    let ids: Vec<u32> = std::iter::once(0).chain(big..big + small - 1).chain(std::iter::once(0)).collect();
    for w in ids.windows(2) {
        links.push([w[0].min(w[1]), w[0].max(w[1])]);
    }
    let r = vec![0.05; c.len()];
    let p = PruneParams { spur_factor: 0.0, ..Default::default() };
    let (g, _, stats) = prune(&c, &r, &vec![0; c.len()], &[Some(1)], &graph(&links), &p);
    assert_eq!(stats.genus_links, 1);
    // The big ring survives whole.
    for i in 0..big {
        assert!(g.links.contains(&[i.min((i + 1) % big), i.max((i + 1) % big)]));
    }
    let (_, _, none) = prune(&c, &r, &vec![0; c.len()], &[None], &graph(&links), &p);
    assert_eq!(none.genus_links, 0);
}

/// The clusters that some kept link touches.
fn linked(g: &ClusterGraph) -> std::collections::HashSet<u32> {
    g.links.iter().flatten().copied().collect()
}

fn graph(links: &[[u32; 2]]) -> ClusterGraph {
    ClusterGraph { links: links.to_vec(), support: vec![1; links.len()] }
}

#[test]
fn of_two_rows_side_by_side_the_longer_stays() {
    // A trunk along x from −1 to 0 (radius 0.1), a limb up +y from its
    // end, and two rows of clusters 0.02 apart along +x, as a thick
    // part's clusters can fall: row A from the trunk's end (0, 0) to
    // x = 1.0, row B from the trunk's node at x = −0.1 to x = 0.95, so
    // 0.05 longer. Each row lies in the other's balls, both are long,
    // and they leave the trunk at different junctions (so the fork rule
    // spares neither).
    let mut c: Vec<DVec3> = (0..=20).map(|i| DVec3::new(-1.0 + 0.05 * i as f64, 0.0, 0.0)).collect();
    let mut links: Vec<[u32; 2]> = (0..20).map(|i| [i, i + 1]).collect();
    let mut chain = |from: u32, pts: Vec<DVec3>, c: &mut Vec<DVec3>| {
        let mut prev = from;
        for p in pts {
            c.push(p);
            let id = c.len() as u32 - 1;
            links.push([prev, id]);
            prev = id;
        }
        prev
    };
    chain(20, (1..=20).map(|i| DVec3::new(0.0, 0.05 * i as f64, 0.0)).collect(), &mut c);
    let end_a = chain(20, (1..=20).map(|i| DVec3::new(0.05 * i as f64, 0.0, 0.0)).collect(), &mut c);
    let end_b = chain(18, (-1..=19).map(|i| DVec3::new(0.05 * i as f64, 0.02, 0.0)).collect(), &mut c);
    let r = vec![0.1; c.len()];
    let (g, target, _) = prune(&c, &r, &vec![0; c.len()], &[None], &graph(&links), &PruneParams::default());
    let kept = linked(&g);
    assert!(kept.contains(&end_b), "the longer row stays whole");
    assert!(!kept.contains(&end_a) && target[end_a as usize] == 20, "the shorter row goes into its junction");
}

#[test]
fn a_sheet_thins_to_its_midline_when_spurs_are_judged_by_reach() {
    // A body along x (radius 0.2) and, above it, a plate (radius 0.02:
    // half its thickness) shaped like an ear, the points within 0.2 of
    // the segment (0, 0.25)-(0, 0.8). Its clusters lie on a grid 0.05
    // apart with every neighbour linked, as a sheet's clusters are;
    // their reach is the distance to the plate's rim. Each column's
    // foot is linked to the body.
    let mut c: Vec<DVec3> = (0..=40).map(|i| DVec3::new(-1.0 + 0.05 * i as f64, 0.0, 0.0)).collect();
    let mut r = vec![0.2; c.len()];
    let mut reach = r.clone();
    let mut links = Vec::new();
    for i in 0..40u32 {
        links.push([i, i + 1]);
    }
    let first = c.len() as u32;
    let mut at = std::collections::HashMap::new();
    for row in 0..16i32 {
        for col in -4..=4i32 {
            let p = DVec3::new(0.05 * col as f64, 0.25 + 0.05 * row as f64, 0.0);
            let axis = DVec3::new(0.0, p.y.clamp(0.25, 0.8), 0.0);
            if p.distance(axis) > 0.2 + 1e-9 {
                continue;
            }
            at.insert((col, row), c.len() as u32);
            c.push(p);
            r.push(0.02);
            reach.push((0.2 - p.distance(axis)).max(0.02));
        }
    }
    for (&(col, row), &v) in &at {
        for next in [(col + 1, row), (col, row + 1)] {
            if let Some(&u) = at.get(&next) {
                links.push([v, u]);
            }
        }
        if row == 0 {
            links.push([(20 + col) as u32, v]);
        }
    }
    links.sort_unstable();
    let p = PruneParams::default();
    let leaves_on_the_plate = |g: &ClusterGraph| {
        let mut deg = vec![0; c.len()];
        for l in &g.links {
            deg[l[0] as usize] += 1;
            deg[l[1] as usize] += 1;
        }
        (first as usize..c.len()).filter(|&v| deg[v] == 1).map(|v| c[v]).collect::<Vec<_>>()
    };
    let (g, _, _) = prune_with_reach(&c, &r, &reach, &vec![0; c.len()], &[Some(0)], &graph(&links), &p);
    let leaves = leaves_on_the_plate(&g);
    assert_eq!(leaves.len(), 1, "one sheet, one leaf: {leaves:?}");
    assert!(leaves[0].y >= 0.9 && leaves[0].x.abs() <= 0.1, "the leaf is the plate's tip: {leaves:?}");
    // Judged by the radius alone the sheet keeps strands to its rim.
    let (g, _, _) = prune(&c, &r, &vec![0; c.len()], &[Some(0)], &graph(&links), &p);
    assert!(leaves_on_the_plate(&g).len() > 1);
}

#[test]
fn of_two_rails_the_deeper_one_is_kept() {
    // A ladder along x: rail A (radius 0.2) at y = 0, rail B (radius
    // 0.15) at y = 0.1, rungs between them. Every cycle is short; the
    // skeleton must run along the deeper rail, whatever the rungs' order.
    let n = 20u32;
    let mut c: Vec<DVec3> = (0..n).map(|i| DVec3::new(i as f64 * 0.05, 0.0, 0.0)).collect();
    c.extend((0..n).map(|i| DVec3::new(i as f64 * 0.05, 0.1, 0.0)));
    let mut r = vec![0.2; n as usize];
    r.extend(vec![0.15; n as usize]);
    let mut links: Vec<[u32; 2]> = Vec::new();
    for i in 0..n - 1 {
        links.push([i, i + 1]);
        links.push([n + i, n + i + 1]);
    }
    for i in 0..n {
        links.push([i, n + i]);
    }
    let (g, target, _) = prune(&c, &r, &vec![0; c.len()], &[Some(0)], &graph(&links), &PruneParams::default());
    let used = linked(&g);
    // Its two end clusters may go as spurs (0.05 long beside a 0.2
    // radius). At an end, the last rung and the rail's end are two short
    // prongs of one fork, and the longer stays: B's end cluster may end
    // the skeleton, 0.1 off A's end, well inside its ball.
    assert!((1..n - 1).all(|i| used.contains(&i)), "rail A is whole: {:?}", g.links);
    assert!(used.iter().all(|&v| v <= n || v == 2 * n - 1), "nothing of rail B is left: {:?}", g.links);
    assert!((n + 1..2 * n - 1).all(|v| target[v as usize] < n), "rail B merged into rail A");
}

#[test]
fn a_short_spur_goes_and_a_long_limb_stays() {
    // A path 0..10 along x (radius 0.1) with a short spur at 5 (length
    // 0.1) and a long branch at 2 (length 1.0).
    let mut c: Vec<DVec3> = (0..10).map(|i| DVec3::new(i as f64 * 0.1, 0.0, 0.0)).collect();
    c.push(DVec3::new(0.5, 0.1, 0.0)); // 10: spur tip
    for k in 1..=5 {
        c.push(DVec3::new(0.2, -0.2 * k as f64, 0.0)); // 11..15: limb
    }
    let mut links: Vec<[u32; 2]> = (0..9).map(|i| [i, i + 1]).collect();
    links.push([5, 10]);
    links.push([2, 11]);
    for k in 11..15 {
        links.push([k, k + 1]);
    }
    let r = vec![0.1; c.len()];
    let (g, target, stats) = prune(&c, &r, &vec![0; c.len()], &[None], &graph(&links), &PruneParams::default());
    assert_eq!(stats.spur_clusters, 1);
    assert_eq!(target[10], 5);
    assert!(g.links.contains(&[14, 15]));
    assert!(!g.links.contains(&[5, 10]));
}

/// A body along x (radius 0.1) and, from its node 5, a limb along +y
/// (radius 0.05, 8 clusters 0.05 apart) ending in a fork of two prongs,
/// of `prong` and `prong + 1` clusters 0.028 apart.
fn limb_with_forked_end(prong: u32) -> (Vec<DVec3>, Vec<f64>, Vec<[u32; 2]>, u32, u32) {
    let mut c: Vec<DVec3> = (0..10).map(|i| DVec3::new(i as f64 * 0.1, 0.0, 0.0)).collect();
    let mut r = vec![0.1; c.len()];
    let mut links: Vec<[u32; 2]> = (0..9).map(|i| [i, i + 1]).collect();
    let limb0 = c.len() as u32;
    for k in 1..=8 {
        c.push(DVec3::new(0.5, 0.05 * k as f64, 0.0));
    }
    links.push([5, limb0]);
    for k in limb0..limb0 + 7 {
        links.push([k, k + 1]);
    }
    let fork = limb0 + 7;
    let mut tips = [0u32; 2];
    for (side, (dx, n)) in [(-0.02, prong), (0.02, prong + 1)].into_iter().enumerate() {
        let mut prev = fork;
        for k in 1..=n {
            let id = c.len() as u32;
            c.push(DVec3::new(0.5 + dx * k as f64, 0.4 + 0.02 * k as f64, 0.0));
            links.push([prev.min(id), prev.max(id)]);
            prev = id;
        }
        tips[side] = prev;
    }
    r.resize(c.len(), 0.05);
    (c, r, links, tips[0], tips[1])
}

#[test]
fn of_two_short_prongs_at_a_limbs_end_the_longer_stays() {
    // Both prongs are shorter than 1.5 fork radii. Cut together in one
    // round, the fork would become the limb's leaf and the next round
    // would eat the limb back to the body.
    let (c, r, links, short, long) = limb_with_forked_end(1);
    let (g, target, _) = prune(&c, &r, &vec![0; c.len()], &[None], &graph(&links), &PruneParams::default());
    let used = linked(&g);
    assert!(used.contains(&long), "the longer prong is the limb's end: {:?}", g.links);
    assert!(!used.contains(&short));
    assert_eq!(target[short as usize], 17, "the shorter prong goes into the fork");
    assert!((10..18).all(|v| used.contains(&v)), "the limb is whole");
}

#[test]
fn a_branch_shorter_than_the_floor_goes_whatever_its_radius() {
    // Prongs of 3 and 4 clusters (0.085 and 0.113 long) against a fork
    // radius of 0.05: long by the radius rule, short by a 0.25 floor
    // (the field's resolution, in the pipeline).
    let (c, r, links, short, long) = limb_with_forked_end(3);
    let leaves = |p: &PruneParams| {
        let (g, _, _) = prune(&c, &r, &vec![0; c.len()], &[None], &graph(&links), p);
        let used = linked(&g);
        (used.contains(&short), used.contains(&long))
    };
    assert_eq!(leaves(&PruneParams::default()), (true, true));
    assert_eq!(leaves(&PruneParams { min_length: 0.25, ..Default::default() }), (false, true));
}

#[test]
fn a_twig_long_for_its_width_stays_below_the_floor() {
    // The same prongs, 0.085 and 0.113 long, as tubes of radius 0.02: over
    // twice their width, twigs thinner than a 0.25 kernel that are still
    // limbs. Judged by the floor alone, the shorter would go.
    let (c, mut r, links, short, long) = limb_with_forked_end(3);
    for x in &mut r[18..] {
        *x = 0.02;
    }
    let leaves = |p: &PruneParams| {
        let (g, _, _) = prune(&c, &r, &vec![0; c.len()], &[None], &graph(&links), p);
        let used = linked(&g);
        (used.contains(&short), used.contains(&long))
    };
    let floor = PruneParams { min_length: 0.25, ..Default::default() };
    assert_eq!(leaves(&floor), (true, true));
    assert_eq!(leaves(&PruneParams { limb_aspect: 10.0, ..floor }), (false, true));
}

#[test]
fn a_long_strand_beside_a_limb_goes_and_the_limb_stays() {
    // A leg along −y (radius 0.07, clusters 0.03 apart) and, from its
    // node 10, a second strand running beside it 0.04 off for 0.3: far
    // longer than the spur length rule allows, but inside the leg.
    let mut c: Vec<DVec3> = (0..25).map(|i| DVec3::new(0.0, -0.03 * i as f64, 0.0)).collect();
    let mut links: Vec<[u32; 2]> = (0..24).map(|i| [i, i + 1]).collect();
    let first = c.len() as u32;
    for k in 1..=10 {
        c.push(DVec3::new(0.04, -0.3 - 0.03 * k as f64, 0.0));
    }
    links.push([10, first]);
    for k in first..first + 9 {
        links.push([k, k + 1]);
    }
    let r = vec![0.07; c.len()];
    let p = PruneParams { spur_factor: 1.5, ..Default::default() };
    let (g, target, stats) = prune(&c, &r, &vec![0; c.len()], &[None], &graph(&links), &p);
    assert_eq!(stats.spur_clusters, 10);
    assert!(target[first as usize..].iter().all(|&t| t == 10));
    assert!(g.links.contains(&[0, 1]) && g.links.contains(&[23, 24]), "the leg keeps both ends");
    // Off the leg (0.2 beside it), the same strand is a limb.
    for p in &mut c[first as usize..] {
        p.x = 0.2;
    }
    let (_, _, stats) = prune(&c, &r, &vec![0; c.len()], &[None], &graph(&links), &p);
    assert_eq!(stats.spur_clusters, 0);
}

/// A body along x (radius 0.2) and, `depth` below its node 5, a fork
/// (radius 0.08) linked straight to it, with two legs of 5 clusters.
fn body_with_fork(depth: f64) -> (Vec<DVec3>, Vec<f64>, ClusterGraph) {
    let mut c: Vec<DVec3> = (0..=10).map(|i| DVec3::new(0.1 * i as f64, 0.0, 0.0)).collect();
    let mut r = vec![0.2; c.len()];
    let mut links: Vec<[u32; 2]> = (0..10).map(|i| [i, i + 1]).collect();
    let fork = c.len() as u32;
    c.push(DVec3::new(0.5, -depth, 0.0));
    r.push(0.08);
    links.push([5, fork]);
    for z in [-1.0, 1.0] {
        let mut prev = fork;
        for k in 1..=5 {
            let id = c.len() as u32;
            c.push(DVec3::new(0.5, -depth - 0.1 * k as f64, 0.05 * z * k as f64));
            r.push(0.07);
            links.push([prev, id]);
            prev = id;
        }
    }
    (c, r, graph(&links))
}

#[test]
fn a_fork_just_below_the_body_goes_into_its_junction() {
    let (c, r, g) = body_with_fork(0.22);
    let (out, target, stats) = prune(&c, &r, &vec![0; c.len()], &[None], &g, &PruneParams::default());
    assert_eq!(stats.fork_clusters, 1);
    assert_eq!(target[11], 5);
    // Both legs now start at the body's node 5; nothing else changed.
    assert!(out.links.contains(&[5, 12]) && out.links.contains(&[5, 17]), "{:?}", out.links);
    assert_eq!(out.links.len(), g.links.len() - 1);
    assert!(out.links.iter().all(|l| !l.contains(&11)));
}

#[test]
fn a_fork_well_below_the_body_stays() {
    let (c, r, g) = body_with_fork(0.3);
    let (out, target, stats) = prune(&c, &r, &vec![0; c.len()], &[None], &g, &PruneParams::default());
    assert_eq!(stats.fork_clusters, 0);
    assert_eq!(target[11], 11);
    assert_eq!(out.links, g.links);
}

#[test]
fn a_small_cycle_is_broken_and_a_big_one_kept() {
    // A big ring (radius 1, tube radius 0.1) with a small square on it.
    let n = 40u32;
    let (mut c, mut links) = ring(n);
    c.push(c[0] + DVec3::new(0.0, 0.0, 0.1));
    c.push(c[1] + DVec3::new(0.0, 0.0, 0.1));
    links.push([0, n]);
    links.push([n, n + 1]);
    links.push([1, n + 1]);
    let r = vec![0.1; c.len()];
    let (g, _, stats) = prune(
        &c,
        &r,
        &vec![0; c.len()],
        &[None],
        &graph(&links),
        &PruneParams { spur_factor: 0.0, ..Default::default() },
    );
    assert_eq!(stats.cycle_links, 1);
    // One loop left: E − V + C over the used nodes (the square's
    // remnant may go as a spur beside the ring).
    let used = linked(&g);
    assert!(used.len() >= n as usize, "the ring is whole");
    assert_eq!(g.links.len(), used.len(), "one loop: as many links as nodes");
}
