//! Savitzky–Golay smoothing, matching `scipy.signal.savgol_filter(y, window, order)` with its
//! default `mode="interp"`.
//!
//! No crate does this exactly: `savgol-rs` (one release, nalgebra + normal equations) and
//! `sci-rs` (pads with the nearest value instead of fitting the edges, panics on bad input)
//! differ from scipy, so the filter is a small least-squares fit here.
//!
//! Every output value is a row of the window's hat matrix `H = Q Qᵀ` (Q an orthonormal basis
//! of the polynomials of degree ≤ order sampled on the window) applied to the data: the middle
//! row gives the interior convolution coefficients, and the first / last `window / 2` rows
//! evaluate the polynomial fitted to the first / last window at the edge points, which is what
//! scipy's `interp` mode does with `np.polyfit`.

use crate::error::{PlotError, Result};

/// Least-squares smoothing projector for one window length and polynomial order.
struct HatMatrix {
    window: usize,
    /// Row-major `window × window`.
    rows: Vec<f64>,
}

impl HatMatrix {
    fn new(window: usize, order: usize) -> Self {
        let half = window / 2;
        // Positions scaled to [-1, 1] keep the powers well conditioned; the projector does not
        // depend on an affine change of the abscissa.
        let scale = half.max(1) as f64;
        let positions: Vec<f64> = (0..window)
            .map(|j| (j as f64 - half as f64) / scale)
            .collect();
        let basis = orthonormal_polynomials(&positions, order);
        let mut rows = vec![0.0; window * window];
        for i in 0..window {
            for j in 0..window {
                rows[i * window + j] = basis.iter().map(|q| q[i] * q[j]).sum();
            }
        }
        Self { window, rows }
    }

    fn row(&self, i: usize) -> &[f64] {
        &self.rows[i * self.window..(i + 1) * self.window]
    }
}

/// Columns `1, t, t², …, t^order` on `positions`, orthonormalised by modified Gram–Schmidt
/// with one re-orthogonalisation pass (enough for the small orders used in smoothing).
fn orthonormal_polynomials(positions: &[f64], order: usize) -> Vec<Vec<f64>> {
    let mut basis: Vec<Vec<f64>> = Vec::with_capacity(order + 1);
    for degree in 0..=order {
        let mut column: Vec<f64> = positions.iter().map(|t| t.powi(degree as i32)).collect();
        for _pass in 0..2 {
            for q in &basis {
                let projection: f64 = q.iter().zip(&column).map(|(a, b)| a * b).sum();
                for (c, a) in column.iter_mut().zip(q) {
                    *c -= projection * a;
                }
            }
        }
        let norm = column.iter().map(|c| c * c).sum::<f64>().sqrt();
        for c in &mut column {
            *c /= norm;
        }
        basis.push(column);
    }
    basis
}

fn validate(window: usize, order: usize) -> Result<()> {
    if window % 2 != 1 {
        return Err(PlotError::InvalidFilter(format!(
            "window must be a positive odd number of samples, got {window}"
        )));
    }
    if order >= window {
        return Err(PlotError::InvalidFilter(format!(
            "polynomial order must be less than the window, got order {order} for window {window}"
        )));
    }
    Ok(())
}

/// Interior convolution coefficients of the filter (scipy's `savgol_coeffs(window, order)`),
/// e.g. `[-3, 12, 17, 12, -3] / 35` for window 5, order 2.
pub fn savgol_coefficients(window: usize, order: usize) -> Result<Vec<f64>> {
    validate(window, order)?;
    Ok(HatMatrix::new(window, order).row(window / 2).to_vec())
}

