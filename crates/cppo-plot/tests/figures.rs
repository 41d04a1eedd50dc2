//! End-to-end figure tests: PNGs decode at the requested size and show every series in its
//! colour, outputs are byte-identical across runs, files are written atomically, and bad
//! inputs give clear errors.

use cppo_plot::{
    plot_curves, plot_curves_png_bytes, plot_curves_svg_string, plot_rates, plot_rates_png_bytes,
    plot_rates_svg_string, savgol_filter, series_color, CurveOptions, PlotError, RateOptions,
    RateSeries, Series, ZoomPanel,
};
use proptest::prelude::*;
use std::path::{Path, PathBuf};

/// Decoded PNG: (width, height, RGB bytes).
fn decode_png(bytes: &[u8]) -> (u32, u32, Vec<u8>) {
    let decoder = png::Decoder::new(bytes);
    let mut reader = decoder.read_info().expect("PNG header");
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).expect("PNG frame");
    assert_eq!(info.color_type, png::ColorType::Rgb);
    assert_eq!(info.bit_depth, png::BitDepth::Eight);
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

fn count_color(rgb: &[u8], color: (u8, u8, u8)) -> usize {
    rgb.chunks_exact(3)
        .filter(|p| (p[0], p[1], p[2]) == color)
        .count()
}

fn count_non_background(rgb: &[u8]) -> usize {
    rgb.chunks_exact(3)
        .filter(|p| p != &[255, 255, 255])
        .count()
}

/// Three noisy learning curves like the reproduction's, smoothed, with min–max bands.
fn reward_series() -> Vec<Series> {
    let episodes: Vec<f64> = (0..400).map(|i| f64::from(i) * 20.0).collect();
    let methods: [(&str, f64, f64); 3] = [
        ("CPPO", 0.0012, 0.0),
        ("PPO (ε = 0.15)", 0.0006, 1.5),
        ("PPO (ε = 0.25)", 0.0008, 3.0),
    ];
    methods
        .iter()
        .map(|(name, rate, phase)| {
            let raw: Vec<f64> = episodes
                .iter()
                .map(|e| 9.0 * (1.0 - (-rate * e).exp()) - 2.0 + 0.8 * (e * 0.05 + phase).sin())
                .collect();
            let y = savgol_filter(&raw, 31, 3).unwrap();
            let low = y.iter().map(|v| v - 0.7).collect();
            let high = y.iter().map(|v| v + 0.5).collect();
            Series {
                name: (*name).to_string(),
                x: episodes.clone(),
                y,
                band: Some((low, high)),
            }
        })
        .collect()
}

fn curve_options() -> CurveOptions {
    CurveOptions {
        title: "Episode reward during training".into(),
        x_label: "Episode".into(),
        y_label: "Episode reward".into(),
        vertical_markers: vec![(2000.0, "stage 2".into()), (5000.0, "stage 3".into())],
        ..CurveOptions::default()
    }
}

fn rate_series() -> Vec<RateSeries> {
    let x: Vec<f64> = (0..=6).map(f64::from).collect();
    let make = |name: &str, rates: [f64; 7], half_width: f64| RateSeries {
        name: name.into(),
        x: x.clone(),
        rate_pct: rates.to_vec(),
        low_pct: rates.iter().map(|r| (r - half_width).max(0.0)).collect(),
        high_pct: rates.iter().map(|r| (r + half_width).min(100.0)).collect(),
    };
    vec![
        make("CPPO", [100.0, 99.0, 97.5, 95.0, 93.0, 90.0, 88.0], 3.0),
        make(
            "PPO (ε = 0.15)",
            [98.0, 90.0, 82.0, 75.0, 70.0, 62.0, 55.0],
            5.0,
        ),
        make(
            "PPO (ε = 0.25)",
            [97.0, 86.0, 76.0, 66.0, 58.0, 50.0, 44.0],
            6.0,
        ),
        make(
            "rule-based",
            [100.0, 80.0, 65.0, 55.0, 47.0, 40.0, 35.0],
            6.5,
        ),
    ]
}

fn rate_options() -> RateOptions {
    RateOptions {
        title: "Success rate on held-out seeds".into(),
        x_label: "Number of surrounding vehicles N_sv".into(),
        y_label: "Success rate (%)".into(),
        ..RateOptions::default()
    }
}

