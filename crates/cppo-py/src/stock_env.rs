//! highway-env 1.12.1's own intersection-v0 (`cppo_sim::envs::intersection`) for the
//! Gymnasium class `cppo.IntersectionStockEnv`: its config keys, spawning, observation,
//! reward and action set, with highway-env's dynamics (every quirk on) by default.

use crate::config::dict_to_toml_text;
use crate::errors::{guard, input_error};
use crate::frame::FrameDrawer;
use cppo_sim::envs::intersection::{
    AgentStepInfo, IntersectionConfig, IntersectionEnv, IntersectionEnvError, IntersectionStepInfo,
};
use cppo_sim::numpy_random::{Generator, Pcg64};
use numpy::{PyArray1, PyArray3};
use pyo3::exceptions::{PyFileNotFoundError, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

/// Parse a TOML config text; errors name the field as the task config's do.
fn parse_config(text: &str, origin: &str) -> PyResult<IntersectionConfig> {
    let cfg: IntersectionConfig = serde_path_to_error::deserialize(toml::Deserializer::new(text))
        .map_err(|e| {
        let field = e.path().to_string();
        let message = cppo_env::config::one_line(e.into_inner().message());
        input_error(if field.is_empty() || field == "." {
            format!("{origin}: {message}")
        } else {
            format!("{origin}: field `{field}`: {message}")
        })
    })?;
    cfg.validate()
        .map_err(|e| PyValueError::new_err(format!("{origin}: invalid config field `{e}")))?;
    Ok(cfg)
}

pub(crate) fn stock_config(config: Option<&Bound<'_, PyAny>>) -> PyResult<IntersectionConfig> {
    let Some(config) = config.filter(|c| !c.is_none()) else {
        return Ok(IntersectionConfig::default());
    };
    if config.is_instance_of::<PyDict>() {
        return parse_config(&dict_to_toml_text(config)?, "config");
    }
    if let Ok(path) = config.extract::<PathBuf>() {
        let origin = path.display().to_string();
        let text = std::fs::read_to_string(&path).map_err(|e| {
            let message = format!("{origin}: cannot read: {e}");
            if e.kind() == std::io::ErrorKind::NotFound {
                PyFileNotFoundError::new_err(message)
            } else {
                pyo3::exceptions::PyOSError::new_err(message)
            }
        })?;
        return parse_config(&text, &origin);
    }
    Err(PyTypeError::new_err(
        "config: invalid type: expected a dict, a path to a TOML file, or None",
    ))
}

pub(crate) fn stock_error(e: IntersectionEnvError) -> PyErr {
    match e {
        IntersectionEnvError::NotRunning => PyRuntimeError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}

/// `(obs, reward, terminated, truncated, info)` of one step.
type StepResult<'py> = (
    Bound<'py, PyArray1<f32>>,
    f64,
    bool,
    bool,
    Bound<'py, PyDict>,
);

fn step_result<'py>(
    py: Python<'py>,
    obs: &[f32],
    env: &IntersectionEnv,
    info: &IntersectionStepInfo,
) -> PyResult<StepResult<'py>> {
    Ok((
        PyArray1::from_slice(py, obs),
        info.reward,
        info.terminated,
        info.truncated,
        info_dict(py, env, info)?,
    ))
}

/// The info dict of the env's state: the aggregate `info`, and `agents` with each controlled
/// vehicle's share (dicts in agent order).
fn info_dict<'py>(
    py: Python<'py>,
    env: &IntersectionEnv,
    info: &IntersectionStepInfo,
) -> PyResult<Bound<'py, PyDict>> {
    let d = aggregate_info_dict(py, info)?;
    let agents = pyo3::types::PyList::empty(py);
    for k in 0..env.agent_count() {
        if let Some(a) = env.agent_info(k) {
            agents.append(agent_info_dict(py, &a)?)?;
        }
    }
    d.set_item(intern!(py, "agents"), agents)?;
    Ok(d)
}

pub(crate) fn agent_info_dict<'py>(
    py: Python<'py>,
    a: &AgentStepInfo,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item(intern!(py, "reward"), a.reward)?;
    d.set_item(intern!(py, "terminated"), a.terminated)?;
    d.set_item(intern!(py, "speed"), a.speed_mps)?;
    d.set_item(intern!(py, "crashed"), a.crashed)?;
    d.set_item(intern!(py, "arrived"), a.arrived)?;
    d.set_item(intern!(py, "on_road"), a.on_road)?;
    Ok(d)
}

