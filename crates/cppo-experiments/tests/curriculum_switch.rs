//! At a stage switch the next stage starts from the previous stage's policy (weights equal to
//! the saved π1), and the value network and optimizer are carried over or reset as configured.

mod common;

use common::two_stages;
use cppo_experiments::training_run::{train, RunObserver, RunOptions, RunSummary};
use cppo_ppo::{ParamGroup, Policy, PolicyValueNet, Trainer, UpdateReport};
use std::path::PathBuf;

/// Network and optimizer state after the last update and at each stage start.
#[derive(Default)]
struct Recorder {
    last_critic: Vec<f32>,
    last_adam_steps: u64,
    /// (actor, critic, actor Adam steps) at the start of each stage.
    starts: Vec<(Vec<f32>, Vec<f32>, u64)>,
    /// (critic, actor Adam steps) after the last update of the previous stage.
    ends: Vec<(Vec<f32>, u64)>,
}

impl RunObserver for Recorder {
    fn stage_started(&mut self, _stage: usize, t: &Trainer) {
        self.ends
            .push((self.last_critic.clone(), self.last_adam_steps));
        self.starts.push((
            t.network().params(ParamGroup::Actor).to_vec(),
            t.network().params(ParamGroup::Critic).to_vec(),
            t.optimizers().0.step,
        ));
    }

    fn update_done(&mut self, t: &Trainer, r: &UpdateReport) {
        self.last_critic = t.network().params(ParamGroup::Critic).to_vec();
        self.last_adam_steps = t.optimizers().0.step;
        assert!(r.episodes.iter().all(|e| e.stage == t.counters().stage));
    }
}

fn run(
    carry_value: bool,
    carry_optimizer: bool,
) -> (Recorder, RunSummary, PathBuf, tempfile::TempDir) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let mut rec = Recorder::default();
    let summary = train(
        &two_stages(carry_value, carry_optimizer),
        &out,
        &RunOptions::default(),
        &mut rec,
    )
    .unwrap();
    assert!(summary.completed);
    assert_eq!(summary.stages.len(), 2);
    assert_eq!(rec.starts.len(), 2);
    (rec, summary, out, dir)
}

#[test]
fn stage_two_starts_from_the_saved_stage_one_policy() {
    let (rec, summary, out, _dir) = run(true, true);
    assert!(
        summary.stages[0].end_episode >= 16,
        "stage 1 runs its 16-episode budget"
    );
    assert_eq!(
        summary.stages[1].start_episode,
        summary.stages[0].end_episode
    );
    let pi1 = Policy::load(&out.join("pi1")).unwrap();
    assert_eq!(
        pi1.actor().params(),
        &rec.starts[1].0[..],
        "stage 2 starts from π1's weights"
    );
    assert_eq!(rec.starts[1].1, rec.ends[1].0, "value network carried over");
    assert_eq!(rec.starts[1].2, rec.ends[1].1, "optimizer carried over");
    assert!(rec.starts[1].2 > 0);
    // Stage 2 trains the policy further, and each stage's policy keeps its traffic beside it.
    let pi2 = Policy::load(&out.join("pi2")).unwrap();
    assert_ne!(pi1.actor().params(), pi2.actor().params());
    let task1 = std::fs::read_to_string(out.join("pi1/task.toml")).unwrap();
    let task2 = std::fs::read_to_string(out.join("pi2/task.toml")).unwrap();
    assert!(
        task1.contains("vehicles = 0") && task2.contains("vehicles = 2"),
        "{task1}\n{task2}"
    );
}

#[test]
fn value_network_and_optimizer_can_be_reset_at_a_switch() {
    let (rec, _summary, out, _dir) = run(false, false);
    let pi1 = Policy::load(&out.join("pi1")).unwrap();
    assert_eq!(
        pi1.actor().params(),
        &rec.starts[1].0[..],
        "the policy is still carried over"
    );
    assert_ne!(
        rec.starts[1].1, rec.ends[1].0,
        "value network re-initialised"
    );
    assert_eq!(rec.starts[1].2, 0, "optimizer moments and step count reset");
}
