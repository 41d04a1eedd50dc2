//! Savitzky–Golay filter against scipy and against the defining property of the filter: a
//! polynomial of degree ≤ order is reproduced exactly, at the edges too (mode "interp").

use cppo_plot::{savgol_coefficients, savgol_filter};
use proptest::prelude::*;

fn assert_close(actual: &[f64], expected: &[f64], tolerance: f64) {
    assert_eq!(actual.len(), expected.len());
    for (i, (a, e)) in actual.iter().zip(expected).enumerate() {
        assert!(
            (a - e).abs() <= tolerance * (1.0 + e.abs()),
            "index {i}: got {a}, expected {e}"
        );
    }
}

// Reference outputs of scipy 1.17.1 `scipy.signal.savgol_filter(y, window, order)` (default
// mode "interp"), printed with repr(). scipy fits the edges with np.polyfit, whose rounding
// differs from ours by up to ~1e-13, hence the tolerance.
const SCIPY_TOLERANCE: f64 = 1e-11;

#[test]
fn matches_scipy_on_a_trend_plus_oscillation() {
    let y: Vec<f64> = (0..15)
        .map(|i| (0.7 * i as f64).sin() + 0.1 * i as f64)
        .collect();
    let expected = [
        0.09169807028573028,
        0.7047287567702408,
        1.0374730154191192,
        1.0899308462323676,
        0.7065507432545131,
        0.17899503573656753,
        -0.19758702124735839,
        -0.19905143949766582,
        0.2223220823140334,
        0.9153865552798994,
        1.601214490876071,
        2.00428185717767,
        2.000870821288757,
        1.6765988736962645,
        1.031466014400189,
    ];
    assert_close(
        &savgol_filter(&y, 7, 2).unwrap(),
        &expected,
        SCIPY_TOLERANCE,
    );
}

const INTEGERS: [f64; 12] = [3., -1., 4., 1., -5., 9., 2., -6., 5., 3., -5., 8.];

#[test]
fn matches_scipy_with_an_odd_order() {
    let expected = [
        2.6857142857142726,
        0.25714285714285445,
        2.1142857142857157,
        -0.5428571428571438,
        0.4857142857142853,
        3.771428571428574,
        2.0000000000000013,
        -1.542857142857145,
        1.6571428571428584,
        1.2857142857142865,
        -3.8571428571427706,
        7.714285714285877,
    ];
    assert_close(
        &savgol_filter(&INTEGERS, 5, 3).unwrap(),
        &expected,
        SCIPY_TOLERANCE,
    );
}

#[test]
fn matches_scipy_with_window_9_order_4() {
    let expected = [
        3.218337218337233,
        -0.2770007770007754,
        0.4316239316239252,
        2.055944055944042,
        2.6573426573426593,
        1.3776223776223773,
        1.2307692307692353,
        2.135198135198136,
        0.4766899766899297,
        -1.1146076146076362,
        -0.21833721833717482,
        6.697746697746884,
    ];
    assert_close(
        &savgol_filter(&INTEGERS, 9, 4).unwrap(),
        &expected,
        SCIPY_TOLERANCE,
    );
}

#[test]
fn matches_scipy_on_a_damped_cosine_with_a_wide_window() {
    let y: Vec<f64> = (0..30)
        .map(|i| (0.3 * i as f64).cos() * (-0.05 * i as f64).exp())
        .collect();
    let expected = [
        1.114174919406912,
        0.8811982886279451,
        0.6597660860869003,
        0.4498783117837776,
        0.2515349657185768,
        0.06473604789129807,
        -0.15520434582076317,
        -0.34065768999215706,
        -0.4787066859169058,
        -0.5618040036700371,
        -0.5879205141917362,
        -0.5601974055622798,
        -0.48617978244566806,
        -0.3767385202127992,
        -0.2448042152632494,
        -0.1040417012065266,
        0.03241343342462113,
        0.153051862163988,
        0.24884109016880662,
        0.31377873246608395,
        0.3451284635620593,
        0.3433482262504828,
        0.31174625592208194,
        0.2559208681083045,
        0.18305352094002872,
        0.12031594730563822,
        0.048803556896216904,
        -0.03148365028823569,
        -0.12054567424771961,
        -0.21838251498223488,
    ];
    assert_close(
        &savgol_filter(&y, 11, 2).unwrap(),
        &expected,
        SCIPY_TOLERANCE,
    );
}

