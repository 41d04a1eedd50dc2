//! The paper's figures from our runs: reward curves (Fig. 2) and success rate versus the
//! number of surrounding vehicles (Fig. 4), drawn with `cppo-plot`.

use crate::error::ExperimentError;
use crate::eval_report::{csv_field, EvalRow};
use cppo_plot::{
    plot_curves, plot_rates, savgol_filter, CurveOptions, RateOptions, RateSeries, Series,
    ZoomPanel,
};
use std::path::Path;

/// Most points drawn per curve (longer curves are thinned after smoothing, so the SVG stays
/// small; smoothing is done on every episode).
pub const MAX_CURVE_POINTS: usize = 2_000;

/// Reads one numeric column of a CSV file with a header row.
pub fn read_csv_column(path: &Path, column: &str) -> Result<Vec<f64>, ExperimentError> {
    // A missing or unreadable file stays an I/O error (Python maps it to FileNotFoundError).
    std::fs::metadata(path).map_err(ExperimentError::io(path))?;
    cppo_io::csv_table::read_column(path, column)
        .map_err(|e| ExperimentError::config(e.path, e.message))
}

/// One method's smoothed reward curve: each seed's episode rewards smoothed with a
/// Savitzky–Golay filter, cut to the shortest seed; the mean over seeds with a min–max band
/// when there are several.
pub fn reward_series(
    name: &str,
    runs: &[Vec<f64>],
    window: usize,
    order: usize,
) -> Result<Series, ExperimentError> {
    let plot_err = |e: cppo_plot::PlotError| ExperimentError::Plot {
        path: "reward_curves".into(),
        message: format!("{name}: {e}"),
    };
    let smoothed: Vec<Vec<f64>> = runs
        .iter()
        .map(|r| savgol_filter(r, window, order).map_err(plot_err))
        .collect::<Result<_, _>>()?;
    let len = smoothed.iter().map(Vec::len).min().unwrap_or(0);
    if len == 0 {
        return Err(ExperimentError::Plot {
            path: "reward_curves".into(),
            message: format!("{name}: no finished episodes"),
        });
    }
    let stride = len.div_ceil(MAX_CURVE_POINTS);
    let picks: Vec<usize> = (0..len)
        .step_by(stride)
        .chain(std::iter::once(len - 1))
        .collect();
    let mut picks = picks;
    picks.dedup();
    let at = |i: usize, f: fn(&mut dyn Iterator<Item = f64>) -> f64| {
        let mut it = smoothed.iter().map(move |s| s[i]);
        f(&mut it)
    };
    let x: Vec<f64> = picks.iter().map(|&i| (i + 1) as f64).collect();
    let y: Vec<f64> = picks
        .iter()
        .map(|&i| {
            at(i, |it| {
                let v: Vec<f64> = it.collect();
                v.iter().sum::<f64>() / v.len() as f64
            })
        })
        .collect();
    let band = (smoothed.len() > 1).then(|| {
        (
            picks
                .iter()
                .map(|&i| at(i, |it| it.fold(f64::INFINITY, f64::min)))
                .collect(),
            picks
                .iter()
                .map(|&i| at(i, |it| it.fold(f64::NEG_INFINITY, f64::max)))
                .collect(),
        )
    });
    Ok(Series {
        name: name.to_string(),
        x,
        y,
        band,
    })
}

/// The early stages get a zoomed panel when they end within this fraction of the episodes
/// (the paper's stages 1 and 2 end at 2,000 and 5,000 of 100,000: 5 % of the width).
const ZOOM_WHEN_EARLY_STAGES_WITHIN: f64 = 0.25;
/// The zoomed panel runs this far past the last switch, so that the start of the last stage
/// shows too.
const ZOOM_PAST_LAST_SWITCH: f64 = 1.5;

/// A panel zoomed on the stages before the last switch when they are a small part of the
/// run, `None` otherwise (no switch, or early stages wide enough to read).
pub fn early_stages_zoom(switches: &[(f64, String)], last_episode: f64) -> Option<ZoomPanel> {
    let last_switch = switches.iter().map(|(x, _)| *x).fold(f64::NAN, f64::max);
    if !(last_switch.is_finite() && last_episode > 0.0)
        || last_switch > ZOOM_WHEN_EARLY_STAGES_WITHIN * last_episode
    {
        return None;
    }
    let x_max = (last_switch * ZOOM_PAST_LAST_SWITCH).round().max(2.0);
    Some(ZoomPanel {
        x_max,
        title: format!("episodes 1–{} (the early stages)", thousands(x_max as u64)),
    })
}

