//! `cppo simulate`: run a reference driver for E episodes and print outcome rates — the
//! smallest main job.

use crate::error::CliError;
use crate::task_config::load_task_config;
use clap::{Args as ClapArgs, ValueEnum};
use cppo_env::driver::{RandomDriver, RuleDriver};
use cppo_env::env::TaskEnv;
use cppo_env::evaluate::{evaluate, OutcomeSummary};
use cppo_env::outcome::Outcome;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum DriverKind {
    /// The rule-based reference driver.
    Rule,
    /// Uniformly random meta-actions.
    Random,
}

#[derive(ClapArgs, Debug)]
pub struct Args {
    /// Which driver controls the ego.
    #[arg(long, value_enum, default_value = "rule")]
    pub driver: DriverKind,
    /// Task config (TOML); defaults are used for everything it omits.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Exact number of surrounding vehicles (default: the config's).
    #[arg(long, value_name = "N")]
    pub vehicles: Option<u32>,
    /// Number of episodes.
    #[arg(long, default_value_t = 200, value_name = "E")]
    pub episodes: usize,
    /// Evaluation seed.
    #[arg(long, default_value_t = 0, value_name = "S")]
    pub seed: u64,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: Args) -> Result<ExitCode, CliError> {
    let cfg = load_task_config(args.config.as_deref())?;
    if args.episodes == 0 {
        return Err(CliError::input("--episodes: expected at least 1, got 0"));
    }
    if let Some(n) = args.vehicles {
        if n > cppo_env::config::MAX_SURROUNDING_VEHICLES {
            return Err(CliError::input(format!(
                "--vehicles: expected at most {}, got {n}",
                cppo_env::config::MAX_SURROUNDING_VEHICLES
            )));
        }
    }
    let env = TaskEnv::new(cfg).map_err(|e| CliError::input(e.to_string()))?;
    let start = Instant::now();
    let eps = match args.driver {
        DriverKind::Rule => evaluate(
            &env,
            RuleDriver::default,
            args.vehicles,
            args.episodes,
            args.seed,
        ),
        DriverKind::Random => evaluate(
            &env,
            RandomDriver::new,
            args.vehicles,
            args.episodes,
            args.seed,
        ),
    }
    .map_err(|e| CliError::runtime(e.to_string()))?;
    let elapsed = start.elapsed().as_secs_f64();
    let s = OutcomeSummary::from_episodes(&eps);
    if args.json {
        let obj = serde_json::json!({
            "episodes": s.episodes,
            "success": s.percent(Outcome::Success),
            "collision": s.percent(Outcome::Collision),
            "timeout": s.percent(Outcome::Timeout),
            "offroad": s.percent(Outcome::Offroad),
        });
        println!("{obj}");
    } else {
        let driver = match args.driver {
            DriverKind::Rule => "rule",
            DriverKind::Random => "random",
        };
        let vehicles = args
            .vehicles
            .map_or("config".to_string(), |n| n.to_string());
        println!(
            "driver {driver}, surrounding vehicles {vehicles}, {} episodes, seed {}",
            s.episodes, args.seed
        );
        println!("| success % | collision % | time-out % | off-road % |");
        println!("|---:|---:|---:|---:|");
        println!(
            "| {:.1} | {:.1} | {:.1} | {:.1} |",
            s.percent(Outcome::Success),
            s.percent(Outcome::Collision),
            s.percent(Outcome::Timeout),
            s.percent(Outcome::Offroad)
        );
        let steps: u64 = eps.iter().map(|e| e.length as u64).sum();
        eprintln!(
            "{steps} decisions in {elapsed:.2} s ({:.0} decisions/s)",
            steps as f64 / elapsed.max(1e-9)
        );
    }
    Ok(ExitCode::SUCCESS)
}
