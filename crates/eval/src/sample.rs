//! Seeded, area-weighted random points on a mesh's surface.

use glam::DVec3;
use rbfskel_mesh::TriMesh;

/// The number of surface samples the paper's Appendix B uses ("more than
/// 20,000").
pub const DEFAULT_SAMPLES: usize = 20_000;

/// SplitMix64 (Steele, Lea & Flood 2014): tiny, fast, and good enough for
/// sampling; written here so that results are reproducible from the seed
/// alone, whatever version of a random-number crate is around.
#[derive(Clone, Debug)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// A generator starting from `seed`.
    pub fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)`, from the top 53 bits.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

/// `n` points uniformly distributed over the surface: a triangle is chosen
/// with probability proportional to its area, then a point uniformly inside
/// it. The same mesh, `n` and `seed` always give the same points.
pub fn sample_surface(mesh: &TriMesh, n: usize, seed: u64) -> Vec<DVec3> {
    let pos = mesh.positions();
    let tris = mesh.triangles();
    let mut cumulative = Vec::with_capacity(tris.len());
    let mut total = 0.0;
    for t in tris {
        let [a, b, c] = t.map(|v| pos[v as usize]);
        total += 0.5 * (b - a).cross(c - a).length();
        cumulative.push(total);
    }
    let mut rng = SplitMix64::new(seed);
    (0..n)
        .map(|_| {
            let u = rng.next_f64() * total;
            let i = cumulative.partition_point(|&c| c <= u).min(tris.len() - 1);
            let [a, b, c] = tris[i].map(|v| pos[v as usize]);
            // The square root makes the density uniform over the triangle
            // rather than bunched at vertex `a`.
            let s = rng.next_f64().sqrt();
            let r2 = rng.next_f64();
            a * (1.0 - s) + b * (s * (1.0 - r2)) + c * (s * r2)
        })
        .collect()
}
