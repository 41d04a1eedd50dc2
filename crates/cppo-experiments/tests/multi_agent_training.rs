//! Multi-agent training: a tiny run of CPPO with two controlled vehicles sharing one policy
//! (`scenario.controlled_vehicles = 2`) trains through its curriculum, validates with every
//! vehicle driven by the policy, is reproducible, and its policy drives 2 to 4 vehicles in
//! `evaluate_multi_agent_policy`.

mod common;

use common::{csv_without_wall_columns, tiny_cppo};
use cppo_experiments::multi_agent_evaluation::evaluate_multi_agent_policy;
use cppo_experiments::training_run::{train, NoObserver, RunOptions, EPISODES_CSV, VALIDATION_CSV};

fn two_agents() -> cppo_experiments::experiment_config::ExperimentConfig {
    let mut cfg = tiny_cppo();
    cfg.task.scenario.controlled_vehicles = 2;
    cfg.validation.every_updates = 1;
    cfg
}

#[test]
fn a_two_agent_run_trains_validates_and_reproduces() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = two_agents();
    assert_eq!(cfg.ppo.num_envs % 2, 0);
    let opts = RunOptions {
        progress: false,
        stop_after_updates: None,
    };
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let summary = train(&cfg, &a, &opts, &mut NoObserver).unwrap();
    train(&cfg, &b, &opts, &mut NoObserver).unwrap();
    assert!(summary.completed);
    for f in [EPISODES_CSV, VALIDATION_CSV] {
        assert_eq!(
            csv_without_wall_columns(&a.join(f)),
            csv_without_wall_columns(&b.join(f)),
            "{f} differs between two runs of one seed"
        );
    }
    assert!(std::fs::read_to_string(a.join("task.toml"))
        .unwrap()
        .contains("controlled_vehicles = 2"));
    let task = cfg.task.clone();
    let report =
        evaluate_multi_agent_policy(&a.join("pi3"), &task, &[2, 3, 4], &[0, 2], 5, 0).unwrap();
    assert_eq!(report.cells.len(), 6);
    for c in &report.cells {
        let outcomes = c.agent_success + c.agent_collision + c.agent_timeout + c.agent_offroad;
        assert_eq!(
            outcomes,
            c.episodes * c.agents,
            "every agent episode has an outcome"
        );
        assert!(c.all_arrived <= c.episodes);
    }
}

#[test]
fn num_envs_that_do_not_split_into_worlds_are_refused() {
    let mut cfg = two_agents();
    cfg.ppo.num_envs = 3;
    cfg.ppo.minibatch_size = cfg.ppo.rollout_steps;
    let err = cfg.validate().unwrap_err();
    assert!(err.contains("ppo.num_envs"), "{err}");
}
