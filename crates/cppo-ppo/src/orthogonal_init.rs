//! Orthogonal weight initialisation, as `torch.nn.init.orthogonal_`.

use rand::Rng;
use rand_distr::StandardNormal;

/// Fills the row-major `rows × cols` matrix `out` with a (semi-)orthogonal matrix times `gain`.
///
/// Like PyTorch: draw a standard-normal matrix, take the Q factor of its QR decomposition with
/// the sign convention `diag(R) > 0` (transposing first when `rows < cols`), scale by `gain`.
/// The QR is modified Gram–Schmidt in f64, whose R has a positive diagonal by construction.
pub fn orthogonal<R: Rng + ?Sized>(
    rng: &mut R,
    rows: usize,
    cols: usize,
    gain: f64,
    out: &mut [f32],
) {
    assert_eq!(
        out.len(),
        rows * cols,
        "orthogonal: buffer does not match shape"
    );
    if rows == 0 || cols == 0 {
        return;
    }
    let draws: Vec<f64> = (0..rows * cols)
        .map(|_| rng.sample::<f64, _>(StandardNormal))
        .collect();
    // Work on a tall matrix `tall_rows × tall_cols` (tall_rows >= tall_cols) stored by column.
    let transpose = rows < cols;
    let (tall_rows, tall_cols) = if transpose {
        (cols, rows)
    } else {
        (rows, cols)
    };
    // Element (i, j) of the drawn rows×cols matrix is draws[i*cols + j]; column j of the tall
    // matrix is column j of the drawn matrix, or row j when transposed.
    let mut columns: Vec<Vec<f64>> = (0..tall_cols)
        .map(|j| {
            (0..tall_rows)
                .map(|i| {
                    if transpose {
                        draws[j * cols + i]
                    } else {
                        draws[i * cols + j]
                    }
                })
                .collect()
        })
        .collect();
    for j in 0..tall_cols {
        let (done, rest) = columns.split_at_mut(j);
        let v = &mut rest[0];
        for q in done.iter() {
            let dot: f64 = q.iter().zip(v.iter()).map(|(a, b)| a * b).sum();
            v.iter_mut().zip(q).for_each(|(x, &qi)| *x -= dot * qi);
        }
        let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        // A standard-normal draw is rank-deficient with probability zero; guard anyway.
        let inv = if norm > 0.0 { 1.0 / norm } else { 0.0 };
        v.iter_mut().for_each(|x| *x *= inv);
    }
    for i in 0..rows {
        for j in 0..cols {
            let q = if transpose {
                columns[i][j]
            } else {
                columns[j][i]
            };
            out[i * cols + j] = (q * gain) as f32;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn gram(m: &[f32], rows: usize, cols: usize, by_rows: bool) -> Vec<f64> {
        let n = if by_rows { rows } else { cols };
        let len = if by_rows { cols } else { rows };
        let at = |v: usize, t: usize| {
            if by_rows {
                m[v * cols + t] as f64
            } else {
                m[t * cols + v] as f64
            }
        };
        let mut g = vec![0.0; n * n];
        for a in 0..n {
            for b in 0..n {
                g[a * n + b] = (0..len).map(|t| at(a, t) * at(b, t)).sum();
            }
        }
        g
    }

    #[test]
    fn tall_and_wide_matrices_are_orthogonal_times_gain() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
        for &(rows, cols, gain) in &[
            (128usize, 105usize, 2f64.sqrt()),
            (5, 128, 0.01),
            (1, 64, 1.0),
        ] {
            let mut w = vec![0.0f32; rows * cols];
            orthogonal(&mut rng, rows, cols, gain, &mut w);
            // Orthonormal along the shorter dimension.
            let by_rows = rows <= cols;
            let g = gram(&w, rows, cols, by_rows);
            let n = rows.min(cols);
            for a in 0..n {
                for b in 0..n {
                    let expect = if a == b { gain * gain } else { 0.0 };
                    assert!((g[a * n + b] - expect).abs() < 1e-5 * (1.0 + gain * gain));
                }
            }
        }
    }
}
