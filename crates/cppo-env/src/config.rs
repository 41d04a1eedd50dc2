//! The task's typed configuration: every field has a documented default and unit, unknown
//! keys are rejected, and [`TaskConfig::validate`] names the first bad field.
//!
//! A config is TOML; any omitted section or key takes its default, so an empty file is
//! the default task. Presets: [`TaskConfig::default`] (the CPPO task, goal features on),
//! [`TaskConfig::paper`] (the paper's bare state matrix), [`TaskConfig::highway_env`]
//! (highway-env's dynamics, behaviour and reward exactly: every quirk on, wrecks kept, the
//! ego's acceleration unbounded) and [`TaskConfig::highway_env_reward`] (highway-env's
//! reward on the corrected simulator).

use cppo_sim::quirks::Quirks;
pub use cppo_sim::road::conflict_zone::YieldingRule;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A config or file error that names the file and the field.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    #[error("{path}: cannot read: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("{path}: {message}")]
    Parse { path: String, message: String },
    #[error("invalid config field `{field}`: expected {expected}, got {got}")]
    Invalid {
        field: String,
        expected: String,
        got: String,
    },
}

impl ConfigError {
    fn invalid(field: &str, expected: &str, got: impl std::fmt::Debug) -> ConfigError {
        ConfigError::Invalid {
            field: field.to_string(),
            expected: expected.to_string(),
            got: format!("{got:?}"),
        }
    }

    /// Prefix the file name to a validation error.
    pub fn in_file(self, path: &str) -> ConfigError {
        match self {
            ConfigError::Invalid { .. } => ConfigError::Parse {
                path: path.to_string(),
                message: self.to_string(),
            },
            other => other,
        }
    }
}

/// A count that is either fixed or drawn uniformly from an inclusive range per episode.
/// TOML: `vehicles = 3` or `vehicles = { min = 0, max = 6 }`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(
    untagged,
    expecting = "expected a count (e.g. 4) or { min = 0, max = 6 }"
)]
pub enum CountRange {
    Fixed(u32),
    Range { min: u32, max: u32 },
}

impl CountRange {
    pub fn bounds(self) -> (u32, u32) {
        match self {
            CountRange::Fixed(n) => (n, n),
            CountRange::Range { min, max } => (min, max),
        }
    }
}

/// A lane id that is either fixed or drawn uniformly per episode. TOML: `"random"` or `0`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(untagged, expecting = "expected \"random\" or a lane id (0, 1, ...)")]
pub enum LaneChoice {
    Fixed(u8),
    Random(RandomTag),
}

/// The literal string `"random"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RandomTag {
    Random,
}

impl LaneChoice {
    pub const RANDOM: LaneChoice = LaneChoice::Random(RandomTag::Random);
}

/// An exit arm of the intersection, as seen from the ego on the south approach.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Exit {
    /// Arm 1 (x < 0): a left turn for the ego.
    West,
    /// Arm 2 (y < 0): straight on.
    North,
    /// Arm 3 (x > 0): a right turn.
    East,
}

impl Exit {
    pub const ALL: [Exit; 3] = [Exit::West, Exit::North, Exit::East];

    /// highway-env arm number (0 south, 1 west, 2 north, 3 east).
    pub fn arm(self) -> u8 {
        match self {
            Exit::West => 1,
            Exit::North => 2,
            Exit::East => 3,
        }
    }

    pub fn from_arm(arm: u8) -> Option<Exit> {
        match arm {
            1 => Some(Exit::West),
            2 => Some(Exit::North),
            3 => Some(Exit::East),
            _ => None,
        }
    }

    /// Position in [`Exit::ALL`] (used by the one-hot goal features).
    pub fn ordinal(self) -> usize {
        self.arm() as usize - 1
    }
}

/// Road layout.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ScenarioConfig {
    /// Lanes per direction on every arm. Default 2 (the paper's bi-lane carriageways).
    pub lanes_per_direction: usize,
}

impl Default for ScenarioConfig {
    fn default() -> Self {
        ScenarioConfig {
            lanes_per_direction: 2,
        }
    }
}