#[test]
fn exact_rational_values_at_the_edges() {
    // Window 5, order 3 on the integers: the last value is the cubic through the last five
    // samples evaluated at the end, 54/7 (scipy prints 7.714285714285877).
    let out = savgol_filter(&INTEGERS, 5, 3).unwrap();
    assert!((out[11] - 54.0 / 7.0).abs() < 1e-12, "{}", out[11]);
    // Interior: (-3·4 + 12·1 + 17·(-5) + 12·9 − 3·2)/35 = 17/35.
    let out = savgol_filter(&INTEGERS, 5, 2).unwrap();
    assert!((out[4] - 17.0 / 35.0).abs() < 1e-14, "{}", out[4]);
}

#[test]
fn coefficients_sum_to_one() {
    for window in (1..=51).step_by(2) {
        for order in 0..window.min(8) {
            let c = savgol_coefficients(window, order).unwrap();
            let sum: f64 = c.iter().sum();
            assert!(
                (sum - 1.0).abs() < 1e-12,
                "window {window} order {order}: {sum}"
            );
        }
    }
}

fn polynomial(coefficients: &[f64], n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| {
            let t = i as f64 / n as f64;
            coefficients.iter().rev().fold(0.0, |acc, c| acc * t + c)
        })
        .collect()
}

proptest! {
    #[test]
    fn reproduces_polynomials_of_degree_up_to_the_order(
        half in 0usize..12,
        order_seed in 0usize..6,
        extra in 0usize..40,
        coefficients in proptest::collection::vec(-10.0f64..10.0, 6),
    ) {
        let window = 2 * half + 1;
        let order = order_seed.min(window - 1);
        let n = window + extra;
        let y = polynomial(&coefficients[..=order], n);
        let out = savgol_filter(&y, window, order).unwrap();
        prop_assert_eq!(out.len(), n);
        for (i, (a, e)) in out.iter().zip(&y).enumerate() {
            prop_assert!((a - e).abs() <= 1e-9 * (1.0 + e.abs()), "index {}: {} vs {}", i, a, e);
        }
    }

    #[test]
    fn shrunken_windows_also_reproduce_polynomials(
        n in 1usize..12,
        order in 0usize..5,
        coefficients in proptest::collection::vec(-10.0f64..10.0, 5),
    ) {
        // The requested window (21) exceeds the data; the filter must still be exact on
        // polynomials of degree ≤ the order it falls back to.
        let shrunk_window = if n % 2 == 1 { n } else { n - 1 };
        let degree = order.min(shrunk_window - 1);
        let y = polynomial(&coefficients[..=degree], n);
        let out = savgol_filter(&y, 21, order.min(20)).unwrap();
        for (a, e) in out.iter().zip(&y) {
            prop_assert!((a - e).abs() <= 1e-9 * (1.0 + e.abs()));
        }
    }

    #[test]
    fn is_linear(
        a in proptest::collection::vec(-100.0f64..100.0, 20),
        b in proptest::collection::vec(-100.0f64..100.0, 20),
        k in -3.0f64..3.0,
    ) {
        let combined: Vec<f64> = a.iter().zip(&b).map(|(x, y)| x + k * y).collect();
        let fa = savgol_filter(&a, 9, 3).unwrap();
        let fb = savgol_filter(&b, 9, 3).unwrap();
        let fc = savgol_filter(&combined, 9, 3).unwrap();
        for i in 0..20 {
            prop_assert!((fc[i] - (fa[i] + k * fb[i])).abs() <= 1e-9 * (1.0 + fc[i].abs()));
        }
    }
}
