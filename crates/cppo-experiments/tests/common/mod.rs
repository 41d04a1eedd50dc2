//! Shared helpers of the integration tests (included with `mod common;`).
#![allow(dead_code)]

use cppo_env::config::CountRange;
use cppo_experiments::experiment_config::{ExperimentConfig, StageClip, StageConfig};
use cppo_experiments::method::Method;
use std::path::Path;

/// A curriculum small enough for tests: CPPO's quick config with three 16-episode stages.
pub fn tiny_cppo() -> ExperimentConfig {
    let mut c = Method::Cppo.quick_config();
    for s in &mut c.curriculum.stages {
        s.episodes = Some(16);
    }
    c.validation.episodes = 3;
    c
}

/// A two-stage run with the given carry-over options.
pub fn two_stages(carry_value: bool, carry_optimizer: bool) -> ExperimentConfig {
    let mut c = tiny_cppo();
    c.curriculum.stages.truncate(2);
    c.curriculum.carry_value_network = carry_value;
    c.curriculum.carry_optimizer = carry_optimizer;
    c.curriculum.stages[1] = StageConfig {
        name: "two".into(),
        vehicles: CountRange::Fixed(2),
        episodes: Some(16),
        steps: None,
        promotion: None,
        clip: StageClip::Constant(0.2),
    };
    c
}

/// The CSV file without its `wall_*` columns (the only machine-dependent ones).
pub fn csv_without_wall_columns(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    let keep: Vec<usize> = (0..header.len())
        .filter(|&i| !header[i].starts_with("wall_"))
        .collect();
    let mut out = String::new();
    for line in std::iter::once(header.join(",")).chain(lines.map(String::from)) {
        let cells: Vec<&str> = line.split(',').collect();
        let row: Vec<&str> = keep.iter().map(|&i| cells[i]).collect();
        out.push_str(&row.join(","));
        out.push('\n');
    }
    out
}
