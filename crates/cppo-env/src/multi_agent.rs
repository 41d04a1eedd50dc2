//! The CPPO task with several controlled vehicles: agent 0 is the task's ego on the south
//! approach, agent k (k < 4) starts on approach k (west, north, east) with a start and a goal
//! drawn as the ego's are and turned by k quarter turns; the surrounding traffic is the
//! task's, placed to meet agent 0 in the box.
//!
//! * **Reset** (a pure function of the seed): the single-agent task's draws in their order
//!   (`spawn::draw_scenario`), then agent 1 … K−1's with `spawn::draw_ego` from the same
//!   generator. A surrounding vehicle that starts on an agent's lane closer than
//!   `traffic.min_spacing_m` to it is not placed (N_sv is the count placed).
//! * **Observation**: each agent sees the scene turned so that its approach is the south one
//!   (positions and headings by −k·90°, exact for quarter turns), so one policy, trained on
//!   the south approach, drives every agent; the other agents are vehicles like the rest.
//! * **Step**: every running agent's meta-action is applied in agent order on the first
//!   frame, then the frames; each agent's outcome (collision, then success, then off-road,
//!   then time-out) and reward terms are the task's. An agent that arrived or left the road
//!   is taken off the road; a crashed one stays as a wreck (towed as the traffic's are). The
//!   episode is over when every agent's is.
//!
//! With one agent, an episode is exactly the task's (`TaskEnv`), seed for seed (tested).

use crate::config::{ConfigError, TaskConfig};
use crate::env::{StepInfo, SUCCESS_EXIT_DISTANCE_M};
use crate::observation::{Goal, ObservationBuilder, ObservedVehicle};
use crate::outcome::Outcome;
use crate::reward::{reward, RewardInputs};
use crate::scenario_world::{empty_world, place_ego, place_scenario, EGO_ID};
use crate::spawn::{draw_ego, draw_scenario, EgoSpawn, Scenario};
use crate::wrecks::{record_crashes, tow_wrecks};
use cppo_sim::math::Vec2;
use cppo_sim::road::network::NodeId;
use cppo_sim::vehicle::controller::MetaAction;
use cppo_sim::vehicle::kinematics::on_road;
use cppo_sim::vehicle::Vehicle;
use cppo_sim::world::World;
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;

/// Most controlled vehicles: one per approach.
pub const MAX_AGENTS: usize = 4;

/// Why a multi-agent call was refused.
#[derive(Debug, thiserror::Error)]
pub enum MultiAgentError {
    #[error("controlled_vehicles: expected 1 to {MAX_AGENTS} (one per approach), got {0}")]
    BadAgentCount(usize),
    #[error("{got} actions for {expected} agents: expected one per agent")]
    BadActions { got: usize, expected: usize },
    #[error("action {0} is out of range: expected 0..5")]
    BadAction(u32),
    #[error("observation buffer has length {got}, expected {expected}")]
    BadBuffer { got: usize, expected: usize },
    #[error("step called before reset or after the episode ended; call reset first")]
    NotRunning,
    #[error(transparent)]
    Config(#[from] ConfigError),
}

/// One agent of the current episode.
#[derive(Debug, Clone)]
struct Agent {
    id: u32,
    /// Quarter turns from the south approach to this agent's (its approach arm).
    arm: u8,
    goal: Goal,
    goal_nodes: (NodeId, NodeId),
    n_car: u32,
    /// The agent's outcome once its episode is over.
    outcome: Option<Outcome>,
    /// The decision at which it ended: its observation then is still written (a time-out
    /// bootstraps from it); zeros after.
    ended_at_step: u32,
}

/// K controlled vehicles in one CPPO intersection (see the module docs).
#[derive(Debug, Clone)]
pub struct MultiAgentTaskEnv {
    cfg: TaskConfig,
    world: World,
    observation: ObservationBuilder,
    scenario: Scenario,
    agents: Vec<Agent>,
    observed: Vec<ObservedVehicle>,
    removed: Vec<u32>,
    crash_time_s: Vec<f64>,
    commands: Vec<(usize, MetaAction)>,
    vehicles_override: Option<u32>,
    central_half_size_m: f64,
    steps: u32,
    seed: u64,
    n_agents: usize,
    n_sv: u32,
}

/// `p` and `heading` turned by −`quarter_turns`·90° (exact).
fn turn(p: Vec2, heading: f64, quarter_turns: u8) -> (Vec2, f64) {
    let q = f64::from(quarter_turns) * std::f64::consts::FRAC_PI_2;
    let p = match quarter_turns % 4 {
        0 => p,
        1 => Vec2::new(p.y, -p.x),
        2 => Vec2::new(-p.x, -p.y),
        _ => Vec2::new(-p.y, p.x),
    };
    (
        p,
        if quarter_turns == 0 {
            heading
        } else {
            heading - q
        },
    )
}

impl MultiAgentTaskEnv {
    /// `agents` controlled vehicles in the task `cfg` (validated).
    pub fn new(cfg: TaskConfig, agents: usize) -> Result<Self, MultiAgentError> {
        if !(1..=MAX_AGENTS).contains(&agents) {
            return Err(MultiAgentError::BadAgentCount(agents));
        }
        cfg.validate()?;
        let (world, box_half_size_m) = empty_world(&cfg)?;
        let observation =
            ObservationBuilder::new(&cfg.observation, cfg.scenario.lanes_per_direction);
        Ok(MultiAgentTaskEnv {
            central_half_size_m: box_half_size_m + cfg.reward.central_area_margin_m,
            cfg,
            world,
            observation,
            scenario: Scenario::default(),
            agents: Vec::with_capacity(MAX_AGENTS),
            observed: Vec::with_capacity(32),
            removed: Vec::with_capacity(32),
            crash_time_s: Vec::with_capacity(32),
            commands: Vec::with_capacity(MAX_AGENTS),
            vehicles_override: None,
            steps: 0,
            seed: 0,
            n_agents: agents,
            n_sv: 0,
        })
    }