/// Time stepping.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimulationConfig {
    /// Physics frequency (Hz). Default 15, as highway-env and the paper.
    pub simulation_frequency_hz: u32,
    /// Decision frequency of the ego (Hz); must divide the simulation frequency.
    /// Default 1, as highway-env's intersection: with the paper's discount 0.9 per decision
    /// the effective horizon 1/(1−γ) = 10 decisions is then ~10 s, long enough to see that
    /// waiting for a gap pays; at 5 Hz it is 2 s, and trained policies never learned to
    /// yield (docs/EXPERIMENTS.md). The vehicle dynamics still run at 15 Hz.
    pub policy_frequency_hz: u32,
    /// Episode time limit (s); reaching it is a time-out. Default 30: a left turn from the
    /// farthest start is about 110 m, 12 s at 9 m/s, and the traffic is timed to meet the
    /// ego in the box, so yielding to one or two vehicles costs another 5–10 s.
    pub duration_s: f64,
    /// highway-env 1.12.1's bugs in the simulated world (the switches of
    /// [`cppo_sim::quirks`], one per bug). Default `"none"`: every switch off, the corrected
    /// behaviour. `"highway_env_1_12"` turns every switch on: the traffic, right-of-way
    /// regulation and collisions then behave exactly as highway-env's (the `highway_env`
    /// preset). A table picks switches by name, e.g.
    /// `quirks = { collision_early_crash = true }`; switches missing from a table are
    /// **off** (the task's default is the corrected behaviour). `"corrected"` = `"none"`.
    /// Written back as `"none"` / `"highway_env_1_12"`, or as the table of all switches.
    /// Two switches have no effect on this task: `observation_lane_axis_order` (the task
    /// builds its own observation, see `observation.rs`) and `arrival_any_exit` (the ego's
    /// success is the task's goal test, see `env.rs`).
    #[serde(with = "cppo_sim::quirks::by_name")]
    pub quirks: Quirks,
}

impl Default for SimulationConfig {
    fn default() -> Self {
        SimulationConfig {
            simulation_frequency_hz: 15,
            policy_frequency_hz: 1,
            duration_s: 30.0,
            quirks: Quirks::corrected(),
        }
    }
}

impl SimulationConfig {
    /// Simulation frames per decision.
    pub fn frames_per_action(&self) -> u32 {
        self.simulation_frequency_hz / self.policy_frequency_hz
    }

    /// Decisions per episode before the time-out.
    pub fn max_policy_steps(&self) -> u32 {
        (self.duration_s * self.policy_frequency_hz as f64).ceil() as u32
    }
}

/// The ego vehicle: start, goal, actuator limits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EgoConfig {
    /// Range of the start position along the south approach (m from its outer end; the
    /// approach is 100 m long and ends at the stop line). Default [40, 70]: 30–60 m before
    /// the box.
    pub start_s_range_m: [f64; 2],
    /// Start lane on the south approach. Default "random".
    pub start_lane: LaneChoice,
    /// Range of the initial speed (m/s). Default [6, 9].
    pub start_speed_range_mps: [f64; 2],
    /// Exits the goal is drawn from. Default all three (west = left turn, north, east).
    pub goal_exits: Vec<Exit>,
    /// Goal lane on the exit road. Default "random".
    pub goal_lane: LaneChoice,
    /// Whether success requires the goal lane (otherwise any lane of the goal exit). Default
    /// false: the paper's goal is a zone of an exit, and with the lane required greedy
    /// policies drove along the exit road without ever changing lanes (docs/EXPERIMENTS.md).
    pub require_goal_lane: bool,
    /// Acceleration bound of the ego (m/s²). Default 8 (the paper). `inf` = unbounded, as
    /// highway-env's MDPVehicle (the `highway_env` preset); JSON, which has no infinity,
    /// writes it as `null`.
    #[serde(deserialize_with = "accel_or_unbounded")]
    pub max_accel_mps2: f64,
    /// Steering bound of the ego (degrees). Default 45 (the paper); highway-env's
    /// MDPVehicle steers up to 60 (the `highway_env` preset).
    pub max_steering_deg: f64,
    /// Speeds (m/s) the FASTER / SLOWER meta-actions step through. Default [0, 4.5, 9]
    /// (highway-env's intersection).
    pub target_speeds_mps: Vec<f64>,
}

impl Default for EgoConfig {
    fn default() -> Self {
        EgoConfig {
            start_s_range_m: [40.0, 70.0],
            start_lane: LaneChoice::RANDOM,
            start_speed_range_mps: [6.0, 9.0],
            goal_exits: Exit::ALL.to_vec(),
            goal_lane: LaneChoice::RANDOM,
            require_goal_lane: false,
            max_accel_mps2: 8.0,
            max_steering_deg: 45.0,
            target_speeds_mps: vec![0.0, 4.5, 9.0],
        }
    }
}

/// highway-env's `ControlledVehicle.MAX_STEERING_ANGLE` (`np.pi / 3`) in degrees:
/// `60f64.to_radians()` is that double exactly.
pub const HIGHWAY_ENV_MAX_STEERING_DEG: f64 = 60.0;

/// A duration in seconds where `null` (JSON's spelling of infinity) means never.
fn seconds_or_never<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::INFINITY))
}

/// A bound where `null` (JSON's spelling of infinity) means unbounded.
fn accel_or_unbounded<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::INFINITY))
}

