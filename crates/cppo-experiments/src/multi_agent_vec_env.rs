//! Several controlled vehicles per world for the PPO trainer, with one shared policy
//! (parameter sharing): each agent of each world is one row of the batch, so the trainer's
//! rollout, GAE and update are the single-agent ones.
//!
//! `num_envs` rows = `num_envs / K` worlds of [`MultiAgentTaskEnv`] × K agents; row
//! `w·K + k` is agent k of world w. Episode k of world w is seeded `episode_seed(run_seed, w,
//! k)`, whatever the order in which worlds finish.
//!
//! An agent's episode ends when its vehicle arrives, crashes, leaves the road or times out:
//! its row reports `terminated` (or `truncated` for a time-out) with its last observation in
//! `final_obs`, and a finished episode with the task's info (outcome, N_car, N_sv, time). The
//! world runs on until every agent is done; meanwhile a finished agent's row is idle (zero
//! observation, reward 0, its action ignored: the "black death" of multi-agent PPO), and the
//! idle stretch is closed as truncated, with a zero final observation, when the world is reset,
//! so that no return flows between it and the next episode. Idle rows are not episodes.

use cppo_env::config::{ConfigError, CountRange, TaskConfig};
use cppo_env::env::StepInfo;
use cppo_env::multi_agent::{MultiAgentError, MultiAgentTaskEnv};
use cppo_env::seeding::episode_seed;
use cppo_ppo::{EnvError, EpisodeStats, StepBuffers};

/// One world and its agents' running episodes.
struct World {
    env: MultiAgentTaskEnv,
    /// Episodes started in this world (the next seed's index).
    episode: u64,
    /// Per agent: return and decisions of its running episode; whether it is idle.
    returns: Vec<f64>,
    lengths: Vec<u32>,
    idle: Vec<bool>,
    infos: Vec<Option<StepInfo>>,
}

/// `num_envs / K` multi-agent worlds as `num_envs` rows.
pub struct MultiAgentBatch {
    worlds: Vec<World>,
    agents: usize,
    obs_dim: usize,
    run_seed: u64,
    /// Scratch: one world's observations (K blocks).
    world_obs: Vec<f32>,
}

fn env_error(e: MultiAgentError) -> EnvError {
    EnvError::new(e.to_string())
}

impl MultiAgentBatch {
    /// `num_envs` rows of `agents`-agent worlds of the task `config` (`num_envs` a multiple
    /// of `agents`).
    pub fn new(config: &TaskConfig, num_envs: usize, agents: usize) -> Result<Self, ConfigError> {
        if agents == 0 || num_envs == 0 || !num_envs.is_multiple_of(agents) {
            return Err(ConfigError::Invalid {
                field: "ppo.num_envs".into(),
                expected: format!("a positive multiple of scenario.controlled_vehicles ({agents})"),
                got: num_envs.to_string(),
            });
        }
        let env = MultiAgentTaskEnv::new(config.clone(), agents).map_err(|e| match e {
            MultiAgentError::Config(c) => c,
            other => ConfigError::Invalid {
                field: "scenario.controlled_vehicles".into(),
                expected: other.to_string(),
                got: agents.to_string(),
            },
        })?;
        let obs_dim = env.obs_dim();
        let world = World {
            env,
            episode: 0,
            returns: vec![0.0; agents],
            lengths: vec![0; agents],
            idle: vec![false; agents],
            infos: vec![None; agents],
        };
        let worlds = (0..num_envs / agents)
            .map(|_| World {
                env: world.env.clone(),
                episode: 0,
                returns: world.returns.clone(),
                lengths: world.lengths.clone(),
                idle: world.idle.clone(),
                infos: world.infos.clone(),
            })
            .collect();
        Ok(MultiAgentBatch {
            worlds,
            agents,
            obs_dim,
            run_seed: 0,
            world_obs: vec![0.0; agents * obs_dim],
        })
    }

    pub fn num_envs(&self) -> usize {
        self.worlds.len() * self.agents
    }

    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    pub fn agents(&self) -> usize {
        self.agents
    }

    /// The N_sv range of the episodes that start from now on (`None`: the task's).
    pub fn set_vehicle_range(&mut self, range: Option<CountRange>) {
        for w in &mut self.worlds {
            w.env.set_vehicle_range(range);
        }
    }

    fn start_episode(&mut self, w: usize, obs: &mut [f32]) -> Result<(), EnvError> {
        let seed = episode_seed(self.run_seed, w as u64, self.worlds[w].episode);
        let world = &mut self.worlds[w];
        world.episode += 1;
        world.returns.fill(0.0);
        world.lengths.fill(0);
        world.idle.fill(false);
        world.env.reset(seed, obs).map_err(env_error)
    }

    /// Reset every world from `run_seed`; `obs` gets `[num_envs × obs_dim]`.
    pub fn reset(&mut self, run_seed: u64, obs: &mut [f32]) -> Result<(), EnvError> {
        if obs.len() != self.num_envs() * self.obs_dim {
            return Err(EnvError::new(format!(
                "observation buffer has length {}, expected {}",
                obs.len(),
                self.num_envs() * self.obs_dim
            )));
        }
        self.run_seed = run_seed;
        let block = self.agents * self.obs_dim;
        for w in 0..self.worlds.len() {
            self.worlds[w].episode = 0;
            self.start_episode(w, &mut obs[w * block..(w + 1) * block])?;
        }
        Ok(())
    }

