//! The settings of `cppo reproduce` (`configs/reproduce.toml`): seeds, evaluation, plots.

use crate::error::ExperimentError;
use cppo_env::config::MAX_SURROUNDING_VEHICLES;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Final evaluation settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EvalSettings {
    /// Episodes per vehicle count. Default 200 (the paper's).
    pub episodes: usize,
    /// Vehicle counts. Default 0..=6 (the paper's Fig. 4).
    pub vehicles: Vec<u32>,
    /// Evaluation seed (disjoint from training seeds). Default 0.
    pub seed: u64,
}

impl Default for EvalSettings {
    fn default() -> Self {
        EvalSettings {
            episodes: 200,
            vehicles: (0..=6).collect(),
            seed: 0,
        }
    }
}

/// Reward-curve smoothing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlotSettings {
    /// Savitzky–Golay window (episodes, odd). Default 2001 (4 % of the default 50,000 episodes).
    pub savgol_window: usize,
    /// Savitzky–Golay polynomial order (< window). Default 3.
    pub savgol_order: usize,
}

impl Default for PlotSettings {
    fn default() -> Self {
        PlotSettings {
            savgol_window: 2001,
            savgol_order: 3,
        }
    }
}

/// Settings of a reproduction (`reproduce.toml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ReproduceConfig {
    /// Seeds per method (K). Default 1.
    pub seeds: usize,
    /// Seed k of every method trains with `first_seed + k`. Default 0.
    pub first_seed: u64,
    /// Final evaluation.
    pub eval: EvalSettings,
    /// Figures.
    pub plot: PlotSettings,
    /// Validation success rates (%) for the time-to-success table. Default [70, 80, 90].
    pub time_to_success_pct: Vec<f64>,
}

impl Default for ReproduceConfig {
    fn default() -> Self {
        ReproduceConfig {
            seeds: 1,
            first_seed: 0,
            eval: EvalSettings::default(),
            plot: PlotSettings::default(),
            time_to_success_pct: vec![70.0, 80.0, 90.0],
        }
    }
}

impl ReproduceConfig {
    /// The CI setting: 10 evaluation episodes per count and a short smoothing window.
    pub fn quick() -> ReproduceConfig {
        ReproduceConfig {
            eval: EvalSettings {
                episodes: 10,
                ..EvalSettings::default()
            },
            plot: PlotSettings {
                savgol_window: 11,
                savgol_order: 2,
            },
            ..ReproduceConfig::default()
        }
    }

    /// Reads and validates a settings file; errors name the file and the field.
    pub fn from_toml_file(path: &Path) -> Result<ReproduceConfig, ExperimentError> {
        let origin = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| ExperimentError::config(&origin, format!("cannot read: {e}")))?;
        let cfg: ReproduceConfig = cppo_io::toml_error::parse(&text)
            .map_err(|e| ExperimentError::config(&origin, e.to_string()))?;
        cfg.validate()
            .map_err(|m| ExperimentError::config(&origin, m))?;
        Ok(cfg)
    }

    /// Checks every field; the message names the first bad one.
    pub fn validate(&self) -> Result<(), String> {
        if self.seeds == 0 {
            return Err("field `seeds`: expected at least 1, got 0".into());
        }
        if self.eval.episodes == 0 {
            return Err("field `eval.episodes`: expected at least 1, got 0".into());
        }
        if self.eval.vehicles.is_empty() {
            return Err("field `eval.vehicles`: expected a non-empty list".into());
        }
        if let Some(n) = self
            .eval
            .vehicles
            .iter()
            .find(|&&n| n > MAX_SURROUNDING_VEHICLES)
        {
            return Err(format!(
                "field `eval.vehicles`: expected counts <= {MAX_SURROUNDING_VEHICLES}, got {n}"
            ));
        }
        let p = &self.plot;
        if p.savgol_window < 3 || p.savgol_window.is_multiple_of(2) {
            return Err(format!(
                "field `plot.savgol_window`: expected an odd number >= 3, got {}",
                p.savgol_window
            ));
        }
        if p.savgol_order >= p.savgol_window {
            return Err(format!(
                "field `plot.savgol_order`: expected less than the window {}, got {}",
                p.savgol_window, p.savgol_order
            ));
        }
        if let Some(t) = self
            .time_to_success_pct
            .iter()
            .find(|t| !(t.is_finite() && **t > 0.0 && **t <= 100.0))
        {
            return Err(format!(
                "field `time_to_success_pct`: expected rates in (0, 100], got {t}"
            ));
        }
        Ok(())
    }
}
