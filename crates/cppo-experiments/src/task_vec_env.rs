//! The CPPO task as a [`cppo_ppo::VecEnv`]: [`cppo_env::batched::BatchedEnv`] behind the
//! trainer's batched-environment trait.
//!
//! * Episode info (per finished episode, in this order): `outcome` (code 0 success,
//!   1 collision, 2 time-out, 3 off-road, see [`Outcome::code`]), `n_car`, `n_sv`, `time_s`.
//! * [`EnvDescription::extra`] holds the observation spec and the resolved task config, so a
//!   saved policy says exactly which task and observation layout it was trained on.
//! * `save_state` / `restore_state`: the batch's [`BatchState`] as JSON (the current episode
//!   and actions of every slot; an episode is a pure function of its seed and actions).
//! * `groups`: the batch's [`BatchGroup`]s, so the trainer runs each group's rollout on one
//!   thread.
//! * With `scenario.controlled_vehicles` K > 1 the rows are the agents of `num_envs / K`
//!   multi-agent worlds ([`crate::multi_agent_vec_env`]), stepped as a whole, without a
//!   saved state (a resumed run starts new episodes).

use crate::multi_agent_vec_env::MultiAgentBatch;
use cppo_env::batched::{BatchGroup, BatchState, BatchedEnv, EpisodeStats as BatchEpisodeStats};
use cppo_env::config::{ConfigError, CountRange, TaskConfig};
use cppo_env::env::{ACTION_NAMES, NUM_ACTIONS};
use cppo_env::outcome::Outcome;
use cppo_ppo::{
    EnvDescription, EnvError, EnvGroup, EpisodeStats as PpoEpisodeStats, OutcomeField, StepBuffers,
    VecEnv,
};

/// Task name stored in checkpoints.
pub const TASK_NAME: &str = "cppo-intersection";
/// Names of the episode-info numbers, in order.
pub const EPISODE_INFO: [&str; 4] = ["outcome", "n_car", "n_sv", "time_s"];
/// Index of the outcome code among [`EPISODE_INFO`].
pub const OUTCOME_INFO_INDEX: usize = 0;
/// Index of N_sv among [`EPISODE_INFO`].
pub const N_SV_INFO_INDEX: usize = 2;

/// The rows: copies of the single-agent task, or the agents of multi-agent worlds.
enum Rows {
    Single(BatchedEnv),
    Multi(MultiAgentBatch),
}

/// `num_envs` copies of the CPPO task for the PPO trainer.
pub struct TaskVecEnv {
    rows: Rows,
    config: TaskConfig,
    description: EnvDescription,
}

impl TaskVecEnv {
    /// `num_envs` copies of the task `config` (validated).
    pub fn new(config: &TaskConfig, num_envs: usize) -> Result<TaskVecEnv, ConfigError> {
        let agents = config.scenario.controlled_vehicles;
        let rows = if agents > 1 {
            Rows::Multi(MultiAgentBatch::new(config, num_envs, agents)?)
        } else {
            Rows::Single(BatchedEnv::new(config, num_envs)?)
        };
        let spec = cppo_env::env::TaskEnv::new(config.clone())?.observation_spec();
        let description = EnvDescription {
            name: TASK_NAME.to_string(),
            obs_shape: vec![spec.dim],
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
            rows,
            config: config.clone(),
            description,
        })
    }

    /// The task config every copy runs.
    pub fn task_config(&self) -> &TaskConfig {
        &self.config
    }

    /// Draw N_sv from `range` in the episodes that start from now on (an automatic
    /// curriculum's level); `None`: the task's `traffic.vehicles`. [`TaskVecEnv::task_config`]
    /// keeps the task as configured.
    pub fn set_vehicle_range(&mut self, range: Option<CountRange>) {
        match &mut self.rows {
            Rows::Single(b) => b.set_vehicle_range(range),
            Rows::Multi(m) => m.set_vehicle_range(range),
        }
    }
}

impl VecEnv for TaskVecEnv {
    fn description(&self) -> EnvDescription {
        self.description.clone()
    }

    fn num_envs(&self) -> usize {
        match &self.rows {
            Rows::Single(b) => b.num_envs(),
            Rows::Multi(m) => m.num_envs(),
        }
    }

    fn obs_dim(&self) -> usize {
        match &self.rows {
            Rows::Single(b) => b.obs_dim(),
            Rows::Multi(m) => m.obs_dim(),
        }
    }

    fn num_actions(&self) -> usize {
        NUM_ACTIONS
    }

    fn episode_info_dim(&self) -> usize {
        EPISODE_INFO.len()
    }

    fn reset(&mut self, seed: u64, obs: &mut [f32]) -> Result<(), EnvError> {
        let batch = match &mut self.rows {
            Rows::Single(b) => b,
            Rows::Multi(m) => return m.reset(seed, obs),
        };
        if obs.len() != batch.obs.len() {
            return Err(EnvError::new(format!(
                "observation buffer has length {}, expected {}",
                obs.len(),
                batch.obs.len()
            )));
        }
        batch.reset(seed);
        obs.copy_from_slice(&batch.obs);
        Ok(())
    }

    fn step(&mut self, actions: &[u32], out: &mut StepBuffers) -> Result<(), EnvError> {
        let batch = match &mut self.rows {
            Rows::Single(b) => b,
            Rows::Multi(m) => return m.step(actions, out),
        };
        out.clear_episodes();
        batch
            .step(actions)
            .map_err(|e| EnvError::new(e.to_string()))?;
        let b = &*batch;
        let rows = StepRows {
            obs_dim: b.obs_dim(),
            obs: &b.obs,
            final_obs: &b.final_obs,
            rewards: &b.rewards,
            terminated: &b.terminated,
            truncated: &b.truncated,
            finished: &b.finished,
        };
        rows.write_into(out);
        Ok(())
    }

