//! Python bindings of cppo: the extension module `cppo._core`.
//!
//! A thin layer over the Rust crates. Each Python-facing concept has one file:
//! [`errors`] (Rust errors as Python exceptions, panics caught at the boundary),
//! [`config`] (Python dicts as task configs), [`task_env`] (one task environment),
//! [`vector_env`] (the batched environment over NumPy views of its buffers),
//! [`stock_env`] (highway-env's own intersection-v0), [`policy`] (trained policies),
//! [`evaluate`] (the evaluation protocol of `cppo eval`), [`train`] (the trainer) and
//! [`frame`] (rgb_array pictures), [`bench`] (the Rust loops of the benchmark). The Gymnasium classes are written in Python on top
//! (`python/cppo/`).

use pyo3::prelude::*;

mod bench;
mod config;
mod errors;
mod evaluate;
mod frame;
mod policy;
mod stock_batch;
mod stock_env;
mod task_env;
mod threads;
mod train;
mod vector_env;
mod views;

/// The seed of episode `episode` of a single environment first reset with `seed` (episode 0
/// is `seed` itself); `VectorEnv` sub-environment i reset with seed `s + i` plays these.
#[pyfunction]
fn follow_on_seed(seed: u64, episode: u64) -> u64 {
    cppo_env::batched::follow_on_seed(seed, episode)
}

/// A task preset as TOML: "default" (`configs/task.toml`), "paper", "highway_env"
/// (highway-env's dynamics and reward exactly) or "highway_env_reward".
#[pyfunction]
#[pyo3(signature = (preset = "default"))]
fn default_task_toml(preset: &str) -> PyResult<String> {
    use cppo_env::config::TaskConfig;
    match TaskConfig::preset(preset) {
        Some(c) => Ok(c.to_toml_string()),
        None => Err(pyo3::exceptions::PyValueError::new_err(format!(
            "unknown task preset {preset:?}: expected one of {}",
            TaskConfig::PRESETS.join(", ")
        ))),
    }
}

/// Panics inside Rust, to test that the boundary turns a panic into `RuntimeError` instead of
/// aborting the interpreter.
#[pyfunction]
fn _panic_for_tests() -> PyResult<()> {
    errors::guard(|| panic!("deliberate panic for the boundary test"))
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("NUM_ACTIONS", cppo_env::env::NUM_ACTIONS)?;
    m.add("ACTION_NAMES", cppo_env::env::ACTION_NAMES.to_vec())?;
    m.add(
        "OUTCOME_NAMES",
        cppo_env::outcome::Outcome::ALL
            .iter()
            .map(|o| o.name())
            .collect::<Vec<_>>(),
    )?;
    m.add(
        "REWARD_TERM_NAMES",
        cppo_env::reward::RewardTerms::NAMES.to_vec(),
    )?;
    m.add(
        "MAX_SURROUNDING_VEHICLES",
        cppo_env::config::MAX_SURROUNDING_VEHICLES,
    )?;
    m.add_function(wrap_pyfunction!(follow_on_seed, m)?)?;
    m.add_function(wrap_pyfunction!(_panic_for_tests, m)?)?;
    m.add_function(wrap_pyfunction!(default_task_toml, m)?)?;
    m.add_function(wrap_pyfunction!(bench::rust_single_env_rate, m)?)?;
    m.add_function(wrap_pyfunction!(bench::rust_batched_rate, m)?)?;
    m.add_function(wrap_pyfunction!(bench::rust_stock_env_rate, m)?)?;
    m.add_class::<task_env::TaskEnv>()?;
    m.add_class::<vector_env::BatchedEnv>()?;
    m.add_class::<stock_env::StockEnv>()?;
    m.add_class::<stock_batch::StockBatch>()?;
    m.add_class::<policy::Policy>()?;
    m.add_function(wrap_pyfunction!(evaluate::evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(train::train, m)?)?;
    m.add_function(wrap_pyfunction!(train::resolved_experiment_toml, m)?)?;
    Ok(())
}
