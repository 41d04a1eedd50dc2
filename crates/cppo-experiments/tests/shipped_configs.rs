//! The shipped configs in `configs/` parse and validate, and they are the built-in ones
//! (compiled in), so `cppo train --config configs/cppo.toml` and `cppo train --method cppo`
//! train the same thing.

use cppo_experiments::method::Method;
use cppo_experiments::{ExperimentConfig, ReproduceConfig};
use std::path::PathBuf;

fn configs_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../configs")
}

#[test]
fn method_configs_parse_validate_and_are_the_built_in_ones() {
    for m in Method::ALL {
        let path = configs_dir().join(format!("{}.toml", m.name()));
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text, m.config_toml(), "{} is compiled in", path.display());
        let shipped = ExperimentConfig::from_toml_file(&path).unwrap();
        assert_eq!(shipped.method, m.name(), "{}", path.display());
        shipped.validate().unwrap();
        assert_eq!(shipped, m.config(), "{}", path.display());
        // The resolved experiment.toml a run writes reads back as the same config.
        let resolved =
            ExperimentConfig::from_toml_str(&shipped.to_toml_string(), "resolved", None).unwrap();
        assert_eq!(resolved, shipped, "{}", path.display());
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

#[test]
fn the_multi_agent_config_is_cppo_with_two_controlled_vehicles() {
    let path = configs_dir().join("cppo_multi_agent.toml");
    let mut shipped = ExperimentConfig::from_toml_file(&path).unwrap();
    shipped.validate().unwrap();
    assert_eq!(shipped.task.scenario.controlled_vehicles, 2);
    assert_eq!(shipped.method, "cppo_multi_agent");
    // Everything else is CPPO's: the curriculum, clipping, PPO settings and budgets.
    shipped.method = "cppo".into();
    shipped.task.scenario.controlled_vehicles = 1;
    assert_eq!(shipped, Method::Cppo.config());
}
