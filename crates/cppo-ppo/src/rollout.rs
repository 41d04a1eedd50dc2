//! Rollout storage `[num_envs × rollout_steps]` and generalised advantage estimation.

/// Everything one rollout collects, env-major: index `i * steps + t` for copy `i` at step `t`,
/// so that each group of consecutive copies owns one contiguous block (see
/// [`RolloutBuffer::groups_mut`]).
#[derive(Clone, Debug)]
pub struct RolloutBuffer {
    /// Steps per env copy.
    pub steps: usize,
    /// Env copies.
    pub num_envs: usize,
    /// Observation length.
    pub obs_dim: usize,
    /// Observations the actions were chosen from `[N × T × obs_dim]`.
    pub obs: Vec<f32>,
    /// Chosen actions.
    pub actions: Vec<u32>,
    /// log π_old(a|s) of the chosen actions.
    pub log_probs: Vec<f32>,
    /// V_old(s).
    pub values: Vec<f32>,
    /// Rewards (truncation bootstrap already added).
    pub rewards: Vec<f32>,
    /// 1.0 where the episode ended at this step (terminated or truncated), else 0.0.
    pub dones: Vec<f32>,
    /// GAE advantages Â.
    pub advantages: Vec<f32>,
    /// Value targets Â + V_old.
    pub returns: Vec<f32>,
}

/// The rows of a group of consecutive copies in a [`RolloutBuffer`], env-major like the
/// buffer (index `j * steps + t` for the group's copy `j`).
#[derive(Debug)]
pub struct RolloutGroupMut<'a> {
    /// Steps per copy.
    pub steps: usize,
    /// Copies in the group.
    pub num_envs: usize,
    /// Observation length.
    pub obs_dim: usize,
    /// As [`RolloutBuffer::obs`].
    pub obs: &'a mut [f32],
    /// As [`RolloutBuffer::actions`].
    pub actions: &'a mut [u32],
    /// As [`RolloutBuffer::log_probs`].
    pub log_probs: &'a mut [f32],
    /// As [`RolloutBuffer::values`].
    pub values: &'a mut [f32],
    /// As [`RolloutBuffer::rewards`].
    pub rewards: &'a mut [f32],
    /// As [`RolloutBuffer::dones`].
    pub dones: &'a mut [f32],
    /// As [`RolloutBuffer::advantages`].
    pub advantages: &'a mut [f32],
    /// As [`RolloutBuffer::returns`].
    pub returns: &'a mut [f32],
}

impl RolloutBuffer {
    /// Zeroed storage.
    pub fn new(steps: usize, num_envs: usize, obs_dim: usize) -> Self {
        let n = steps * num_envs;
        Self {
            steps,
            num_envs,
            obs_dim,
            obs: vec![0.0; n * obs_dim],
            actions: vec![0; n],
            log_probs: vec![0.0; n],
            values: vec![0.0; n],
            rewards: vec![0.0; n],
            dones: vec![0.0; n],
            advantages: vec![0.0; n],
            returns: vec![0.0; n],
        }
    }

    /// Samples held (`steps × num_envs`).
    pub fn len(&self) -> usize {
        self.steps * self.num_envs
    }

    /// Whether the buffer holds no samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The buffer as disjoint groups of `group_envs` consecutive copies (the last may be
    /// shorter), in order.
    pub fn groups_mut(&mut self, group_envs: usize) -> Vec<RolloutGroupMut<'_>> {
        assert!(group_envs > 0, "groups of at least one copy");
        let (t, d) = (self.steps, self.obs_dim);
        let rows = group_envs * t;
        self.obs
            .chunks_mut(rows * d)
            .zip(self.actions.chunks_mut(rows))
            .zip(self.log_probs.chunks_mut(rows))
            .zip(self.values.chunks_mut(rows))
            .zip(self.rewards.chunks_mut(rows))
            .zip(self.dones.chunks_mut(rows))
            .zip(self.advantages.chunks_mut(rows))
            .zip(self.returns.chunks_mut(rows))
            .map(
                |(
                    ((((((obs, actions), log_probs), values), rewards), dones), advantages),
                    returns,
                )| {
                    RolloutGroupMut {
                        steps: t,
                        num_envs: actions.len() / t.max(1),
                        obs_dim: d,
                        obs,
                        actions,
                        log_probs,
                        values,
                        rewards,
                        dones,
                        advantages,
                        returns,
                    }
                },
            )
            .collect()
    }

    /// Fills `advantages` and `returns` by GAE(γ, λ), bootstrapping the last step of each copy
    /// from `last_values` (the value of the observation after the rollout).
    pub fn compute_gae(&mut self, last_values: &[f32], gamma: f32, lambda: f32) {
        compute_gae(
            &self.rewards,
            &self.values,
            &self.dones,
            last_values,
            self.steps,
            gamma,
            lambda,
            &mut self.advantages,
            &mut self.returns,
        );
    }
}

impl RolloutGroupMut<'_> {
    /// [`RolloutBuffer::compute_gae`] of the group's copies.
    pub fn compute_gae(&mut self, last_values: &[f32], gamma: f32, lambda: f32) {
        compute_gae(
            self.rewards,
            self.values,
            self.dones,
            last_values,
            self.steps,
            gamma,
            lambda,
            self.advantages,
            self.returns,
        );
    }
}

