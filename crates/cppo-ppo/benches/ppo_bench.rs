//! Benchmarks (harness = false):
//!
//! * `timing`: one full PPO training step (actor and critic forward, PPO losses, backward, global
//!   gradient clipping, both Adam steps) of the paper's networks (obs 105, actor 128 → 5,
//!   critic 64 → 1) at minibatch 64 and 512, and one rollout inference (8 rows).
//! * `cartpole`: PPO on CartPole-v1 for seeds 0..5 with `PpoConfig::cartpole()`, evaluating the
//!   greedy policy on 100 episodes every 5,120 steps; reports the first step at which the mean
//!   return reached 475 and the final evaluation after the last whole update within 100,000 steps (99,840).
//!
//! * `update`: whole PPO updates (`Trainer::collect_and_update`, the paper's networks, 32 envs ×
//!   128 steps, minibatch 1,024, 20 epochs) on an environment that does no work, on pools of
//!   1 and 2 threads: the update's own cost and scaling, without the simulator's.
//! * `awake`: the cost of waking the rayon pool for short parallel phases separated by serial
//!   work, as in an update: 2,000 rounds of (one `rayon::join` of two halves, then serial work)
//!   on a 2-thread pool, with and without [`cppo_ppo::awake_workers::with_workers_awake`], and
//!   the same rounds on one thread.
//!
//! `cargo bench -p cppo-ppo --bench ppo_bench [-- timing|cartpole|update|awake]` (all by default); add
//! `--features gemm` to time the other matrix-product backend.

use cppo_ppo::ppo_loss::{log_softmax, policy_loss_and_grad, value_loss_and_grad};
use cppo_ppo::{
    evaluate, ActionMode, Activation, Adam, AdamParams, CartPoleVecEnv, MlpActorCritic, ParamGroup,
    Policy, PolicyValueNet, PpoConfig, Trainer, VecEnv, CARTPOLE_CLIP_EPSILON,
};
use rand::{Rng, SeedableRng};
use std::time::Instant;

const OBS_DIM: usize = 105;
const NUM_ACTIONS: usize = 5;

