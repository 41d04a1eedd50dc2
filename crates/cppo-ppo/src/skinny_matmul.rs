//! Matrix products with one dimension of at most [`SKINNY`]: the networks' output layers (5
//! logits, 1 value) and their gradients. A blocked GEMM pads such a product to its full tile
//! and packs both operands on every call, so these products took 40 % of a chunk's
//! matrix-product time for 2 % of its floating-point work (docs/PERFORMANCE.md §7); written out
//! as dot products or row updates they run several times faster.
//!
//! Every element is summed in a fixed order that does not depend on the vector width: a row
//! update adds `a(i, p) · b(p, ·)` for p = 0, 1, … in turn, and a dot product keeps 16 partial
//! sums (element p goes to sum p mod 16) reduced in a fixed tree. Rust never fuses a multiply
//! and an add on its own, so the AVX2 build of the same loops (chosen at run time) gives the
//! same bits as the portable one (tested below).

// The kernels index several fixed-size arrays in lock-step over lanes, rows and columns;
// index loops say that more plainly than zipped iterators.
#![allow(clippy::needless_range_loop)]

use crate::mat_ref::MatRef;

/// The largest dimension handled here.
pub(crate) const SKINNY: usize = 8;

/// Lanes of a dot product's partial sums and of a row update's column blocks.
const LANES: usize = 8;

/// Evaluates `$body` with `N` = `$n` (1 ..= SKINNY) and `R`, the rows done at once, as
/// constants: R · N partial sums keep several independent additions in flight (the one table
/// of this choice, for both builds of the kernels).
macro_rules! with_rows_and_columns {
    ($n:expr, |$r:ident, $c:ident| $body:expr) => {
        match $n {
            1 => with_rows_and_columns!(@ $r = 8, $c = 1, $body),
            2 => with_rows_and_columns!(@ $r = 4, $c = 2, $body),
            3 => with_rows_and_columns!(@ $r = 2, $c = 3, $body),
            4 => with_rows_and_columns!(@ $r = 2, $c = 4, $body),
            5 => with_rows_and_columns!(@ $r = 1, $c = 5, $body),
            6 => with_rows_and_columns!(@ $r = 1, $c = 6, $body),
            7 => with_rows_and_columns!(@ $r = 1, $c = 7, $body),
            8 => with_rows_and_columns!(@ $r = 1, $c = 8, $body),
            n => unreachable!("dot_products: n = {n} > SKINNY"),
        }
    };
    (@ $r:ident = $rv:literal, $c:ident = $cv:literal, $body:expr) => {{
        const $r: usize = $rv;
        const $c: usize = $cv;
        $body
    }};
}

/// Evaluates `$body` with `M` = `$m` (1 ..= SKINNY) as a constant.
macro_rules! with_rows {
    ($m:expr, |$r:ident| $body:expr) => {
        match $m {
            1 => with_rows!(@ $r = 1, $body),
            2 => with_rows!(@ $r = 2, $body),
            3 => with_rows!(@ $r = 3, $body),
            4 => with_rows!(@ $r = 4, $body),
            5 => with_rows!(@ $r = 5, $body),
            6 => with_rows!(@ $r = 6, $body),
            7 => with_rows!(@ $r = 7, $body),
            8 => with_rows!(@ $r = 8, $body),
            m => unreachable!("row_updates: m = {m} > SKINNY"),
        }
    };
    (@ $r:ident = $rv:literal, $body:expr) => {{
        const $r: usize = $rv;
        $body
    }};
}

/// `c[i][j] = (accumulate ? c[i][j] : 0) + Σ_p a[i][p] · b[p][j]` for `n ≤ SKINNY`, where the
/// rows of `a` and the columns of `b` are contiguous (`a.col_stride == 1`, `b.row_stride ==
/// 1`): each element is one dot product.
pub(crate) fn dot_products(
    m: usize,
    n: usize,
    k: usize,
    a: MatRef<'_>,
    b: MatRef<'_>,
    c: &mut [f32],
    accumulate: bool,
) {
    debug_assert!(a.col_stride == 1 && b.row_stride == 1 && n <= SKINNY);
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2 (checked above).
        unsafe { dot_products_avx2(m, n, k, a, b, c, accumulate) };
        return;
    }
    dot_products_generic(m, n, k, a, b, c, accumulate);
}