    pub fn agent_count(&self) -> usize {
        self.n_agents
    }

    /// One agent's observation length (the task's).
    pub fn obs_dim(&self) -> usize {
        self.observation.dim()
    }

    pub fn world(&self) -> &World {
        &self.world
    }

    pub fn config(&self) -> &TaskConfig {
        &self.cfg
    }

    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Surrounding vehicles placed in this episode.
    pub fn n_sv(&self) -> u32 {
        self.n_sv
    }

    /// Fixed N_sv for the next resets; `None` = the config's count.
    pub fn set_vehicle_count(&mut self, n: Option<u32>) {
        self.vehicles_override = n;
    }

    /// The task's N_sv range for the next resets (an automatic curriculum's level).
    pub fn set_vehicle_range(&mut self, range: Option<crate::config::CountRange>) {
        if let Some(r) = range {
            self.cfg.traffic.vehicles = r;
        }
    }

    /// Agent 0's goal (the task's ego's).
    pub fn goal(&self) -> Option<Goal> {
        self.agents.first().map(|a| a.goal)
    }

    /// Agent 0's goal lane.
    pub fn goal_lane_index(&self) -> Option<cppo_sim::road::network::LaneIndex> {
        self.agents.first().map(|a| {
            cppo_sim::road::network::LaneIndex::new(a.goal_nodes.0, a.goal_nodes.1, a.goal.lane)
        })
    }

    /// The ids of the agents' vehicles, in agent order.
    pub fn agent_ids(&self) -> impl Iterator<Item = u32> + '_ {
        self.agents.iter().map(|a| a.id)
    }

    /// Agent `k`'s outcome once its episode is over.
    pub fn outcome(&self, k: usize) -> Option<Outcome> {
        self.agents.get(k).and_then(|a| a.outcome)
    }

    /// Whether some agent is still driving.
    pub fn is_running(&self) -> bool {
        self.agents.iter().any(|a| a.outcome.is_none())
    }

    fn check_buffer(&self, obs: &[f32]) -> Result<(), MultiAgentError> {
        let expected = self.n_agents * self.obs_dim();
        if obs.len() != expected {
            return Err(MultiAgentError::BadBuffer {
                got: obs.len(),
                expected,
            });
        }
        Ok(())
    }