/// Smooths `y` like `scipy.signal.savgol_filter(y, window, order)` (mode `"interp"`).
///
/// `window` must be odd and `order < window`. If `y` is shorter than the window, the window
/// shrinks to the largest odd length ≤ `y.len()` and the order to at most that length − 1,
/// rather than failing (scipy would raise). Empty input gives empty output.
pub fn savgol_filter(y: &[f64], window: usize, order: usize) -> Result<Vec<f64>> {
    validate(window, order)?;
    let n = y.len();
    if n == 0 {
        return Ok(Vec::new());
    }
    let window = if window <= n {
        window
    } else if n % 2 == 1 {
        n
    } else {
        n - 1
    };
    let order = order.min(window - 1);
    let hat = HatMatrix::new(window, order);
    let half = window / 2;
    let apply = |row: &[f64], start: usize| -> f64 {
        row.iter()
            .zip(&y[start..start + window])
            .map(|(c, v)| c * v)
            .sum()
    };

    let mut out = Vec::with_capacity(n);
    let centre = hat.row(half);
    for i in 0..n {
        let value = if i < half {
            apply(hat.row(i), 0)
        } else if i + half >= n {
            apply(hat.row(i + window - n), n - window)
        } else {
            apply(centre, i - half)
        };
        out.push(value);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn assert_close(actual: &[f64], expected: &[f64], tolerance: f64) {
        assert_eq!(actual.len(), expected.len());
        for (i, (a, e)) in actual.iter().zip(expected).enumerate() {
            assert!(
                (a - e).abs() <= tolerance * (1.0 + e.abs()),
                "index {i}: {a} vs {e}"
            );
        }
    }

    fn scaled(numerators: &[f64], denominator: f64) -> Vec<f64> {
        numerators.iter().map(|n| n / denominator).collect()
    }

    #[test]
    fn coefficients_match_the_published_savitzky_golay_tables() {
        let cases: [(usize, usize, Vec<f64>); 6] = [
            (5, 2, scaled(&[-3., 12., 17., 12., -3.], 35.)),
            (7, 2, scaled(&[-2., 3., 6., 7., 6., 3., -2.], 21.)),
            (
                9,
                2,
                scaled(&[-21., 14., 39., 54., 59., 54., 39., 14., -21.], 231.),
            ),
            (7, 4, scaled(&[5., -30., 75., 131., 75., -30., 5.], 231.)),
            (
                9,
                4,
                scaled(&[15., -55., 30., 135., 179., 135., 30., -55., 15.], 429.),
            ),
            // An odd order gives the same smoothing coefficients as the even order below it.
            (7, 3, scaled(&[-2., 3., 6., 7., 6., 3., -2.], 21.)),
        ];
        for (window, order, expected) in cases {
            let actual = savgol_coefficients(window, order).unwrap();
            assert_close(&actual, &expected, 1e-14);
        }
    }

    #[test]
    fn order_zero_is_a_moving_average() {
        assert_close(&savgol_coefficients(5, 0).unwrap(), &[0.2; 5], 1e-15);
    }

    #[test]
    fn rejects_even_zero_and_too_small_windows() {
        for (window, order) in [(0, 0), (4, 2), (5, 5), (3, 7)] {
            let err = savgol_filter(&[1.0; 10], window, order).unwrap_err();
            assert!(matches!(err, PlotError::InvalidFilter(_)), "{err}");
            assert!(savgol_coefficients(window, order).is_err());
        }
        assert!(savgol_filter(&[1.0; 10], 4, 2)
            .unwrap_err()
            .to_string()
            .contains("odd"));
    }

    #[test]
    fn empty_input_gives_empty_output() {
        assert!(savgol_filter(&[], 7, 2).unwrap().is_empty());
    }

    #[test]
    fn window_shrinks_to_short_input() {
        let y = [1.0, 4.0, 2.0, 8.0, 5.0, 7.0];
        // Six samples: window 11 → 5, order 3 stays below it.
        assert_eq!(
            savgol_filter(&y, 11, 3).unwrap(),
            savgol_filter(&y, 5, 3).unwrap()
        );
        // Two samples: window 1 reproduces the data.
        assert_eq!(savgol_filter(&[3.0, -1.0], 7, 2).unwrap(), vec![3.0, -1.0]);
        // Three samples with window 9, order 4 → window 3, order 2: an exact fit.
        assert_close(
            &savgol_filter(&[1.0, 5.0, 2.0], 9, 4).unwrap(),
            &[1.0, 5.0, 2.0],
            1e-12,
        );
    }
}
