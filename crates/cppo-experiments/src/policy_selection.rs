//! Which policy a run ships: the best validation checkpoint, kept beside the last policy.
//!
//! After every validation point the current policy becomes the run's best when
//! * its mean validation success (over `validation.vehicles`, validation seeds only) is at
//!   least the best so far (a tie goes to the later, longer-trained policy), and
//! * it succeeds in every one of `validation.empty_road_episodes` greedy episodes on the empty
//!   road (N_sv = 0, validation seeds; in a multi-agent run with its K vehicles, every one of
//!   which must arrive). The regular validation's 50 empty-road episodes cannot
//!   see a policy that leaves the road in 0.4 % of them; this check runs only for candidates,
//!   so it costs little.
//!
//! The best policy is saved in [`BEST_POLICY_DIR`] (assembled in a temporary directory and
//! renamed in, so a crash never leaves half of one), with the run's last-stage `task.toml`
//! and `experiment.toml` like every stage policy. `validation.ship` names the policy the run
//! ships ([`ShipPolicy`]); without a qualifying validation point the last policy is shipped.

use crate::batch_evaluation::evaluate_policy;
use crate::error::ExperimentError;
use crate::evaluation::POLICY_TASK_FILE;
use crate::experiment_config::ExperimentConfig;
use crate::multi_agent_evaluation::evaluate_multi_agent;
use crate::run_dir::{remove_dir_if_present, rename, write_text, EXPERIMENT_FILE};
use crate::run_logs::ValidationPoint;
use crate::task_vec_env::TaskVecEnv;
use cppo_ppo::{Policy, Trainer};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Directory of the best validation policy inside a run directory.
pub const BEST_POLICY_DIR: &str = "pi_best";
const BEST_POLICY_TMP_DIR: &str = "pi_best.tmp";

/// The policy a run ships.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ShipPolicy {
    /// The best validation checkpoint ([`BEST_POLICY_DIR`]).
    #[default]
    Best,
    /// The last stage's final policy.
    Last,
}

/// The validation point whose policy is the run's best.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BestValidation {
    /// Updates done at that point.
    pub update: u64,
    /// Finished training episodes at that point.
    pub episodes_total: u64,
    /// Stage (0-based) at that point.
    pub stage: usize,
    /// Mean validation success over the validation vehicle counts (%).
    pub success: f64,
    /// Empty-road episodes it succeeded in, all of those played (`validation.empty_road_episodes`).
    pub empty_road_episodes: usize,
}

/// Whether `point` improves on `best` by score alone (before the empty-road check).
pub fn is_candidate(point: &ValidationPoint, best: Option<&BestValidation>) -> bool {
    best.is_none_or(|b| point.success >= b.success)
}

/// Greedy success of the trainer's policy in all of `episodes` empty-road validation
/// episodes.
fn passes_empty_road(
    cfg: &ExperimentConfig,
    trainer: &Trainer,
    episodes: usize,
) -> Result<bool, ExperimentError> {
    if episodes == 0 {
        return Ok(true);
    }
    let agents = cfg.task.scenario.controlled_vehicles;
    if agents > 1 {
        // A multi-agent run's policy drives its K vehicles: every one must arrive.
        let mut policy = Policy::from_trainer(trainer);
        let rep = evaluate_multi_agent(
            &mut policy,
            &cfg.task,
            &[agents],
            &[0],
            episodes,
            cfg.validation.seed,
        )
        .map_err(|e| ExperimentError::config("validation", e.to_string()))?;
        return Ok(rep.cells.iter().all(|c| c.all_arrived == c.episodes));
    }
    let policy = Policy::from_trainer(trainer);
    let rep = evaluate_policy(
        &policy,
        &cfg.task,
        &[0],
        episodes,
        cfg.validation.seed,
        "validation",
    )?;
    Ok(rep.rows.iter().all(|r| r.success >= 100.0))
}

/// Considers the trainer's policy at validation point `point`: when it qualifies (see the
/// module's rules), saves it as the run's best in `out` and returns its record.
pub(crate) fn consider(
    cfg: &ExperimentConfig,
    out: &Path,
    trainer: &Trainer,
    env: &TaskVecEnv,
    point: &ValidationPoint,
    best: Option<&BestValidation>,
) -> Result<Option<BestValidation>, ExperimentError> {
    if !is_candidate(point, best) {
        return Ok(None);
    }
    let episodes = cfg.validation.empty_road_episodes;
    if !passes_empty_road(cfg, trainer, episodes)? {
        return Ok(None);
    }
    save_best_policy(cfg, out, trainer, env)?;
    Ok(Some(BestValidation {
        update: point.update,
        episodes_total: point.episodes_total,
        stage: point.stage,
        success: point.success,
        empty_road_episodes: episodes,
    }))
}

fn save_best_policy(
    cfg: &ExperimentConfig,
    out: &Path,
    trainer: &Trainer,
    env: &TaskVecEnv,
) -> Result<(), ExperimentError> {
    let tmp = out.join(BEST_POLICY_TMP_DIR);
    let dir = out.join(BEST_POLICY_DIR);
    remove_dir_if_present(&tmp)?;
    trainer.save_checkpoint(&tmp, Some(env))?;
    let last = cfg.curriculum.stages.last().expect("validated");
    write_text(
        &tmp.join(POLICY_TASK_FILE),
        &last.task(&cfg.task).to_toml_string(),
    )?;
    write_text(&tmp.join(EXPERIMENT_FILE), &cfg.to_toml_string())?;
    remove_dir_if_present(&dir)?;
    rename(&tmp, &dir)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(success: f64) -> ValidationPoint {
        ValidationPoint {
            update: 5,
            global_step: 100,
            episodes_total: 10,
            stage: 0,
            success,
            collision: 0.0,
            timeout: 0.0,
            offroad: 0.0,
            success_by_n_sv: vec![success],
            wall_train_s: 0.0,
        }
    }

    #[test]
    fn a_tie_goes_to_the_later_policy_and_a_worse_score_never_replaces_the_best() {
        let best = BestValidation {
            update: 5,
            episodes_total: 10,
            stage: 0,
            success: 90.0,
            empty_road_episodes: 1000,
        };
        assert!(is_candidate(&point(0.0), None));
        assert!(is_candidate(&point(90.0), Some(&best)));
        assert!(is_candidate(&point(95.5), Some(&best)));
        assert!(!is_candidate(&point(89.5), Some(&best)));
    }

    #[test]
    fn ship_policy_reads_its_toml_names() {
        #[derive(Deserialize)]
        struct T {
            ship: ShipPolicy,
        }
        let t: T = toml::from_str("ship = \"last\"").unwrap();
        assert_eq!(t.ship, ShipPolicy::Last);
        let t: T = toml::from_str("ship = \"best\"").unwrap();
        assert_eq!(t.ship, ShipPolicy::Best);
        assert!(toml::from_str::<T>("ship = \"first\"").is_err());
    }
}