    /// Start an episode from `seed`; `obs` gets each agent's observation in turn.
    pub fn reset(&mut self, seed: u64, obs: &mut [f32]) -> Result<(), MultiAgentError> {
        self.check_buffer(obs)?;
        self.seed = seed;
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        draw_scenario(
            &mut rng,
            &self.cfg,
            self.vehicles_override,
            &mut self.scenario,
        );
        let others: Vec<EgoSpawn> = (1..self.n_agents)
            .map(|_| draw_ego(&mut rng, &self.cfg))
            .collect();
        // Traffic that would start on an agent's lane too close to it is not placed.
        let spacing = self.cfg.traffic.min_spacing_m;
        self.scenario.vehicles.retain(|v| {
            !others.iter().enumerate().any(|(k, e)| {
                v.arm == k as u8 + 1 && v.lane == e.lane && (v.s_m - e.s_m).abs() < spacing
            })
        });
        let (goal, goal_nodes) = place_scenario(&mut self.world, &self.scenario, &self.cfg.ego);
        self.agents.clear();
        self.agents.push(Agent {
            id: EGO_ID,
            arm: 0,
            goal,
            goal_nodes,
            n_car: 0,
            outcome: None,
            ended_at_step: 0,
        });
        let n_sv = self.scenario.vehicles.len() as u32;
        self.n_sv = n_sv;
        for (k, spawn) in others.iter().enumerate() {
            let arm = k as u8 + 1;
            let id = n_sv + 1 + k as u32;
            let goal_nodes = place_ego(&mut self.world, id, arm, spawn, &self.cfg.ego);
            self.agents.push(Agent {
                id,
                arm,
                goal: spawn.goal,
                goal_nodes,
                n_car: 0,
                outcome: None,
                ended_at_step: 0,
            });
        }
        self.crash_time_s.clear();
        self.crash_time_s
            .resize(self.world.vehicles.len() + 1, f64::NAN);
        for k in 0..self.agents.len() {
            self.agents[k].n_car = self.count_central(self.agents[k].id);
        }
        self.steps = 0;
        self.observe(obs);
        Ok(())
    }

    fn is_central(&self, v: &Vehicle) -> bool {
        v.position.x.abs() <= self.central_half_size_m
            && v.position.y.abs() <= self.central_half_size_m
    }

    /// Vehicles other than `id` in the central area now.
    fn count_central(&self, id: u32) -> u32 {
        self.world
            .vehicles
            .iter()
            .filter(|v| v.id != id && self.is_central(v))
            .count() as u32
    }

    /// Agent `k`'s outcome in the current state, if its episode ends now.
    fn classify(&self, k: usize) -> Option<Outcome> {
        let a = &self.agents[k];
        let v = self.world.vehicle(a.id)?;
        if v.crashed {
            return Some(Outcome::Collision);
        }
        let li = v.lane_index;
        if (li.from, li.to) == a.goal_nodes {
            let s = self.world.network.lane(li).local_coordinates(v.position).0;
            if s >= SUCCESS_EXIT_DISTANCE_M
                && (!self.cfg.ego.require_goal_lane || li.id == a.goal.lane)
            {
                return Some(Outcome::Success);
            }
        }
        if !on_road(v, &self.world.network) {
            return Some(Outcome::Offroad);
        }
        if self.steps >= self.cfg.simulation.max_policy_steps() {
            return Some(Outcome::Timeout);
        }
        None
    }

    /// One decision: `actions[k]` for agent k (ignored for an agent whose episode is over).
    /// `obs` gets each agent's next observation (zeros for an agent that is done); `infos[k]`
    /// is agent k's step, `None` for an agent that was already done.
    pub fn step(
        &mut self,
        actions: &[u32],
        obs: &mut [f32],
        infos: &mut [Option<StepInfo>],
    ) -> Result<(), MultiAgentError> {
        self.step_with(actions, obs, infos, |_, _| {})
    }