fn train_step_ms(batch: usize, iterations: usize) -> f64 {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(1);
    let mut net = MlpActorCritic::new(
        OBS_DIM,
        NUM_ACTIONS,
        &[128],
        &[64],
        Activation::Tanh,
        &mut rng,
    );
    let obs: Vec<f32> = (0..batch * OBS_DIM)
        .map(|_| rng.gen_range(-1.0..1.0))
        .collect();
    let actions: Vec<u32> = (0..batch)
        .map(|_| rng.gen_range(0..NUM_ACTIONS as u32))
        .collect();
    let advantages: Vec<f32> = (0..batch).map(|_| rng.gen_range(-1.0..1.0)).collect();
    let returns: Vec<f32> = (0..batch).map(|_| rng.gen_range(-1.0..1.0)).collect();
    let mut logits = vec![0.0; batch * NUM_ACTIONS];
    net.actor_forward(&obs, batch, &mut logits);
    let mut scratch = vec![0.0f64; NUM_ACTIONS];
    let old_log_probs: Vec<f32> = (0..batch)
        .map(|r| {
            log_softmax(
                &logits[r * NUM_ACTIONS..(r + 1) * NUM_ACTIONS],
                &mut scratch,
            );
            scratch[actions[r] as usize] as f32
        })
        .collect();
    let mut values = vec![0.0; batch];
    net.critic_forward(&obs, batch, &mut values);
    let old_values = values.clone();
    let mut d_logits = vec![0.0; batch * NUM_ACTIONS];
    let mut d_values = vec![0.0; batch];
    let mut actor_adam = Adam::new(net.params(ParamGroup::Actor).len());
    let mut critic_adam = Adam::new(net.params(ParamGroup::Critic).len());
    let hp = AdamParams::default();
    let mut old_log_probs = old_log_probs;
    let mut count = 0usize;
    let mut step = |net: &mut MlpActorCritic| {
        net.actor_forward(&obs, batch, &mut logits);
        // As in training, the reference policy is renewed every 20 steps (one update's epochs);
        // a fixed reference would end with every sample clipped and all gradients zero.
        if count % 20 == 0 {
            for r in 0..batch {
                log_softmax(
                    &logits[r * NUM_ACTIONS..(r + 1) * NUM_ACTIONS],
                    &mut scratch,
                );
                old_log_probs[r] = scratch[actions[r] as usize] as f32;
            }
        }
        count += 1;
        policy_loss_and_grad(
            &logits,
            NUM_ACTIONS,
            &actions,
            &old_log_probs,
            &advantages,
            0.2,
            0.0,
            &mut d_logits,
            &mut scratch,
        );
        net.critic_forward(&obs, batch, &mut values);
        value_loss_and_grad(&values, &returns, &old_values, None, 0.5, &mut d_values);
        net.actor_backward(&obs, &d_logits);
        net.critic_backward(&obs, &d_values);
        let norm: f64 = [ParamGroup::Actor, ParamGroup::Critic]
            .iter()
            .map(|&g| {
                net.params_and_grads_mut(g)
                    .1
                    .iter()
                    .map(|&x| x as f64 * x as f64)
                    .sum::<f64>()
            })
            .sum::<f64>()
            .sqrt();
        let coef = 0.5 / (norm + 1e-6);
        if coef < 1.0 {
            for g in [ParamGroup::Actor, ParamGroup::Critic] {
                net.params_and_grads_mut(g)
                    .1
                    .iter_mut()
                    .for_each(|x| *x = (*x as f64 * coef) as f32);
            }
        }
        let (p, g) = net.params_and_grads_mut(ParamGroup::Actor);
        actor_adam.update(p, g, 5e-4, &hp);
        let (p, g) = net.params_and_grads_mut(ParamGroup::Critic);
        critic_adam.update(p, g, 1e-3, &hp);
    };
    for _ in 0..iterations / 10 {
        step(&mut net);
    }
    let start = Instant::now();
    for _ in 0..iterations {
        step(&mut net);
    }
    start.elapsed().as_secs_f64() * 1e3 / iterations as f64
}

fn inference_us(rows: usize, iterations: usize) -> f64 {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(2);
    let mut net = MlpActorCritic::new(
        OBS_DIM,
        NUM_ACTIONS,
        &[128],
        &[64],
        Activation::Tanh,
        &mut rng,
    );
    let obs: Vec<f32> = (0..rows * OBS_DIM)
        .map(|_| rng.gen_range(-1.0..1.0))
        .collect();
    let mut logits = vec![0.0; rows * NUM_ACTIONS];
    let mut values = vec![0.0; rows];
    let start = Instant::now();
    for _ in 0..iterations {
        net.actor_forward(&obs, rows, &mut logits);
        net.critic_forward(&obs, rows, &mut values);
    }
    start.elapsed().as_secs_f64() * 1e6 / iterations as f64
}

fn timing() {
    let backend = if cfg!(feature = "gemm") {
        "gemm"
    } else {
        "matrixmultiply"
    };
    println!("== network timing (backend {backend}, obs {OBS_DIM}, actor 128 -> {NUM_ACTIONS}, critic 64 -> 1, 1 thread)");
    // Many short runs and their minimum: on a shared machine the minimum filters out the
    // runs that were preempted.
    for &(batch, iterations) in &[(64usize, 500usize), (512, 100)] {
        let mut runs: Vec<f64> = (0..30).map(|_| train_step_ms(batch, iterations)).collect();
        runs.sort_by(f64::total_cmp);
        println!(
            "training step, minibatch {batch:>3}: {:.4} ms min, {:.4} ms median (30 runs of {iterations})",
            runs[0], runs[15]
        );
    }
    let best = (0..30)
        .map(|_| inference_us(8, 2_000))
        .fold(f64::INFINITY, f64::min);
    println!("rollout inference (actor + critic), 8 rows: {best:.2} us");
}