    /// One decision of every world (see the module docs); `out` is sized for every row.
    pub fn step(&mut self, actions: &[u32], out: &mut StepBuffers) -> Result<(), EnvError> {
        out.clear_episodes();
        let (k_agents, d) = (self.agents, self.obs_dim);
        if actions.len() != self.num_envs() {
            return Err(EnvError::new(format!(
                "{} actions for {} rows: expected one per row",
                actions.len(),
                self.num_envs()
            )));
        }
        let mut world_obs = std::mem::take(&mut self.world_obs);
        for w in 0..self.worlds.len() {
            let rows = w * k_agents..(w + 1) * k_agents;
            let world = &mut self.worlds[w];
            world
                .env
                .step(&actions[rows.clone()], &mut world_obs, &mut world.infos)
                .map_err(env_error)?;
            for k in 0..k_agents {
                let r = rows.start + k;
                let obs_k = &world_obs[k * d..(k + 1) * d];
                out.obs[r * d..(r + 1) * d].copy_from_slice(obs_k);
                out.terminated[r] = false;
                out.truncated[r] = false;
                out.rewards[r] = 0.0;
                let Some(info) = world.infos[k] else {
                    continue; // idle
                };
                out.rewards[r] = info.reward as f32;
                world.returns[k] += info.reward;
                world.lengths[k] += 1;
                if let Some(outcome) = info.outcome {
                    out.terminated[r] = info.terminated;
                    out.truncated[r] = info.truncated;
                    out.final_obs[r * d..(r + 1) * d].copy_from_slice(obs_k);
                    out.push_episode(
                        EpisodeStats {
                            env_index: r,
                            episode_return: world.returns[k],
                            length: world.lengths[k],
                        },
                        &[
                            outcome.code() as f64,
                            info.n_car as f64,
                            info.n_sv as f64,
                            info.time_s,
                        ],
                    );
                    world.idle[k] = true;
                }
            }
            if !world.env.is_running() {
                // Close the idle stretches of the agents that finished earlier.
                for k in 0..k_agents {
                    let r = rows.start + k;
                    if world.infos[k].is_none() {
                        out.truncated[r] = true;
                        out.final_obs[r * d..(r + 1) * d].fill(0.0);
                    }
                }
                self.start_episode(w, &mut world_obs)?;
                out.obs[rows.start * d..rows.end * d].copy_from_slice(&world_obs);
            }
        }
        self.world_obs = world_obs;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_are_agents_and_idle_rows_end_with_the_world() {
        let cfg = TaskConfig::default();
        let mut batch = MultiAgentBatch::new(&cfg, 6, 2).unwrap();
        let d = batch.obs_dim();
        let mut obs = vec![0.0; 6 * d];
        batch.reset(4, &mut obs).unwrap();
        let mut out = StepBuffers::new(6, d, 4);
        let mut episodes = 0;
        let mut idle_closed = 0;
        for t in 0..120 {
            let actions: Vec<u32> = (0..6).map(|i| [3, 1, 3][(t + i) % 3]).collect();
            batch.step(&actions, &mut out).unwrap();
            for e in out.episodes() {
                assert!(out.terminated[e.env_index] || out.truncated[e.env_index]);
                assert!(e.length > 0);
                episodes += 1;
            }
            for r in 0..6 {
                let ended = out.episodes().iter().any(|e| e.env_index == r);
                if out.truncated[r] && !ended {
                    // An idle stretch closed at the world's reset: zero final observation.
                    assert!(out.final_obs[r * d..(r + 1) * d].iter().all(|&x| x == 0.0));
                    idle_closed += 1;
                }
            }
        }
        assert!(episodes >= 12, "{episodes} agent episodes");
        assert!(idle_closed > 0, "some agent finished before the other");
    }

    #[test]
    fn a_batch_is_a_pure_function_of_the_seed() {
        let cfg = TaskConfig::default();
        let run = || {
            let mut batch = MultiAgentBatch::new(&cfg, 4, 2).unwrap();
            let d = batch.obs_dim();
            let mut obs = vec![0.0; 4 * d];
            batch.reset(11, &mut obs).unwrap();
            let mut out = StepBuffers::new(4, d, 4);
            let mut trace = Vec::new();
            for t in 0..60u32 {
                batch.step(&[t % 5, 3, 1, 3], &mut out).unwrap();
                trace.extend_from_slice(&out.rewards);
            }
            (trace, out.obs.clone())
        };
        assert_eq!(run(), run());
    }

    #[test]
    fn num_envs_must_be_a_multiple_of_the_agents() {
        let err = MultiAgentBatch::new(&TaskConfig::default(), 5, 2)
            .err()
            .unwrap();
        assert!(err.to_string().contains("ppo.num_envs"), "{err}");
    }
}
