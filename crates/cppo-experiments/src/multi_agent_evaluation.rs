//! Evaluation with several controlled vehicles: a policy drives every agent of
//! [`MultiAgentTaskEnv`] (greedy actions, one batch per decision), for each number of agents
//! and of surrounding vehicles, on the evaluation's reserved seeds (episode k of a cell is
//! `episode_seed(seed, EVAL_STREAM, k)`, so every cell replays with the same seeds).
//!
//! Reported per cell: the agents' outcome rates (every agent's episode counts once) and the
//! share of episodes in which every controlled vehicle arrives, with 95 % Wilson intervals.

use crate::error::ExperimentError;
use cppo_env::config::TaskConfig;
use cppo_env::evaluate::{wilson_interval_pct, EVAL_STREAM};
use cppo_env::multi_agent::{MultiAgentError, MultiAgentTaskEnv};
use cppo_env::outcome::Outcome;
use cppo_env::seeding::episode_seed;
use cppo_ppo::Policy;
use serde::Serialize;

/// One (agents, N_sv) cell.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MultiAgentCell {
    pub agents: usize,
    pub n_sv: u32,
    pub episodes: usize,
    /// Agent episodes by outcome (`episodes × agents` in all).
    pub agent_success: usize,
    pub agent_collision: usize,
    pub agent_timeout: usize,
    pub agent_offroad: usize,
    /// Episodes in which every agent arrived.
    pub all_arrived: usize,
    /// Agent success rate (%) and its 95 % Wilson interval.
    pub agent_success_pct: f64,
    pub agent_success_ci_pct: (f64, f64),
    /// Share of episodes in which every agent arrived (%) and its interval.
    pub all_arrived_pct: f64,
    pub all_arrived_ci_pct: (f64, f64),
}

/// Every cell of one evaluation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MultiAgentReport {
    pub seed: u64,
    pub cells: Vec<MultiAgentCell>,
}

impl MultiAgentReport {
    /// The cells as a Markdown table.
    pub fn to_markdown(&self) -> String {
        let mut s = String::from(
            "| agents | N_sv | episodes | agent success % [95 % CI] | agent collision % | \
             every agent arrives % [95 % CI] |\n|---:|---:|---:|---|---:|---|\n",
        );
        for c in &self.cells {
            let n = (c.episodes * c.agents).max(1) as f64;
            s.push_str(&format!(
                "| {} | {} | {} | {:.1} [{:.1}, {:.1}] | {:.1} | {:.1} [{:.1}, {:.1}] |\n",
                c.agents,
                c.n_sv,
                c.episodes,
                c.agent_success_pct,
                c.agent_success_ci_pct.0,
                c.agent_success_ci_pct.1,
                100.0 * c.agent_collision as f64 / n,
                c.all_arrived_pct,
                c.all_arrived_ci_pct.0,
                c.all_arrived_ci_pct.1,
            ));
        }
        s
    }
}

/// Play `episodes` episodes of each (agents, N_sv) cell with `policy` driving every agent.
pub fn evaluate_multi_agent(
    policy: &mut Policy,
    task: &TaskConfig,
    agent_counts: &[usize],
    vehicle_counts: &[u32],
    episodes: usize,
    seed: u64,
) -> Result<MultiAgentReport, MultiAgentError> {
    let mut cells = Vec::new();
    for &agents in agent_counts {
        let mut env = MultiAgentTaskEnv::new(task.clone(), agents)?;
        let d = env.obs_dim();
        let mut obs = vec![0.0; agents * d];
        let mut actions = vec![0u32; agents];
        let mut infos = vec![None; agents];
        for &n_sv in vehicle_counts {
            env.set_vehicle_count(Some(n_sv));
            let mut counts = [0usize; 4];
            let mut all_arrived = 0;
            for k in 0..episodes {
                env.reset(episode_seed(seed, EVAL_STREAM, k as u64), &mut obs)?;
                while env.is_running() {
                    policy.greedy_actions(&obs, agents, &mut actions);
                    env.step(&actions, &mut obs, &mut infos)?;
                }
                let mut every = true;
                for a in 0..agents {
                    let outcome = env.outcome(a).unwrap_or(Outcome::Timeout);
                    counts[outcome.code() as usize] += 1;
                    every &= outcome == Outcome::Success;
                }
                all_arrived += usize::from(every);
            }
            let agent_episodes = episodes * agents;
            let pct = |k: usize, n: usize| 100.0 * k as f64 / n.max(1) as f64;
            cells.push(MultiAgentCell {
                agents,
                n_sv,
                episodes,
                agent_success: counts[Outcome::Success.code() as usize],
                agent_collision: counts[Outcome::Collision.code() as usize],
                agent_timeout: counts[Outcome::Timeout.code() as usize],
                agent_offroad: counts[Outcome::Offroad.code() as usize],
                all_arrived,
                agent_success_pct: pct(counts[0], agent_episodes),
                agent_success_ci_pct: wilson_interval_pct(counts[0], agent_episodes),
                all_arrived_pct: pct(all_arrived, episodes),
                all_arrived_ci_pct: wilson_interval_pct(all_arrived, episodes),
            });
        }
    }
    Ok(MultiAgentReport { seed, cells })
}

/// [`evaluate_multi_agent`] of the policy saved in `dir` (its observation size checked
/// against the task's).
pub fn evaluate_multi_agent_policy(
    dir: &std::path::Path,
    task: &TaskConfig,
    agent_counts: &[usize],
    vehicle_counts: &[u32],
    episodes: usize,
    seed: u64,
) -> Result<MultiAgentReport, ExperimentError> {
    let mut policy = Policy::load(dir)?;
    let env = cppo_env::env::TaskEnv::new(task.clone())
        .map_err(|e| ExperimentError::task(e, "the task"))?;
    policy.check_shape(env.obs_dim(), cppo_env::env::NUM_ACTIONS)?;
    evaluate_multi_agent(
        &mut policy,
        task,
        agent_counts,
        vehicle_counts,
        episodes,
        seed,
    )
    .map_err(|e| ExperimentError::config("--controlled-vehicles", e.to_string()))
}
