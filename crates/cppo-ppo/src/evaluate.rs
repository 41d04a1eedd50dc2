//! Evaluation of a policy on a [`VecEnv`]: returns, lengths and info of E episodes.

use crate::error::PpoError;
use crate::policy::{ActionMode, Policy};
use crate::vec_env::{StepBuffers, VecEnv};
use rand::SeedableRng;
use rand_pcg::Pcg64;

/// Finished evaluation episodes, in the order they finished.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EvalResult {
    /// Undiscounted return of each episode.
    pub returns: Vec<f64>,
    /// Length (steps) of each episode.
    pub lengths: Vec<u32>,
    /// Episode-info numbers of each episode.
    pub infos: Vec<Vec<f64>>,
}

impl EvalResult {
    /// Mean return (NaN without episodes).
    pub fn mean_return(&self) -> f64 {
        self.returns.iter().sum::<f64>() / self.returns.len() as f64
    }

    /// Population standard deviation of the returns.
    pub fn std_return(&self) -> f64 {
        let m = self.mean_return();
        (self.returns.iter().map(|r| (r - m).powi(2)).sum::<f64>() / self.returns.len() as f64)
            .sqrt()
    }
}

/// Runs `policy` for `episodes` episodes on `env` (reset with `seed`). To avoid favouring short
/// episodes, copy `i` contributes `(episodes + i) / num_envs` episodes (as Stable-Baselines3's
/// `evaluate_policy`); episodes beyond a copy's quota are ignored. Sampling (if `mode` is
/// [`ActionMode::Sampled`]) uses a generator seeded from `seed`.
pub fn evaluate<E: VecEnv + ?Sized>(
    policy: &mut Policy,
    env: &mut E,
    episodes: usize,
    mode: ActionMode,
    seed: u64,
) -> Result<EvalResult, PpoError> {
    policy
        .check_env(env)
        .map_err(|e| PpoError::EnvMismatch(e.to_string()))?;
    let n = env.num_envs();
    let d = env.obs_dim();
    let mut obs = vec![0.0f32; n * d];
    env.reset(seed, &mut obs)?;
    let mut buf = StepBuffers::new(n, d, env.episode_info_dim());
    let mut rng = Pcg64::seed_from_u64(seed ^ 0x5EED_0FE7_A1A1);
    let quota: Vec<usize> = (0..n).map(|i| (episodes + i) / n).collect();
    let mut done = vec![0usize; n];
    let mut actions = vec![0u32; n];
    let mut result = EvalResult::default();
    while done.iter().zip(&quota).any(|(d, q)| d < q) {
        policy.act_batch(&obs, n, mode, &mut rng, &mut actions);
        env.step(&actions, &mut buf)?;
        for (k, e) in buf.episodes().iter().enumerate() {
            if done[e.env_index] < quota[e.env_index] {
                done[e.env_index] += 1;
                result.returns.push(e.episode_return);
                result.lengths.push(e.length);
                result.infos.push(buf.episode_info(k).to_vec());
            }
        }
        obs.copy_from_slice(&buf.obs);
    }
    Ok(result)
}
