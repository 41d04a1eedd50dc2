//! Recording whole episodes frame by frame, as plain data for pictures and animations.

use crate::driver::Driver;
use crate::env::{EnvError, TaskEnv, ACTION_NAMES, EGO_ID};
use crate::multi_agent::{MultiAgentError, MultiAgentTaskEnv};
use crate::observation::Goal;
use crate::outcome::Outcome;
use cppo_sim::math::Vec2;
use cppo_sim::road::network::LaneIndex;
use cppo_sim::vehicle::Vehicle;
use serde::Serialize;

/// One vehicle in one frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct VehicleSnapshot {
    pub id: u32,
    pub is_ego: bool,
    pub position: Vec2,
    pub heading_rad: f64,
    pub speed_mps: f64,
    pub crashed: bool,
    pub length_m: f64,
    pub width_m: f64,
}

impl VehicleSnapshot {
    fn of(v: &Vehicle) -> VehicleSnapshot {
        VehicleSnapshot {
            id: v.id,
            is_ego: v.id == EGO_ID,
            position: v.position,
            heading_rad: v.heading,
            speed_mps: v.speed,
            crashed: v.crashed,
            length_m: v.params.length_m,
            width_m: v.params.width_m,
        }
    }
}

/// The world at one simulation frame.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrameSnapshot {
    /// Episode time (s).
    pub time_s: f64,
    /// Decisions taken before this frame's state (0 at the reset).
    pub step: usize,
    /// Name of the action being executed (`None` at the reset).
    pub action: Option<&'static str>,
    pub vehicles: Vec<VehicleSnapshot>,
}

impl FrameSnapshot {
    pub fn ego(&self) -> Option<&VehicleSnapshot> {
        self.vehicles.iter().find(|v| v.is_ego)
    }
}

/// A whole episode.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EpisodeRecording {
    pub seed: u64,
    pub goal: Goal,
    /// The goal exit lane (for drawing it).
    #[serde(skip)]
    pub goal_lane: LaneIndex,
    /// Frame 0 is the state after the reset, then one per simulation frame.
    pub frames: Vec<FrameSnapshot>,
    /// Index in `frames` of the state after each decision: `step_frames[k]` is the frame
    /// after decision k + 1 (so `step_frames[t - 1]` shows "timestep t").
    pub step_frames: Vec<usize>,
    pub actions: Vec<u32>,
    pub outcome: Outcome,
    pub episode_return: f64,
}

impl EpisodeRecording {
    /// Index in `frames` of the frame showing policy timestep `t` (0 = the reset), if the
    /// episode lasted that long.
    pub fn frame_index_at_step(&self, t: usize) -> Option<usize> {
        if t == 0 {
            Some(0)
        } else {
            self.step_frames.get(t - 1).copied()
        }
    }

    /// The frame showing policy timestep `t`.
    pub fn frame_at_step(&self, t: usize) -> Option<&FrameSnapshot> {
        self.frame_index_at_step(t).map(|k| &self.frames[k])
    }
}

fn snapshot(
    vehicles: &[Vehicle],
    time_s: f64,
    step: usize,
    action: Option<&'static str>,
) -> FrameSnapshot {
    FrameSnapshot {
        time_s,
        step,
        action,
        vehicles: vehicles.iter().map(VehicleSnapshot::of).collect(),
    }
}

/// Play one episode from `seed` with `driver`, recording every frame.
pub fn record_episode(
    env: &mut TaskEnv,
    driver: &mut dyn Driver,
    seed: u64,
) -> Result<EpisodeRecording, EnvError> {
    let mut obs = vec![0.0; env.obs_dim()];
    env.reset(seed, &mut obs)?;
    driver.reset(seed);
    let goal = env.goal();
    let goal_lane = env.goal_lane_index();
    let mut frames = vec![snapshot(&env.world().vehicles, 0.0, 0, None)];
    let mut step_frames = Vec::new();
    let mut actions = Vec::new();
    let mut ret = 0.0;
    loop {
        let action = driver.act(env, &obs);
        let step = actions.len();
        let name = ACTION_NAMES[action as usize % ACTION_NAMES.len()];
        let info = env.step_with(action, &mut obs, |vehicles, t| {
            frames.push(snapshot(vehicles, t, step, Some(name)));
        })?;
        actions.push(action);
        step_frames.push(frames.len() - 1);
        ret += info.reward;
        if let Some(outcome) = info.outcome {
            return Ok(EpisodeRecording {
                seed,
                goal,
                goal_lane,
                frames,
                step_frames,
                actions,
                outcome,
                episode_return: ret,
            });
        }
    }
}

