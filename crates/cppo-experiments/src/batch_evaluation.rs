//! Evaluation with batched inference: the episodes of an evaluation run side by side, and the
//! policy acts on all the running episodes of a block at once.
//!
//! The episodes, seeds and report are those of [`evaluate_with`] with one driver per episode.
//! A batched forward pass gives every row exactly the bits it gets alone (each output element
//! is summed in the same order whatever the number of rows), so the blocking changes only the
//! speed: one forward pass of ten rows costs little more than one of a single row, because
//! the weights are packed once per call.
//!
//! - [`evaluate_policy`] (a [`Policy`] held in memory: validation during training, `cppo
//!   eval`, the reproduction's evaluations) cuts every vehicle count's episodes into blocks of
//!   [`EVAL_BLOCK_EPISODES`] and plays the blocks of all counts in parallel on the rayon pool.
//!   The report does not depend on the thread count nor on the block size.
//! - [`evaluate_batch_policy`] (a caller's policy, Python's) plays all episodes of a count as
//!   one block on the calling thread.
//!
//! [`evaluate_with`]: crate::evaluation::evaluate_with

use crate::error::ExperimentError;
use crate::eval_report::{report_from_episodes, EvalReport};
use cppo_env::batched::EpisodeStats;
use cppo_env::config::TaskConfig;
use cppo_env::env::{EnvError, TaskEnv, NUM_ACTIONS};
use cppo_env::evaluate::EVAL_STREAM;
use cppo_env::seeding::episode_seed;
use cppo_ppo::Policy;
use rayon::prelude::*;
use std::convert::Infallible;
use std::ops::Range;

/// Episodes per block of [`evaluate_policy`]: enough rows to amortise a forward pass's
/// packing of the weights, few enough that a validation's 4 × 50 episodes make 20 parallel
/// tasks (the last blocks to finish leave a core idle for less time).
pub const EVAL_BLOCK_EPISODES: usize = 10;

/// Why an evaluation with a batch policy stopped.
#[derive(Debug)]
pub enum BatchEvalError<E> {
    /// The policy failed (its own error, passed through).
    Policy(E),
    /// The task or an action was invalid.
    Experiment(ExperimentError),
}

fn env_error<E>(e: EnvError) -> BatchEvalError<E> {
    BatchEvalError::Experiment(ExperimentError::Env(e.to_string()))
}

fn task_env(task: &TaskConfig) -> Result<TaskEnv, ExperimentError> {
    TaskEnv::new(task.clone()).map_err(|e| ExperimentError::config("task", e.to_string()))
}

/// Plays the episodes `episodes` (indices into the evaluation's stream `seed`) side by side
/// with `n_sv` surrounding vehicles, on the first of `envs` (grown with clones of `template`
/// when too few); `act(obs, rows, actions)` answers the running episodes' observations in
/// episode order. Returns the episodes' statistics in episode order.
fn play_side_by_side<E>(
    envs: &mut Vec<TaskEnv>,
    template: &TaskEnv,
    n_sv: u32,
    episodes: Range<usize>,
    seed: u64,
    act: &mut impl FnMut(&[f32], usize, &mut [u32]) -> Result<(), E>,
) -> Result<Vec<EpisodeStats>, BatchEvalError<E>> {
    let count = episodes.len();
    let dim = template.obs_dim();
    if envs.len() < count {
        envs.resize(count, template.clone());
    }
    let envs = &mut envs[..count];
    let mut obs = vec![0.0f32; count * dim];
    for ((env, o), k) in envs.iter_mut().zip(obs.chunks_mut(dim)).zip(episodes) {
        env.set_vehicle_count(Some(n_sv));
        env.reset(episode_seed(seed, EVAL_STREAM, k as u64), o)
            .map_err(env_error)?;
    }
    let spawned: Vec<u32> = envs
        .iter()
        .map(|e| e.world().vehicles.len() as u32 - 1)
        .collect();
    let mut returns = vec![0.0f64; count];
    let mut done: Vec<Option<EpisodeStats>> = vec![None; count];
    let mut running: Vec<usize> = (0..count).collect();
    let mut batch = Vec::with_capacity(count * dim);
    let mut actions = vec![0u32; count];
    while !running.is_empty() {
        batch.clear();
        for &k in &running {
            batch.extend_from_slice(&obs[k * dim..(k + 1) * dim]);
        }
        act(&batch, running.len(), &mut actions[..running.len()])
            .map_err(BatchEvalError::Policy)?;
        for (&k, &a) in running.iter().zip(&actions) {
            let env = &mut envs[k];
            let info = env
                .step(a, &mut obs[k * dim..(k + 1) * dim])
                .map_err(env_error)?;
            returns[k] += info.reward;
            if let Some(outcome) = info.outcome {
                done[k] = Some(EpisodeStats {
                    env_index: 0,
                    seed: env.seed(),
                    episode_return: returns[k],
                    length: env.steps(),
                    outcome,
                    n_car: info.n_car,
                    n_sv: spawned[k],
                    time_s: info.time_s,
                });
            }
        }
        running.retain(|&k| done[k].is_none());
    }
    Ok(done.into_iter().flatten().collect())
}

