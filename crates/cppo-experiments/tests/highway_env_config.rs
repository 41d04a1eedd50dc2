//! `configs/cppo_highway_env.toml` (CPPO trained on highway-env's dynamics) parses and
//! validates, is the CPPO curriculum and PPO settings of `configs/cppo.toml`, and its task is
//! the default task on highway-env's dynamics (`on_highway_env_dynamics`): the one
//! `cppo reproduce` evaluates every policy on.

use cppo_env::config::{RewardKind, TaskConfig};
use cppo_experiments::method::Method;
use cppo_experiments::reproduce::on_highway_env_dynamics;
use cppo_experiments::ExperimentConfig;
use std::path::PathBuf;

fn shipped() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../configs/cppo_highway_env.toml")
}

#[test]
fn cppo_highway_env_config_is_cppo_on_highway_env_dynamics() {
    let cfg = ExperimentConfig::from_toml_file(&shipped()).unwrap();
    cfg.validate().unwrap();
    assert_eq!(cfg.method, "cppo_highway_env");
    let cppo = Method::Cppo.config();
    assert_eq!(cfg.ppo, cppo.ppo);
    assert_eq!(cfg.curriculum, cppo.curriculum);
    assert_eq!(cfg.validation, cppo.validation);
    assert_eq!(cfg.task, on_highway_env_dynamics(&TaskConfig::default()));
    assert_eq!(
        cfg.task.simulation.quirks,
        TaskConfig::highway_env().simulation.quirks
    );
    assert_eq!(cfg.task.traffic.tow_crashed_after_s, f64::INFINITY);
    assert_eq!(cfg.task.ego.max_accel_mps2, f64::INFINITY);
    assert_eq!(cfg.task.ego.max_steering_deg, 60.0);
    assert_eq!(cfg.task.reward.kind, RewardKind::Cppo);
    // The resolved experiment.toml a run writes reads back as the same config.
    let resolved =
        ExperimentConfig::from_toml_str(&cfg.to_toml_string(), "resolved", None).unwrap();
    assert_eq!(resolved, cfg);
}
