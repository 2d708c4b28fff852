//! Least-squares smoothing of resampled logged poses (Whittaker–Eilers smoother).
//!
//! For samples `y_0..y_{n-1}` at a fixed timestep, the smoothed series `z` minimises
//! `sum (z_i - y_i)^2 + lambda * sum (z_{i-1} - 2 z_i + z_{i+1})^2`, a penalty on
//! acceleration. The normal equations `(I + lambda D^T D) z = y`, with `D` the second
//! difference operator, are a symmetric positive-definite pentadiagonal system; faer's
//! sparse Cholesky solves it in O(n) for x, y and the unwrapped yaw at once. Motion capture
//! and odometry noise is white at the sample rate, while a pushed object's motion is slow,
//! so the penalty removes most of the noise and little of the motion.

use faer::sparse::{SparseColMat, Triplet};
use faer::{Mat, Side, linalg::solvers::Solve};

use crate::error::{Error, Result};

/// Long series are smoothed in overlapping blocks of this many samples, all solved with
/// one factorisation: the smoother's influence decays within a few `lambda^(1/4)` samples,
/// so with [`MARGIN`] samples of overlap the seams agree with the global solution to
/// rounding (checked by a test), and an hour-long log costs one small factorisation.
const BLOCK: usize = 4096;
/// Samples discarded at each inner block edge.
const MARGIN: usize = 128;
/// Lambda above which the blocks would be too short for the smoother's reach.
const MAX_BLOCKED_LAMBDA: f64 = 1e4;

type Factor = faer::sparse::linalg::solvers::Llt<usize, f64>;

/// Smooths each column of `series` (rows = samples) in place with weight `lambda`
/// (in units of samples^4; 0 leaves the series unchanged).
pub(crate) fn whittaker(series: &mut [[f64; 3]], lambda: f64) -> Result<()> {
    let n = series.len();
    if lambda <= 0.0 || n < 3 {
        return Ok(());
    }
    if n <= BLOCK || lambda > MAX_BLOCKED_LAMBDA {
        let f = factor(n, lambda)?;
        let z = solve(&f, series);
        return store(series, 0, &z, 0..n);
    }
    let f = factor(BLOCK, lambda)?;
    let raw = series.to_vec();
    let mut done = 0;
    while done < n {
        // Every block is full length; the last one is aligned to the end.
        let start = done.saturating_sub(MARGIN).min(n - BLOCK);
        let end = start + BLOCK;
        let z = solve(&f, &raw[start..end]);
        let keep_to = if end == n { n } else { end - MARGIN };
        store(series, start, &z, done..keep_to)?;
        done = keep_to;
    }
    Ok(())
}

fn factor(n: usize, lambda: f64) -> Result<Factor> {
    // Lower triangle of I + lambda D^T D. Row i of D is (1, -2, 1) at columns i..i+2.
    let mut diag = vec![1.0; n];
    let mut off1 = vec![0.0; n - 1];
    let mut off2 = vec![0.0; n - 2];
    let c = [1.0, -2.0, 1.0];
    for i in 0..n - 2 {
        for a in 0..3 {
            diag[i + a] += lambda * c[a] * c[a];
            for b in a + 1..3 {
                let v = lambda * c[a] * c[b];
                if b - a == 1 {
                    off1[i + a] += v;
                } else {
                    off2[i + a] += v;
                }
            }
        }
    }
    let mut triplets = Vec::with_capacity(3 * n);
    for (i, d) in diag.iter().enumerate() {
        triplets.push(Triplet::new(i, i, *d));
    }
    for (i, v) in off1.iter().enumerate() {
        triplets.push(Triplet::new(i + 1, i, *v));
    }
    for (i, v) in off2.iter().enumerate() {
        triplets.push(Triplet::new(i + 2, i, *v));
    }
    let fail = || Error::Smoothing { samples: n };
    let a =
        SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &triplets).map_err(|_| fail())?;
    a.sp_cholesky(Side::Lower).map_err(|_| fail())
}

fn solve(f: &Factor, rows: &[[f64; 3]]) -> Mat<f64> {
    let rhs = Mat::<f64>::from_fn(rows.len(), 3, |i, j| rows[i][j]);
    f.solve(&rhs)
}

fn store(
    series: &mut [[f64; 3]],
    offset: usize,
    z: &Mat<f64>,
    range: std::ops::Range<usize>,
) -> Result<()> {
    for i in range {
        for j in 0..3 {
            let v = z[(i - offset, j)];
            if !v.is_finite() {
                return Err(Error::Smoothing {
                    samples: series.len(),
                });
            }
            series[i][j] = v;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blocks_agree_with_the_global_solution() {
        let n = 3 * BLOCK + 1234;
        let mut s: u64 = 99;
        let mut series: Vec<[f64; 3]> = (0..n)
            .map(|i| {
                s = s.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
                let noise = (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
                let t = i as f64 * 0.1;
                [t.sin() + 0.01 * noise, 0.001 * t * t, noise]
            })
            .collect();
        let global = {
            let f = factor(n, 4.0).unwrap();
            solve(&f, &series)
        };
        whittaker(&mut series, 4.0).unwrap();
        let worst = (0..n)
            .flat_map(|i| (0..3).map(move |j| (i, j)))
            .map(|(i, j)| (series[i][j] - global[(i, j)]).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-12, "largest seam error {worst}");
    }

    #[test]
    fn preserves_lines_and_reduces_noise() {
        // A straight line is in the null space of the penalty: unchanged.
        let mut line: Vec<[f64; 3]> = (0..50)
            .map(|i| [0.1 * f64::from(i), -0.05 * f64::from(i), 2.0])
            .collect();
        let orig = line.clone();
        whittaker(&mut line, 50.0).unwrap();
        for (a, b) in line.iter().zip(&orig) {
            for j in 0..3 {
                assert!((a[j] - b[j]).abs() < 1e-9, "{a:?} {b:?}");
            }
        }
        // Deterministic pseudo-noise on a parabola: the error drops.
        let truth: Vec<[f64; 3]> = (0..200)
            .map(|i| {
                let t = f64::from(i) * 0.05;
                [0.1 * t * t, t.sin(), 0.3 * t]
            })
            .collect();
        let mut noisy = truth.clone();
        let mut s: u64 = 12345;
        for row in &mut noisy {
            for v in row.iter_mut() {
                s = s.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
                *v += ((s >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.02;
            }
        }
        let rms = |a: &[[f64; 3]]| {
            (a.iter()
                .zip(&truth)
                .map(|(p, q)| (0..3).map(|j| (p[j] - q[j]).powi(2)).sum::<f64>())
                .sum::<f64>()
                / a.len() as f64)
                .sqrt()
        };
        let before = rms(&noisy);
        whittaker(&mut noisy, 20.0).unwrap();
        let after = rms(&noisy);
        assert!(after < 0.5 * before, "before {before}, after {after}");
    }
}