    /// [`MultiAgentTaskEnv::step`], calling `on_frame(vehicles, time_s)` after every
    /// simulation frame (for recordings and animations).
    pub fn step_with(
        &mut self,
        actions: &[u32],
        obs: &mut [f32],
        infos: &mut [Option<StepInfo>],
        mut on_frame: impl FnMut(&[Vehicle], f64),
    ) -> Result<(), MultiAgentError> {
        if !self.is_running() {
            return Err(MultiAgentError::NotRunning);
        }
        self.check_buffer(obs)?;
        if actions.len() != self.n_agents || infos.len() != self.n_agents {
            return Err(MultiAgentError::BadActions {
                got: actions.len(),
                expected: self.n_agents,
            });
        }
        // Agents that arrived or left the road in an earlier decision leave the scene now (their
        // last observation showed them where they ended).
        let gone: [Option<u32>; MAX_AGENTS] = std::array::from_fn(|k| {
            self.agents
                .get(k)
                .filter(|a| matches!(a.outcome, Some(Outcome::Success | Outcome::Offroad)))
                .map(|a| a.id)
        });
        self.world.vehicles.retain(|v| !gone.contains(&Some(v.id)));
        self.commands.clear();
        for (a, &action) in self.agents.iter().zip(actions) {
            let meta = MetaAction::from_index(u8::try_from(action).unwrap_or(u8::MAX))
                .ok_or(MultiAgentError::BadAction(action))?;
            if a.outcome.is_none() {
                if let Some(i) = self.world.index_of(a.id) {
                    self.commands.push((i, meta));
                }
            }
        }
        let frames = u64::from(self.cfg.simulation.frames_per_action());
        let step_start_s = self.world.clock.time_s;
        let dt = 1.0 / f64::from(self.cfg.simulation.simulation_frequency_hz);
        let crash_time_s = &mut self.crash_time_s;
        self.world
            .policy_step_commands(&self.commands, |vehicles, clock, _| {
                let k = (clock.env_steps - 1) % frames + 1;
                let time_s = step_start_s + k as f64 * dt;
                record_crashes(crash_time_s, vehicles, time_s);
                on_frame(vehicles, time_s);
            });
        self.steps += 1;
        let n_sv = self.n_sv();
        for k in 0..self.agents.len() {
            infos[k] = None;
            if self.agents[k].outcome.is_some() {
                continue;
            }
            let id = self.agents[k].id;
            let n_central_now = self.count_central(id);
            let Some(v) = self.world.vehicle(id) else {
                continue;
            };
            if !self.world.network.is_exit_lane(v.lane_index) {
                self.agents[k].n_car = self.agents[k].n_car.max(n_central_now);
            }
            let outcome = self.classify(k);
            let v = self.world.vehicle(id).expect("checked above");
            let lane = self.world.network.lane(v.lane_index);
            let meta = MetaAction::from_index(actions[k] as u8);
            let inputs = RewardInputs {
                outcome,
                time_s: self.world.clock.time_s,
                n_car: self.agents[k].n_car,
                n_central_now,
                ego_speed_mps: v.speed,
                lane_change_action: matches!(
                    meta,
                    Some(MetaAction::LaneLeft | MetaAction::LaneRight)
                ),
                crashed: v.crashed,
                arrived_any_exit: self.world.network.is_exit_lane(v.lane_index)
                    && lane.local_coordinates(v.position).0 >= SUCCESS_EXIT_DISTANCE_M,
                on_road: on_road(v, &self.world.network),
            };
            let terms = reward(&self.cfg.reward, &inputs);
            let truncated = outcome == Some(Outcome::Timeout);
            infos[k] = Some(StepInfo {
                reward: terms.total(),
                terms,
                outcome,
                terminated: outcome.is_some() && !truncated,
                truncated,
                n_car: self.agents[k].n_car,
                n_sv,
                n_central_now,
                time_s: self.world.clock.time_s,
                ego_speed_mps: v.speed,
            });
            self.agents[k].outcome = outcome;
            self.agents[k].ended_at_step = self.steps;
        }
        self.removed.clear();
        // Wrecks are towed as the traffic's (the task's ego id is never towed: its wreck
        // stays).
        tow_wrecks(
            &mut self.world,
            &self.crash_time_s,
            self.cfg.traffic.tow_crashed_after_s,
            &mut self.removed,
        );
        self.world.remove_leaving_vehicles(&mut self.removed);
        self.observe(obs);
        Ok(())
    }