/// Default of [`TrafficConfig::tow_crashed_after_s`] (s): long enough that the crash is seen
/// (the vehicles stop, the ego must not drive into them), short next to a 30 s episode.
pub const DEFAULT_TOW_CRASHED_AFTER_S: f64 = 3.0;

/// Surrounding (IDM/MOBIL) traffic.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrafficConfig {
    /// Number of surrounding vehicles N_sv per episode. Default 4.
    pub vehicles: CountRange,
    /// Whether some vehicles may also start on the south approach behind the ego.
    /// Default false (the paper's traffic comes from the other three arms).
    pub spawn_behind_ego: bool,
    /// Range of the initial (and target) speed of surrounding vehicles (m/s). Default [6, 9].
    pub speed_range_mps: [f64; 2],
    /// Each vehicle is placed so that it would reach the box this many seconds after the
    /// ego would at its start speed, drawn uniformly from this range (s). Default [−3, 3]:
    /// the vehicles actually meet the ego in the box.
    pub arrival_offset_range_s: [f64; 2],
    /// Minimum distance between two vehicles spawned on the same lane (m), at least
    /// [`MIN_SPAWN_SPACING_M`]. Default 15.
    pub min_spacing_m: f64,
    /// Range of the IDM velocity exponent δ (highway-env's randomize_behavior). Default [3.5, 4.5].
    pub delta_range: [f64; 2],
    /// Surrounding vehicles that crashed into each other are towed away (removed) this many
    /// seconds after the crash (s). highway-env keeps wrecks until the episode ends, and at
    /// N_sv ≥ 5 a wreck in the box then blocks every route through it: the ego can only time
    /// out, whatever it does. `inf` (the `highway_env` preset) keeps wrecks; JSON, which has
    /// no infinity, writes it as `null`. Default 3.
    #[serde(deserialize_with = "seconds_or_never")]
    pub tow_crashed_after_s: f64,
    /// How surrounding vehicles give way to each other at the box: `"highway_env"`
    /// (highway-env's regulation: the lower-priority vehicle of a predicted conflict yields
    /// for one regulation period; two surrounding vehicles crash in about 15 % of episodes
    /// at N_sv = 6) or `"first_come_first_served"` (a vehicle enters only once every earlier
    /// request on a conflicting lane has left the box: `cppo_sim::road::conflict_zone`).
    /// Pairs with the ego follow highway-env's rule either way. Default `"highway_env"`.
    pub yielding: YieldingRule,
}

impl Default for TrafficConfig {
    fn default() -> Self {
        TrafficConfig {
            vehicles: CountRange::Fixed(4),
            spawn_behind_ego: false,
            speed_range_mps: [6.0, 9.0],
            arrival_offset_range_s: [-3.0, 3.0],
            min_spacing_m: 15.0,
            delta_range: [3.5, 4.5],
            tow_crashed_after_s: DEFAULT_TOW_CRASHED_AFTER_S,
            yielding: YieldingRule::HighwayEnv,
        }
    }
}

/// The observation (see `observation.rs` for the exact layout).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ObservationConfig {
    /// Rows of the state matrix, the ego's included. Default 9 (ego + 8).
    pub vehicles_count: usize,
    /// Prepend a presence column (1 for a real row, 0 for padding). Default true.
    pub presence: bool,
    /// Give the other rows' x, y, vx, vy relative to the ego. Default true.
    pub relative: bool,
    /// Append the goal (one-hot exit, one-hot lane) after the matrix. Default true.
    pub goal_features: bool,
    /// Append the fraction of the episode's time left (1 → 0). The time-out and the success
    /// reward's time term depend on the episode time, which the state matrix does not show;
    /// with this feature the state is Markov again (Pardo et al., "Time Limits in
    /// Reinforcement Learning", 2018), and trained policies time out less. Default true.
    pub time_feature: bool,
    /// Position normalisation range (m): x, y are divided by it. Default 50: lanes 4 m apart
    /// differ by 0.08 (values beyond 50 m are clipped; the ego starts within 60 m of the box).
    pub position_range_m: f64,
    /// Velocity normalisation range (m/s). Default 20.
    pub velocity_range_mps: f64,
    /// Clip normalised values to [−1, 1]. Default true.
    pub clip: bool,
    /// Vehicles farther than this (m) are not observed. Default 200 (highway-env).
    pub perception_distance_m: f64,
}

impl Default for ObservationConfig {
    fn default() -> Self {
        ObservationConfig {
            vehicles_count: 9,
            presence: true,
            relative: true,
            goal_features: true,
            time_feature: true,
            position_range_m: 50.0,
            velocity_range_mps: 20.0,
            clip: true,
            perception_distance_m: 200.0,
        }
    }
}

