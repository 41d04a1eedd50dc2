//! The task configs shipped in `configs/` parse, and `configs/task.toml` lists exactly the
//! defaults (so the file documents the real behaviour).

use cppo_env::config::{RewardKind, TaskConfig};
use std::path::PathBuf;

fn configs_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../configs")
}

#[test]
fn task_toml_is_the_default() {
    let cfg = TaskConfig::from_toml_file(&configs_dir().join("task.toml")).unwrap();
    assert_eq!(cfg, TaskConfig::default());
}

#[test]
fn presets_ship_as_files() {
    let paper = TaskConfig::from_toml_file(&configs_dir().join("paper.toml")).unwrap();
    assert_eq!(paper, TaskConfig::paper());
    let he = TaskConfig::from_toml_file(&configs_dir().join("highway_env_reward.toml")).unwrap();
    assert_eq!(he.reward.kind, RewardKind::HighwayEnv);
    assert_eq!(he, TaskConfig::highway_env());
}