/// The evaluation protocol of [`evaluate_with`](crate::evaluation::evaluate_with) (the same
/// episodes, seeds and report) for a policy that acts on a batch: at every decision,
/// `act(obs, rows, actions)` gets the observations `[rows × obs_dim]` of the episodes still
/// running (in episode order) and writes one action per row. All episodes of a vehicle count
/// run side by side, so a policy that answers each row as it would alone gives exactly the
/// report of `evaluate_with`.
pub fn evaluate_batch_policy<E>(
    task: &TaskConfig,
    mut act: impl FnMut(&[f32], usize, &mut [u32]) -> Result<(), E>,
    vehicles: &[u32],
    episodes: usize,
    seed: u64,
    label: &str,
) -> Result<EvalReport, BatchEvalError<E>> {
    let template = task_env(task).map_err(BatchEvalError::Experiment)?;
    let mut envs = Vec::new();
    let per_count = vehicles
        .iter()
        .map(|&n| play_side_by_side(&mut envs, &template, n, 0..episodes, seed, &mut act))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(report_from_episodes(label, seed, vehicles, &per_count))
}

/// Evaluates a policy held in memory (greedy actions): `episodes` episodes at each count of
/// `vehicles`, in blocks of [`EVAL_BLOCK_EPISODES`] played in parallel. Errors when the
/// policy does not fit `task` (observation length, actions).
pub fn evaluate_policy(
    policy: &Policy,
    task: &TaskConfig,
    vehicles: &[u32],
    episodes: usize,
    seed: u64,
    label: &str,
) -> Result<EvalReport, ExperimentError> {
    evaluate_policy_in_blocks(
        policy,
        task,
        vehicles,
        episodes,
        seed,
        label,
        EVAL_BLOCK_EPISODES,
    )
}

/// [`evaluate_policy`] in blocks of `block_episodes` episodes (the report is the same for
/// any block size).
pub(crate) fn evaluate_policy_in_blocks(
    policy: &Policy,
    task: &TaskConfig,
    vehicles: &[u32],
    episodes: usize,
    seed: u64,
    label: &str,
    block_episodes: usize,
) -> Result<EvalReport, ExperimentError> {
    let template = task_env(task)?;
    policy.check_shape(template.obs_dim(), NUM_ACTIONS)?;
    // (vehicle count index, episode range) of every block, counts first.
    let blocks: Vec<(usize, Range<usize>)> = (0..vehicles.len())
        .flat_map(|c| {
            (0..episodes)
                .step_by(block_episodes)
                .map(move |s| (c, s..(s + block_episodes).min(episodes)))
        })
        .collect();
    let played: Vec<Vec<EpisodeStats>> = blocks
        .par_iter()
        .with_max_len(1)
        .map_init(
            || (policy.clone(), Vec::new()),
            |(policy, envs), (c, range)| {
                let mut act = |obs: &[f32], rows: usize, actions: &mut [u32]| {
                    policy.greedy_actions(obs, rows, actions);
                    Ok::<(), Infallible>(())
                };
                play_side_by_side(envs, &template, vehicles[*c], range.clone(), seed, &mut act)
            },
        )
        .collect::<Result<_, _>>()
        .map_err(experiment_error)?;
    let mut per_count = vec![Vec::with_capacity(episodes); vehicles.len()];
    for ((c, _), eps) in blocks.iter().zip(played) {
        per_count[*c].extend(eps);
    }
    Ok(report_from_episodes(label, seed, vehicles, &per_count))
}

fn experiment_error(e: BatchEvalError<Infallible>) -> ExperimentError {
    match e {
        BatchEvalError::Experiment(e) => e,
        BatchEvalError::Policy(never) => match never {},
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::task_vec_env::TaskVecEnv;

    /// A freshly initialised policy for `task` (also used by `evaluation.rs`'s comparison of
    /// both protocols).
    pub(crate) fn fresh_policy(task: &TaskConfig, seed: u64) -> Policy {
        let env = TaskVecEnv::new(task, 1).unwrap();
        let cfg = cppo_ppo::PpoConfig {
            seed,
            ..cppo_ppo::PpoConfig::default()
        };
        let trainer = cppo_ppo::Trainer::new(
            cfg,
            cppo_ppo::VecEnv::obs_dim(&env),
            cppo_ppo::VecEnv::num_actions(&env),
        )
        .unwrap();
        Policy::from_trainer(&trainer)
    }

    #[test]
    fn the_report_does_not_depend_on_the_thread_count() {
        let task = TaskConfig::default();
        let policy = fresh_policy(&task, 3);
        let on = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| evaluate_policy(&policy, &task, &[2, 5], 31, 9, "p").unwrap())
        };
        let one = on(1);
        assert_eq!(on(2), one);
        assert_eq!(on(3), one);
    }

    #[test]
    fn a_policy_for_another_observation_is_an_error() {
        let task = TaskConfig::default();
        let policy = fresh_policy(&task, 1);
        let mut other = task.clone();
        other.observation.vehicles_count += 1;
        let err = evaluate_policy(&policy, &other, &[0], 2, 0, "p").unwrap_err();
        assert!(err.to_string().contains("observation length"), "{err}");
    }

    #[test]
    fn a_batch_policy_with_an_action_out_of_range_is_an_error() {
        let err = evaluate_batch_policy(
            &TaskConfig::default(),
            |_, _, actions| -> Result<(), ()> {
                actions.fill(7);
                Ok(())
            },
            &[0],
            2,
            0,
            "bad",
        )
        .unwrap_err();
        match err {
            BatchEvalError::Experiment(e) => assert!(e.to_string().contains("action 7"), "{e}"),
            BatchEvalError::Policy(()) => panic!("the policy did not fail"),
        }
    }

    #[test]
    fn a_failing_batch_policy_passes_its_error_through() {
        let err = evaluate_batch_policy(
            &TaskConfig::default(),
            |_, _, _| -> Result<(), &str> { Err("no") },
            &[0],
            2,
            0,
            "bad",
        )
        .unwrap_err();
        assert!(matches!(err, BatchEvalError::Policy("no")));
    }
}