/// `c[i][·] = (accumulate ? c[i][·] : 0) + Σ_p a(i, p) · b[p][·]` for `m ≤ SKINNY`, where the
/// rows of `b` are contiguous (`b.col_stride == 1`): every output row's block is built in
/// registers at once from scaled blocks of `b`'s rows, so `b` is read once.
pub(crate) fn row_updates(
    m: usize,
    n: usize,
    k: usize,
    a: MatRef<'_>,
    b: MatRef<'_>,
    c: &mut [f32],
    accumulate: bool,
) {
    debug_assert!(b.col_stride == 1 && m <= SKINNY);
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2 (checked above).
        unsafe { row_updates_avx2(m, n, k, a, b, c, accumulate) };
        return;
    }
    row_updates_generic(m, n, k, a, b, c, accumulate);
}

// The kernels take their small dimension as a constant so that the partial sums live in
// registers, and keep several independent sums going at once: one dot product is a chain of
// dependent additions that would otherwise wait on each other.

#[inline(always)]
fn dot_products_generic(
    m: usize,
    n: usize,
    k: usize,
    a: MatRef<'_>,
    b: MatRef<'_>,
    c: &mut [f32],
    accumulate: bool,
) {
    let run = Dots {
        k,
        a,
        b,
        accumulate,
    };
    with_rows_and_columns!(n, |R, N| run.rows::<R, N>(m, c))
}

/// The operands of [`dot_products`].
#[derive(Clone, Copy)]
struct Dots<'a> {
    k: usize,
    a: MatRef<'a>,
    b: MatRef<'a>,
    accumulate: bool,
}

impl Dots<'_> {
    /// All rows, `R` at a time (the last few one at a time), each against the `N` columns.
    #[inline(always)]
    fn rows<const R: usize, const N: usize>(self, m: usize, c: &mut [f32]) {
        let mut i = 0;
        while i + R <= m {
            self.block::<R, N>(i, c);
            i += R;
        }
        while i < m {
            self.block::<1, N>(i, c);
            i += 1;
        }
    }

    /// Rows `i0 .. i0 + R`: element p of a dot product goes to partial sum p mod LANES, and
    /// the partial sums are added in a fixed tree.
    #[inline(always)]
    fn block<const R: usize, const N: usize>(self, i0: usize, c: &mut [f32]) {
        let (k, a, b) = (self.k, self.a, self.b);
        let rows: [&[f32]; R] = std::array::from_fn(|r| &a.data[(i0 + r) * a.row_stride..][..k]);
        let cols: [&[f32]; N] = std::array::from_fn(|j| &b.data[j * b.col_stride..][..k]);
        let mut acc = [[[0.0f32; LANES]; N]; R];
        let full = k / LANES * LANES;
        for p in (0..full).step_by(LANES) {
            let x: [[f32; LANES]; R] = std::array::from_fn(|r| lanes(rows[r], p));
            for j in 0..N {
                let y = lanes(cols[j], p);
                for r in 0..R {
                    for l in 0..LANES {
                        acc[r][j][l] += x[r][l] * y[l];
                    }
                }
            }
        }
        for r in 0..R {
            for j in 0..N {
                let d = finish_dot(acc[r][j], &rows[r][full..], &cols[j][full..]);
                let out = &mut c[(i0 + r) * N + j];
                *out = if self.accumulate { *out + d } else { d };
            }
        }
    }
}

/// A dot product's end: the last `k mod LANES` terms into the first partial sums, then the
/// partial sums added in a fixed tree (4 + 4, 2 + 2, 1 + 1).
#[inline(always)]
fn finish_dot(mut sums: [f32; LANES], x_tail: &[f32], y_tail: &[f32]) -> f32 {
    for (l, (&u, &v)) in x_tail.iter().zip(y_tail).enumerate() {
        sums[l] += u * v;
    }
    let mut width = LANES / 2;
    while width > 0 {
        for l in 0..width {
            sums[l] += sums[l + width];
        }
        width /= 2;
    }
    sums[0]
}

