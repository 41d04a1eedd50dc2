//! Rollout storage `[rollout_steps × num_envs]` and generalised advantage estimation.

/// Everything one rollout collects, time-major: index `t * num_envs + i`.
#[derive(Clone, Debug)]
pub struct RolloutBuffer {
    /// Steps per env copy.
    pub steps: usize,
    /// Env copies.
    pub num_envs: usize,
    /// Observation length.
    pub obs_dim: usize,
    /// Observations the actions were chosen from `[T × N × obs_dim]`.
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

    /// Fills `advantages` and `returns` by GAE(γ, λ), bootstrapping the last step of each copy
    /// from `last_values` (the value of the observation after the rollout).
    pub fn compute_gae(&mut self, last_values: &[f32], gamma: f32, lambda: f32) {
        compute_gae(
            &self.rewards,
            &self.values,
            &self.dones,
            last_values,
            self.num_envs,
            gamma,
            lambda,
            &mut self.advantages,
            &mut self.returns,
        );
    }
}

/// GAE over time-major `[T × N]` arrays:
/// `δₜ = rₜ + γ V(sₜ₊₁)(1 − doneₜ) − V(sₜ)`, `Âₜ = δₜ + γλ(1 − doneₜ) Âₜ₊₁`, `Rₜ = Âₜ + V(sₜ)`,
/// where `doneₜ` means the episode ended at step t (so sₜ₊₁ belongs to the next episode).
#[allow(clippy::too_many_arguments)]
pub fn compute_gae(
    rewards: &[f32],
    values: &[f32],
    dones: &[f32],
    last_values: &[f32],
    num_envs: usize,
    gamma: f32,
    lambda: f32,
    advantages: &mut [f32],
    returns: &mut [f32],
) {
    let steps = rewards.len() / num_envs;
    for (i, &last_value) in last_values.iter().enumerate().take(num_envs) {
        let mut last_gae = 0.0f32;
        for t in (0..steps).rev() {
            let k = t * num_envs + i;
            let next_value = if t + 1 == steps {
                last_value
            } else {
                values[k + num_envs]
            };
            let not_done = 1.0 - dones[k];
            let delta = rewards[k] + gamma * next_value * not_done - values[k];
            last_gae = delta + gamma * lambda * not_done * last_gae;
            advantages[k] = last_gae;
            returns[k] = last_gae + values[k];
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
            compute_gae(&r, &v, &d, &[last], 1, g, l, &mut adv, &mut ret);
            let expect = naive(&r, &v, &d, last, g, l);
            for t in 0..r.len() {
                prop_assert!((adv[t] - expect[t]).abs() < 1e-4);
                prop_assert!((ret[t] - adv[t] - v[t]).abs() < 1e-6);
            }
        }
    }

    #[test]
    fn envs_are_independent_in_the_time_major_layout() {
        // Two envs, three steps; env 1 ends its episode at t = 0.
        let r = [1.0, 2.0, 1.0, 2.0, 1.0, 2.0];
        let v = [0.0; 6];
        let d = [0.0, 1.0, 0.0, 0.0, 0.0, 0.0];
        let mut adv = [0.0; 6];
        let mut ret = [0.0; 6];
        compute_gae(&r, &v, &d, &[0.0, 0.0], 2, 1.0, 1.0, &mut adv, &mut ret);
        assert_eq!([adv[0], adv[2], adv[4]], [3.0, 2.0, 1.0]);
        assert_eq!([adv[1], adv[3], adv[5]], [2.0, 4.0, 2.0]);
    }
}