fn aggregate_info_dict<'py>(
    py: Python<'py>,
    info: &IntersectionStepInfo,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item(intern!(py, "speed"), info.speed_mps)?;
    d.set_item(intern!(py, "crashed"), info.crashed)?;
    d.set_item(intern!(py, "arrived"), info.arrived)?;
    let rewards = PyDict::new(py);
    rewards.set_item(intern!(py, "collision_reward"), info.collision_reward)?;
    rewards.set_item(intern!(py, "high_speed_reward"), info.high_speed_reward)?;
    rewards.set_item(intern!(py, "arrived_reward"), info.arrived_reward)?;
    rewards.set_item(intern!(py, "on_road_reward"), info.on_road_reward)?;
    d.set_item(intern!(py, "rewards"), rewards)?;
    d.set_item(intern!(py, "time_s"), info.time_s)?;
    Ok(d)
}

/// highway-env's intersection-v0, reset with explicit seeds.
#[pyclass(module = "cppo._core")]
pub struct StockEnv {
    env: IntersectionEnv,
    obs: Vec<f32>,
    drawer: Option<FrameDrawer>,
}

#[pymethods]
impl StockEnv {
    /// `config`: a dict of intersection-v0 keys (see `IntersectionConfig`), a TOML file, or
    /// None for intersection-v0's defaults.
    #[new]
    #[pyo3(signature = (config = None))]
    fn new(config: Option<&Bound<'_, PyAny>>) -> PyResult<StockEnv> {
        guard(|| {
            let cfg = stock_config(config)?;
            let env = IntersectionEnv::new(cfg)
                .map_err(|e| PyValueError::new_err(format!("config: invalid config field `{e}")))?;
            let obs = vec![0.0; env.obs_buffer_len()];
            Ok(StockEnv {
                env,
                obs,
                drawer: None,
            })
        })
    }

    /// numpy's shape of the observation: `(rows, features)` for Kinematics.
    #[getter]
    fn obs_shape(&self) -> Vec<usize> {
        self.env.obs_shape()
    }

    #[getter]
    fn num_actions(&self) -> usize {
        self.env.num_actions()
    }