/// `x[p .. p + LANES]` as an array (one bounds check, then a plain vector load).
#[inline(always)]
fn lanes(x: &[f32], p: usize) -> [f32; LANES] {
    x[p..p + LANES].try_into().expect("LANES elements")
}

#[inline(always)]
fn row_updates_generic(
    m: usize,
    n: usize,
    k: usize,
    a: MatRef<'_>,
    b: MatRef<'_>,
    c: &mut [f32],
    accumulate: bool,
) {
    let run = RowUpdates {
        n,
        k,
        a,
        b,
        accumulate,
    };
    with_rows!(m, |M| run.blocks::<M>(0, c))
}

/// The operands of [`row_updates`].
#[derive(Clone, Copy)]
struct RowUpdates<'a> {
    n: usize,
    k: usize,
    a: MatRef<'a>,
    b: MatRef<'a>,
    accumulate: bool,
}

impl RowUpdates<'_> {
    /// Output rows `i0 .. i0 + M`: each element starts from `c` (or 0) and adds
    /// `a(i, p) · b[p][j]` for p = 0, 1, … in turn.
    #[inline(always)]
    fn blocks<const M: usize>(self, i0: usize, c: &mut [f32]) {
        let (n, k, a, b) = (self.n, self.k, self.a, self.b);
        let a_at = |i: usize, p: usize| a.data[(i0 + i) * a.row_stride + p * a.col_stride];
        let full = n / LANES * LANES;
        for j in (0..full).step_by(LANES) {
            let mut acc: [[f32; LANES]; M] = if self.accumulate {
                std::array::from_fn(|i| lanes(&c[(i0 + i) * n..], j))
            } else {
                [[0.0; LANES]; M]
            };
            for p in 0..k {
                let y = lanes(&b.data[p * b.row_stride..], j);
                for i in 0..M {
                    let s = a_at(i, p);
                    for l in 0..LANES {
                        acc[i][l] += s * y[l];
                    }
                }
            }
            for i in 0..M {
                c[(i0 + i) * n + j..][..LANES].copy_from_slice(&acc[i]);
            }
        }
        self.tail_columns::<M>(i0, full, c);
    }

    /// Columns `full .. n` (past the last whole block), one element at a time.
    #[inline(always)]
    fn tail_columns<const M: usize>(self, i0: usize, full: usize, c: &mut [f32]) {
        let (n, k, a, b) = (self.n, self.k, self.a, self.b);
        for i in 0..M {
            for j in full..n {
                let mut sum = if self.accumulate {
                    c[(i0 + i) * n + j]
                } else {
                    0.0
                };
                for p in 0..k {
                    sum += a.data[(i0 + i) * a.row_stride + p * a.col_stride]
                        * b.data[p * b.row_stride + j];
                }
                c[(i0 + i) * n + j] = sum;
            }
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::{finish_dot, Dots, RowUpdates, LANES};
    use std::arch::x86_64::*;

    impl Dots<'_> {
        #[target_feature(enable = "avx2")]
        pub(super) unsafe fn rows_avx2<const R: usize, const N: usize>(
            self,
            m: usize,
            c: &mut [f32],
        ) {
            let mut i = 0;
            while i + R <= m {
                self.block_avx2::<R, N>(i, c);
                i += R;
            }
            while i < m {
                self.block_avx2::<1, N>(i, c);
                i += 1;
            }
        }

        #[target_feature(enable = "avx2")]
        unsafe fn block_avx2<const R: usize, const N: usize>(self, i0: usize, c: &mut [f32]) {
            let (k, a, b) = (self.k, self.a, self.b);
            let rows: [&[f32]; R] =
                std::array::from_fn(|r| &a.data[(i0 + r) * a.row_stride..][..k]);
            let cols: [&[f32]; N] = std::array::from_fn(|j| &b.data[j * b.col_stride..][..k]);
            let mut acc = [[_mm256_setzero_ps(); N]; R];
            let full = k / LANES * LANES;
            let mut p = 0;
            while p < full {
                // Loops, not `array::from_fn`: a closure would not inherit the AVX2 feature,
                // and each load would become a call.
                let mut x = [_mm256_setzero_ps(); R];
                for r in 0..R {
                    x[r] = _mm256_loadu_ps(rows[r].as_ptr().add(p));
                }
                for j in 0..N {
                    let y = _mm256_loadu_ps(cols[j].as_ptr().add(p));
                    for r in 0..R {
                        acc[r][j] = _mm256_add_ps(acc[r][j], _mm256_mul_ps(x[r], y));
                    }
                }
                p += LANES;
            }
            for r in 0..R {
                for j in 0..N {
                    let mut sums = [0.0f32; LANES];
                    _mm256_storeu_ps(sums.as_mut_ptr(), acc[r][j]);
                    let d = finish_dot(sums, &rows[r][full..], &cols[j][full..]);
                    let out = &mut c[(i0 + r) * N + j];
                    *out = if self.accumulate { *out + d } else { d };
                }
            }
        }
    }

    impl RowUpdates<'_> {
        #[target_feature(enable = "avx2")]
        pub(super) unsafe fn blocks_avx2<const M: usize>(self, i0: usize, c: &mut [f32]) {
            let (n, k, a, b) = (self.n, self.k, self.a, self.b);
            let full = n / LANES * LANES;
            let mut j = 0;
            while j < full {
                let mut acc = [_mm256_setzero_ps(); M];
                if self.accumulate {
                    for (i, acc_i) in acc.iter_mut().enumerate() {
                        *acc_i = _mm256_loadu_ps(c[(i0 + i) * n + j..][..LANES].as_ptr());
                    }
                }
                for p in 0..k {
                    let y = _mm256_loadu_ps(b.data[p * b.row_stride + j..][..LANES].as_ptr());
                    for (i, acc_i) in acc.iter_mut().enumerate() {
                        let s = _mm256_set1_ps(a.data[(i0 + i) * a.row_stride + p * a.col_stride]);
                        *acc_i = _mm256_add_ps(*acc_i, _mm256_mul_ps(s, y));
                    }
                }
                for (i, acc_i) in acc.iter().enumerate() {
                    _mm256_storeu_ps(c[(i0 + i) * n + j..][..LANES].as_mut_ptr(), *acc_i);
                }
                j += LANES;
            }
            self.tail_columns::<M>(i0, full, c);
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn dot_products_avx2(
    m: usize,
    n: usize,
    k: usize,
    a: MatRef<'_>,
    b: MatRef<'_>,
    c: &mut [f32],
    accumulate: bool,
) {
    let run = Dots {
        k,
        a,
        b,
        accumulate,
    };
    with_rows_and_columns!(n, |R, N| run.rows_avx2::<R, N>(m, c))
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn row_updates_avx2(
    m: usize,
    n: usize,
    k: usize,
    a: MatRef<'_>,
    b: MatRef<'_>,
    c: &mut [f32],
    accumulate: bool,
) {
    let run = RowUpdates {
        n,
        k,
        a,
        b,
        accumulate,
    };
    with_rows!(m, |M| run.blocks_avx2::<M>(0, c))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn filled(len: usize, seed: usize) -> Vec<f32> {
        (0..len)
            .map(|i| (((i * 37 + seed * 11) % 23) as f32 - 11.0) * 0.173)
            .collect()
    }

    fn naive(m: usize, n: usize, k: usize, a: MatRef<'_>, b: MatRef<'_>) -> Vec<f64> {
        let mut c = vec![0.0f64; m * n];
        for i in 0..m {
            for j in 0..n {
                for p in 0..k {
                    c[i * n + j] += a.data[i * a.row_stride + p * a.col_stride] as f64
                        * b.data[p * b.row_stride + j * b.col_stride] as f64;
                }
            }
        }
        c
    }

    fn close(got: &[f32], want: &[f64]) {
        for (g, w) in got.iter().zip(want) {
            assert!(
                (*g as f64 - w).abs() <= 1e-4 * (1.0 + w.abs()),
                "{g} vs {w}"
            );
        }
    }

    // (m, n, k): the networks' output layers (x Wᵀ, n ≤ SKINNY) and their weight gradients
    // (gᵀ h, m ≤ SKINNY), plus shapes whose k or n leave a partial block of lanes.
    const SHAPES: [(usize, usize, usize); 7] = [
        (256, 5, 128),
        (32, 1, 64),
        (7, 3, 21),
        (3, 5, 69),
        (5, 128, 256),
        (1, 64, 256),
        (5, 69, 37),
    ];

    #[test]
    fn both_kernels_match_the_exact_product_with_and_without_accumulation() {
        for &(m, n, k) in &SHAPES {
            let a = filled(m * k, 1);
            let bt = filled(n * k, 2); // b stored transposed: n × k
            let b = filled(k * n, 3); // b stored row-major: k × n
            let start = filled(m * n, 4);
            if n <= SKINNY {
                let (ar, br) = (MatRef::row_major(&a, k), MatRef::transposed(&bt, k));
                let mut c = start.clone();
                dot_products(m, n, k, ar, br, &mut c, false);
                close(&c, &naive(m, n, k, ar, br));
                let mut c2 = start.clone();
                dot_products(m, n, k, ar, br, &mut c2, true);
                let want: Vec<f64> = naive(m, n, k, ar, br)
                    .iter()
                    .zip(&start)
                    .map(|(w, &s)| w + s as f64)
                    .collect();
                close(&c2, &want);
            }
            if m > SKINNY {
                continue;
            }
            // a given transposed (stored k × m), as the weight gradient reads g.
            let at = filled(k * m, 5);
            for ar in [MatRef::row_major(&a, k), MatRef::transposed(&at, m)] {
                let br = MatRef::row_major(&b, n);
                let mut c = start.clone();
                row_updates(m, n, k, ar, br, &mut c, false);
                close(&c, &naive(m, n, k, ar, br));
                let mut c2 = start.clone();
                row_updates(m, n, k, ar, br, &mut c2, true);
                let want: Vec<f64> = naive(m, n, k, ar, br)
                    .iter()
                    .zip(&start)
                    .map(|(w, &s)| w + s as f64)
                    .collect();
                close(&c2, &want);
            }
        }
    }

    #[test]
    fn the_avx2_build_gives_the_portable_bits() {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            for &(m, n, k) in &SHAPES {
                let a = filled(m * k, 6);
                let bt = filled(n * k, 7);
                let b = filled(k * n, 8);
                if n <= SKINNY {
                    let (ar, br) = (MatRef::row_major(&a, k), MatRef::transposed(&bt, k));
                    let (mut x, mut y) = (vec![0.0; m * n], vec![0.0; m * n]);
                    dot_products_generic(m, n, k, ar, br, &mut x, false);
                    // SAFETY: the CPU has AVX2 (checked above).
                    unsafe { dot_products_avx2(m, n, k, ar, br, &mut y, false) };
                    assert_eq!(bits(&x), bits(&y));
                }
                if m > SKINNY {
                    continue;
                }
                let (ar, br) = (MatRef::row_major(&a, k), MatRef::row_major(&b, n));
                let (mut x, mut y) = (vec![0.5; m * n], vec![0.5; m * n]);
                row_updates_generic(m, n, k, ar, br, &mut x, true);
                // SAFETY: as above.
                unsafe { row_updates_avx2(m, n, k, ar, br, &mut y, true) };
                assert_eq!(bits(&x), bits(&y));
            }
        }
    }

    #[test]
    fn a_row_does_not_depend_on_the_other_rows_of_the_batch() {
        // Rollout inference runs 32 rows at once, evaluation one: the same row, the same bits.
        let (m, n, k) = (32, 5, 128);
        let a = filled(m * k, 9);
        let bt = filled(n * k, 10);
        let mut all = vec![0.0; m * n];
        dot_products(
            m,
            n,
            k,
            MatRef::row_major(&a, k),
            MatRef::transposed(&bt, k),
            &mut all,
            false,
        );
        let mut one = vec![0.0; n];
        let row = &a[3 * k..4 * k];
        dot_products(
            1,
            n,
            k,
            MatRef::row_major(row, k),
            MatRef::transposed(&bt, k),
            &mut one,
            false,
        );
        assert_eq!(bits(&all[3 * n..4 * n]), bits(&one));
    }

    fn bits(x: &[f32]) -> Vec<u32> {
        x.iter().map(|v| v.to_bits()).collect()
    }
}
