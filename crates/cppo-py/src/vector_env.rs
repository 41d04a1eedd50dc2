//! M task environments stepped together in Rust (`cppo_env::batched::BatchedEnv`) for the
//! Gymnasium class `cppo.VectorEnv`.
//!
//! Every buffer is allocated once, here or in `BatchedEnv`, and Python sees it as a NumPy
//! array that views the Rust memory (no copy): `obs`, `final_obs`, `rewards`, `terminated`,
//! `truncated` and the per-env info arrays. A step overwrites them in place, with the
//! interpreter released (the GIL is not held while the environments run).

use crate::config::task_config;
use crate::errors::{config_error, env_error, guard};
use crate::threads::{check_batch_size, pool_of};
use crate::views::{view1, view2};
use cppo_env::batched::BatchedEnv as RustBatchedEnv;
use cppo_env::reward::RewardTerms;
use numpy::{PyArray1, PyArray2, PyReadonlyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::sync::Arc;

/// Number of named reward terms (columns of `reward_terms`).
const TERMS: usize = RewardTerms::NAMES.len();

/// Outcome code of an env whose episode did not end this step.
pub const RUNNING: i8 = -1;

/// M task environments with same-step autoreset.
#[pyclass(module = "cppo._core")]
pub struct BatchedEnv {
    inner: RustBatchedEnv,
    pool: Option<Arc<rayon::ThreadPool>>,
    /// Threads asked for (None: the global pool).
    num_threads: Option<usize>,
    actions: Vec<u32>,
    rewards: Vec<f64>,
    outcome: Vec<i8>,
    n_sv: Vec<u32>,
    time_s: Vec<f64>,
    ego_speed_mps: Vec<f64>,
    reward_terms: Vec<f64>,
    episode_return: Vec<f64>,
    episode_length: Vec<u32>,
}

impl BatchedEnv {
    /// Fill the per-env info buffers from the last step.
    fn collect_infos(&mut self) {
        for i in 0..self.inner.num_envs() {
            let info = self.inner.infos[i];
            let Some(info) = info else { continue };
            self.rewards[i] = info.reward;
            self.outcome[i] = info.outcome.map_or(RUNNING, |o| o.code() as i8);
            self.n_sv[i] = info.n_sv;
            self.time_s[i] = info.time_s;
            self.ego_speed_mps[i] = info.ego_speed_mps;
            self.reward_terms[i * TERMS..(i + 1) * TERMS].copy_from_slice(&info.terms.as_array());
            if let Some(stats) = &self.inner.finished[i] {
                self.episode_return[i] = stats.episode_return;
                self.episode_length[i] = stats.length;
            }
        }
    }

    /// Threads the batch steps on: its own pool's, else the global pool's.
    fn threads(&self) -> usize {
        match (&self.pool, self.num_threads) {
            (Some(p), _) => p.current_num_threads(),
            (None, Some(n)) => n,
            (None, None) => rayon::current_num_threads(),
        }
    }

    fn run<R: Send>(&mut self, f: impl FnOnce(&mut RustBatchedEnv, &[u32]) -> R + Send) -> R {
        let (inner, actions) = (&mut self.inner, &self.actions[..]);
        match &self.pool {
            Some(pool) => pool.install(|| f(inner, actions)),
            None => f(inner, actions),
        }
    }
}

#[pymethods]
impl BatchedEnv {
    /// `num_envs` task environments; `num_threads` sizes a pool of their own (None: rayon's
    /// global pool, one thread per core or RAYON_NUM_THREADS).
    #[new]
    #[pyo3(signature = (num_envs, config = None, num_threads = None))]
    fn new(
        num_envs: usize,
        config: Option<&Bound<'_, PyAny>>,
        num_threads: Option<usize>,
    ) -> PyResult<BatchedEnv> {
        guard(|| {
            check_batch_size(num_envs, num_threads)?;
            let cfg = task_config(config)?;
            let inner = RustBatchedEnv::new(&cfg, num_envs).map_err(config_error)?;
            let pool = num_threads
                .filter(|&n| n > 1)
                .map(pool_of)
                .transpose()
                .map_err(|e| PyValueError::new_err(format!("num_threads: {e}")))?;
            Ok(BatchedEnv {
                inner,
                pool,
                num_threads,
                actions: vec![0; num_envs],
                rewards: vec![0.0; num_envs],
                outcome: vec![RUNNING; num_envs],
                n_sv: vec![0; num_envs],
                time_s: vec![0.0; num_envs],
                ego_speed_mps: vec![0.0; num_envs],
                reward_terms: vec![0.0; num_envs * TERMS],
                episode_return: vec![0.0; num_envs],
                episode_length: vec![0; num_envs],
            })
        })
    }

    #[getter]
    fn num_envs(&self) -> usize {
        self.inner.num_envs()
    }

    #[getter]
    fn obs_dim(&self) -> usize {
        self.inner.obs_dim()
    }

    /// Whether observations are clipped to [-1, 1].
    #[getter]
    fn obs_clipped(&self) -> bool {
        self.inner.env(0).config().observation.clip
    }

    /// Reset env i with `seeds[i]` (it then plays the episodes of a single environment reset
    /// with that seed); `vehicles` fixes N_sv from now on (None: the config's count).
    #[pyo3(signature = (seeds, vehicles = None))]
    fn reset(&mut self, py: Python<'_>, seeds: Vec<u64>, vehicles: Option<u32>) -> PyResult<()> {
        guard(|| {
            let max = cppo_env::config::MAX_SURROUNDING_VEHICLES;
            if let Some(n) = vehicles.filter(|&n| n > max) {
                return Err(PyValueError::new_err(format!(
                    "reset option `vehicles`: expected at most {max}, got {n}"
                )));
            }
            self.inner.set_vehicle_count(vehicles);
            let result = py.allow_threads(|| self.run(|inner, _| inner.reset_seeds(&seeds)));
            result.map_err(env_error)?;
            self.outcome.fill(RUNNING);
            Ok(())
        })
    }

    /// Step every env with its action (a sequence or array of M integers in 0..5); the
    /// buffers then hold the results, the first observation of the next episode where one
    /// ended (same-step autoreset; the last one is in `final_obs`).
    fn step(&mut self, py: Python<'_>, actions: &Bound<'_, PyAny>) -> PyResult<()> {
        guard(|| {
            let m = self.inner.num_envs();
            let check = |i: usize, a: i64| -> PyResult<u32> {
                crate::task_env::action_index(a)
                    .map_err(|e| PyValueError::new_err(format!("actions[{i}]: {}", e.value(py))))
            };
            if let Ok(array) = actions.extract::<PyReadonlyArray1<i64>>() {
                let a = array.as_slice()?;
                if a.len() != m {
                    return Err(PyValueError::new_err(format!(
                        "actions: expected {m} actions, one per env, got {}",
                        a.len()
                    )));
                }
                for (i, (&x, slot)) in a.iter().zip(self.actions.iter_mut()).enumerate() {
                    *slot = check(i, x)?;
                }
            } else {
                let a: Vec<i64> = actions.extract()?;
                if a.len() != m {
                    return Err(PyValueError::new_err(format!(
                        "actions: expected {m} actions, one per env, got {}",
                        a.len()
                    )));
                }
                for (i, (&x, slot)) in a.iter().zip(self.actions.iter_mut()).enumerate() {
                    *slot = check(i, x)?;
                }
            }
            // One thread: step on this thread rather than hand the work to a pool and wait.
            let serial = self.threads() == 1;
            let result = py.allow_threads(|| {
                if serial {
                    self.inner.step_serial(&self.actions)
                } else {
                    self.run(|inner, actions| inner.step(actions))
                }
            });
            result.map_err(env_error)?;
            self.collect_infos();
            Ok(())
        })
    }

    /// `[M, obs_dim]` float32: the observation after the last step or reset.
    #[getter]
    fn obs<'py>(slf: &Bound<'py, Self>) -> Bound<'py, PyArray2<f32>> {
        let this = slf.borrow();
        view2(
            slf,
            &this.inner.obs,
            this.inner.num_envs(),
            this.inner.obs_dim(),
        )
    }

    /// `[M, obs_dim]` float32: the last observation of the episodes that ended in the last
    /// step (rows where `terminated | truncated`).
    #[getter]
    fn final_obs<'py>(slf: &Bound<'py, Self>) -> Bound<'py, PyArray2<f32>> {
        let this = slf.borrow();
        view2(
            slf,
            &this.inner.final_obs,
            this.inner.num_envs(),
            this.inner.obs_dim(),
        )
    }

    /// `[M]` float64 rewards of the last step.
    #[getter]
    fn rewards<'py>(slf: &Bound<'py, Self>) -> Bound<'py, PyArray1<f64>> {
        let this = slf.borrow();
        view1(slf, &this.rewards)
    }

    /// `[M]` bool.
    #[getter]
    fn terminated<'py>(slf: &Bound<'py, Self>) -> Bound<'py, PyArray1<bool>> {
        let this = slf.borrow();
        view1(slf, &this.inner.terminated)
    }

    /// `[M]` bool.
    #[getter]
    fn truncated<'py>(slf: &Bound<'py, Self>) -> Bound<'py, PyArray1<bool>> {
        let this = slf.borrow();
        view1(slf, &this.inner.truncated)
    }

    /// `[M]` int8: the outcome code of an episode that ended in the last step (0 success,
    /// 1 collision, 2 time-out, 3 off-road), -1 where it goes on.
    #[getter]
    fn outcome<'py>(slf: &Bound<'py, Self>) -> Bound<'py, PyArray1<i8>> {
        let this = slf.borrow();
        view1(slf, &this.outcome)
    }

    /// `[M]` uint32: N_sv of the episode the last step belonged to.
    #[getter]
    fn n_sv<'py>(slf: &Bound<'py, Self>) -> Bound<'py, PyArray1<u32>> {
        let this = slf.borrow();
        view1(slf, &this.n_sv)
    }

    /// `[M]` float64: episode time after the last step (s).
    #[getter]
    fn time_s<'py>(slf: &Bound<'py, Self>) -> Bound<'py, PyArray1<f64>> {
        let this = slf.borrow();
        view1(slf, &this.time_s)
    }

    /// `[M]` float64: the ego's speed after the last step (m/s).
    #[getter]
    fn ego_speed_mps<'py>(slf: &Bound<'py, Self>) -> Bound<'py, PyArray1<f64>> {
        let this = slf.borrow();
        view1(slf, &this.ego_speed_mps)
    }

    /// `[M, 7]` float64: the named reward terms of the last step (columns in the order of
    /// `REWARD_TERM_NAMES`).
    #[getter]
    fn reward_terms<'py>(slf: &Bound<'py, Self>) -> Bound<'py, PyArray2<f64>> {
        let this = slf.borrow();
        view2(slf, &this.reward_terms, this.inner.num_envs(), TERMS)
    }

    /// `[M]` float64: undiscounted return of the episode that ended in the last step.
    #[getter]
    fn episode_return<'py>(slf: &Bound<'py, Self>) -> Bound<'py, PyArray1<f64>> {
        let this = slf.borrow();
        view1(slf, &this.episode_return)
    }

    /// `[M]` uint32: decisions of the episode that ended in the last step.
    #[getter]
    fn episode_length<'py>(slf: &Bound<'py, Self>) -> Bound<'py, PyArray1<u32>> {
        let this = slf.borrow();
        view1(slf, &this.episode_length)
    }

    /// The seed of env i's current episode.
    fn episode_seed(&self, i: usize) -> PyResult<u64> {
        if i >= self.inner.num_envs() {
            return Err(PyValueError::new_err(format!(
                "env index {i} is out of range: expected 0..{}",
                self.inner.num_envs()
            )));
        }
        Ok(self.inner.env(i).seed())
    }
}