    #[getter]
    fn action_names(&self) -> Vec<&'static str> {
        self.env.action_names()
    }

    /// highway-env's action type: "DiscreteMetaAction", "ContinuousAction" or
    /// "DiscreteAction".
    #[getter]
    fn action_kind(&self) -> &'static str {
        self.env.action_kind().name()
    }

    /// `ContinuousAction`'s number of axes; None for the discrete types.
    #[getter]
    fn continuous_action_size(&self) -> Option<usize> {
        self.env.continuous_action_size()
    }

    /// Decisions per simulated second (the rate of `render` frames).
    #[getter]
    fn policy_frequency_hz(&self) -> u32 {
        self.env.config().policy_frequency_hz
    }

    /// Whether observations are normalised and clipped to [-1, 1].
    #[getter]
    fn obs_clipped(&self) -> bool {
        use cppo_sim::observation::Feature;
        let o = &self.env.config().observation;
        let ranged = |f: &Feature| match &o.features_range {
            // highway-env's default ranges cover x, y, vx and vy.
            None => true,
            Some(r) => r.is_empty() || r.contains_key(f),
        };
        o.features.iter().all(|f| match f {
            Feature::Presence
            | Feature::CosH
            | Feature::SinH
            | Feature::CosD
            | Feature::SinD
            | Feature::OnRoad => true,
            Feature::X | Feature::Y | Feature::Vx | Feature::Vy => {
                o.normalize && o.clip && ranged(f)
            }
            Feature::Heading | Feature::LongOff | Feature::LatOff | Feature::AngOff => false,
        })
    }

    /// The resolved config as TOML.
    fn config_toml(&self) -> String {
        toml::to_string_pretty(self.env.config()).expect("the config serializes")
    }

    /// Start an episode; returns the first observation (flat). With a seed (an integer in
    /// [0, 2**128)), numpy's generator is seeded as Gymnasium seeds `np_random`, so the episode
    /// is highway-env's `reset(seed=seed)`; with None the generator goes on.
    #[pyo3(signature = (seed = None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<u128>,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        guard(|| {
            self.obs.resize(self.env.obs_buffer_len(), 0.0);
            match seed {
                Some(seed) => self.env.reset_entropy(seed, &mut self.obs),
                None => self.env.reset_continue(&mut self.obs),
            }
            .map_err(stock_error)?;
            Ok(PyArray1::from_slice(py, &self.obs))
        })
    }

    /// The generator's state `(state, inc, has_uint32, uinteger)`: numpy's
    /// `PCG64.state["state"]` and the 32-bit buffer, so that a rebuilt env goes on with it.
    fn generator_state(&self) -> (u128, u128, bool, u32) {
        let bits = self.env.generator().bit_generator();
        (
            bits.state(),
            bits.inc(),
            bits.buffered_u32().is_some(),
            bits.uinteger(),
        )
    }

    /// Restore a state from [`StockEnv::generator_state`].
    fn set_generator_state(&mut self, state: (u128, u128, bool, u32)) {
        let (s, inc, has_uint32, uinteger) = state;
        self.env.set_generator(Generator::new(Pcg64::from_state(
            s, inc, has_uint32, uinteger,
        )));
    }

    /// highway-env's reward and info of the current state (what `reset`'s info reports):
    /// the info dict of `step` with `reward`, `terminated` and `truncated` added.
    fn last_info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let info = self
            .env
            .info()
            .ok_or_else(|| PyRuntimeError::new_err("no episode: call reset first"))?;
        let d = info_dict(py, &self.env, &info)?;
        d.set_item(intern!(py, "reward"), info.reward)?;
        d.set_item(intern!(py, "terminated"), info.terminated)?;
        d.set_item(intern!(py, "truncated"), info.truncated)?;
        Ok(d)
    }

    /// Re-create a recorded highway-env episode's initial state (the schema of the golden
    /// recordings), with the recording's config for this episode.
    fn reset_from_recording<'py>(
        &mut self,
        py: Python<'py>,
        path: PathBuf,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        guard(|| {
            if !path.exists() {
                return Err(PyFileNotFoundError::new_err(format!(
                    "{}: no such episode file",
                    path.display()
                )));
            }
            let file = cppo_sim::episode::load_episode(&path)
                .map_err(|e| PyValueError::new_err(e.to_string()))?;
            let len = IntersectionConfig::from_recording(&file.config, self.env.config().quirks)
                .observation_len();
            self.obs.resize(len, 0.0);
            self.env
                .reset_from_recording(&file, &mut self.obs)
                .map_err(stock_error)?;
            Ok(PyArray1::from_slice(py, &self.obs))
        })
    }

    /// One decision: `(obs, reward, terminated, truncated, info)`.
    fn step<'py>(&mut self, py: Python<'py>, action: i64) -> PyResult<StepResult<'py>> {
        guard(|| {
            let a = crate::task_env::action_in(action, self.env.num_actions())?;
            let info = self.env.step(a, &mut self.obs).map_err(stock_error)?;
            step_result(py, &self.obs, &self.env, &info)
        })
    }

    /// One decision of several controlled vehicles: one action index per agent, in agent
    /// order; the observation holds every agent's, one after the other.
    fn step_agents<'py>(
        &mut self,
        py: Python<'py>,
        actions: Vec<i64>,
    ) -> PyResult<StepResult<'py>> {
        guard(|| {
            let n = self.env.num_actions();
            let actions = actions
                .into_iter()
                .map(|a| crate::task_env::action_in(a, n))
                .collect::<PyResult<Vec<u32>>>()?;
            let info = self
                .env
                .step_agents(&actions, &mut self.obs)
                .map_err(stock_error)?;
            step_result(py, &self.obs, &self.env, &info)
        })
    }

    /// Number of controlled vehicles (agents).
    #[getter]
    fn agent_count(&self) -> usize {
        self.env.agent_count()
    }

    /// One `ContinuousAction` decision: `action` holds one value per axis (each agent's in
    /// turn with several controlled vehicles); `float32` says they were numpy float32
    /// (highway-env then maps them in float32).
    fn step_continuous<'py>(
        &mut self,
        py: Python<'py>,
        action: Vec<f64>,
        float32: bool,
    ) -> PyResult<StepResult<'py>> {
        guard(|| {
            let info = self
                .env
                .step_continuous(&action, float32, &mut self.obs)
                .map_err(stock_error)?;
            step_result(py, &self.obs, &self.env, &info)
        })
    }

    /// The current state as an H×W×3 uint8 picture.
    #[pyo3(signature = (width_px = 600, height_px = 600))]
    fn render_rgb<'py>(
        &mut self,
        py: Python<'py>,
        width_px: u32,
        height_px: u32,
    ) -> PyResult<Bound<'py, PyArray3<u8>>> {
        guard(|| {
            let drawer = FrameDrawer::ensure(&mut self.drawer, width_px, height_px)?;
            let world = self.env.world();
            let ego_id = self.env.ego().map_or(u32::MAX, |v| v.id);
            drawer.draw(py, &world.network, &world.vehicles, ego_id, None)
        })
    }
}
