//! Marching squares: the iso-lines of a sampled grid as polylines.
//!
//! Segments are chained into polylines (rather than drawn one per cell) so
//! that a dash pattern runs along the whole line instead of restarting in
//! every cell, where it would look solid.

use std::collections::HashMap;

/// A chain of points in grid coordinates (`x` = column, `y` = row, sample
/// `(i, j)` at `(i, j)`).
#[derive(Clone, Debug, PartialEq)]
pub struct Polyline {
    /// The points, in order.
    pub points: Vec<[f64; 2]>,
    /// Whether the last point joins the first.
    pub closed: bool,
}

/// The lines where the row-major `width` × `height` grid `values` crosses
/// `iso`. A cell with a non-finite corner has no line (the field is
/// undefined there); a saddle cell is split by its centre's mean value.
pub fn iso_lines(values: &[f64], width: usize, height: usize, iso: f64) -> Vec<Polyline> {
    assert_eq!(values.len(), width * height, "grid size");
    let v = |i: usize, j: usize| values[j * width + i];
    // A crossing is named by its grid edge: 2·(sample index) for the edge to
    // the right of the sample, +1 for the edge below it. Two cells sharing
    // an edge thus name its crossing alike, which is what chains them.
    let mut at: HashMap<usize, [f64; 2]> = HashMap::new();
    let mut links: HashMap<usize, Vec<usize>> = HashMap::new();
    let mut crossing = |i0: usize, j0: usize, i1: usize, j1: usize| -> usize {
        let id = 2 * (j0 * width + i0) + usize::from(j1 != j0);
        at.entry(id).or_insert_with(|| {
            let (a, b) = (v(i0, j0), v(i1, j1));
            let t = ((iso - a) / (b - a)).clamp(0.0, 1.0);
            [i0 as f64 + t * (i1 as f64 - i0 as f64), j0 as f64 + t * (j1 as f64 - j0 as f64)]
        });
        id
    };
    for j in 0..height.saturating_sub(1) {
        for i in 0..width.saturating_sub(1) {
            let c = [v(i, j), v(i + 1, j), v(i + 1, j + 1), v(i, j + 1)];
            if c.iter().any(|x| !x.is_finite()) {
                continue;
            }
            let above = c.map(|x| x > iso);
            let case = above.iter().enumerate().fold(0u8, |s, (k, &a)| s | (u8::from(a) << k));
            if case == 0 || case == 15 {
                continue;
            }
            // Edges: 0 top (c0-c1), 1 right (c1-c2), 2 bottom (c3-c2), 3 left (c0-c3).
            let mut edge = |e: usize| match e {
                0 => crossing(i, j, i + 1, j),
                1 => crossing(i + 1, j, i + 1, j + 1),
                2 => crossing(i, j + 1, i + 1, j + 1),
                _ => crossing(i, j, i, j + 1),
            };
            let pairs: Vec<[usize; 2]> = match case {
                5 | 10 => {
                    let centre_above = c.iter().sum::<f64>() / 4.0 > iso;
                    // Isolate the corners that are not joined through the centre.
                    if (case == 5) == centre_above {
                        vec![[0, 1], [2, 3]]
                    } else {
                        vec![[3, 0], [1, 2]]
                    }
                }
                _ => {
                    // Edge e joins corners e and e + 1 (mod 4).
                    let crossed: Vec<usize> = (0..4).filter(|&e| above[e] != above[(e + 1) % 4]).collect();
                    vec![[crossed[0], crossed[1]]]
                }
            };
            for [a, b] in pairs {
                let (a, b) = (edge(a), edge(b));
                if a != b {
                    links.entry(a).or_default().push(b);
                    links.entry(b).or_default().push(a);
                }
            }
        }
    }
    chain(&at, &mut links)
}

fn chain(at: &HashMap<usize, [f64; 2]>, links: &mut HashMap<usize, Vec<usize>>) -> Vec<Polyline> {
    let mut out = Vec::new();
    // Sorted starts keep the output independent of hash order.
    let mut ids: Vec<usize> = links.keys().copied().collect();
    ids.sort_unstable();
    let ends: Vec<usize> = ids.iter().copied().filter(|id| links[id].len() == 1).collect();
    for start in ends.into_iter().chain(ids) {
        while links.get(&start).is_some_and(|l| !l.is_empty()) {
            let mut points = vec![at[&start]];
            let mut cur = start;
            while let Some(next) = links.get_mut(&cur).and_then(|l| l.pop()) {
                if let Some(back) = links.get_mut(&next) {
                    if let Some(k) = back.iter().position(|&x| x == cur) {
                        back.swap_remove(k);
                    }
                }
                points.push(at[&next]);
                cur = next;
                if cur == start {
                    break;
                }
            }
            let closed = points.len() > 2 && cur == start;
            if closed {
                points.pop();
            }
            out.push(Polyline { points, closed });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(w: usize, h: usize, f: impl Fn(f64, f64) -> f64) -> Vec<f64> {
        (0..h).flat_map(|j| (0..w).map(move |i| (i, j))).map(|(i, j)| f(i as f64, j as f64)).collect()
    }

    #[test]
    fn circle_is_one_closed_line_on_the_radius() {
        let g = grid(41, 41, |x, y| 15.0 - ((x - 20.0).powi(2) + (y - 20.0).powi(2)).sqrt());
        let lines = iso_lines(&g, 41, 41, 0.0);
        assert_eq!(lines.len(), 1);
        assert!(lines[0].closed);
        assert!(lines[0].points.len() > 60);
        for p in &lines[0].points {
            let r = ((p[0] - 20.0).powi(2) + (p[1] - 20.0).powi(2)).sqrt();
            assert!((r - 15.0).abs() < 0.1, "{r}");
        }
    }

    #[test]
    fn open_line_and_holes() {
        // A straight front x = 10.5 crosses the whole grid: one open line.
        let g = grid(20, 10, |x, _| x - 10.5);
        let lines = iso_lines(&g, 20, 10, 0.0);
        assert_eq!(lines.len(), 1);
        assert!(!lines[0].closed);
        assert_eq!(lines[0].points.len(), 10);
        // Undefined samples end the line instead of bending it.
        let mut g = g;
        g[5 * 20 + 10] = f64::NEG_INFINITY;
        assert_eq!(iso_lines(&g, 20, 10, 0.0).len(), 2);
        assert!(iso_lines(&[1.0; 4], 2, 2, 0.0).is_empty());
    }

    #[test]
    fn saddles_give_two_segments() {
        let lines = iso_lines(&[1.0, -1.0, 1.0, -1.0], 2, 2, 0.0);
        assert_eq!(lines.len(), 1, "a plain crossing");
        let lines = iso_lines(&[1.0, -1.0, -1.0, 1.0], 2, 2, 0.0);
        assert_eq!(lines.len(), 2);
    }
}
