//! The CPPO task as a [`cppo_ppo::VecEnv`]: [`cppo_env::batched::BatchedEnv`] behind the
//! trainer's batched-environment trait.
//!
//! * Episode info (per finished episode, in this order): `outcome` (code 0 success,
//!   1 collision, 2 time-out, 3 off-road, see [`Outcome::code`]), `n_car`, `n_sv`, `time_s`.
//! * [`EnvDescription::extra`] holds the observation spec and the resolved task config, so a
//!   saved policy says exactly which task and observation layout it was trained on.
//! * `save_state` / `restore_state`: the batch's [`BatchState`] as JSON (the current episode
//!   and actions of every slot; an episode is a pure function of its seed and actions).

use cppo_env::batched::{BatchState, BatchedEnv};
use cppo_env::config::{ConfigError, TaskConfig};
use cppo_env::env::{ACTION_NAMES, NUM_ACTIONS};
use cppo_env::outcome::Outcome;
use cppo_ppo::{
    EnvDescription, EnvError, EpisodeStats as PpoEpisodeStats, OutcomeField, StepBuffers, VecEnv,
};

/// Task name stored in checkpoints.
pub const TASK_NAME: &str = "cppo-intersection";
/// Names of the episode-info numbers, in order.
pub const EPISODE_INFO: [&str; 4] = ["outcome", "n_car", "n_sv", "time_s"];
/// Index of the outcome code among [`EPISODE_INFO`].
pub const OUTCOME_INFO_INDEX: usize = 0;

/// `num_envs` copies of the CPPO task for the PPO trainer.
pub struct TaskVecEnv {
    batch: BatchedEnv,
    config: TaskConfig,
    description: EnvDescription,
}

impl TaskVecEnv {
    /// `num_envs` copies of the task `config` (validated).
    pub fn new(config: &TaskConfig, num_envs: usize) -> Result<TaskVecEnv, ConfigError> {
        let batch = BatchedEnv::new(config, num_envs)?;
        let spec = batch.env(0).observation_spec();
        let description = EnvDescription {
            name: TASK_NAME.to_string(),
            obs_shape: vec![batch.obs_dim()],
            action_names: ACTION_NAMES.iter().map(|s| s.to_string()).collect(),
            episode_info: EPISODE_INFO.iter().map(|s| s.to_string()).collect(),
            outcome: Some(OutcomeField {
                info_index: OUTCOME_INFO_INDEX,
                names: Outcome::ALL.iter().map(|o| o.name().to_string()).collect(),
            }),
            extra: serde_json::json!({
                "observation": spec,
                "task": config,
            }),
        };
        Ok(TaskVecEnv {
            batch,
            config: config.clone(),
            description,
        })
    }

    /// The task config every copy runs.
    pub fn task_config(&self) -> &TaskConfig {
        &self.config
    }

    /// The underlying batch.
    pub fn batch(&self) -> &BatchedEnv {
        &self.batch
    }
}

impl VecEnv for TaskVecEnv {
    fn description(&self) -> EnvDescription {
        self.description.clone()
    }

    fn num_envs(&self) -> usize {
        self.batch.num_envs()
    }

    fn obs_dim(&self) -> usize {
        self.batch.obs_dim()
    }

    fn num_actions(&self) -> usize {
        NUM_ACTIONS
    }

    fn episode_info_dim(&self) -> usize {
        EPISODE_INFO.len()
    }

    fn reset(&mut self, seed: u64, obs: &mut [f32]) -> Result<(), EnvError> {
        if obs.len() != self.batch.obs.len() {
            return Err(EnvError::new(format!(
                "observation buffer has length {}, expected {}",
                obs.len(),
                self.batch.obs.len()
            )));
        }
        self.batch.reset(seed);
        obs.copy_from_slice(&self.batch.obs);
        Ok(())
    }

    fn step(&mut self, actions: &[u32], out: &mut StepBuffers) -> Result<(), EnvError> {
        out.clear_episodes();
        self.batch
            .step(actions)
            .map_err(|e| EnvError::new(e.to_string()))?;
        let b = &self.batch;
        out.obs.copy_from_slice(&b.obs);
        out.rewards.copy_from_slice(&b.rewards);
        out.terminated.copy_from_slice(&b.terminated);
        out.truncated.copy_from_slice(&b.truncated);
        for (i, finished) in b.finished.iter().enumerate() {
            if let Some(e) = finished {
                let d = b.obs_dim();
                out.final_obs[i * d..(i + 1) * d].copy_from_slice(&b.final_obs[i * d..(i + 1) * d]);
                out.push_episode(
                    PpoEpisodeStats {
                        env_index: e.env_index,
                        episode_return: e.episode_return,
                        length: e.length,
                    },
                    &[
                        e.outcome.code() as f64,
                        e.n_car as f64,
                        e.n_sv as f64,
                        e.time_s,
                    ],
                );
            }
        }
        Ok(())
    }

    fn save_state(&self) -> Option<Vec<u8>> {
        serde_json::to_vec(&self.batch.save_state()).ok()
    }

    fn restore_state(&mut self, state: &[u8]) -> Result<(), EnvError> {
        let state: BatchState = serde_json::from_slice(state)
            .map_err(|e| EnvError::new(format!("saved environment state is not valid: {e}")))?;
        self.batch.restore_state(&state).map_err(EnvError::new)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn description_names_outcomes_and_info() {
        let env = TaskVecEnv::new(&TaskConfig::default(), 2).unwrap();
        let d = env.description();
        assert_eq!(d.obs_dim(), env.obs_dim());
        assert_eq!(d.num_actions(), 5);
        assert_eq!(d.episode_info, EPISODE_INFO);
        assert_eq!(
            d.outcome.unwrap().names,
            ["success", "collision", "timeout", "offroad"]
        );
        assert_eq!(d.extra["observation"]["dim"], env.obs_dim());
        assert!(d.extra["task"]["traffic"].is_object());
    }

    #[test]
    fn steps_report_finished_episodes_with_info() {
        let mut env = TaskVecEnv::new(&TaskConfig::default(), 3).unwrap();
        let mut obs = vec![0.0; 3 * env.obs_dim()];
        env.reset(5, &mut obs).unwrap();
        let mut out = StepBuffers::new(3, env.obs_dim(), 4);
        let mut finished = 0;
        for _ in 0..200 {
            env.step(&[3, 3, 1], &mut out).unwrap();
            for k in 0..out.episodes().len() {
                let info = out.episode_info(k);
                assert!(Outcome::from_code(info[0] as u8).is_some());
                assert_eq!(info[2], 4.0, "default N_sv");
                let i = out.episodes()[k].env_index;
                assert!(out.terminated[i] || out.truncated[i]);
                finished += 1;
            }
        }
        assert!(finished > 3);
    }
}