    fn groups(&mut self, group_envs: usize) -> Option<Vec<Box<dyn EnvGroup + Send + '_>>> {
        let Rows::Single(batch) = &mut self.rows else {
            return None;
        };
        let groups = batch
            .groups_mut(group_envs)
            .into_iter()
            .map(|group| Box::new(TaskEnvGroup { group }) as Box<dyn EnvGroup + Send + '_>)
            .collect();
        Some(groups)
    }

    fn save_state(&self) -> Option<Vec<u8>> {
        match &self.rows {
            Rows::Single(b) => serde_json::to_vec(&b.save_state()).ok(),
            Rows::Multi(_) => None,
        }
    }

    fn restore_state(&mut self, state: &[u8]) -> Result<(), EnvError> {
        let Rows::Single(batch) = &mut self.rows else {
            return Err(EnvError::new(
                "a multi-agent run has no saved environment state",
            ));
        };
        let state: BatchState = serde_json::from_slice(state)
            .map_err(|e| EnvError::new(format!("saved environment state is not valid: {e}")))?;
        batch.restore_state(&state).map_err(EnvError::new)
    }
}

/// A group of the batch's copies, stepped on its own ([`VecEnv::groups`]).
struct TaskEnvGroup<'a> {
    group: BatchGroup<'a>,
}

impl EnvGroup for TaskEnvGroup<'_> {
    fn first_env(&self) -> usize {
        self.group.first_env()
    }

    fn num_envs(&self) -> usize {
        self.group.num_envs()
    }

    fn step(&mut self, actions: &[u32], out: &mut StepBuffers) -> Result<(), EnvError> {
        out.clear_episodes();
        self.group
            .step(actions)
            .map_err(|e| EnvError::new(e.to_string()))?;
        let g = &self.group;
        let rows = StepRows {
            obs_dim: g.obs_dim(),
            obs: g.obs,
            final_obs: g.final_obs,
            rewards: g.rewards,
            terminated: g.terminated,
            truncated: g.truncated,
            finished: g.finished,
        };
        rows.write_into(out);
        Ok(())
    }
}

/// The rows of the batch's buffers a step wrote (all copies, or one group's).
struct StepRows<'a> {
    obs_dim: usize,
    obs: &'a [f32],
    final_obs: &'a [f32],
    rewards: &'a [f32],
    terminated: &'a [bool],
    truncated: &'a [bool],
    finished: &'a [Option<BatchEpisodeStats>],
}

impl StepRows<'_> {
    /// Copies the rows into the trainer's buffers, with the finished episodes' info.
    fn write_into(&self, out: &mut StepBuffers) {
        let d = self.obs_dim;
        out.obs.copy_from_slice(self.obs);
        out.rewards.copy_from_slice(self.rewards);
        out.terminated.copy_from_slice(self.terminated);
        out.truncated.copy_from_slice(self.truncated);
        for (j, finished) in self.finished.iter().enumerate() {
            if let Some(e) = finished {
                out.final_obs[j * d..(j + 1) * d]
                    .copy_from_slice(&self.final_obs[j * d..(j + 1) * d]);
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

    #[test]
    fn groups_report_what_the_whole_batch_reports() {
        let mut whole = TaskVecEnv::new(&TaskConfig::default(), 5).unwrap();
        let mut split = TaskVecEnv::new(&TaskConfig::default(), 5).unwrap();
        let d = whole.obs_dim();
        let mut obs = vec![0.0; 5 * d];
        whole.reset(8, &mut obs).unwrap();
        split.reset(8, &mut obs).unwrap();
        let mut out = StepBuffers::new(5, d, 4);
        let mut group_out = [StepBuffers::new(3, d, 4), StepBuffers::new(2, d, 4)];
        let mut finished = 0;
        for t in 0..150 {
            let actions: Vec<u32> = (0..5).map(|i| ((t + 2 * i) % 5) as u32).collect();
            whole.step(&actions, &mut out).unwrap();
            let mut groups = split.groups(3).unwrap();
            assert_eq!(groups.len(), 2);
            for (g, o) in groups.iter_mut().zip(&mut group_out) {
                let first = g.first_env();
                g.step(&actions[first..first + g.num_envs()], o).unwrap();
            }
            let [a, b] = &group_out;
            assert_eq!(out.obs, [&a.obs[..], &b.obs[..]].concat());
            assert_eq!(out.rewards, [&a.rewards[..], &b.rewards[..]].concat());
            assert_eq!(
                out.terminated,
                [&a.terminated[..], &b.terminated[..]].concat()
            );
            assert_eq!(out.truncated, [&a.truncated[..], &b.truncated[..]].concat());
            let grouped: Vec<_> = a.episodes().iter().chain(b.episodes()).copied().collect();
            assert_eq!(out.episodes(), grouped);
            for (k, e) in out.episodes().iter().enumerate() {
                let (o, j) = if e.env_index < 3 {
                    (a, e.env_index)
                } else {
                    (b, e.env_index - 3)
                };
                let rows = |buf: &[f32], r: usize| buf[r * d..(r + 1) * d].to_vec();
                assert_eq!(rows(&out.final_obs, e.env_index), rows(&o.final_obs, j));
                let in_group = o.episodes().iter().position(|x| x == e).unwrap();
                assert_eq!(out.episode_info(k), o.episode_info(in_group));
                finished += 1;
            }
        }
        assert!(finished > 3, "episodes end inside the groups");
    }
}
