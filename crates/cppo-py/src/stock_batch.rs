//! N highway-env intersection-v0 environments stepped together in Rust
//! (`cppo_sim::envs::intersection::batch`) for `gym.make_vec("cppo/intersection-v0")`.
//!
//! `obs`, `final_obs`, `rewards`, `terminated` and `truncated` are NumPy arrays viewing the
//! Rust buffers (allocated once, overwritten by every step); a step runs with the
//! interpreter released, on the pool of `num_threads` threads.

use crate::errors::guard;
use crate::stock_env::{stock_config, stock_error};
use crate::threads::{check_batch_size, pool_of};
use crate::views::{view1, view2};
use cppo_sim::envs::intersection::batch::{BatchActions, IntersectionBatch};
use cppo_sim::envs::intersection::{AgentStepInfo, IntersectionStepInfo};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::Arc;

/// N intersection-v0 environments with same-step autoreset.
#[pyclass(module = "cppo._core")]
pub struct StockBatch {
    inner: IntersectionBatch,
    pool: Option<Arc<rayon::ThreadPool>>,
    actions: Vec<u32>,
}

/// The info fields of several envs as a dict of NumPy arrays (one entry per env), with
/// `agents_reward` and `agents_terminated` of shape [envs, agents].
fn info_arrays<'py>(
    py: Python<'py>,
    infos: &[&IntersectionStepInfo],
    agents: &[&[AgentStepInfo]],
    agent_count: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let rows = agents.len();
    let rewards: Vec<f64> = agents
        .iter()
        .flat_map(|a| a.iter().map(|x| x.reward))
        .collect();
    let ended: Vec<bool> = agents
        .iter()
        .flat_map(|a| a.iter().map(|x| x.terminated))
        .collect();
    if rewards.len() != rows * agent_count {
        return Err(pyo3::exceptions::PyRuntimeError::new_err(
            "no episode in some env: call reset first",
        ));
    }
    d.set_item(
        "agents_reward",
        PyArray1::from_vec(py, rewards).reshape([rows, agent_count])?,
    )?;
    d.set_item(
        "agents_terminated",
        PyArray1::from_vec(py, ended).reshape([rows, agent_count])?,
    )?;
    let column =
        |f: fn(&IntersectionStepInfo) -> f64| -> Vec<f64> { infos.iter().map(|i| f(i)).collect() };
    let flags = |f: fn(&IntersectionStepInfo) -> bool| -> Vec<bool> {
        infos.iter().map(|i| f(i)).collect()
    };
    d.set_item("speed", PyArray1::from_vec(py, column(|i| i.speed_mps)))?;
    d.set_item("crashed", PyArray1::from_vec(py, flags(|i| i.crashed)))?;
    d.set_item("arrived", PyArray1::from_vec(py, flags(|i| i.arrived)))?;
    d.set_item("reward", PyArray1::from_vec(py, column(|i| i.reward)))?;
    d.set_item(
        "terminated",
        PyArray1::from_vec(py, flags(|i| i.terminated)),
    )?;
    d.set_item("truncated", PyArray1::from_vec(py, flags(|i| i.truncated)))?;
    d.set_item(
        "collision_reward",
        PyArray1::from_vec(py, column(|i| i.collision_reward)),
    )?;
    d.set_item(
        "high_speed_reward",
        PyArray1::from_vec(py, column(|i| i.high_speed_reward)),
    )?;
    d.set_item(
        "arrived_reward",
        PyArray1::from_vec(py, column(|i| i.arrived_reward)),
    )?;
    d.set_item(
        "on_road_reward",
        PyArray1::from_vec(py, column(|i| i.on_road_reward)),
    )?;
    Ok(d)
}

impl StockBatch {
    fn run<R: Send>(&mut self, f: impl FnOnce(&mut IntersectionBatch) -> R + Send) -> R {
        let inner = &mut self.inner;
        match &self.pool {
            Some(pool) => pool.install(|| f(inner)),
            None => f(inner),
        }
    }
}

#[pymethods]
impl StockBatch {
    /// `num_envs` environments of one config (as `StockEnv` takes it); `num_threads` sizes a
    /// pool of their own (None: rayon's global pool).
    #[new]
    #[pyo3(signature = (num_envs, config = None, num_threads = None))]
    fn new(
        num_envs: usize,
        config: Option<&Bound<'_, PyAny>>,
        num_threads: Option<usize>,
    ) -> PyResult<StockBatch> {
        guard(|| {
            check_batch_size(num_envs, num_threads)?;
            let cfg = stock_config(config)?;
            let inner = IntersectionBatch::new(cfg, num_envs)
                .map_err(|e| PyValueError::new_err(format!("config: invalid config field `{e}")))?;
            let pool = num_threads
                .map(pool_of)
                .transpose()
                .map_err(|e| PyValueError::new_err(format!("num_threads: {e}")))?;
            let agents = inner.agent_count();
            Ok(StockBatch {
                inner,
                pool,
                actions: vec![0; num_envs * agents],
            })
        })
    }

    #[getter]
    fn num_envs(&self) -> usize {
        self.inner.num_envs()
    }

    /// numpy's shape of one env's observation.
    #[getter]
    fn obs_shape(&self) -> Vec<usize> {
        self.inner.env(0).obs_shape()
    }