/// 12345 as "12,345".
pub(crate) fn thousands(n: u64) -> String {
    let digits = n.to_string();
    let mut out = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

/// Writes `reward_curves.png` and `.svg` into `out`, with dashed lines at `switches`
/// (episode, label), and a panel zoomed on the early stages when they are short.
pub fn write_reward_curves(
    out: &Path,
    series: &[Series],
    switches: &[(f64, String)],
) -> Result<(), ExperimentError> {
    let last_episode = series
        .iter()
        .filter_map(|s| s.x.last().copied())
        .fold(0.0, f64::max);
    let opts = CurveOptions {
        title: "Episode reward during training (Savitzky–Golay smoothed)".into(),
        x_label: "episode".into(),
        y_label: "episode reward".into(),
        vertical_markers: switches.to_vec(),
        zoom: early_stages_zoom(switches, last_episode),
        ..CurveOptions::default()
    };
    let png = out.join("reward_curves.png");
    plot_curves(&png, &out.join("reward_curves.svg"), series, &opts).map_err(|e| {
        ExperimentError::Plot {
            path: png.clone(),
            message: e.to_string(),
        }
    })
}

/// Writes `success_rate.png` and `.svg` into `out`: success rate versus N_sv with 95 %
/// Wilson interval bars, one series per `(label, rows)`.
pub fn write_success_rates(
    out: &Path,
    methods: &[(String, Vec<EvalRow>)],
) -> Result<(), ExperimentError> {
    let series: Vec<RateSeries> = methods
        .iter()
        .map(|(name, rows)| RateSeries {
            name: name.clone(),
            x: rows.iter().map(|r| r.n_sv as f64).collect(),
            rate_pct: rows.iter().map(|r| r.success).collect(),
            low_pct: rows
                .iter()
                .map(|r| r.success_ci[0].min(r.success))
                .collect(),
            high_pct: rows
                .iter()
                .map(|r| r.success_ci[1].max(r.success))
                .collect(),
        })
        .collect();
    let opts = RateOptions {
        title: "Success rate on held-out evaluation seeds (95 % Wilson intervals)".into(),
        x_label: "surrounding vehicles N_sv".into(),
        y_label: "success rate (%)".into(),
        ..RateOptions::default()
    };
    let png = out.join("success_rate.png");
    plot_rates(&png, &out.join("success_rate.svg"), &series, &opts).map_err(|e| {
        ExperimentError::Plot {
            path: png.clone(),
            message: e.to_string(),
        }
    })
}

/// The smoothed curves as CSV (`method,episode,reward,min,max`), beside the figure.
pub fn curves_csv(series: &[Series]) -> String {
    let mut s = String::from("method,episode,smoothed_reward,band_min,band_max\n");
    for c in series {
        for (i, (&x, &y)) in c.x.iter().zip(&c.y).enumerate() {
            let (lo, hi) = match &c.band {
                Some((lo, hi)) => (lo[i].to_string(), hi[i].to_string()),
                None => (String::new(), String::new()),
            };
            s.push_str(&format!("{},{x},{y},{lo},{hi}\n", csv_field(&c.name)));
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_columns_are_read_and_bad_files_named() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("u.csv");
        std::fs::write(&path, "update,success\n1,0.5\n\n2,1\n").unwrap();
        assert_eq!(read_csv_column(&path, "success").unwrap(), vec![0.5, 1.0]);
        let missing = read_csv_column(&path, "wall").unwrap_err().to_string();
        assert!(
            missing.contains("u.csv") && missing.contains("no column `wall`"),
            "{missing}"
        );
        std::fs::write(&path, "update,success\n1,x\n").unwrap();
        let bad = read_csv_column(&path, "success").unwrap_err().to_string();
        assert!(bad.contains("row 1") && bad.contains("success"), "{bad}");
        let gone = read_csv_column(&dir.path().join("none.csv"), "success").unwrap_err();
        assert!(matches!(gone, ExperimentError::Io { .. }), "{gone}");
    }

    #[test]
    fn one_seed_has_no_band_and_several_have_min_max() {
        let a: Vec<f64> = (0..50).map(|i| i as f64).collect();
        let b: Vec<f64> = (0..40).map(|i| i as f64 + 2.0).collect();
        let one = reward_series("a", std::slice::from_ref(&a), 11, 2).unwrap();
        assert!(one.band.is_none());
        assert_eq!(one.x.len(), 50);
        // A linear signal passes a quadratic Savitzky–Golay filter unchanged.
        assert!((one.y[10] - 10.0).abs() < 1e-9);
        let two = reward_series("ab", &[a, b], 11, 2).unwrap();
        let (lo, hi) = two.band.as_ref().unwrap();
        assert_eq!(two.x.len(), 40);
        assert!((lo[5] - 5.0).abs() < 1e-9 && (hi[5] - 7.0).abs() < 1e-9);
        assert!((two.y[5] - 6.0).abs() < 1e-9);
    }

    #[test]
    fn short_early_stages_get_a_zoomed_panel() {
        let switches = |xs: &[f64]| -> Vec<(f64, String)> {
            xs.iter().map(|x| (*x, format!("at {x}"))).collect()
        };
        // The paper's budgets: stages end at 2,000 and 5,000 of 100,000 episodes.
        let zoom = early_stages_zoom(&switches(&[2_164.0, 5_210.0]), 100_000.0).unwrap();
        assert_eq!(zoom.x_max, 7_815.0);
        assert_eq!(zoom.title, "episodes 1–7,815 (the early stages)");
        // Early stages a third of the run are readable without one.
        assert!(early_stages_zoom(&switches(&[36.0, 67.0]), 95.0).is_none());
        // No switches (a PPO baseline alone), no zoom.
        assert!(early_stages_zoom(&[], 1_000.0).is_none());
        assert_eq!(thousands(999), "999");
        assert_eq!(thousands(1_000), "1,000");
        assert_eq!(thousands(1_234_567), "1,234,567");
    }

    #[test]
    fn long_curves_are_thinned_but_keep_their_ends() {
        let a: Vec<f64> = (0..10_001).map(|i| (i % 7) as f64).collect();
        let s = reward_series("a", &[a], 101, 3).unwrap();
        assert!(s.x.len() <= MAX_CURVE_POINTS + 1);
        assert_eq!(s.x[0], 1.0);
        assert_eq!(*s.x.last().unwrap(), 10_001.0);
    }
}