/// Which reward design is used.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RewardKind {
    /// The paper's multi-term reward (section III-C) with the weights below.
    Cppo,
    /// highway-env's intersection reward: −5·collision + high-speed + arrived override, × on_road.
    HighwayEnv,
}

/// Reward weights. The paper gives the terms but no constants; see `reward.rs` for the
/// formulas and why these defaults.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RewardConfig {
    pub kind: RewardKind,
    /// r_succ base. Default 1.0.
    pub success: f64,
    /// r_succ increase per vehicle of N_car. Default 0.1.
    pub success_per_car: f64,
    /// r_succ decrease per second of episode time T. Default 0.02.
    pub success_per_s: f64,
    /// Lower bound of r_succ. Default 0.5.
    pub success_min: f64,
    /// r_colli base penalty (positive number, subtracted). Default 2.0.
    pub collision: f64,
    /// r_colli increase per m/s of ego speed at the collision. Default 1.0.
    pub collision_per_mps: f64,
    /// r_colli increase per vehicle of N_car. Default 0.5.
    pub collision_per_car: f64,
    /// r_TO penalty (subtracted). Default 1.0.
    pub timeout: f64,
    /// r_OfR penalty (subtracted). Default 5.0.
    pub offroad: f64,
    /// r_LC penalty per lane-change action (subtracted). Default 0.
    pub lane_change: f64,
    /// r_l survival reward per decision. Default 0.
    pub survival: f64,
    /// Density-dependent speed term weight per decision. Default 0.05.
    pub speed: f64,
    /// Speed normalisation (m/s): the term uses v / this, clipped to [0, 1]. Default 9.
    pub speed_ref_mps: f64,
    /// Vehicles in the central area at which the speed term changes sign. Default 6.
    pub dense_traffic_vehicles: f64,
    /// Half size of the central area used by N_car and the speed term, beyond the box
    /// edge (m). Default 10.
    pub central_area_margin_m: f64,
}

impl Default for RewardConfig {
    fn default() -> Self {
        RewardConfig {
            kind: RewardKind::Cppo,
            success: 1.0,
            success_per_car: 0.1,
            success_per_s: 0.02,
            success_min: 0.5,
            collision: 2.0,
            collision_per_mps: 1.0,
            collision_per_car: 0.5,
            timeout: 1.0,
            offroad: 5.0,
            lane_change: 0.0,
            survival: 0.0,
            speed: 0.05,
            speed_ref_mps: 9.0,
            dense_traffic_vehicles: 6.0,
            central_area_margin_m: 10.0,
        }
    }
}

/// The whole task.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct TaskConfig {
    pub scenario: ScenarioConfig,
    pub simulation: SimulationConfig,
    pub ego: EgoConfig,
    pub traffic: TrafficConfig,
    pub observation: ObservationConfig,
    pub reward: RewardConfig,
}

fn check_range(field: &str, r: [f64; 2], lo: f64, hi: f64) -> Result<(), ConfigError> {
    if !(r[0].is_finite() && r[1].is_finite() && lo <= r[0] && r[0] <= r[1] && r[1] <= hi) {
        return Err(ConfigError::invalid(
            field,
            &format!("[min, max] with {lo} <= min <= max <= {hi}"),
            r,
        ));
    }
    Ok(())
}

fn check_finite_nonneg(field: &str, v: f64) -> Result<(), ConfigError> {
    if !(v.is_finite() && v >= 0.0) {
        return Err(ConfigError::invalid(field, "a finite number >= 0", v));
    }
    Ok(())
}

fn check_positive(field: &str, v: f64) -> Result<(), ConfigError> {
    if !(v.is_finite() && v > 0.0) {
        return Err(ConfigError::invalid(field, "a finite number > 0", v));
    }
    Ok(())
}

// The TOML error formatter lives in `cppo_io::toml_error`, shared by every config kind; it is
// re-exported here for the Python binding's stock-environment config.
pub use cppo_io::toml_error::{line_column, one_line};

/// Smallest `traffic.min_spacing_m` (m): the spawn search walks the 100 m approach in steps
/// of the spacing, and closer than a fifth of a vehicle length is a collision anyway.
pub const MIN_SPAWN_SPACING_M: f64 = 1.0;

/// Largest number of surrounding vehicles a scenario supports (three arms × lanes, several
/// vehicles per lane).
pub const MAX_SURROUNDING_VEHICLES: u32 = 24;

impl TaskConfig {
    /// The paper's bare observation: absolute [x, y, vx, vy, sin h, cos h] rows, no presence
    /// column, no goal features (the policy cannot tell where to go).
    pub fn paper() -> TaskConfig {
        let mut c = TaskConfig::default();
        c.observation.presence = false;
        c.observation.relative = false;
        c.observation.goal_features = false;
        c
    }

