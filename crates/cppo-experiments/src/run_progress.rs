//! Progress of a run on stderr: an indicatif bar when stderr is a terminal, and otherwise
//! (a log file, a pipe, a batch job) a plain line every few seconds, so that progress also
//! reaches logs.
//!
//! A line reads `cppo seed 1: 120/1000 episodes (12.0%) | stage 1/3 | 850 decisions/s |
//! ETA 1m 04s | success 40% | validation 35%`. Decisions are environment steps (one per
//! env per policy step), counted over this process's training time, so a resumed run's
//! rate is its own.

use crate::experiment_config::ExperimentConfig;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::time::{Duration, Instant};

/// Seconds between two plain progress lines.
pub const LINE_EVERY: Duration = Duration::from_secs(5);

/// Where the run stands after an update.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Status {
    /// Finished episodes (episode budgets) or environment steps (step budgets).
    pub position: u64,
    /// Environment steps so far.
    pub global_step: u64,
    /// Current stage (0-based) and the number of stages.
    pub stage: usize,
    pub stages: usize,
    /// Success share of the last update's episodes (0–1; NaN without episodes).
    pub success: f64,
    /// Mean validation success (%) of the latest validation.
    pub validation: Option<f64>,
}

enum Mode {
    Hidden,
    Bar(ProgressBar),
    Lines { last: Option<Instant> },
}

/// The progress display of one run.
pub(crate) struct Progress {
    mode: Mode,
    label: String,
    total: u64,
    unit: &'static str,
    started: Instant,
    /// Position and environment steps when this process started (a resume starts late).
    start: (u64, u64),
}

impl Progress {
    /// A bar when `enabled` and stderr is a terminal, lines when `enabled` otherwise, and
    /// nothing when not `enabled`. `start` is the (position, environment steps) the run
    /// stands at now, from which rates are counted.
    pub(crate) fn new(cfg: &ExperimentConfig, enabled: bool, start: (u64, u64)) -> Progress {
        let (total, unit) = match cfg.total_episodes() {
            Some(e) => (e, "episodes"),
            None => (
                cfg.curriculum
                    .stages
                    .iter()
                    .map(|s| s.steps.unwrap_or(0))
                    .sum(),
                "steps",
            ),
        };
        let mode = if !enabled {
            Mode::Hidden
        } else if std::io::stderr().is_terminal() {
            Mode::Bar(bar(&cfg.method, total, unit))
        } else {
            Mode::Lines { last: None }
        };
        Progress {
            mode,
            label: format!("{} seed {}", cfg.method, cfg.seed),
            total,
            unit,
            started: Instant::now(),
            start,
        }
    }

    /// Shows `s` (a line at the first update, then at most every [`LINE_EVERY`]).
    pub(crate) fn update(&mut self, s: &Status) {
        let start = self.start;
        match &mut self.mode {
            Mode::Hidden => {}
            Mode::Bar(bar) => {
                bar.set_position(s.position);
                bar.set_message(bar_message(s));
            }
            Mode::Lines { last } => {
                let now = Instant::now();
                if last.is_none_or(|t| now.duration_since(t) >= LINE_EVERY) {
                    *last = Some(now);
                    let elapsed = self.started.elapsed().as_secs_f64();
                    eprintln!(
                        "{}",
                        plain_line(&self.label, self.total, self.unit, s, start, elapsed)
                    );
                }
            }
        }
    }

    /// Clears the bar, or writes the last line whatever the time since the previous one.
    pub(crate) fn finish(&mut self, s: Option<&Status>) {
        match &mut self.mode {
            Mode::Hidden => {}
            Mode::Bar(bar) => bar.finish_and_clear(),
            Mode::Lines { last } => {
                if let (Some(s), Some(_)) = (s, last.as_ref()) {
                    let start = self.start;
                    let elapsed = self.started.elapsed().as_secs_f64();
                    eprintln!(
                        "{}",
                        plain_line(&self.label, self.total, self.unit, s, start, elapsed)
                    );
                }
            }
        }
    }
}

fn bar(method: &str, total: u64, unit: &str) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
    let template = format!(
        "{{prefix}} {{elapsed_precise}} [{{bar:25}}] {{human_pos}}/{{human_len}} {unit} (ETA {{eta}}) {{msg}}"
    );
    bar.set_style(
        ProgressStyle::with_template(&template)
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar.set_prefix(method.to_string());
    bar
}

