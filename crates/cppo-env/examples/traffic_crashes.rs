//! Share of episodes in which surrounding vehicles crash into each other, with the
//! rule-based driver as the ego, for highway-env's yielding and the first-come-first-served
//! reservation of the box (`traffic.yielding`):
//!
//! ```sh
//! cargo run --release -p cppo-env --example traffic_crashes -- [VEHICLES] [EPISODES] [SEED] [TASK.toml]
//! ```
//!
//! Defaults: 8 vehicles, 1,000 episodes, evaluation seed 0, the default task. Episode k uses
//! the evaluation stream of `cppo eval`.

use cppo_env::config::{TaskConfig, YieldingRule};
use cppo_env::driver::RuleDriver;
use cppo_env::env::TaskEnv;
use cppo_env::evaluate::{evaluate_with_traffic_crashes, traffic_crash_percent, OutcomeSummary};
use cppo_env::outcome::Outcome;
use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let vehicles: u32 = args.first().map_or(Ok(8), |s| s.parse())?;
    let episodes: usize = args.get(1).map_or(Ok(1000), |s| s.parse())?;
    let seed: u64 = args.get(2).map_or(Ok(0), |s| s.parse())?;
    let base = match args.get(3) {
        Some(path) => TaskConfig::from_toml_file(Path::new(path))?,
        None => TaskConfig::default(),
    };
    println!("rule driver, N_sv {vehicles}, {episodes} episodes, seed {seed}");
    println!(
        "| yielding | episodes with a traffic crash % | success % | collision % | time-out % |"
    );
    println!("|---|---:|---:|---:|---:|");
    for (name, rule) in YieldingRule::NAMES
        .iter()
        .zip([YieldingRule::HighwayEnv, YieldingRule::FirstComeFirstServed])
    {
        let mut cfg = base.clone();
        cfg.traffic.yielding = rule;
        let env = TaskEnv::new(cfg)?;
        let eps = evaluate_with_traffic_crashes(
            &env,
            RuleDriver::default,
            Some(vehicles),
            episodes,
            seed,
        )?;
        let stats: Vec<_> = eps.iter().map(|(e, _)| *e).collect();
        let s = OutcomeSummary::from_episodes(&stats);
        println!(
            "| {name} | {:.1} | {:.1} | {:.1} | {:.1} |",
            traffic_crash_percent(&eps),
            s.percent(Outcome::Success),
            s.percent(Outcome::Collision),
            s.percent(Outcome::Timeout)
        );
    }
    Ok(())
}