    /// highway-env's dynamics and behaviour on the CPPO scenario, exactly: every quirk of
    /// highway-env 1.12.1 on (`simulation.quirks = "highway_env_1_12"`), wrecks kept until
    /// the episode ends (`traffic.tow_crashed_after_s = inf`), the ego's acceleration
    /// unbounded and its steering bounded at 60° as highway-env's MDPVehicle
    /// (`ego.max_accel_mps2 = inf`, `ego.max_steering_deg = 60`) and highway-env's
    /// intersection reward (`reward.kind = "highway_env"`). `configs/highway_env.toml`.
    pub fn highway_env() -> TaskConfig {
        let mut c = TaskConfig::highway_env_reward();
        c.simulation.quirks = Quirks::highway_env_1_12();
        c.ego.max_accel_mps2 = f64::INFINITY;
        c.ego.max_steering_deg = HIGHWAY_ENV_MAX_STEERING_DEG;
        c
    }

    /// highway-env's own intersection reward on the corrected simulator (every other key at
    /// its default), wrecks kept as highway-env keeps them. `configs/highway_env_reward.toml`.
    pub fn highway_env_reward() -> TaskConfig {
        let mut c = TaskConfig::default();
        c.reward.kind = RewardKind::HighwayEnv;
        c.traffic.tow_crashed_after_s = f64::INFINITY;
        c
    }

    /// The preset names [`TaskConfig::preset`] knows (`cppo` is also `default`).
    pub const PRESETS: [&'static str; 4] =
        ["default", "paper", "highway_env", "highway_env_reward"];

    /// A preset by name: `default` (or `cppo`), `paper`, `highway_env` or
    /// `highway_env_reward`.
    pub fn preset(name: &str) -> Option<TaskConfig> {
        match name {
            "default" | "cppo" => Some(TaskConfig::default()),
            "paper" => Some(TaskConfig::paper()),
            "highway_env" => Some(TaskConfig::highway_env()),
            "highway_env_reward" => Some(TaskConfig::highway_env_reward()),
            _ => None,
        }
    }

    /// Parse TOML text; `origin` names the source in errors.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<TaskConfig, ConfigError> {
        // The path of the bad field (`simulation.duration_s`), line and column.
        let cfg: TaskConfig = cppo_io::toml_error::parse(text).map_err(|e| ConfigError::Parse {
            path: origin.to_string(),
            message: e.to_string(),
        })?;
        cfg.validate().map_err(|e| e.in_file(origin))?;
        Ok(cfg)
    }

