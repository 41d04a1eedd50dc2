//! `--export DIR` of `cppo eval` and `cppo render`: every episode as a recorded-episode file
//! (`cppo_env::export`), replayable with `cppo conformance DIR/*.json`, plus an
//! `index.json` listing them (which `cppo conformance` skips).

use crate::error::CliError;
use cppo_env::config::TaskConfig;
use cppo_env::driver::{Driver, RandomDriver, RuleDriver};
use cppo_env::env::TaskEnv;
use cppo_env::evaluate::EVAL_STREAM;
use cppo_env::export::{export_episode, TaskEpisodeExport};
use cppo_env::outcome::Outcome;
use cppo_env::seeding::episode_seed;
use cppo_experiments::evaluation::{load_policy, DriverSpec, EvalReport, PolicyDriver};
use std::path::Path;

/// Create the export directory (before anything is evaluated, so a bad path fails fast).
pub fn prepare_dir(dir: &Path) -> Result<(), CliError> {
    if dir.exists() && !dir.is_dir() {
        return Err(CliError::input(format!(
            "--export {}: not a directory",
            dir.display()
        )));
    }
    std::fs::create_dir_all(dir).map_err(|e| {
        CliError::input(format!(
            "--export {}: cannot create the directory: {e}",
            dir.display()
        ))
    })
}

/// The driver named by `spec` for `task`.
pub fn make_driver(spec: &DriverSpec, task: &TaskConfig) -> Result<Box<dyn Driver>, CliError> {
    Ok(match spec {
        DriverSpec::Rule => Box::new(RuleDriver::default()),
        DriverSpec::Random => Box::new(RandomDriver::new()),
        DriverSpec::Policy(dir) => {
            let policy = load_policy(dir, task).map_err(|e| CliError::input(e.to_string()))?;
            Box::new(PolicyDriver::new(policy, dir.display().to_string()))
        }
    })
}

fn write_file(dir: &Path, name: &str, text: &str) -> Result<(), CliError> {
    let path = dir.join(name);
    cppo_io::write_atomic(&path, text.as_bytes())
        .map_err(|e| CliError::runtime(format!("{}: cannot write: {e}", path.display())))
}

fn index_entry(name: &str, episode: usize, ex: &TaskEpisodeExport) -> serde_json::Value {
    serde_json::json!({
        "file": name,
        "n_sv": ex.task.n_sv,
        "episode": episode,
        "seed": ex.task.seed,
        "outcome": ex.task.outcome,
        "policy_steps": ex.task.steps.len(),
        "label": ex.episode.outcome.label,
    })
}

fn write_index(dir: &Path, entries: Vec<serde_json::Value>) -> Result<(), CliError> {
    let text = serde_json::to_string_pretty(&serde_json::json!({ "episodes": entries }))
        .expect("the index serializes");
    write_file(dir, "index.json", &text)
}

/// Export every episode of an evaluation (`cppo eval`'s seeds: `episode_seed(seed,
/// EVAL_STREAM, k)` at each vehicle count), played again one by one; the outcome counts must
/// be the report's. Returns the number of files written.
pub fn export_evaluation(
    spec: &DriverSpec,
    task: &TaskConfig,
    vehicles: &[u32],
    episodes: usize,
    seed: u64,
    report: &EvalReport,
    dir: &Path,
) -> Result<usize, CliError> {
    let mut env = TaskEnv::new(task.clone()).map_err(|e| CliError::input(e.to_string()))?;
    let mut driver = make_driver(spec, task)?;
    let mut entries = Vec::new();
    for (row, &n) in report.rows.iter().zip(vehicles) {
        env.set_vehicle_count(Some(n));
        let mut counts = [0usize; 4];
        for k in 0..episodes {
            let s = episode_seed(seed, EVAL_STREAM, k as u64);
            let ex = export_episode(&mut env, driver.as_mut(), s)
                .map_err(|e| CliError::runtime(e.to_string()))?;
            counts[match ex.task.outcome {
                Outcome::Success => 0,
                Outcome::Collision => 1,
                Outcome::Timeout => 2,
                Outcome::Offroad => 3,
            }] += 1;
            let name = format!("nsv{n}_ep{k:04}_seed{s}_{}.json", ex.task.outcome);
            write_file(dir, &name, &ex.to_json())?;
            entries.push(index_entry(&name, k, &ex));
        }
        if counts != row.counts() {
            return Err(CliError::runtime(format!(
                "--export: the exported episodes at N_sv {n} have outcome counts {counts:?}, the evaluation {:?}",
                row.counts()
            )));
        }
    }
    let written = entries.len();
    write_index(dir, entries)?;
    Ok(written)
}

/// Export one episode (`cppo render`'s) as `nsv{N}_seed{S}_{outcome}.json`; returns its name.
pub fn export_one(
    spec: &DriverSpec,
    task: &TaskConfig,
    vehicles: Option<u32>,
    seed: u64,
    dir: &Path,
) -> Result<String, CliError> {
    let mut env = TaskEnv::new(task.clone()).map_err(|e| CliError::input(e.to_string()))?;
    env.set_vehicle_count(vehicles);
    let mut driver = make_driver(spec, task)?;
    let ex = export_episode(&mut env, driver.as_mut(), seed)
        .map_err(|e| CliError::runtime(e.to_string()))?;
    let name = ex.file_name();
    write_file(dir, &name, &ex.to_json())?;
    Ok(name)
}
