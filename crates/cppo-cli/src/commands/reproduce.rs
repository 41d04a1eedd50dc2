//! `cppo reproduce`: train CPPO, PPO₁ and PPO₂ for K seeds, evaluate them and the rule-based
//! driver, and write report.md, the figures, CSVs, checkpoints and results.json.

use crate::commands::train::cli_error;
use crate::error::CliError;
use clap::Args as ClapArgs;
use cppo_experiments::reproduce::{built_in_methods, reproduce, ReproduceConfig, ReproduceOptions};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(ClapArgs, Debug)]
pub struct Args {
    /// Output directory (rerunning with the same directory continues an interrupted run).
    #[arg(long, default_value = "reproduction", value_name = "DIR")]
    pub out: PathBuf,
    /// Seeds per method (K); with K > 1 the reward curves get min–max bands.
    #[arg(long, value_name = "K")]
    pub seeds: Option<usize>,
    /// Tiny training budgets (well under a minute), for CI.
    #[arg(long)]
    pub quick: bool,
    /// Reproduction settings (TOML: seeds, first_seed, [eval], [plot], time_to_success_pct).
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// No progress bars or status lines.
    #[arg(long)]
    pub quiet: bool,
}

pub fn run(args: Args) -> Result<ExitCode, CliError> {
    let mut cfg = match &args.config {
        Some(path) => ReproduceConfig::from_toml_file(path).map_err(cli_error)?,
        None if args.quick => ReproduceConfig::quick(),
        None => ReproduceConfig::default(),
    };
    if let Some(k) = args.seeds {
        cfg.seeds = k;
    }
    cfg.validate().map_err(|m| {
        CliError::input(match &args.config {
            Some(p) => format!("{}: {m}", p.display()),
            None => m.replace("field `seeds`", "--seeds"),
        })
    })?;
    let opts = ReproduceOptions {
        progress: !args.quiet,
        log: !args.quiet,
        demo: Some(&crate::commands::demo::write_demo),
    };
    let methods = built_in_methods(args.quick);
    let outcome = reproduce(&args.out, &cfg, &methods, args.quick, &opts).map_err(cli_error)?;
    println!("{}", outcome.out.join("report.md").display());
    Ok(ExitCode::SUCCESS)
}