fn out_dir(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("cppo-plot-{test}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Where example figures go when `CPPO_PLOT_EXAMPLES_DIR` is set, to look at them.
fn keep_example(name: &str, bytes: &[u8]) {
    if let Ok(dir) = std::env::var("CPPO_PLOT_EXAMPLES_DIR") {
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(Path::new(&dir).join(name), bytes).unwrap();
    }
}

#[test]
fn curves_png_has_the_requested_size_and_every_series_colour() {
    let series = reward_series();
    let png = plot_curves_png_bytes(&series, &curve_options()).unwrap();
    keep_example("reward_curves.png", &png);
    let (w, h, rgb) = decode_png(&png);
    assert_eq!((w, h), (1000, 600));
    for i in 0..series.len() {
        let c = series_color(i);
        let n = count_color(&rgb, (c.0, c.1, c.2));
        // A line across the plot is far more than the legend swatch (~ 28 × 3 pixels).
        assert!(n > 1500, "series {i} colour {c:?}: only {n} pixels");
    }
    // Axis text is drawn (anti-aliased glyphs give many grey levels).
    assert!(count_non_background(&rgb) > 20_000);
}

#[test]
fn curves_honour_a_custom_size() {
    let opts = CurveOptions {
        width_px: 640,
        height_px: 400,
        ..curve_options()
    };
    let (w, h, _) = decode_png(&plot_curves_png_bytes(&reward_series(), &opts).unwrap());
    assert_eq!((w, h), (640, 400));
    let svg = plot_curves_svg_string(&reward_series(), &opts).unwrap();
    assert!(
        svg.contains(r#"width="640""#) && svg.contains(r#"height="400""#),
        "{}",
        &svg[..200]
    );
}

#[test]
fn rates_png_has_the_requested_size_and_every_series_colour() {
    let series = rate_series();
    let png = plot_rates_png_bytes(&series, &rate_options()).unwrap();
    keep_example("success_rate.png", &png);
    let (w, h, rgb) = decode_png(&png);
    assert_eq!((w, h), (1000, 600));
    for i in 0..series.len() {
        let c = series_color(i);
        let n = count_color(&rgb, (c.0, c.1, c.2));
        assert!(n > 1000, "series {i} colour {c:?}: only {n} pixels");
    }
}

#[test]
fn a_series_left_out_leaves_its_colour_out() {
    // Guards the colour test above: with only the first series, the second colour is absent.
    let series = &rate_series()[..1];
    let (_, _, rgb) = decode_png(&plot_rates_png_bytes(series, &rate_options()).unwrap());
    let c = series_color(1);
    assert_eq!(count_color(&rgb, (c.0, c.1, c.2)), 0);
}

#[test]
fn outputs_are_byte_identical_across_runs() {
    let (series, opts) = (reward_series(), curve_options());
    assert_eq!(
        plot_curves_png_bytes(&series, &opts).unwrap(),
        plot_curves_png_bytes(&series, &opts).unwrap()
    );
    assert_eq!(
        plot_curves_svg_string(&series, &opts).unwrap(),
        plot_curves_svg_string(&series, &opts).unwrap()
    );
    let (rates, ropts) = (rate_series(), rate_options());
    assert_eq!(
        plot_rates_png_bytes(&rates, &ropts).unwrap(),
        plot_rates_png_bytes(&rates, &ropts).unwrap()
    );
    assert_eq!(
        plot_rates_svg_string(&rates, &ropts).unwrap(),
        plot_rates_svg_string(&rates, &ropts).unwrap()
    );
}

#[test]
fn svg_holds_the_labels_legend_and_colours() {
    let svg = plot_curves_svg_string(&reward_series(), &curve_options()).unwrap();
    keep_example("reward_curves.svg", svg.as_bytes());
    for text in [
        "Episode reward during training",
        "Episode",
        "stage 2",
        "stage 3",
        "CPPO",
        "PPO (ε = 0.15)",
    ] {
        assert!(svg.contains(text), "SVG lacks '{text}'");
    }
    let svg = plot_rates_svg_string(&rate_series(), &rate_options()).unwrap();
    keep_example("success_rate.svg", svg.as_bytes());
    for text in [
        "Success rate (%)",
        "rule-based",
        "\n100\n",
        "\n0\n",
        "\n6\n",
    ] {
        assert!(svg.contains(text), "SVG lacks '{text}'");
    }
    for i in 0..4 {
        let c = series_color(i);
        let hex = format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2);
        assert!(svg.to_uppercase().contains(&hex), "SVG lacks colour {hex}");
    }
}

#[test]
fn files_are_written_and_match_the_in_memory_renderings() {
    let dir = out_dir("files");
    let (png_path, svg_path) = (dir.join("reward_curves.png"), dir.join("reward_curves.svg"));
    let (series, opts) = (reward_series(), curve_options());
    plot_curves(&png_path, &svg_path, &series, &opts).unwrap();
    assert_eq!(
        std::fs::read(&png_path).unwrap(),
        plot_curves_png_bytes(&series, &opts).unwrap()
    );
    assert_eq!(
        std::fs::read_to_string(&svg_path).unwrap(),
        plot_curves_svg_string(&series, &opts).unwrap()
    );
    let (png_path, svg_path) = (dir.join("success_rate.png"), dir.join("success_rate.svg"));
    plot_rates(&png_path, &svg_path, &rate_series(), &rate_options()).unwrap();
    assert_eq!(decode_png(&std::fs::read(&png_path).unwrap()).0, 1000);
    // Only the four figures, no temporary files.
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 4);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn invalid_data_writes_nothing() {
    let dir = out_dir("nothing");
    let (png_path, svg_path) = (dir.join("a.png"), dir.join("a.svg"));
    let mut series = reward_series();
    series[1].y.pop();
    assert!(plot_curves(&png_path, &svg_path, &series, &curve_options()).is_err());
    assert!(!png_path.exists() && !svg_path.exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_unwritable_path_is_an_io_error_naming_it() {
    let png = Path::new("/nonexistent-cppo-plot-dir/r.png");
    let svg = Path::new("/nonexistent-cppo-plot-dir/r.svg");
    let err = plot_curves(png, svg, &reward_series(), &curve_options()).unwrap_err();
    assert!(matches!(err, PlotError::Io { .. }), "{err}");
    assert!(
        err.to_string().contains("/nonexistent-cppo-plot-dir/r.png"),
        "{err}"
    );
    let err = plot_rates(png, svg, &rate_series(), &rate_options()).unwrap_err();
    assert!(matches!(err, PlotError::Io { .. }), "{err}");
}

fn curve_error(series: &[Series], opts: &CurveOptions) -> String {
    let err = plot_curves_svg_string(series, opts).unwrap_err();
    let png_err = plot_curves_png_bytes(series, opts).unwrap_err();
    assert_eq!(err.to_string(), png_err.to_string());
    err.to_string()
}

fn rate_error(series: &[RateSeries]) -> String {
    plot_rates_svg_string(series, &rate_options())
        .unwrap_err()
        .to_string()
}

#[test]
fn bad_curve_inputs_are_clear_errors() {
    let opts = curve_options();
    assert!(curve_error(&[], &opts).contains("empty"));

    let mut s = reward_series();
    s[2].y.truncate(10);
    let msg = curve_error(&s, &opts);
    assert!(
        msg.contains("PPO (ε = 0.25)") && msg.contains("y has 10 values but x has 400"),
        "{msg}"
    );

    let mut s = reward_series();
    s[0].y[7] = f64::NAN;
    let msg = curve_error(&s, &opts);
    assert!(
        msg.contains("'CPPO'") && msg.contains("y[7] = NaN"),
        "{msg}"
    );

    let mut s = reward_series();
    s[0].x[3] = f64::INFINITY;
    assert!(curve_error(&s, &opts).contains("x[3] = inf"));

    let mut s = reward_series();
    s[1].band.as_mut().unwrap().1.pop();
    assert!(curve_error(&s, &opts).contains("band.1 (max) has 399 values"));

    let mut s = reward_series();
    let band = s[1].band.as_mut().unwrap();
    band.0[5] = band.1[5] + 1.0;
    assert!(curve_error(&s, &opts).contains("band min"));

    let mut s = reward_series();
    s[0].band.as_mut().unwrap().0[0] = f64::NAN;
    assert!(curve_error(&s, &opts).contains("band.0 (min)[0] = NaN"));

    let empty = Series {
        name: "nothing".into(),
        ..Series::default()
    };
    assert!(curve_error(&[empty], &opts).contains("'nothing' has no points"));

    let bad_marker = CurveOptions {
        vertical_markers: vec![(f64::NAN, "stage 2".into())],
        ..curve_options()
    };
    let msg = curve_error(&reward_series(), &bad_marker);
    assert!(msg.contains("vertical_markers[0]"), "{msg}");

    let tiny = CurveOptions {
        width_px: 0,
        ..curve_options()
    };
    assert!(curve_error(&reward_series(), &tiny).contains("width_px = 0"));
}

#[test]
fn bad_rate_inputs_are_clear_errors() {
    let empty: [RateSeries; 0] = [];
    assert!(rate_error(&empty).contains("empty"));

    let mut s = rate_series();
    s[0].low_pct.pop();
    assert!(rate_error(&s).contains("low_pct has 6 values but x has 7"));

    let mut s = rate_series();
    s[3].rate_pct[2] = f64::NAN;
    let msg = rate_error(&s);
    assert!(
        msg.contains("'rule-based'") && msg.contains("rate_pct[2] = NaN"),
        "{msg}"
    );

    let mut s = rate_series();
    s[1].high_pct[4] = s[1].rate_pct[4] - 1.0;
    assert!(rate_error(&s).contains("low_pct <= rate_pct <= high_pct"));

    let mut s = rate_series();
    s[1].rate_pct[0] = 120.0;
    s[1].high_pct[0] = 130.0;
    assert!(rate_error(&s).contains("<= 100"));

    let tall = RateOptions {
        height_px: 50_000,
        ..rate_options()
    };
    let msg = plot_rates_png_bytes(&rate_series(), &tall)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("RateOptions.height_px = 50000"), "{msg}");
}

#[test]
fn degenerate_but_valid_data_still_draws() {
    // A single point, a flat line, unnamed series and a marker beyond the data.
    let series = [
        Series {
            name: String::new(),
            x: vec![3.0],
            y: vec![1.0],
            band: None,
        },
        Series {
            name: "flat".into(),
            x: vec![0.0, 1.0, 2.0],
            y: vec![1.0, 1.0, 1.0],
            band: None,
        },
    ];
    let opts = CurveOptions {
        vertical_markers: vec![(10.0, "late switch".into())],
        title: String::new(),
        ..CurveOptions::default()
    };
    let (w, _, _) = decode_png(&plot_curves_png_bytes(&series, &opts).unwrap());
    assert_eq!(w, 1000);

    let one = RateSeries {
        name: "only".into(),
        x: vec![4.0],
        rate_pct: vec![100.0],
        low_pct: vec![95.0],
        high_pct: vec![100.0],
    };
    assert!(plot_rates_png_bytes(&[one], &RateOptions::default()).is_ok());
}

#[test]
fn more_series_than_colours_still_draw() {
    let series: Vec<Series> = (0..10)
        .map(|i| Series {
            name: format!("seed {i}"),
            x: vec![0.0, 1.0],
            y: vec![f64::from(i), f64::from(i) + 1.0],
            band: None,
        })
        .collect();
    assert!(plot_curves_png_bytes(&series, &CurveOptions::default()).is_ok());
}

/// Values from everyday to hostile: NaN, infinities, huge and tiny magnitudes.
fn any_value() -> BoxedStrategy<f64> {
    prop_oneof![
        8 => -1e4f64..1e4,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => prop_oneof![Just(1e300), Just(-1e120), Just(1e-300), Just(5e-324), Just(1e99)],
    ]
    .boxed()
}

fn any_series() -> impl Strategy<Value = Series> {
    (1usize..6, 0usize..3, proptest::bool::ANY).prop_flat_map(|(n, extra, with_band)| {
        let values = proptest::collection::vec(any_value(), n..=n + extra);
        (values.clone(), values.clone(), values.clone(), values).prop_map(move |(x, y, lo, hi)| {
            Series {
                name: "s".into(),
                x,
                y,
                band: with_band.then_some((lo, hi)),
            }
        })
    })
}

fn any_rate_series() -> impl Strategy<Value = RateSeries> {
    let pct = prop_oneof![8 => 0.0f64..100.0, 1 => Just(f64::NAN), 1 => Just(150.0)];
    (1usize..5).prop_flat_map(move |n| {
        let v = |s: BoxedStrategy<f64>| proptest::collection::vec(s, n..n + 1);
        (
            v(any_value()),
            v(pct.clone().boxed()),
            v(pct.clone().boxed()),
            v(pct.clone().boxed()),
        )
            .prop_map(|(x, rate_pct, low_pct, high_pct)| RateSeries {
                name: "r".into(),
                x,
                rate_pct,
                low_pct,
                high_pct,
            })
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn curves_never_panic(series in proptest::collection::vec(any_series(), 0..3)) {
        // Either a figure or an error; a panic or a hang fails the test.
        let _ = plot_curves_svg_string(&series, &CurveOptions::default());
    }

    #[test]
    fn rates_never_panic(series in proptest::collection::vec(any_rate_series(), 0..3)) {
        let _ = plot_rates_svg_string(&series, &RateOptions::default());
    }
}

#[test]
fn extreme_magnitudes_are_rejected_or_drawn() {
    // Ranges beyond ±1e100 once sent plotters' tick search into an endless loop.
    let too_big = Series {
        name: "big".into(),
        x: vec![0.0, 1.0],
        y: vec![-1e308, 1e308],
        band: None,
    };
    let msg = curve_error(&[too_big], &CurveOptions::default());
    assert!(msg.contains("y values reach 1e308"), "{msg}");
    let wide_x = RateSeries {
        name: "wide".into(),
        x: vec![-1e300, 1e300],
        rate_pct: vec![1.0, 2.0],
        low_pct: vec![0.0, 1.0],
        high_pct: vec![3.0, 4.0],
    };
    assert!(rate_error(&[wide_x]).contains("x values reach 1e300"));
    // Tiny, subnormal and nearly coinciding values draw as flat lines.
    for (lo, hi) in [
        (1e-300, 2e-300),
        (5e-324, 1e-323),
        (1.0, 1.0 + 1e-15),
        (1e99, 1.000000000001e99),
    ] {
        let s = Series {
            name: "s".into(),
            x: vec![lo, hi],
            y: vec![lo, hi],
            band: None,
        };
        assert!(
            plot_curves_png_bytes(&[s], &CurveOptions::default()).is_ok(),
            "{lo} {hi}"
        );
        let r = RateSeries {
            name: "r".into(),
            x: vec![lo, hi],
            rate_pct: vec![1.0, 2.0],
            low_pct: vec![0.0, 1.0],
            high_pct: vec![3.0, 4.0],
        };
        assert!(
            plot_rates_png_bytes(&[r], &RateOptions::default()).is_ok(),
            "{lo} {hi}"
        );
    }
}

#[test]
fn a_zoomed_panel_shows_the_early_episodes_beside_the_main_plot() {
    let series = reward_series();
    let opts = CurveOptions {
        vertical_markers: vec![(300.0, "stage 2".into()), (700.0, "stage 3".into())],
        zoom: Some(ZoomPanel {
            x_max: 1000.0,
            title: "episodes 1–1,000".into(),
        }),
        ..curve_options()
    };
    let png = plot_curves_png_bytes(&series, &opts).unwrap();
    keep_example("curves_zoomed.png", &png);
    let (w, h, rgb) = decode_png(&png);
    assert_eq!((w, h), (1000, 600));
    // Every series is drawn in the right-hand panel too.
    let right: Vec<u8> = rgb
        .chunks_exact(3 * w as usize)
        .flat_map(|row| row[3 * 700..].to_vec())
        .collect();
    for i in 0..series.len() {
        let c = series_color(i);
        assert!(
            count_color(&right, (c.0, c.1, c.2)) > 30,
            "series {i} missing from the zoomed panel"
        );
    }
    let svg = plot_curves_svg_string(&series, &opts).unwrap();
    assert!(svg.contains("episodes 1–1,000"));
    // The switch labels show in both panels.
    assert_eq!(svg.matches("stage 2").count(), 2);
    // A zoom ending before the data starts is refused, naming the field.
    let bad = CurveOptions {
        zoom: Some(ZoomPanel {
            x_max: -5.0,
            title: String::new(),
        }),
        ..curve_options()
    };
    let err = plot_curves_png_bytes(&series, &bad)
        .unwrap_err()
        .to_string();
    assert!(err.contains("zoom.x_max"), "{err}");
}

#[test]
fn rate_axis_zooms_on_high_rates_and_keeps_every_interval() {
    let x: Vec<f64> = (0..=6).map(f64::from).collect();
    let high = vec![RateSeries {
        name: "CPPO".into(),
        x: x.clone(),
        rate_pct: vec![100.0, 99.0, 98.0, 97.0, 96.0, 95.0, 95.5],
        low_pct: vec![98.1, 96.4, 95.0, 93.6, 92.3, 91.0, 91.6],
        high_pct: vec![100.0, 99.7, 99.2, 98.6, 98.0, 97.3, 97.7],
    }];
    let svg = plot_rates_svg_string(&high, &rate_options()).unwrap();
    let png = plot_rates_png_bytes(&high, &rate_options()).unwrap();
    keep_example("rates_high.png", &png);
    // Tick labels are those of a 90–100 % axis, not 0, 20, ..., 100.
    assert!(!svg.contains(">20<") && !svg.contains(">40<"), "{svg}");
    let (lo, hi) = cppo_plot::fit_rate_axis(91.0, 100.0);
    assert!(lo < 91.0 && hi > 100.0);
}
