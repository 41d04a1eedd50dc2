//! A group of consecutive env slots of a [`BatchedEnv`] with their rows of its buffers
//! ([`BatchedEnv::groups_mut`]), and the stepping of one slot that the whole batch and its
//! groups share.
//!
//! [`BatchedEnv`]: crate::batched::BatchedEnv
//! [`BatchedEnv::groups_mut`]: crate::batched::BatchedEnv::groups_mut

use crate::env::{EnvError, StepInfo};
use crate::episode_stats::EpisodeStats;
use crate::slot::{start_episode, Slot};
use rayon::prelude::*;

/// The fewest envs of one task when a step is split over the rayon pool. A group's step
/// (called from its own rayon task, [`BatchGroup::step`]) is then split in halves that
/// another thread may take: groups whose episodes cost less (fewer vehicles) finish early,
/// and their thread helps with the others' steps instead of waiting. Two envs (about 40 µs
/// of simulation with traffic) are long next to a steal.
const MIN_ENVS_PER_TASK: usize = 2;

/// What stepping one env slot touches: its index, the slot, its rows of the buffers
/// (obs, final_obs, reward, terminated, truncated, finished, info) and its action.
type SlotStep<'a> = (
    usize,
    (
        (
            (
                (
                    (((&'a mut Slot, &'a mut [f32]), &'a mut [f32]), &'a mut f32),
                    &'a mut bool,
                ),
                &'a mut bool,
            ),
            &'a mut Option<EpisodeStats>,
        ),
        &'a mut Option<StepInfo>,
    ),
    u32,
);

/// Consecutive slots `first_env ..` of a [`BatchedEnv`] with their rows of its buffers (the
/// same fields, for these envs only); see [`BatchedEnv::groups_mut`].
///
/// [`BatchedEnv`]: crate::batched::BatchedEnv
/// [`BatchedEnv::groups_mut`]: crate::batched::BatchedEnv::groups_mut
pub struct BatchGroup<'a> {
    pub(crate) first_env: usize,
    pub(crate) run_seed: u64,
    pub(crate) obs_dim: usize,
    pub(crate) slots: &'a mut [Slot],
    pub obs: &'a mut [f32],
    pub final_obs: &'a mut [f32],
    pub rewards: &'a mut [f32],
    pub terminated: &'a mut [bool],
    pub truncated: &'a mut [bool],
    /// `Some(stats)` for an env whose episode ended this step (`env_index` in the whole batch).
    pub finished: &'a mut [Option<EpisodeStats>],
    pub infos: &'a mut [Option<StepInfo>],
}

impl BatchGroup<'_> {
    /// Index of the group's first env in the batch.
    pub fn first_env(&self) -> usize {
        self.first_env
    }

    /// Envs in the group.
    pub fn num_envs(&self) -> usize {
        self.slots.len()
    }

    /// Observation length.
    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    /// Step every env of the group with its action. Called from a task on the rayon pool, the
    /// calling thread steps the envs unless an idle thread of the pool takes some of them; the
    /// results are the same either way.
    pub fn step(&mut self, actions: &[u32]) -> Result<(), EnvError> {
        check_actions(actions, self.slots.len())?;
        self.step_checked(actions, true)
    }

    /// Steps the envs (actions checked) on the rayon pool (`on_pool`) or on the calling
    /// thread alone.
    pub(crate) fn step_checked(&mut self, actions: &[u32], on_pool: bool) -> Result<(), EnvError> {
        let dim = self.obs_dim;
        let (first, run_seed) = (self.first_env, self.run_seed);
        if on_pool {
            self.slots
                .par_iter_mut()
                .zip(self.obs.par_chunks_mut(dim))
                .zip(self.final_obs.par_chunks_mut(dim))
                .zip(self.rewards.par_iter_mut())
                .zip(self.terminated.par_iter_mut())
                .zip(self.truncated.par_iter_mut())
                .zip(self.finished.par_iter_mut())
                .zip(self.infos.par_iter_mut())
                .with_min_len(MIN_ENVS_PER_TASK)
                .enumerate()
                .map(|(j, x)| (first + j, x, actions[j]))
                .try_for_each(|s| step_slot(run_seed, s))
        } else {
            self.slots
                .iter_mut()
                .zip(self.obs.chunks_mut(dim))
                .zip(self.final_obs.chunks_mut(dim))
                .zip(self.rewards.iter_mut())
                .zip(self.terminated.iter_mut())
                .zip(self.truncated.iter_mut())
                .zip(self.finished.iter_mut())
                .zip(self.infos.iter_mut())
                .enumerate()
                .map(|(j, x)| (first + j, x, actions[j]))
                .try_for_each(|s| step_slot(run_seed, s))
        }
    }
}

/// Errors unless there is one action in 0..5 per env.
pub(crate) fn check_actions(actions: &[u32], num_envs: usize) -> Result<(), EnvError> {
    if actions.len() != num_envs {
        return Err(EnvError::BadBuffer {
            got: actions.len(),
            expected: num_envs,
        });
    }
    if let Some(&bad) = actions
        .iter()
        .find(|&&a| a as usize >= crate::env::NUM_ACTIONS)
    {
        return Err(EnvError::BadAction(bad));
    }
    Ok(())
}

/// Steps env `i` (its slot and rows) with its action; auto-resets a finished episode.
fn step_slot(
    run_seed: u64,
    (i, (((((((slot, obs), final_obs), reward), term), trunc), finished), step_info), action): SlotStep<'_>,
) -> Result<(), EnvError> {
    let info: StepInfo = slot.env.step(action, obs)?;
    *step_info = Some(info);
    slot.actions.push(action as u8);
    slot.episode_return += info.reward;
    *reward = info.reward as f32;
    *term = info.terminated;
    *trunc = info.truncated;
    *finished = None;
    if let Some(outcome) = info.outcome {
        final_obs.copy_from_slice(obs);
        *finished = Some(EpisodeStats {
            env_index: i,
            seed: slot.env.seed(),
            episode_return: slot.episode_return,
            length: slot.env.steps(),
            outcome,
            n_car: info.n_car,
            n_sv: slot.n_sv,
            time_s: info.time_s,
        });
        slot.episode += 1;
        start_episode(slot, run_seed, i, obs);
    }
    Ok(())
}
