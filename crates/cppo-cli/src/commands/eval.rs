//! `cppo eval`: outcome rates of a saved policy, the rule-based driver or random actions at
//! each number of surrounding vehicles, with 95 % Wilson intervals and the mean time to goal;
//! with `--controlled-vehicles`, a policy driving several vehicles at once.

use crate::commands::train::cli_error;
use crate::counts::{parse_counts, Counts};
use crate::error::CliError;
use crate::task_config::load_task_config;
use clap::Args as ClapArgs;
use cppo_env::config::TaskConfig;
use cppo_experiments::evaluation::{evaluate_driver, policy_task_config, DriverSpec};
use cppo_experiments::multi_agent_evaluation::evaluate_multi_agent_policy;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(ClapArgs, Debug)]
pub struct Args {
    /// `rule`, `random`, or a policy directory (e.g. runs/cppo-seed0/pi3).
    #[arg(long, value_name = "DIR|rule|random")]
    pub policy: String,
    /// Numbers of surrounding vehicles: a list (0,2,4), a range (0-6) or a mix (0-2,6).
    #[arg(long, value_parser = parse_counts, default_value = "0-6", value_name = "N,...|A-B")]
    pub vehicles: Counts,
    /// Episodes per vehicle count.
    #[arg(long, default_value_t = 200, value_name = "E")]
    pub episodes: usize,
    /// Evaluation seed (episode seeds are disjoint from every training seed).
    #[arg(long, default_value_t = 0, value_name = "S")]
    pub seed: u64,
    /// Task config (TOML); for a policy, the task it was trained on is used by default.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Print JSON instead of the Markdown table.
    #[arg(long, conflicts_with = "csv")]
    pub json: bool,
    /// Print CSV instead of the Markdown table.
    #[arg(long)]
    pub csv: bool,
    /// After the table, list every failed episode with the `cppo render` command that
    /// replays it (the JSON always holds them).
    #[arg(long)]
    pub failures: bool,
    /// Also write eval.md, eval.csv and eval.json into this directory.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Also write every episode into this directory as a recorded-episode file (the schema
    /// of highway-env's recordings; `cppo conformance DIR/*.json` replays them), with an
    /// index.json.
    #[arg(long, value_name = "DIR")]
    pub export: Option<PathBuf>,
    /// Let the policy drive this many controlled vehicles at once, one per approach from the
    /// south (a list or range within 1-4, e.g. 2-4): per-agent outcome rates and the share of
    /// episodes in which every vehicle arrives.
    #[arg(
        long,
        value_parser = parse_counts,
        value_name = "K,...|A-B",
        conflicts_with_all = ["csv", "failures", "export"]
    )]
    pub controlled_vehicles: Option<Counts>,
}

pub fn run(args: Args) -> Result<ExitCode, CliError> {
    if args.episodes == 0 {
        return Err(CliError::input("--episodes: expected at least 1, got 0"));
    }
    let task = match &args.config {
        Some(p) => Some(load_task_config(Some(p))?),
        None => None,
    };
    let spec = DriverSpec::parse(&args.policy);
    crate::policy_dir::check(&spec)?;
    if let Some(agents) = &args.controlled_vehicles {
        return run_multi_agent(&args, &spec, task, &agents.0);
    }
    if let Some(dir) = &args.export {
        crate::export::prepare_dir(dir)?;
    }
    let report = evaluate_driver(
        &spec,
        task.as_ref(),
        &args.vehicles.0,
        args.episodes,
        args.seed,
    )
    .map_err(cli_error)?;
    if let Some(dir) = &args.out {
        report.write_files(dir).map_err(cli_error)?;
    }
    if let Some(dir) = &args.export {
        let task = match (task, &spec) {
            (Some(t), _) => t,
            (None, DriverSpec::Policy(p)) => policy_task_config(p).map_err(cli_error)?,
            (None, _) => TaskConfig::default(),
        };
        let n = crate::export::export_evaluation(
            &spec,
            &task,
            &args.vehicles.0,
            args.episodes,
            args.seed,
            &report,
            dir,
        )?;
        eprintln!("{}: {n} episode files and index.json", dir.display());
    }
    if args.json {
        println!("{}", report.to_json());
    } else if args.csv {
        print!("{}", report.to_csv(true));
    } else {
        println!(
            "driver {}, {} episodes per N_sv, seed {}\n",
            report.driver, args.episodes, args.seed
        );
        print!("{}", report.to_markdown());
        if args.failures {
            println!();
            print!("{}", report.failures_markdown(&args.policy));
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// `--controlled-vehicles`: the policy drives every agent.
fn run_multi_agent(
    args: &Args,
    spec: &DriverSpec,
    task: Option<TaskConfig>,
    agents: &[u32],
) -> Result<ExitCode, CliError> {
    let DriverSpec::Policy(dir) = spec else {
        return Err(CliError::input(
            "--controlled-vehicles: expected --policy to be a policy directory",
        ));
    };
    if let Some(&k) = agents.iter().find(|&&k| !(1..=4).contains(&k)) {
        return Err(CliError::input(format!(
            "--controlled-vehicles: expected counts in 1-4 (one vehicle per approach), got {k}"
        )));
    }
    let task = match task {
        Some(t) => t,
        None => policy_task_config(dir).map_err(cli_error)?,
    };
    let agents: Vec<usize> = agents.iter().map(|&k| k as usize).collect();
    let report = evaluate_multi_agent_policy(
        dir,
        &task,
        &agents,
        &args.vehicles.0,
        args.episodes,
        args.seed,
    )
    .map_err(cli_error)?;
    let json = serde_json::to_string_pretty(&report).expect("the report serialises");
    if let Some(out) = &args.out {
        std::fs::create_dir_all(out)
            .map_err(|e| CliError::input(format!("{}: {e}", out.display())))?;
        for (name, text) in [
            ("eval_multi_agent.md", report.to_markdown()),
            ("eval_multi_agent.json", json.clone()),
        ] {
            cppo_io::write_atomic(&out.join(name), text.as_bytes())
                .map_err(|e| CliError::input(format!("{}: {e}", out.join(name).display())))?;
        }
    }
    if args.json {
        println!("{json}");
    } else {
        println!(
            "policy {} driving every controlled vehicle, {} episodes per cell, seed {}\n",
            dir.display(),
            args.episodes,
            args.seed
        );
        print!("{}", report.to_markdown());
    }
    Ok(ExitCode::SUCCESS)
}
