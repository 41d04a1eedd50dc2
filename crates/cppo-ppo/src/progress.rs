//! A thin progress-bar layer over `indicatif`, hidden when disabled or when stderr is not a
//! terminal (scripts, CI).

use crate::metrics::UpdateMetrics;
use crate::vec_env::EnvDescription;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;

/// Training progress display: environment steps with ETA, mean return, and the rate of the
/// first outcome (e.g. success) when the environment reports outcomes.
#[derive(Debug)]
pub struct Progress {
    bar: ProgressBar,
}

impl Progress {
    /// A bar up to `total_steps`, drawn on stderr only if `enabled` and stderr is a terminal.
    pub fn new(total_steps: u64, enabled: bool) -> Self {
        let bar = if enabled && std::io::stderr().is_terminal() {
            let bar =
                ProgressBar::with_draw_target(Some(total_steps), ProgressDrawTarget::stderr());
            let style = ProgressStyle::with_template(
                "{elapsed_precise} [{bar:30}] {human_pos}/{human_len} steps ({per_sec}, ETA {eta}) {msg}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> ");
            bar.set_style(style);
            bar
        } else {
            ProgressBar::hidden()
        };
        Self { bar }
    }

    /// A progress display that draws nothing.
    pub fn hidden() -> Self {
        Self {
            bar: ProgressBar::hidden(),
        }
    }

    /// Shows the state after an update.
    pub fn update(&self, m: &UpdateMetrics, env: Option<&EnvDescription>) {
        self.bar.set_position(m.global_step);
        let mut msg = format!("update {} | return {:.1}", m.update, m.episode_return_mean);
        if let (Some(outcome), Some(rate)) = (
            env.and_then(|e| e.outcome.as_ref()),
            m.outcome_rates.first(),
        ) {
            if let Some(name) = outcome.names.first() {
                msg.push_str(&format!(" | {name} {:.0}%", rate * 100.0));
            }
        }
        self.bar.set_message(msg);
    }

    /// Removes the bar.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}
