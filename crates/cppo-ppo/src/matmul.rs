//! Single-threaded f32 matrix product, the only linear-algebra kernel the MLP needs.
//!
//! Matrices are described by a slice and (row stride, column stride) in elements
//! ([`MatRef`], `mat_ref.rs`), so a transposed operand costs nothing. The backend is
//! `matrixmultiply` (default; measured as fast as `gemm` at minibatch 64 and faster at 512,
//! see docs/PPO.md) or `gemm` (cargo feature `gemm`). Both run on the calling thread only (no
//! `threading` / `rayon` features), so the trainer alone decides parallelism and results do
//! not depend on any thread pool.
//! Products with a dimension of at most [`SKINNY`] (the output layers and their gradients)
//! bypass the backend for the loops of `skinny_matmul.rs`.

use crate::mat_ref::MatRef;
use crate::skinny_matmul::{self, SKINNY};

/// `c[m×n] = (accumulate ? c : 0) + a[m×k] · b[k×n]`, with `c` row-major (row stride `n`).
///
/// Panics only on a programming error (a buffer too small for the stated shape), never on data.
pub(crate) fn matmul(
    m: usize,
    n: usize,
    k: usize,
    a: MatRef<'_>,
    b: MatRef<'_>,
    c: &mut [f32],
    accumulate: bool,
) {
    if m == 0 || n == 0 {
        return;
    }
    assert!(c.len() >= m * n, "matmul: output buffer too small");
    if k == 0 {
        if !accumulate {
            c[..m * n].fill(0.0);
        }
        return;
    }
    a.check(m, k, "a");
    b.check(k, n, "b");
    let c = &mut c[..m * n];
    if n <= SKINNY && a.col_stride == 1 && b.row_stride == 1 {
        skinny_matmul::dot_products(m, n, k, a, b, c, accumulate);
    } else if m <= SKINNY && b.col_stride == 1 {
        skinny_matmul::row_updates(m, n, k, a, b, c, accumulate);
    } else {
        backend::matmul(m, n, k, a, b, c, accumulate);
    }
}

#[cfg(feature = "gemm")]
mod backend {
    use super::MatRef;

    pub(super) fn matmul(
        m: usize,
        n: usize,
        k: usize,
        a: MatRef<'_>,
        b: MatRef<'_>,
        c: &mut [f32],
        accumulate: bool,
    ) {
        // SAFETY: the caller checked that every addressed element of a, b and c lies inside its
        // slice; c is borrowed mutably so it cannot alias a or b.
        unsafe {
            gemm::gemm(
                m,
                n,
                k,
                c.as_mut_ptr(),
                1,
                n as isize,
                accumulate,
                a.data.as_ptr(),
                a.col_stride as isize,
                a.row_stride as isize,
                b.data.as_ptr(),
                b.col_stride as isize,
                b.row_stride as isize,
                1.0,
                1.0,
                false,
                false,
                false,
                gemm::Parallelism::None,
            );
        }
    }
}

#[cfg(not(feature = "gemm"))]
mod backend {
    use super::MatRef;

    pub(super) fn matmul(
        m: usize,
        n: usize,
        k: usize,
        a: MatRef<'_>,
        b: MatRef<'_>,
        c: &mut [f32],
        accumulate: bool,
    ) {
        let beta = if accumulate { 1.0 } else { 0.0 };
        // SAFETY: the caller checked that every addressed element of a, b and c lies inside its
        // slice; c is borrowed mutably so it cannot alias a or b.
        unsafe {
            matrixmultiply::sgemm(
                m,
                k,
                n,
                1.0,
                a.data.as_ptr(),
                a.row_stride as isize,
                a.col_stride as isize,
                b.data.as_ptr(),
                b.row_stride as isize,
                b.col_stride as isize,
                beta,
                c.as_mut_ptr(),
                n as isize,
                1,
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn naive(m: usize, n: usize, k: usize, a: MatRef<'_>, b: MatRef<'_>) -> Vec<f32> {
        let mut c = vec![0.0f32; m * n];
        for i in 0..m {
            for j in 0..n {
                let mut s = 0.0f64;
                for p in 0..k {
                    s += a.data[i * a.row_stride + p * a.col_stride] as f64
                        * b.data[p * b.row_stride + j * b.col_stride] as f64;
                }
                c[i * n + j] = s as f32;
            }
        }
        c
    }

    #[test]
    fn matches_naive_product_with_transposes_and_accumulation() {
        let (m, n, k) = (7, 5, 11);
        let a: Vec<f32> = (0..m * k)
            .map(|i| ((i * 37 % 19) as f32 - 9.0) * 0.1)
            .collect();
        let b: Vec<f32> = (0..k * n)
            .map(|i| ((i * 23 % 17) as f32 - 8.0) * 0.1)
            .collect();
        // a as row-major m×k, b given transposed (stored n×k row-major).
        let mut bt = vec![0.0f32; n * k];
        for p in 0..k {
            for j in 0..n {
                bt[j * k + p] = b[p * n + j];
            }
        }
        let expect = naive(m, n, k, MatRef::row_major(&a, k), MatRef::row_major(&b, n));
        let mut c = vec![1.0f32; m * n];
        matmul(
            m,
            n,
            k,
            MatRef::row_major(&a, k),
            MatRef::transposed(&bt, k),
            &mut c,
            false,
        );
        for (x, y) in c.iter().zip(&expect) {
            assert!((x - y).abs() < 1e-5, "{x} vs {y}");
        }
        matmul(
            m,
            n,
            k,
            MatRef::row_major(&a, k),
            MatRef::row_major(&b, n),
            &mut c,
            true,
        );
        for (x, y) in c.iter().zip(&expect) {
            assert!((x - 2.0 * y).abs() < 1e-5, "{x} vs {}", 2.0 * y);
        }
    }
}