/// Play one episode of `env` (several controlled vehicles) from `seed`, recording every frame:
/// `act(obs, actions)` chooses every agent's action from their observations (`[agents ×
/// obs_dim]`). Every agent is marked as an ego; the goal, actions and outcome are agent 0's,
/// the return the agents' sum.
pub fn record_multi_agent_episode(
    env: &mut MultiAgentTaskEnv,
    act: &mut dyn FnMut(&[f32], &mut [u32]),
    seed: u64,
) -> Result<EpisodeRecording, MultiAgentError> {
    let agents = env.agent_count();
    let mut obs = vec![0.0; agents * env.obs_dim()];
    env.reset(seed, &mut obs)?;
    let ids: Vec<u32> = env.agent_ids().collect();
    let mark = |mut f: FrameSnapshot| {
        for v in &mut f.vehicles {
            v.is_ego = ids.contains(&v.id);
        }
        f
    };
    let goal = env.goal().expect("an episode has agents");
    let goal_lane = env.goal_lane_index().expect("an episode has agents");
    let mut frames = vec![mark(snapshot(&env.world().vehicles, 0.0, 0, None))];
    let mut step_frames = Vec::new();
    let mut recorded = Vec::new();
    let mut actions = vec![0u32; agents];
    let mut infos = vec![None; agents];
    let mut ret = 0.0;
    while env.is_running() {
        act(&obs, &mut actions);
        let step = recorded.len();
        let name = ACTION_NAMES[actions[0] as usize % ACTION_NAMES.len()];
        env.step_with(&actions, &mut obs, &mut infos, |vehicles, t| {
            frames.push(mark(snapshot(vehicles, t, step, Some(name))));
        })?;
        recorded.push(actions[0]);
        step_frames.push(frames.len() - 1);
        ret += infos.iter().flatten().map(|i| i.reward).sum::<f64>();
    }
    Ok(EpisodeRecording {
        seed,
        goal,
        goal_lane,
        frames,
        step_frames,
        actions: recorded,
        outcome: env.outcome(0).unwrap_or(Outcome::Timeout),
        episode_return: ret,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::TaskConfig;
    use crate::driver::RuleDriver;
    use crate::evaluate::run_episode;

    #[test]
    fn recording_matches_an_unrecorded_run() {
        let mut env = TaskEnv::new(TaskConfig::default()).unwrap();
        let rec = record_episode(&mut env, &mut RuleDriver::default(), 77).unwrap();
        let stats = run_episode(&mut env, &mut RuleDriver::default(), 77).unwrap();
        assert_eq!(rec.outcome, stats.outcome);
        assert_eq!(rec.actions.len() as u32, stats.length);
        let frames_per_step = env.config().simulation.frames_per_action() as usize;
        assert_eq!(rec.frames.len(), 1 + rec.actions.len() * frames_per_step);
        assert_eq!(rec.step_frames.last(), Some(&(rec.frames.len() - 1)));
        // Frame times advance by one simulation step.
        let dt = 1.0 / 15.0;
        assert!((rec.frames[1].time_s - dt).abs() < 1e-12);
        let decision_s = 1.0 / f64::from(env.config().simulation.policy_frequency_hz);
        assert!((rec.frames[frames_per_step].time_s - decision_s).abs() < 1e-9);
        assert!(rec.frame_at_step(1).unwrap().ego().is_some());
    }

    #[test]
    fn a_multi_agent_recording_marks_every_agent() {
        let mut env = MultiAgentTaskEnv::new(TaskConfig::default(), 3).unwrap();
        let rec = record_multi_agent_episode(&mut env, &mut |_, a| a.fill(3), 5).unwrap();
        assert_eq!(
            rec.frames[0].vehicles.iter().filter(|v| v.is_ego).count(),
            3
        );
        assert_eq!(rec.step_frames.len(), rec.actions.len());
        assert!(!env.is_running());
    }
}
