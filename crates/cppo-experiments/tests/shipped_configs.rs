//! The shipped configs in `configs/` equal the built-in ones, so `cppo train --config
//! configs/cppo.toml` and `cppo train --method cppo` train the same thing.

use cppo_experiments::method::Method;
use cppo_experiments::{ExperimentConfig, ReproduceConfig};
use std::path::PathBuf;

fn configs_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../configs")
}

#[test]
fn method_configs_equal_the_built_in_ones() {
    for m in Method::ALL {
        let path = configs_dir().join(format!("{}.toml", m.name()));
        let shipped = ExperimentConfig::from_toml_file(&path).unwrap();
        let built_in = m.config().validated("<built-in>").unwrap();
        assert_eq!(shipped, built_in, "{}", path.display());
    }
}

#[test]
fn reproduce_settings_equal_the_defaults() {
    let path = configs_dir().join("reproduce.toml");
    assert_eq!(
        ReproduceConfig::from_toml_file(&path).unwrap(),
        ReproduceConfig::default()
    );
}

#[test]
fn the_baselines_share_cppo_budget_task_and_hyper_parameters() {
    let cppo = Method::Cppo.config();
    for m in [Method::PpoEps015, Method::PpoEps025] {
        let b = m.config();
        assert_eq!(b.total_episodes(), cppo.total_episodes());
        assert_eq!((&b.task, &b.ppo), (&cppo.task, &cppo.ppo));
        assert_eq!(b.curriculum.stages.len(), 1);
        assert_eq!(
            b.curriculum.stages[0].vehicles,
            cppo.curriculum.stages[2].vehicles
        );
    }
}
