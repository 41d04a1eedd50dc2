//! `cppo`: train and evaluate self-driving policies at an unsignalized intersection.
//!
//! Every subcommand returns a [`CliError`]; `main` prints it as one line and exits with
//! status 2 for bad input (flags, files, configs) and 1 for a failure while running.
//! Nothing panics on bad input.

mod commands;
mod counts;
mod episode_render;
mod error;
mod export;
mod policy_dir;
mod task_config;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser, Debug)]
#[command(
    name = "cppo",
    version,
    about = "Curriculum PPO for self-driving at unsignalized intersections"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run a reference driver (rule-based or random) and print outcome rates.
    Simulate(commands::simulate::Args),
    /// Train CPPO (the curriculum) or a PPO baseline; resume an interrupted run.
    Train(commands::train::Args),
    /// Outcome rates of a policy or reference driver per number of surrounding vehicles.
    Eval(commands::eval::Args),
    /// Train and evaluate every method and write the report, figures and results.json.
    Reproduce(commands::reproduce::Args),
    /// Draw one episode: an animated GIF, a frame, or a figure of chosen timesteps.
    Render(commands::render::Args),
    /// Throughput of the stock intersection, the task (single and batched), training and GIF
    /// rendering, with peak memory; a table, or one JSON object per row with --json.
    Bench(commands::bench::Args),
    /// Replay recorded highway-env episodes and compare them frame by frame.
    Conformance(commands::conformance::Args),
    /// Print a resolved config: a built-in method's experiment config or a task file's.
    Config(commands::config::Args),
}

/// clap's usage error as one line (its text has the error, tips, a usage block and a
/// pointer to --help on separate lines).
fn one_line_usage_error(e: &clap::Error) -> String {
    let text = e.render().to_string();
    let mut line = String::new();
    for part in text
        .lines()
        .map(str::trim)
        .take_while(|l| !l.starts_with("Usage:"))
        .filter(|l| !l.is_empty() && !l.starts_with("For more information"))
    {
        if !line.is_empty() {
            line.push_str(if line.ends_with(':') { " " } else { "; " });
        }
        line.push_str(part);
    }
    line + " (see --help)"
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if !e.use_stderr() => {
            // --help and --version: clap prints them on stdout.
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
        Err(e) => {
            eprintln!("{}", one_line_usage_error(&e));
            return ExitCode::from(2);
        }
    };
    // The main thread is one of the global pool's threads (RAYON_NUM_THREADS, default one per
    // core): a parallel step runs part of its work here instead of handing all of it to a
    // worker and sleeping until it is done. With one thread that hand-off made training
    // about 1.7 times slower.
    let _ = rayon::ThreadPoolBuilder::new()
        .use_current_thread()
        .build_global();
    let result = match cli.command {
        Command::Simulate(args) => commands::simulate::run(args),
        Command::Train(args) => commands::train::run(args),
        Command::Eval(args) => commands::eval::run(args),
        Command::Reproduce(args) => commands::reproduce::run(args),
        Command::Render(args) => commands::render::run(args),
        Command::Bench(args) => commands::bench::run(args),
        Command::Conformance(args) => commands::conformance::run(args),
        Command::Config(args) => commands::config::run(args),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