/// GAE over env-major `[N × T]` arrays (copy `i`'s steps at `i * steps ..`):
/// `δₜ = rₜ + γ V(sₜ₊₁)(1 − doneₜ) − V(sₜ)`, `Âₜ = δₜ + γλ(1 − doneₜ) Âₜ₊₁`, `Rₜ = Âₜ + V(sₜ)`,
/// where `doneₜ` means the episode ended at step t (so sₜ₊₁ belongs to the next episode), and
/// `V(s_T)` of copy `i` is `last_values[i]`.
#[allow(clippy::too_many_arguments)]
pub fn compute_gae(
    rewards: &[f32],
    values: &[f32],
    dones: &[f32],
    last_values: &[f32],
    steps: usize,
    gamma: f32,
    lambda: f32,
    advantages: &mut [f32],
    returns: &mut [f32],
) {
    let num_envs = rewards.len() / steps.max(1);
    for (i, &last_value) in last_values.iter().enumerate().take(num_envs) {
        let block = i * steps..(i + 1) * steps;
        let (r, v, d) = (
            &rewards[block.clone()],
            &values[block.clone()],
            &dones[block.clone()],
        );
        let (adv, ret) = (&mut advantages[block.clone()], &mut returns[block]);
        let mut last_gae = 0.0f32;
        for t in (0..steps).rev() {
            let next_value = if t + 1 == steps { last_value } else { v[t + 1] };
            let not_done = 1.0 - d[t];
            let delta = r[t] + gamma * next_value * not_done - v[t];
            last_gae = delta + gamma * lambda * not_done * last_gae;
            adv[t] = last_gae;
            ret[t] = last_gae + v[t];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Direct definition: Âₜ = Σₗ (γλ)ˡ δₜ₊ₗ within the episode.
    fn naive(r: &[f32], v: &[f32], d: &[f32], last: f32, g: f32, l: f32) -> Vec<f32> {
        let n = r.len();
        let next_v = |t: usize| if t + 1 == n { last } else { v[t + 1] };
        let delta: Vec<f64> = (0..n)
            .map(|t| r[t] as f64 + g as f64 * next_v(t) as f64 * (1.0 - d[t] as f64) - v[t] as f64)
            .collect();
        (0..n)
            .map(|t| {
                let mut sum = 0.0f64;
                let mut w = 1.0f64;
                for (k, dk) in delta.iter().enumerate().skip(t) {
                    sum += w * dk;
                    if d[k] > 0.5 {
                        break;
                    }
                    w *= g as f64 * l as f64;
                }
                sum as f32
            })
            .collect()
    }

    proptest! {
        #[test]
        fn gae_matches_its_definition(
            data in proptest::collection::vec((-1.0f32..1.0, -1.0f32..1.0, proptest::bool::weighted(0.2)), 1..40),
            last in -1.0f32..1.0, g in 0.0f32..1.0, l in 0.0f32..1.0,
        ) {
            let r: Vec<f32> = data.iter().map(|x| x.0).collect();
            let v: Vec<f32> = data.iter().map(|x| x.1).collect();
            let d: Vec<f32> = data.iter().map(|x| if x.2 { 1.0 } else { 0.0 }).collect();
            let mut adv = vec![0.0; r.len()];
            let mut ret = vec![0.0; r.len()];
            compute_gae(&r, &v, &d, &[last], r.len(), g, l, &mut adv, &mut ret);
            let expect = naive(&r, &v, &d, last, g, l);
            for t in 0..r.len() {
                prop_assert!((adv[t] - expect[t]).abs() < 1e-4);
                prop_assert!((ret[t] - adv[t] - v[t]).abs() < 1e-6);
            }
        }
    }

    #[test]
    fn envs_are_independent_in_the_env_major_layout() {
        // Two envs, three steps each; env 1 ends its episode at t = 0.
        let r = [1.0, 1.0, 1.0, 2.0, 2.0, 2.0];
        let v = [0.0; 6];
        let d = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0];
        let mut adv = [0.0; 6];
        let mut ret = [0.0; 6];
        compute_gae(&r, &v, &d, &[0.0, 0.0], 3, 1.0, 1.0, &mut adv, &mut ret);
        assert_eq!(adv[..3], [3.0, 2.0, 1.0]);
        assert_eq!(adv[3..], [2.0, 4.0, 2.0]);
    }

    #[test]
    fn groups_cover_the_buffer_in_order_and_give_the_same_gae() {
        // 5 copies × 4 steps in groups of 2: blocks of 2, 2 and 1 copies.
        let mut whole = RolloutBuffer::new(4, 5, 3);
        for k in 0..whole.len() {
            whole.rewards[k] = (k % 7) as f32 - 3.0;
            whole.values[k] = (k % 5) as f32 * 0.25;
            whole.dones[k] = if k % 6 == 5 { 1.0 } else { 0.0 };
        }
        let last: Vec<f32> = (0..5).map(|i| i as f32 * 0.5 - 1.0).collect();
        let mut grouped = whole.clone();
        whole.compute_gae(&last, 0.9, 0.95);
        let mut groups = grouped.groups_mut(2);
        assert_eq!(
            groups
                .iter()
                .map(|g| (g.num_envs, g.obs.len()))
                .collect::<Vec<_>>(),
            [(2, 24), (2, 24), (1, 12)]
        );
        for (g, group) in groups.iter_mut().enumerate() {
            let copies = g * 2..g * 2 + group.num_envs;
            group.compute_gae(&last[copies], 0.9, 0.95);
        }
        assert_eq!(whole.advantages, grouped.advantages);
        assert_eq!(whole.returns, grouped.returns);
    }
}
