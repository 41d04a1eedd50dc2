//! `cppo.evaluate`: the protocol of `cppo eval` (the same episodes, seeds, rows and Wilson
//! intervals) for a saved policy, the rule-based or random driver, or any Python callable
//! from an observation batch to actions.

use crate::config::task_config;
use crate::errors::{experiment_error, guard};
use crate::policy::Policy;
use crate::threads::run_with_threads;
use cppo_experiments::batch_evaluation::{evaluate_batch_policy, evaluate_policy, BatchEvalError};
use cppo_experiments::evaluation::{evaluate_driver, DriverSpec};
use numpy::{PyArrayMethods, PyReadonlyArray1};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use std::path::PathBuf;

fn check_counts(vehicles: &[u32], episodes: usize) -> PyResult<()> {
    if episodes == 0 {
        return Err(PyValueError::new_err(
            "episodes: expected at least 1, got 0",
        ));
    }
    let max = cppo_env::config::MAX_SURROUNDING_VEHICLES;
    if let Some(n) = vehicles.iter().find(|&&n| n > max) {
        return Err(PyValueError::new_err(format!(
            "vehicles: expected counts of at most {max}, got {n}"
        )));
    }
    Ok(())
}

/// Calls `act(obs [rows, dim]) -> int64 array [rows]` with the interpreter attached.
fn call_policy(act: &Py<PyAny>, obs: &[f32], rows: usize, actions: &mut [u32]) -> PyResult<()> {
    Python::with_gil(|py| {
        py.check_signals()?;
        let dim = obs.len() / rows.max(1);
        let array = numpy::PyArray1::from_slice(py, obs).reshape([rows, dim])?;
        let out = act.call1(py, (array,))?;
        let out: PyReadonlyArray1<i64> = out.extract(py).map_err(|_| {
            PyTypeError::new_err("the policy must return one integer action per observation row")
        })?;
        let out = out.as_slice()?;
        if out.len() != rows {
            return Err(PyValueError::new_err(format!(
                "the policy returned {} actions for {rows} observations",
                out.len()
            )));
        }
        for (i, (&a, slot)) in out.iter().zip(actions.iter_mut()).enumerate() {
            *slot = crate::task_env::action_index(a).map_err(|e| {
                PyValueError::new_err(format!("action of row {i}: {}", e.value(py)))
            })?;
        }
        Ok(())
    })
}

/// Evaluate `policy` at each count of `vehicles` for `episodes` episodes on evaluation seeds
/// derived from `seed`; returns the report as JSON (the output of `cppo eval --json`).
///
/// `policy`: "rule", "random", a policy directory, a loaded `Policy`, or a callable
/// (`act(obs) -> actions`, int64, one per row). `config` replaces the task (a policy's own
/// task otherwise, the default task for drivers and callables). `threads` sizes a pool of
/// its own for a policy or driver (a callable runs on the calling thread).
#[pyfunction]
#[pyo3(signature = (policy, vehicles, episodes, seed, config = None, label = None, threads = None))]
#[allow(clippy::too_many_arguments)] // the Python signature, keyword arguments included
pub fn evaluate(
    py: Python<'_>,
    policy: &Bound<'_, PyAny>,
    vehicles: Vec<u32>,
    episodes: usize,
    seed: u64,
    config: Option<&Bound<'_, PyAny>>,
    label: Option<String>,
    threads: Option<usize>,
) -> PyResult<String> {
    guard(|| {
        check_counts(&vehicles, episodes)?;
        let task = match config.filter(|c| !c.is_none()) {
            Some(c) => Some(task_config(Some(c))?),
            None => None,
        };
        if let Ok(p) = policy.downcast::<Policy>() {
            let p = p.borrow();
            let task = task.unwrap_or_else(|| p.task.clone());
            let label = label.unwrap_or_else(|| p.directory().display().to_string());
            let inner = p.inner.clone();
            drop(p);
            let report = py
                .allow_threads(|| {
                    guard(|| {
                        run_with_threads(threads, || {
                            evaluate_policy(&inner, &task, &vehicles, episodes, seed, &label)
                        })
                    })
                })?
                .map_err(experiment_error)?;
            return Ok(report.to_json());
        }
        if policy.is_callable() {
            let act: Py<PyAny> = policy.clone().unbind();
            let task = task.unwrap_or_default();
            let label = label.unwrap_or_else(|| "python".to_string());
            let result = py.allow_threads(|| {
                guard_rust(|| {
                    evaluate_batch_policy(
                        &task,
                        |obs, rows, actions| call_policy(&act, obs, rows, actions),
                        &vehicles,
                        episodes,
                        seed,
                        &label,
                    )
                })
            })?;
            return match result {
                Ok(report) => Ok(report.to_json()),
                Err(BatchEvalError::Policy(e)) => Err(e),
                Err(BatchEvalError::Experiment(e)) => Err(experiment_error(e)),
            };
        }
        let spec = if let Ok(name) = policy.extract::<String>() {
            DriverSpec::parse(&name)
        } else if let Ok(path) = policy.extract::<PathBuf>() {
            DriverSpec::Policy(path)
        } else {
            return Err(PyTypeError::new_err(format!(
                "policy: invalid type: {}, expected \"rule\", \"random\", a policy directory, a cppo.Policy or a callable",
                policy.get_type().name()?
            )));
        };
        let report = py
            .allow_threads(|| {
                guard(|| {
                    run_with_threads(threads, || {
                        evaluate_driver(&spec, task.as_ref(), &vehicles, episodes, seed)
                    })
                })
            })?
            .map_err(experiment_error)?;
        Ok(report.to_json())
    })
}

/// [`guard`] for work done with the interpreter released.
fn guard_rust<T>(f: impl FnOnce() -> T) -> PyResult<T> {
    guard(|| Ok(f()))
}
