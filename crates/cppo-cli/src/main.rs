//! `cppo`: train and evaluate self-driving policies at an unsignalized intersection.
//!
//! Every subcommand returns a [`CliError`]; `main` prints it as one line and exits with
//! status 2 for bad input (flags, files, configs) and 1 for a failure while running.
//! Nothing panics on bad input.

mod commands;
mod demo;
mod episode_render;
mod error;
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
    /// Throughput figures of the simulator, the environment and rendering.
    Bench(commands::bench::Args),
    /// Replay recorded highway-env episodes and compare them frame by frame.
    Conformance(commands::conformance::Args),
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // clap prints help/version on stdout with exit 0 and usage errors with exit 2.
            let _ = e.print();
            return ExitCode::from(if e.use_stderr() { 2 } else { 0 });
        }
    };
    let result = match cli.command {
        Command::Simulate(args) => commands::simulate::run(args),
        Command::Train(args) => commands::train::run(args),
        Command::Eval(args) => commands::eval::run(args),
        Command::Reproduce(args) => commands::reproduce::run(args),
        Command::Render(args) => commands::render::run(args),
        Command::Bench(args) => commands::bench::run(args),
        Command::Conformance(args) => commands::conformance::run(args),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