fn cartpole() {
    const EVAL_EVERY_STEPS: u64 = 5_120;
    const EVAL_EPISODES: usize = 100;
    const TARGET_RETURN: f64 = 475.0;
    println!("== CartPole-v1, PpoConfig::cartpole(), greedy evaluation on {EVAL_EPISODES} episodes every {EVAL_EVERY_STEPS} steps");
    let mut solved = 0;
    for seed in 0..5u64 {
        let config = PpoConfig {
            seed,
            ..PpoConfig::cartpole()
        };
        // Whole updates only, so that training never exceeds the 100k-step budget.
        let batch = config.batch_size() as u64;
        let total = config.total_env_steps / batch * batch;
        let mut env = CartPoleVecEnv::new(config.num_envs);
        let mut trainer =
            Trainer::new(config, env.obs_dim(), env.num_actions()).expect("valid config");
        let mut eval_env = CartPoleVecEnv::new(10);
        let mut first_solved: Option<u64> = None;
        let mut next_eval = EVAL_EVERY_STEPS;
        let mut evals = Vec::new();
        let start = Instant::now();
        let mut train_s = 0.0;
        while trainer.counters().global_step < total {
            trainer
                .collect_and_update(&mut env, CARTPOLE_CLIP_EPSILON)
                .expect("training");
            let step = trainer.counters().global_step;
            if step >= next_eval || step >= total {
                next_eval += EVAL_EVERY_STEPS;
                let pause = Instant::now();
                let mut policy = Policy::from_trainer(&trainer);
                let r = evaluate(
                    &mut policy,
                    &mut eval_env,
                    EVAL_EPISODES,
                    ActionMode::Greedy,
                    1_000 + seed,
                )
                .expect("evaluation");
                train_s -= pause.elapsed().as_secs_f64();
                let mean = r.mean_return();
                if mean >= TARGET_RETURN && first_solved.is_none() {
                    first_solved = Some(step);
                }
                evals.push((step, mean));
            }
        }
        train_s += start.elapsed().as_secs_f64();
        let (final_step, final_mean) = *evals.last().expect("evaluated at the end");
        if first_solved.is_some() {
            solved += 1;
        }
        let curve: Vec<String> = evals
            .iter()
            .map(|(s, m)| format!("{}k:{m:.0}", s / 1000))
            .collect();
        println!(
            "seed {seed}: first mean >= {TARGET_RETURN} at {} steps; final ({final_step} steps) mean {final_mean:.1}; \
             training {train_s:.2} s ({:.0} steps/s)",
            first_solved.map_or("never".to_string(), |s| s.to_string()),
            final_step as f64 / train_s
        );
        println!("  curve {}", curve.join(" "));
    }
    println!("solved (mean >= {TARGET_RETURN} within 100k steps): {solved}/5 seeds");
}

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let want = |name: &str| args.is_empty() || args.iter().any(|a| a == name);
    if want("timing") {
        timing();
    }
    if want("cartpole") {
        cartpole();
    }
    if want("update") {
        update();
    }
    if want("awake") {
        awake();
    }
}

/// 32 copies of an environment with the task's observation and action sizes that does no work:
/// fixed pseudo-random observations, episodes of 40 steps.
struct NoopEnv {
    t: usize,
}

impl VecEnv for NoopEnv {
    fn description(&self) -> cppo_ppo::EnvDescription {
        cppo_ppo::EnvDescription {
            name: "noop".into(),
            obs_shape: vec![69],
            action_names: (0..NUM_ACTIONS).map(|a| a.to_string()).collect(),
            episode_info: vec![],
            outcome: None,
            extra: serde_json::Value::Null,
        }
    }
    fn num_envs(&self) -> usize {
        32
    }
    fn obs_dim(&self) -> usize {
        69
    }
    fn num_actions(&self) -> usize {
        NUM_ACTIONS
    }
    fn episode_info_dim(&self) -> usize {
        0
    }
    fn reset(&mut self, _seed: u64, obs: &mut [f32]) -> Result<(), cppo_ppo::EnvError> {
        for (i, o) in obs.iter_mut().enumerate() {
            *o = ((i * 7919) % 1000) as f32 / 1000.0;
        }
        Ok(())
    }
    fn step(
        &mut self,
        actions: &[u32],
        out: &mut cppo_ppo::StepBuffers,
    ) -> Result<(), cppo_ppo::EnvError> {
        out.clear_episodes();
        self.t += 1;
        for (i, &a) in actions.iter().enumerate() {
            let end = (self.t + i) % 40 == 0;
            out.rewards[i] = a as f32 * 0.1;
            out.terminated[i] = end;
            out.truncated[i] = false;
            for j in 0..69 {
                out.obs[i * 69 + j] = ((self.t + i * 31 + j * 7) % 97) as f32 / 97.0;
            }
            if end {
                let stats = cppo_ppo::EpisodeStats {
                    env_index: i,
                    episode_return: 1.0,
                    length: 40,
                };
                out.push_episode(stats, &[]);
            }
        }
        Ok(())
    }
}