fn bar_message(s: &Status) -> String {
    let mut msg = format!(
        "stage {}/{} | success {:.0}%",
        s.stage + 1,
        s.stages,
        100.0 * s.success
    );
    if let Some(v) = s.validation {
        msg.push_str(&format!(" | validation {v:.0}%"));
    }
    msg
}

/// `1m 04s`, `2h 05m`, `12s`.
fn duration(seconds: f64) -> String {
    if !seconds.is_finite() || seconds < 0.0 {
        return "?".into();
    }
    let s = seconds.round() as u64;
    match s {
        0..60 => format!("{s}s"),
        60..3600 => format!("{}m {:02}s", s / 60, s % 60),
        _ => format!("{}h {:02}m", s / 3600, (s % 3600) / 60),
    }
}

/// One plain progress line; `start` is (position, environment steps) when this process
/// began and `elapsed_s` the seconds since.
fn plain_line(
    label: &str,
    total: u64,
    unit: &str,
    s: &Status,
    start: (u64, u64),
    elapsed_s: f64,
) -> String {
    // The last update may finish a few episodes past the budget: the share stops at 100 %.
    let pct = if total > 0 {
        (100.0 * s.position as f64 / total as f64).min(100.0)
    } else {
        0.0
    };
    let rate = |now: u64, then: u64| {
        if elapsed_s > 0.0 {
            now.saturating_sub(then) as f64 / elapsed_s
        } else {
            f64::NAN
        }
    };
    let decisions = rate(s.global_step, start.1);
    let eta = total.saturating_sub(s.position) as f64 / rate(s.position, start.0);
    let mut line = format!(
        "{label}: {}/{total} {unit} ({pct:.1}%) | stage {}/{} | {} decisions/s | ETA {}",
        s.position,
        s.stage + 1,
        s.stages,
        if decisions.is_finite() {
            format!("{decisions:.0}")
        } else {
            "?".into()
        },
        if s.position >= total {
            "0s".into()
        } else {
            duration(eta)
        },
    );
    if s.success.is_finite() {
        line.push_str(&format!(" | success {:.0}%", 100.0 * s.success));
    }
    if let Some(v) = s.validation {
        line.push_str(&format!(" | validation {v:.0}%"));
    }
    line
}

#[cfg(test)]
mod tests {
    use super::*;

    fn status(position: u64, global_step: u64) -> Status {
        Status {
            position,
            global_step,
            stage: 1,
            stages: 3,
            success: 0.4,
            validation: Some(35.0),
        }
    }

    #[test]
    fn a_line_has_position_stage_rate_and_eta() {
        // 100 of 1000 episodes and 8000 decisions in 10 s since the start: 800 decisions/s,
        // 10 episodes/s, so 900 episodes take 90 s.
        let line = plain_line(
            "cppo seed 1",
            1000,
            "episodes",
            &status(100, 8000),
            (0, 0),
            10.0,
        );
        assert_eq!(
            line,
            "cppo seed 1: 100/1000 episodes (10.0%) | stage 2/3 | 800 decisions/s | \
             ETA 1m 30s | success 40% | validation 35%"
        );
    }

    #[test]
    fn a_resumed_run_counts_its_rate_from_where_it_started() {
        let line = plain_line(
            "m seed 2",
            1000,
            "episodes",
            &status(600, 9000),
            (500, 8000),
            10.0,
        );
        assert!(line.contains("| 100 decisions/s |"), "{line}");
        assert!(line.contains("ETA 40s"), "{line}");
    }

    #[test]
    fn no_time_or_no_progress_gives_an_unknown_eta_not_a_panic() {
        let line = plain_line("m seed 0", 10, "steps", &status(0, 0), (0, 0), 0.0);
        assert!(line.contains("? decisions/s | ETA ?"), "{line}");
        let done = plain_line("m seed 0", 10, "steps", &status(12, 12), (0, 0), 1.0);
        assert!(done.contains("12/10 steps (100.0%)"), "{done}");
        assert!(done.contains("ETA 0s"), "{done}");
    }

    #[test]
    fn durations_read_as_minutes_and_hours() {
        assert_eq!(duration(12.4), "12s");
        assert_eq!(duration(64.0), "1m 04s");
        assert_eq!(duration(7500.0), "2h 05m");
        assert_eq!(duration(f64::INFINITY), "?");
    }
}
