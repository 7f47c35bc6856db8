//! A blocked, rayon-parallel dense Cholesky factorisation.
//!
//! Hand-written on purpose: nalgebra's Cholesky is unblocked and
//! single-threaded (minutes at 6k unknowns), and faer, which is fast, adds
//! minutes to a cold build on a 2-core CI machine. The dense solver is only
//! the small-mesh reference, so a simple blocked right-looking algorithm with
//! a 1×4 dot-product micro-kernel is enough.

use rayon::prelude::*;

/// Block width: the panel of `n × BLOCK` doubles should stay in cache.
const BLOCK: usize = 96;

/// A lower-triangular Cholesky factor `L` with `A = L Lᵀ`, row-major.
pub(crate) struct Cholesky {
    n: usize,
    l: Vec<f64>,
}

/// Four independent accumulators let the compiler keep several additions in
/// flight; a single running sum is latency-bound.
#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut s = [0.0f64; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for k in 0..4 {
            s[k] += x[k] * y[k];
        }
    }
    let mut t = (s[0] + s[1]) + (s[2] + s[3]);
    for (x, y) in ra.iter().zip(rb) {
        t += x * y;
    }
    t
}

impl Cholesky {
    /// Factors the symmetric positive definite matrix given row-major in `a`
    /// (only the lower triangle is read). Returns the failing pivot on
    /// breakdown.
    pub(crate) fn factor(mut a: Vec<f64>, n: usize) -> Result<Self, usize> {
        assert_eq!(a.len(), n * n);
        let mut panel = Vec::new();
        let mut kb = 0;
        while kb < n {
            let ke = (kb + BLOCK).min(n);
            let bw = ke - kb;
            // Diagonal block, unblocked.
            for j in kb..ke {
                let (rj_lo, _) = a.split_at(j * n + j);
                let rowj = &rj_lo[j * n + kb..];
                let d = a[j * n + j] - dot(rowj, rowj);
                if d <= 0.0 || !d.is_finite() {
                    return Err(j);
                }
                a[j * n + j] = d.sqrt();
                let ljj = a[j * n + j];
                for i in j + 1..ke {
                    let s = {
                        let ri = &a[i * n + kb..i * n + j];
                        let rj = &a[j * n + kb..j * n + j];
                        dot(ri, rj)
                    };
                    a[i * n + j] = (a[i * n + j] - s) / ljj;
                }
            }
            if ke == n {
                break;
            }
            // Panel: rows below the block solve against the block's factor.
            let (top, below) = a.split_at_mut(ke * n);
            let diag: Vec<f64> = (kb..ke).flat_map(|j| top[j * n + kb..j * n + ke].to_vec()).collect();
            below.par_chunks_mut(n).for_each(|row| {
                for j in 0..bw {
                    let s = dot(&row[kb..kb + j], &diag[j * bw..j * bw + j]);
                    row[kb + j] = (row[kb + j] - s) / diag[j * bw + j];
                }
            });
            // Trailing update A₂₂ −= L₂₁ L₂₁ᵀ on the lower triangle, from a
            // contiguous copy of the panel so rows can be updated in parallel.
            panel.clear();
            for row in below.chunks(n) {
                panel.extend_from_slice(&row[kb..ke]);
            }
            let panel = &panel;
            below.par_chunks_mut(n).enumerate().for_each(|(ii, row)| {
                let pi = &panel[ii * bw..(ii + 1) * bw];
                let mut jj = 0;
                while jj + 4 <= ii + 1 {
                    let mut s = [0.0f64; 4];
                    for (k, sk) in s.iter_mut().enumerate() {
                        *sk = dot(pi, &panel[(jj + k) * bw..(jj + k + 1) * bw]);
                    }
                    for k in 0..4 {
                        row[ke + jj + k] -= s[k];
                    }
                    jj += 4;
                }
                while jj <= ii {
                    row[ke + jj] -= dot(pi, &panel[jj * bw..(jj + 1) * bw]);
                    jj += 1;
                }
            });
            kb = ke;
        }
        Ok(Self { n, l: a })
    }

    /// Solves `A x = b` in place.
    pub(crate) fn solve_in_place(&self, b: &mut [f64]) {
        let n = self.n;
        let l = &self.l;
        for i in 0..n {
            let s = dot(&l[i * n..i * n + i], &b[..i]);
            b[i] = (b[i] - s) / l[i * n + i];
        }
        for i in (0..n).rev() {
            b[i] /= l[i * n + i];
            let xi = b[i];
            let row = &l[i * n..i * n + i];
            for (bp, lp) in b[..i].iter_mut().zip(row) {
                *bp -= lp * xi;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn factors_and_solves_an_spd_matrix_across_block_boundaries() {
        // n spans several blocks so the panel and trailing paths are exercised.
        let n = 2 * BLOCK + 37;
        let mut a = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                let d = (i as f64 - j as f64) / 7.0;
                a[i * n + j] = (-d * d).exp();
            }
            a[i * n + i] += 0.5;
        }
        let x_true: Vec<f64> = (0..n).map(|i| ((i * 37 % 11) as f64) - 5.0).collect();
        let mut b: Vec<f64> = (0..n).map(|i| (0..n).map(|j| a[i * n + j] * x_true[j]).sum()).collect();
        let ch = Cholesky::factor(a, n).expect("SPD");
        ch.solve_in_place(&mut b);
        for (x, t) in b.iter().zip(&x_true) {
            assert!((x - t).abs() < 1e-9, "{x} vs {t}");
        }
    }

    #[test]
    fn reports_the_pivot_of_an_indefinite_matrix() {
        let a = vec![1.0, 2.0, 2.0, 1.0];
        assert_eq!(Cholesky::factor(a, 2).err(), Some(1));
    }
}