fn update() {
    const UPDATES: usize = 30;
    println!(
        "update: ms per PPO update (32 envs × 128 steps, minibatch 1,024, 20 epochs, no-op env)"
    );
    for threads in [1usize, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("a rayon pool");
        let (rollout_s, update_s) = pool.install(|| {
            let cfg = PpoConfig {
                num_envs: 32,
                rollout_steps: 128,
                minibatch_size: 1024,
                ..PpoConfig::default()
            };
            let mut env = NoopEnv { t: 0 };
            let mut trainer = Trainer::new(cfg, 69, NUM_ACTIONS).expect("a valid config");
            let (mut r, mut u) = (0.0, 0.0);
            for _ in 0..UPDATES {
                let m = trainer
                    .collect_and_update(&mut env, 0.2)
                    .expect("finite numbers")
                    .metrics;
                r += m.wall_rollout_s;
                u += m.wall_update_s;
            }
            (r, u)
        });
        println!(
            "  {threads} thread(s): update {:.1} ms, rollout (inference only) {:.2} ms",
            update_s / UPDATES as f64 * 1e3,
            rollout_s / UPDATES as f64 * 1e3
        );
    }
}

/// A fixed amount of floating-point work (a dependent chain, so it cannot be optimised away).
fn spin_work(iterations: usize) -> f64 {
    let mut x = 1.0f64;
    for i in 0..iterations {
        x = (x * 1.000_000_1 + i as f64 * 1e-9).sqrt() + 0.5;
    }
    x
}

/// µs per round of `join(half, half)` then `serial` iterations of serial work.
fn rounds_us(parallel: usize, serial: usize, awake: bool) -> f64 {
    const ROUNDS: usize = 2000;
    let round = || {
        let mut sum = 0.0;
        for _ in 0..ROUNDS {
            let (a, b) = rayon::join(|| spin_work(parallel / 2), || spin_work(parallel / 2));
            sum += a + b + spin_work(serial);
        }
        sum
    };
    let start = Instant::now();
    let sum = if awake {
        cppo_ppo::awake_workers::with_workers_awake(round)
    } else {
        round()
    };
    assert!(sum.is_finite());
    start.elapsed().as_secs_f64() / ROUNDS as f64 * 1e6
}

fn awake() {
    println!("awake: µs per round of a parallel phase then serial work (2,000 rounds)");
    let serial_only = |iterations: usize| {
        let start = Instant::now();
        for _ in 0..200 {
            assert!(spin_work(iterations).is_finite());
        }
        start.elapsed().as_secs_f64() / 200.0 * 1e6
    };
    for threads in [1usize, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("a rayon pool");
        for (parallel, serial) in [(20_000, 0), (20_000, 5_000), (100_000, 10_000)] {
            let (work_us, serial_us) = (serial_only(parallel), serial_only(serial));
            let asleep = pool.install(|| rounds_us(parallel, serial, false));
            let kept = pool.install(|| rounds_us(parallel, serial, true));
            println!(
                "  {threads} thread(s), parallel {work_us:7.1} µs + serial {serial_us:6.1} µs: \
                 {asleep:7.1} µs as rayon schedules it, {kept:7.1} µs with the workers kept awake"
            );
        }
    }
}