    /// Each agent's observation in its own turned frame (zeros once its episode is over).
    pub fn observe(&mut self, obs: &mut [f32]) {
        let dim = self.obs_dim();
        let time_left_fraction =
            1.0 - f64::from(self.steps) / f64::from(self.cfg.simulation.max_policy_steps());
        for (k, block) in obs.chunks_exact_mut(dim.max(1)).enumerate() {
            let Some(a) = self.agents.get(k) else {
                block.fill(0.0);
                continue;
            };
            if a.outcome.is_some() && a.ended_at_step < self.steps {
                block.fill(0.0);
                continue;
            }
            self.observed.clear();
            let mut me = None;
            for v in &self.world.vehicles {
                let (position, heading_rad) = turn(v.position, v.heading, a.arm);
                let o = ObservedVehicle {
                    position,
                    heading_rad,
                    speed_mps: v.speed,
                };
                if v.id == a.id {
                    me = Some(o);
                } else {
                    self.observed.push(o);
                }
            }
            match me {
                Some(me) => {
                    self.observation
                        .build(me, &self.observed, a.goal, time_left_fraction, block)
                }
                None => block.fill(0.0),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::TaskEnv;
    use crate::scenario_world::node;

    #[test]
    fn one_agent_plays_the_tasks_episode() {
        let cfg = TaskConfig::default();
        let mut single = TaskEnv::new(cfg.clone()).unwrap();
        let mut multi = MultiAgentTaskEnv::new(cfg, 1).unwrap();
        let d = single.obs_dim();
        for seed in 0..20 {
            let (mut a, mut b) = (vec![0.0; d], vec![0.0; d]);
            single.reset(seed, &mut a).unwrap();
            multi.reset(seed, &mut b).unwrap();
            assert_eq!(a, b, "seed {seed} reset");
            let mut infos = [None];
            for t in 0..40u32 {
                let action = [3, 1, 3, 4, 1][(t as usize + seed as usize) % 5];
                let s = single.step(action, &mut a).unwrap();
                multi.step(&[action], &mut b, &mut infos).unwrap();
                let m = infos[0].unwrap();
                assert_eq!(s.reward, m.reward, "seed {seed} step {t}");
                assert_eq!(s.outcome, m.outcome, "seed {seed} step {t}");
                assert_eq!(a, b, "seed {seed} step {t}");
                if s.outcome.is_some() {
                    assert!(!multi.is_running());
                    break;
                }
            }
        }
    }

    #[test]
    fn agents_start_on_their_approaches_with_goals_turned_with_them() {
        let mut env = MultiAgentTaskEnv::new(TaskConfig::default(), 4).unwrap();
        let mut obs = vec![0.0; 4 * env.obs_dim()];
        env.reset(7, &mut obs).unwrap();
        let ids: Vec<u32> = env.agent_ids().collect();
        assert_eq!(ids.len(), 4);
        for (k, id) in ids.iter().enumerate() {
            let v = env.world().vehicle(*id).unwrap();
            let from = &env.world().network.node_names()[v.lane_index.from.0 as usize];
            assert_eq!(from, &format!("o{k}"), "agent {k} starts on approach {k}");
            let goal_arm = env.agents[k].goal_nodes.1;
            assert_ne!(goal_arm, node(&env.world().network, &format!("o{k}")));
        }
        // The turned frame: every agent sees itself where the south ego would be.
        let d = env.obs_dim();
        for k in 0..4 {
            assert!(obs[k * d..(k + 1) * d].iter().any(|&x| x != 0.0));
        }
    }

    #[test]
    fn quarter_turns_are_exact() {
        let p = Vec2::new(3.5, -97.25);
        assert_eq!(turn(p, 0.3, 0), (p, 0.3));
        assert_eq!(turn(p, 0.0, 1).0, Vec2::new(-97.25, -3.5));
        assert_eq!(turn(turn(p, 0.0, 1).0, 0.0, 3).0, p);
        assert_eq!(turn(p, 0.0, 2).0, Vec2::new(-3.5, 97.25));
    }

    #[test]
    fn the_episode_ends_when_every_agent_is_done() {
        let mut env = MultiAgentTaskEnv::new(TaskConfig::default(), 2).unwrap();
        let d = env.obs_dim();
        let mut obs = vec![0.0; 2 * d];
        let mut infos = [None, None];
        env.reset(3, &mut obs).unwrap();
        let mut seen_done = [false; 2];
        let mut steps = 0;
        while env.is_running() {
            env.step(&[3, 3], &mut obs, &mut infos).unwrap();
            for k in 0..2 {
                if seen_done[k] {
                    assert!(infos[k].is_none(), "a finished agent reports nothing");
                    assert!(obs[k * d..(k + 1) * d].iter().all(|&x| x == 0.0));
                }
                if infos[k].is_some_and(|i| i.outcome.is_some()) {
                    seen_done[k] = true;
                }
            }
            steps += 1;
            assert!(steps <= 100);
        }
        assert_eq!(seen_done, [true, true]);
        assert!(matches!(
            env.step(&[1, 1], &mut obs, &mut infos),
            Err(MultiAgentError::NotRunning)
        ));
        assert!(MultiAgentTaskEnv::new(TaskConfig::default(), 5).is_err());
    }
}
