//! N intersection-v0 environments stepped together into buffers allocated once, with
//! Gymnasium's same-step autoreset: what `SyncVectorEnv(autoreset_mode=SAME_STEP)` over N
//! highway-env envs does, in Rust. An env whose episode ends in a step keeps that step's
//! observation and info in `final_obs` / `final_infos` and is reset at once without a seed
//! (its generator goes on, as `env.reset()` does), so `obs` and `infos` hold the first
//! observation and the reset info of its next episode.
//!
//! The envs are independent, so stepping them on several threads gives the same numbers as
//! stepping them one by one.

use super::{
    AgentStepInfo, IntersectionConfig, IntersectionConfigError, IntersectionEnv,
    IntersectionEnvError, IntersectionStepInfo,
};
use rayon::prelude::*;

/// One step's actions, env after env (with several controlled vehicles, each env's agents
/// in turn).
#[derive(Debug, Clone, Copy)]
pub enum BatchActions<'a> {
    /// Discrete action indices (`DiscreteMetaAction`, `DiscreteAction`): one per agent.
    Discrete(&'a [u32]),
    /// `ContinuousAction`: `size` values per agent, env after env; `float32` as in
    /// [`IntersectionEnv::step_continuous`].
    Continuous { values: &'a [f64], float32: bool },
}

/// One env with what its last step reported.
#[derive(Debug, Clone)]
struct Slot {
    env: IntersectionEnv,
    /// The info of the last step; where the episode ended, the reset info of the next one.
    info: IntersectionStepInfo,
    /// Where the episode ended in the last step: that step's info.
    final_info: IntersectionStepInfo,
    /// Whether the episode ended in the last step.
    ended: bool,
    /// Each agent's share of `info` and of `final_info` (capacity reserved: no allocation
    /// in a step).
    agents: Vec<AgentStepInfo>,
    final_agents: Vec<AgentStepInfo>,
    error: Option<IntersectionEnvError>,
}

impl Slot {
    /// Copy the env's per-agent infos into `agents` (or `final_agents`).
    fn record_agents(&mut self, last: bool) {
        let out = if last {
            &mut self.final_agents
        } else {
            &mut self.agents
        };
        out.clear();
        out.extend((0..self.env.agent_count()).filter_map(|k| self.env.agent_info(k)));
    }
}

/// The batch and its buffers (row i belongs to env i).
#[derive(Debug, Clone)]
pub struct IntersectionBatch {
    slots: Vec<Slot>,
    obs_len: usize,
    /// `[N × obs_len]`: the observation after the last step or reset.
    pub obs: Vec<f32>,
    /// `[N × obs_len]`: the last observation of the episodes that ended in the last step
    /// (other rows keep older values).
    pub final_obs: Vec<f32>,
    /// `[N]`: the last step's reward, terminated, truncated (of the episode that ended, for
    /// the rows that were reset).
    pub rewards: Vec<f64>,
    pub terminated: Vec<bool>,
    pub truncated: Vec<bool>,
}

/// An info of no episode (before the first reset).
fn empty_info() -> IntersectionStepInfo {
    IntersectionStepInfo {
        reward: 0.0,
        terminated: false,
        truncated: false,
        speed_mps: 0.0,
        crashed: false,
        arrived: false,
        collision_reward: 0.0,
        high_speed_reward: 0.0,
        arrived_reward: 0.0,
        on_road_reward: 0.0,
        time_s: 0.0,
    }
}

impl IntersectionBatch {
    /// `num_envs` environments of one config (validated).
    pub fn new(cfg: IntersectionConfig, num_envs: usize) -> Result<Self, IntersectionConfigError> {
        let env = IntersectionEnv::new(cfg)?;
        let obs_len = env.obs_buffer_len();
        let agents = env.agent_count();
        let slot = Slot {
            env,
            info: empty_info(),
            final_info: empty_info(),
            ended: false,
            agents: Vec::with_capacity(agents),
            final_agents: Vec::with_capacity(agents),
            error: None,
        };
        Ok(IntersectionBatch {
            slots: vec![slot; num_envs],
            obs_len,
            obs: vec![0.0; num_envs * obs_len],
            final_obs: vec![0.0; num_envs * obs_len],
            rewards: vec![0.0; num_envs],
            terminated: vec![false; num_envs],
            truncated: vec![false; num_envs],
        })
    }

    pub fn num_envs(&self) -> usize {
        self.slots.len()
    }

    /// Length of one env's flat observation (every agent's, in agent order).
    pub fn obs_len(&self) -> usize {
        self.obs_len
    }

    /// Controlled vehicles per env.
    pub fn agent_count(&self) -> usize {
        self.slots.first().map_or(1, |s| s.env.agent_count())
    }

    /// Env i's per-agent infos of the last step or reset (the reset's where its episode
    /// ended).
    pub fn agent_infos(&self, i: usize) -> &[AgentStepInfo] {
        &self.slots[i].agents
    }

    /// Env i's per-agent infos of the last step if its episode ended in it.
    pub fn final_agent_infos(&self, i: usize) -> Option<&[AgentStepInfo]> {
        let slot = &self.slots[i];
        slot.ended.then_some(slot.final_agents.as_slice())
    }

    pub fn env(&self, i: usize) -> &IntersectionEnv {
        &self.slots[i].env
    }

    pub fn env_mut(&mut self, i: usize) -> &mut IntersectionEnv {
        &mut self.slots[i].env
    }

    /// Env i's info of the last step or reset (the reset info where its episode ended).
    pub fn info(&self, i: usize) -> &IntersectionStepInfo {
        &self.slots[i].info
    }

    /// Env i's last-step info if its episode ended in the last step.
    pub fn final_info(&self, i: usize) -> Option<&IntersectionStepInfo> {
        let slot = &self.slots[i];
        slot.ended.then_some(&slot.final_info)
    }

    /// Reset env i with `seeds[i]` (`Some`: Gymnasium's `reset(seed=s)`; `None`: `reset()`,
    /// the generator going on). `seeds` has one entry per env.
    pub fn reset(&mut self, seeds: &[Option<u128>]) -> Result<(), IntersectionEnvError> {
        assert_eq!(seeds.len(), self.slots.len(), "one seed per env");
        let len = self.obs_len;
        for (i, (slot, seed)) in self.slots.iter_mut().zip(seeds).enumerate() {
            let obs = &mut self.obs[i * len..(i + 1) * len];
            match seed {
                Some(s) => slot.env.reset_entropy(*s, obs)?,
                None => slot.env.reset_continue(obs)?,
            }
            slot.info = slot.env.info().unwrap_or_else(empty_info);
            slot.record_agents(false);
            slot.ended = false;
        }
        self.terminated.fill(false);
        self.truncated.fill(false);
        self.rewards.fill(0.0);
        Ok(())
    }

    /// Step every env with its action (see the module docs), on rayon's current pool. The
    /// first env that refuses its action (by index) gives the error; the others have
    /// stepped. Allocation-free (an error aside).
    pub fn step(&mut self, actions: BatchActions<'_>) -> Result<(), IntersectionEnvError> {
        let n = self.slots.len();
        let agents = self.agent_count();
        let size = match actions {
            BatchActions::Discrete(a) => {
                assert!(
                    n > 0 && a.len().is_multiple_of(n) && (1..=agents).contains(&(a.len() / n)),
                    "the same number of actions per env, one per agent at most"
                );
                a.len() / n
            }
            BatchActions::Continuous { values, .. } => {
                assert!(
                    n > 0 && values.len().is_multiple_of(n),
                    "the same number of values per env"
                );
                values.len() / n
            }
        };
        let len = self.obs_len.max(1);
        self.slots
            .par_iter_mut()
            .zip(self.obs.par_chunks_mut(len))
            .zip(self.final_obs.par_chunks_mut(len))
            .enumerate()
            .for_each(|(i, ((slot, obs), final_obs))| {
                let result = match actions {
                    BatchActions::Discrete(a) => {
                        slot.env.step_agents(&a[i * size..(i + 1) * size], obs)
                    }
                    BatchActions::Continuous { values, float32 } => {
                        let row = &values[i * size..(i + 1) * size];
                        slot.env.step_continuous(row, float32, obs)
                    }
                };
                slot.ended = false;
                slot.error = match result {
                    Err(e) => Some(e),
                    Ok(step) if step.terminated || step.truncated => {
                        final_obs.copy_from_slice(obs);
                        slot.final_info = step;
                        slot.record_agents(true);
                        slot.ended = true;
                        let reset = slot.env.reset_continue(obs);
                        slot.info = slot.env.info().unwrap_or_else(empty_info);
                        slot.record_agents(false);
                        reset.err()
                    }
                    Ok(step) => {
                        slot.info = step;
                        slot.record_agents(false);
                        None
                    }
                };
            });
        for (i, slot) in self.slots.iter_mut().enumerate() {
            let step = if slot.ended {
                &slot.final_info
            } else {
                &slot.info
            };
            self.rewards[i] = step.reward;
            self.terminated[i] = step.terminated;
            self.truncated[i] = step.truncated;
        }
        match self.slots.iter_mut().find_map(|s| s.error.take()) {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_batch_plays_the_episodes_of_single_envs_and_resets_on_the_same_step() {
        let cfg = IntersectionConfig::default();
        let mut batch = IntersectionBatch::new(cfg.clone(), 3).unwrap();
        let mut singles: Vec<IntersectionEnv> = (0..3)
            .map(|_| IntersectionEnv::new(cfg.clone()).unwrap())
            .collect();
        let len = batch.obs_len();
        let mut obs = vec![0.0; len];
        batch.reset(&[Some(5), Some(6), Some(7)]).unwrap();
        for (i, env) in singles.iter_mut().enumerate() {
            env.reset(5 + i as u64, &mut obs).unwrap();
            assert_eq!(&batch.obs[i * len..(i + 1) * len], &obs[..]);
        }
        let mut endings = 0;
        for step in 0..40u32 {
            let actions: Vec<u32> = (0..3).map(|i| (step + i) % 3).collect();
            batch.step(BatchActions::Discrete(&actions)).unwrap();
            for (i, env) in singles.iter_mut().enumerate() {
                let info = env.step(actions[i], &mut obs).unwrap();
                assert_eq!(batch.rewards[i], info.reward);
                assert_eq!(batch.terminated[i], info.terminated);
                assert_eq!(batch.truncated[i], info.truncated);
                if info.terminated || info.truncated {
                    endings += 1;
                    assert_eq!(&batch.final_obs[i * len..(i + 1) * len], &obs[..]);
                    assert_eq!(batch.final_info(i), Some(&info));
                    env.reset_continue(&mut obs).unwrap();
                    assert_eq!(batch.info(i), &env.info().unwrap());
                } else {
                    assert_eq!(batch.final_info(i), None);
                }
                assert_eq!(
                    &batch.obs[i * len..(i + 1) * len],
                    &obs[..],
                    "env {i} step {step}"
                );
            }
        }
        assert!(endings >= 3, "episodes ended and were reset: {endings}");
    }

    #[test]
    fn a_refused_action_is_the_first_env_error() {
        let mut batch = IntersectionBatch::new(IntersectionConfig::default(), 2).unwrap();
        assert_eq!(
            batch.step(BatchActions::Discrete(&[0, 0])),
            Err(IntersectionEnvError::NotRunning)
        );
        batch.reset(&[Some(1), None]).unwrap();
        assert_eq!(
            batch.step(BatchActions::Discrete(&[0, 7])),
            Err(IntersectionEnvError::BadAction(7, 3))
        );
        assert!(batch
            .step(BatchActions::Continuous {
                values: &[0.0, 0.0],
                float32: false
            })
            .is_err());
    }
}