    /// Reset env i with `seeds[i]` (an integer in [0, 2**128): highway-env's
    /// `reset(seed=s)`; None: `reset()`, its generator going on).
    fn reset(&mut self, py: Python<'_>, seeds: Vec<Option<u128>>) -> PyResult<()> {
        guard(|| {
            let n = self.inner.num_envs();
            if seeds.len() != n {
                return Err(PyValueError::new_err(format!(
                    "seeds: expected {n}, one per env, got {}",
                    seeds.len()
                )));
            }
            py.allow_threads(|| self.inner.reset(&seeds))
                .map_err(stock_error)
        })
    }

    /// Step every env with its action index (`DiscreteMetaAction`, `DiscreteAction`); with
    /// several controlled vehicles, one index per agent, env after env.
    fn step(&mut self, py: Python<'_>, actions: PyReadonlyArray1<'_, i64>) -> PyResult<()> {
        guard(|| {
            let a = actions.as_slice()?;
            let (envs, agents) = (self.inner.num_envs(), self.inner.agent_count());
            if a.len() != envs && a.len() != envs * agents {
                return Err(PyValueError::new_err(format!(
                    "actions: expected {envs} actions (one per env) or {} (one per env and \
                     agent), got {}",
                    envs * agents,
                    a.len()
                )));
            }
            self.actions.resize(a.len(), 0);
            for (i, (&x, slot)) in a.iter().zip(self.actions.iter_mut()).enumerate() {
                *slot = u32::try_from(x).map_err(|_| {
                    PyValueError::new_err(format!("actions[{i}]: expected an index >= 0, got {x}"))
                })?;
            }
            let actions = std::mem::take(&mut self.actions);
            let result =
                py.allow_threads(|| self.run(|inner| inner.step(BatchActions::Discrete(&actions))));
            self.actions = actions;
            result.map_err(stock_error)
        })
    }

    /// Step every env with its `ContinuousAction` row of `actions` ([N, axes]); `float32`
    /// says the values were numpy float32 (highway-env then maps them in float32).
    fn step_continuous(
        &mut self,
        py: Python<'_>,
        actions: PyReadonlyArray2<'_, f64>,
        float32: bool,
    ) -> PyResult<()> {
        guard(|| {
            let n = self.inner.num_envs();
            let rows = actions.as_array().nrows();
            if rows != n {
                return Err(PyValueError::new_err(format!(
                    "actions: expected {n} rows, one per env, got {rows}"
                )));
            }
            let values = actions.as_slice()?;
            py.allow_threads(|| {
                self.run(|inner| inner.step(BatchActions::Continuous { values, float32 }))
            })
            .map_err(stock_error)
        })
    }

    /// `[N, obs_len]` float32: the observation after the last step or reset (flat rows).
    #[getter]
    fn obs<'py>(slf: &Bound<'py, Self>) -> Bound<'py, PyArray2<f32>> {
        let this = slf.borrow();
        let (n, len) = (this.inner.num_envs(), this.inner.obs_len());
        view2(slf, &this.inner.obs, n, len)
    }

    /// `[N, obs_len]` float32: the last observation of the episodes that ended in the last
    /// step (rows where `terminated | truncated`).
    #[getter]
    fn final_obs<'py>(slf: &Bound<'py, Self>) -> Bound<'py, PyArray2<f32>> {
        let this = slf.borrow();
        let (n, len) = (this.inner.num_envs(), this.inner.obs_len());
        view2(slf, &this.inner.final_obs, n, len)
    }

    #[getter]
    fn rewards<'py>(slf: &Bound<'py, Self>) -> Bound<'py, PyArray1<f64>> {
        let this = slf.borrow();
        view1(slf, &this.inner.rewards)
    }

    #[getter]
    fn terminated<'py>(slf: &Bound<'py, Self>) -> Bound<'py, PyArray1<bool>> {
        let this = slf.borrow();
        view1(slf, &this.inner.terminated)
    }

    #[getter]
    fn truncated<'py>(slf: &Bound<'py, Self>) -> Bound<'py, PyArray1<bool>> {
        let this = slf.borrow();
        view1(slf, &this.inner.truncated)
    }

    /// The infos of the last step or reset, one array per field (the reset info of the next
    /// episode where one ended).
    fn infos<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let n = self.inner.num_envs();
        let infos: Vec<&IntersectionStepInfo> = (0..n).map(|i| self.inner.info(i)).collect();
        let agents: Vec<&[AgentStepInfo]> = (0..n).map(|i| self.inner.agent_infos(i)).collect();
        info_arrays(py, &infos, &agents, self.inner.agent_count())
    }

    /// Controlled vehicles per env.
    #[getter]
    fn agent_count(&self) -> usize {
        self.inner.agent_count()
    }

    /// `(ended, infos)`: which envs' episodes ended in the last step, and those steps'
    /// infos (arrays over the ended envs, in env order).
    fn final_infos<'py>(&self, py: Python<'py>) -> PyResult<(Vec<bool>, Bound<'py, PyDict>)> {
        let n = self.inner.num_envs();
        let ended: Vec<bool> = (0..n).map(|i| self.inner.final_info(i).is_some()).collect();
        let infos: Vec<&IntersectionStepInfo> =
            (0..n).filter_map(|i| self.inner.final_info(i)).collect();
        let agents: Vec<&[AgentStepInfo]> = (0..n)
            .filter_map(|i| self.inner.final_agent_infos(i))
            .collect();
        let arrays = info_arrays(py, &infos, &agents, self.inner.agent_count())?;
        Ok((ended, arrays))
    }
}