    /// Read and validate a TOML config file.
    pub fn from_toml_file(path: &Path) -> Result<TaskConfig, ConfigError> {
        let origin = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Io {
            path: origin.clone(),
            source,
        })?;
        TaskConfig::from_toml_str(&text, &origin)
    }

    /// The resolved config as TOML (saved beside every checkpoint and result).
    pub fn to_toml_string(&self) -> String {
        toml::to_string_pretty(self).expect("a TaskConfig always serializes")
    }

    /// Check every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let s = &self.scenario;
        if !(1..=4).contains(&s.lanes_per_direction) {
            return Err(ConfigError::invalid(
                "scenario.lanes_per_direction",
                "an integer in 1..=4",
                s.lanes_per_direction,
            ));
        }
        let n_lanes = s.lanes_per_direction as u8;

        let sim = &self.simulation;
        if sim.simulation_frequency_hz == 0 || sim.simulation_frequency_hz > 1000 {
            return Err(ConfigError::invalid(
                "simulation.simulation_frequency_hz",
                "an integer in 1..=1000",
                sim.simulation_frequency_hz,
            ));
        }
        if sim.policy_frequency_hz == 0
            || sim.policy_frequency_hz > sim.simulation_frequency_hz
            || !sim
                .simulation_frequency_hz
                .is_multiple_of(sim.policy_frequency_hz)
        {
            return Err(ConfigError::invalid(
                "simulation.policy_frequency_hz",
                "a divisor of simulation.simulation_frequency_hz",
                sim.policy_frequency_hz,
            ));
        }
        if !(sim.duration_s.is_finite() && sim.duration_s > 0.0 && sim.duration_s <= 3600.0) {
            return Err(ConfigError::invalid(
                "simulation.duration_s",
                "a number in (0, 3600]",
                sim.duration_s,
            ));
        }

        let e = &self.ego;
        check_range("ego.start_s_range_m", e.start_s_range_m, 0.0, 95.0)?;
        check_range(
            "ego.start_speed_range_mps",
            e.start_speed_range_mps,
            0.0,
            20.0,
        )?;
        if let LaneChoice::Fixed(l) = e.start_lane {
            if l >= n_lanes {
                return Err(ConfigError::invalid(
                    "ego.start_lane",
                    "\"random\" or a lane id below scenario.lanes_per_direction",
                    l,
                ));
            }
        }
        if let LaneChoice::Fixed(l) = e.goal_lane {
            if l >= n_lanes {
                return Err(ConfigError::invalid(
                    "ego.goal_lane",
                    "\"random\" or a lane id below scenario.lanes_per_direction",
                    l,
                ));
            }
        }
        if e.goal_exits.is_empty() {
            return Err(ConfigError::invalid(
                "ego.goal_exits",
                "a non-empty list of \"west\", \"north\", \"east\"",
                &e.goal_exits,
            ));
        }
        if e.max_accel_mps2.is_nan() || e.max_accel_mps2 <= 0.0 {
            return Err(ConfigError::invalid(
                "ego.max_accel_mps2",
                "a number > 0 (inf = unbounded)",
                e.max_accel_mps2,
            ));
        }
        if !(e.max_steering_deg.is_finite()
            && e.max_steering_deg > 0.0
            && e.max_steering_deg < 90.0)
        {
            return Err(ConfigError::invalid(
                "ego.max_steering_deg",
                "a number in (0, 90)",
                e.max_steering_deg,
            ));
        }
        if e.target_speeds_mps.len() < 2
            || e.target_speeds_mps
                .iter()
                .any(|v| !v.is_finite() || *v < 0.0 || *v > 40.0)
            || e.target_speeds_mps.windows(2).any(|w| w[0] >= w[1])
        {
            return Err(ConfigError::invalid(
                "ego.target_speeds_mps",
                "at least two increasing speeds in [0, 40]",
                &e.target_speeds_mps,
            ));
        }

        let t = &self.traffic;
        let (lo, hi) = t.vehicles.bounds();
        if lo > hi || hi > MAX_SURROUNDING_VEHICLES {
            return Err(ConfigError::invalid(
                "traffic.vehicles",
                &format!("a count or {{ min, max }} with min <= max <= {MAX_SURROUNDING_VEHICLES}"),
                t.vehicles,
            ));
        }
        check_range("traffic.speed_range_mps", t.speed_range_mps, 0.5, 20.0)?;
        check_range(
            "traffic.arrival_offset_range_s",
            t.arrival_offset_range_s,
            -60.0,
            60.0,
        )?;
        if !(t.min_spacing_m.is_finite() && t.min_spacing_m >= MIN_SPAWN_SPACING_M) {
            return Err(ConfigError::invalid(
                "traffic.min_spacing_m",
                &format!("a finite number >= {MIN_SPAWN_SPACING_M}"),
                t.min_spacing_m,
            ));
        }
        check_range("traffic.delta_range", t.delta_range, 0.5, 20.0)?;
        if t.tow_crashed_after_s.is_nan() || t.tow_crashed_after_s < 0.0 {
            return Err(ConfigError::invalid(
                "traffic.tow_crashed_after_s",
                "a number of seconds >= 0 (inf keeps wrecks)",
                t.tow_crashed_after_s,
            ));
        }

        let o = &self.observation;
        if !(1..=64).contains(&o.vehicles_count) {
            return Err(ConfigError::invalid(
                "observation.vehicles_count",
                "an integer in 1..=64",
                o.vehicles_count,
            ));
        }
        check_positive("observation.position_range_m", o.position_range_m)?;
        check_positive("observation.velocity_range_mps", o.velocity_range_mps)?;
        check_positive("observation.perception_distance_m", o.perception_distance_m)?;

        let r = &self.reward;
        for (name, v) in [
            ("reward.success", r.success),
            ("reward.success_per_car", r.success_per_car),
            ("reward.success_per_s", r.success_per_s),
            ("reward.success_min", r.success_min),
            ("reward.collision", r.collision),
            ("reward.collision_per_mps", r.collision_per_mps),
            ("reward.collision_per_car", r.collision_per_car),
            ("reward.timeout", r.timeout),
            ("reward.offroad", r.offroad),
            ("reward.lane_change", r.lane_change),
            ("reward.survival", r.survival),
            ("reward.speed", r.speed),
            ("reward.central_area_margin_m", r.central_area_margin_m),
        ] {
            check_finite_nonneg(name, v)?;
        }
        check_positive("reward.speed_ref_mps", r.speed_ref_mps)?;
        check_positive("reward.dense_traffic_vehicles", r.dense_traffic_vehicles)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_toml_is_the_default() {
        let c = TaskConfig::from_toml_str("", "<empty>").unwrap();
        assert_eq!(c, TaskConfig::default());
    }

    #[test]
    fn default_round_trips_through_toml() {
        for c in TaskConfig::PRESETS.map(|n| TaskConfig::preset(n).unwrap()) {
            let text = c.to_toml_string();
            assert_eq!(TaskConfig::from_toml_str(&text, "<rt>").unwrap(), c);
        }
    }

    #[test]
    fn presets_round_trip_through_json() {
        // The task is stored in checkpoint.json; `inf` must survive JSON's lack of infinity.
        for c in TaskConfig::PRESETS.map(|n| TaskConfig::preset(n).unwrap()) {
            let json = serde_json::to_string(&c).unwrap();
            assert_eq!(serde_json::from_str::<TaskConfig>(&json).unwrap(), c);
        }
    }

    #[test]
    fn highway_env_preset_is_highway_envs_dynamics_and_reward() {
        let c = TaskConfig::highway_env();
        assert_eq!(c.simulation.quirks, Quirks::highway_env_1_12());
        assert_eq!(c.ego.max_accel_mps2, f64::INFINITY);
        // Regression: the preset once kept the task's 45° bound, and its episodes did not
        // replay in highway-env (the ego's steering saturated earlier).
        assert_eq!(
            c.ego.max_steering_deg.to_radians(),
            cppo_sim::vehicle::VehicleParams::HIGHWAY_ENV.max_steering_rad
        );
        assert_eq!(c.traffic.tow_crashed_after_s, f64::INFINITY);
        assert_eq!(c.reward.kind, RewardKind::HighwayEnv);
        c.validate().unwrap();
        let r = TaskConfig::highway_env_reward();
        assert_eq!(r.simulation.quirks, Quirks::corrected());
        assert_eq!(r.ego.max_accel_mps2, EgoConfig::default().max_accel_mps2);
        assert_eq!(r.reward.kind, RewardKind::HighwayEnv);
        let text = c.to_toml_string();
        assert!(text.contains("quirks = \"highway_env_1_12\""), "{text}");
        assert!(text.contains("max_accel_mps2 = inf"), "{text}");
        let json = serde_json::to_value(&c).unwrap();
        assert_eq!(json["simulation"]["quirks"], "highway_env_1_12");
        assert!(json["ego"]["max_accel_mps2"].is_null());
        assert!(TaskConfig::default()
            .to_toml_string()
            .contains("quirks = \"none\""));
    }

    #[test]
    fn quirks_parse_names_and_tables_and_round_trip() {
        let parse = |t: &str| {
            TaskConfig::from_toml_str(t, "<q>")
                .unwrap()
                .simulation
                .quirks
        };
        assert_eq!(
            parse("[simulation]\nquirks = \"highway_env_1_12\"\n"),
            Quirks::highway_env_1_12()
        );
        assert_eq!(
            parse("[simulation]\nquirks = \"none\"\n"),
            Quirks::corrected()
        );
        assert_eq!(
            parse("[simulation]\nquirks = \"corrected\"\n"),
            Quirks::corrected()
        );
        let mixed = Quirks {
            collision_early_crash: true,
            idm_desired_gap_unfloored: true,
            ..Quirks::corrected()
        };
        // Missing switches of a table are off; inline and standard tables alike.
        assert_eq!(
            parse("[simulation]\nquirks = { collision_early_crash = true, idm_desired_gap_unfloored = true }\n"),
            mixed
        );
        assert_eq!(
            parse("[simulation.quirks]\ncollision_early_crash = true\nidm_desired_gap_unfloored = true\n"),
            mixed
        );
        assert_eq!(parse("[simulation.quirks]\n"), Quirks::corrected());

        let mut c = TaskConfig::highway_env();
        c.simulation.quirks = mixed;
        let text = c.to_toml_string();
        assert_eq!(
            TaskConfig::from_toml_str(&text, "<rt>").unwrap(),
            c,
            "{text}"
        );
        let json = serde_json::to_string(&c).unwrap();
        assert_eq!(
            serde_json::from_str::<TaskConfig>(&json).unwrap(),
            c,
            "{json}"
        );
        // checkpoint.json stores the task as a JSON value (`env.extra.task`).
        let value = serde_json::json!({ "task": c });
        assert_eq!(
            serde_json::from_value::<TaskConfig>(value["task"].clone()).unwrap(),
            c
        );
        let json = serde_json::to_string(&TaskConfig::highway_env()).unwrap();
        assert_eq!(
            serde_json::from_str::<TaskConfig>(&json).unwrap(),
            TaskConfig::highway_env()
        );
    }

    #[test]
    fn bad_quirks_name_the_field() {
        for (text, detail) in [
            (
                "[simulation.quirks]\ncollision_eraly_crash = true\n",
                "unknown quirk `collision_eraly_crash`",
            ),
            ("[simulation]\nquirks = \"all\"\n", "\"highway_env_1_12\""),
            ("[simulation]\nquirks = 1\n", "invalid type"),
            ("[simulation]\nquirks = true\n", "invalid type"),
            (
                "[simulation]\nquirks = { collision_early_crash = 1 }\n",
                "invalid type",
            ),
        ] {
            let msg = TaskConfig::from_toml_str(text, "c.toml")
                .unwrap_err()
                .to_string();
            assert!(
                msg.contains("c.toml: field `simulation.quirks") && msg.contains(detail),
                "{text:?} -> {msg}"
            );
            assert!(!msg.contains('\n'), "one line: {msg}");
        }
    }

    #[test]
    fn max_accel_accepts_inf_but_not_nan_or_zero() {
        let c = TaskConfig::from_toml_str("[ego]\nmax_accel_mps2 = inf\n", "<a>").unwrap();
        assert_eq!(c.ego.max_accel_mps2, f64::INFINITY);
        for bad in ["nan", "0.0", "-inf"] {
            let msg =
                TaskConfig::from_toml_str(&format!("[ego]\nmax_accel_mps2 = {bad}\n"), "c.toml")
                    .unwrap_err()
                    .to_string();
            assert!(msg.contains("ego.max_accel_mps2"), "{bad} -> {msg}");
        }
    }

    #[test]
    fn counts_and_lane_choices_parse_both_forms() {
        let c = TaskConfig::from_toml_str(
            "[traffic]\nvehicles = { min = 0, max = 6 }\n[ego]\nstart_lane = 1\ngoal_lane = \"random\"\n",
            "<t>",
        )
        .unwrap();
        assert_eq!(c.traffic.vehicles, CountRange::Range { min: 0, max: 6 });
        assert_eq!(c.ego.start_lane, LaneChoice::Fixed(1));
        assert_eq!(c.ego.goal_lane, LaneChoice::RANDOM);
    }

    #[test]
    fn unknown_key_is_rejected_with_its_name() {
        let err = TaskConfig::from_toml_str("[ego]\nmax_acel_mps2 = 3\n", "f.toml").unwrap_err();
        let msg = err.to_string();
        assert!(
            msg.contains("f.toml") && msg.contains("max_acel_mps2"),
            "{msg}"
        );
    }

    #[test]
    fn bad_values_name_the_field() {
        let cases = [
            (
                "[simulation]\npolicy_frequency_hz = 4\n",
                "simulation.policy_frequency_hz",
            ),
            ("[ego]\nstart_lane = 2\n", "ego.start_lane"),
            (
                "[traffic]\nvehicles = { min = 5, max = 2 }\n",
                "traffic.vehicles",
            ),
            ("[reward]\ncollision = -1.0\n", "reward.collision"),
            ("[ego]\nmax_steering_deg = nan\n", "ego.max_steering_deg"),
            ("[ego]\ngoal_exits = []\n", "ego.goal_exits"),
            (
                "[traffic]\ntow_crashed_after_s = -1.0\n",
                "traffic.tow_crashed_after_s",
            ),
        ];
        for (text, field) in cases {
            let msg = TaskConfig::from_toml_str(text, "c.toml")
                .unwrap_err()
                .to_string();
            assert!(msg.contains(field), "{text:?} -> {msg}");
        }
    }

    #[test]
    fn wrong_type_is_a_parse_error() {
        let msg = TaskConfig::from_toml_str("[simulation]\nduration_s = \"long\"\n", "c.toml")
            .unwrap_err()
            .to_string();
        assert!(msg.contains("c.toml"), "{msg}");
    }

    #[test]
    fn traffic_yielding_parses_round_trips_and_names_the_field() {
        assert_eq!(
            TaskConfig::default().traffic.yielding,
            YieldingRule::HighwayEnv
        );
        for (name, rule) in YieldingRule::NAMES
            .iter()
            .zip([YieldingRule::HighwayEnv, YieldingRule::FirstComeFirstServed])
        {
            let text = format!("[traffic]\nyielding = \"{name}\"\n");
            let c = TaskConfig::from_toml_str(&text, "c.toml").unwrap();
            assert_eq!(c.traffic.yielding, rule);
            let saved = c.to_toml_string();
            assert!(saved.contains(&format!("yielding = \"{name}\"")), "{saved}");
            assert_eq!(TaskConfig::from_toml_str(&saved, "task.toml").unwrap(), c);
        }
        let msg = TaskConfig::from_toml_str("[traffic]\nyielding = \"polite\"\n", "c.toml")
            .unwrap_err()
            .to_string();
        assert!(msg.contains("yielding") && !msg.contains('\n'), "{msg}");
        assert!(msg.contains("first_come_first_served"), "{msg}");
    }
}
