//! `cppo render`: draw one episode of a driver (a saved policy, the rule-based driver or
//! random actions) as an animated GIF, a single frame, or a one-row figure of chosen
//! timesteps like the paper's Fig. 3.

use crate::episode_render::{write_frame, write_gif, write_panels, Decorations};
use crate::error::CliError;
use crate::task_config::load_task_config;
use clap::Args as ClapArgs;
use cppo_env::config::{Exit, LaneChoice, TaskConfig};
use cppo_env::driver::{Driver, RandomDriver, RuleDriver};
use cppo_env::env::TaskEnv;
use cppo_env::multi_agent::MultiAgentTaskEnv;
use cppo_env::record::{record_episode, record_multi_agent_episode, EpisodeRecording};
use cppo_experiments::evaluation::{load_policy, policy_task_config, DriverSpec, PolicyDriver};
use cppo_render::RenderOptions;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(ClapArgs, Debug)]
pub struct Args {
    /// `rule`, `random`, or a policy directory (a checkpoint written by `cppo train`).
    #[arg(long, value_name = "DIR|rule|random")]
    pub policy: String,
    /// Task config (TOML); for a policy, the task it was trained on is used by default.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Exact number of surrounding vehicles (at most 24, as in `simulate` and `eval`).
    #[arg(long, value_parser = crate::counts::parse_count, value_name = "N")]
    pub vehicles: Option<u32>,
    /// Episode seed.
    #[arg(long, default_value_t = 0, value_name = "S")]
    pub seed: u64,
    /// Output file: .gif (animation), .png or .svg (the last frame, or the snapshot figure).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Policy timesteps for a one-row figure: `auto` (four evenly spaced timesteps: the
    /// first, two between, the last) or a comma-separated list (e.g. 0,5,10,15).
    #[arg(long, value_parser = parse_snapshots, value_name = "auto|T,...")]
    pub snapshots: Option<Snapshots>,
    /// Goal exit of the ego (overrides the config).
    #[arg(long, value_name = "west|north|east")]
    pub goal: Option<String>,
    /// Goal lane id on the exit (overrides the config).
    #[arg(long, value_name = "ID")]
    pub goal_lane: Option<u8>,
    /// Start lane id on the south approach (overrides the config).
    #[arg(long, value_name = "ID")]
    pub start_lane: Option<u8>,
    /// Picture size (pixels).
    #[arg(long, default_value_t = 600)]
    pub width: u32,
    #[arg(long, default_value_t = 600)]
    pub height: u32,
    /// Draw the ego's trail.
    #[arg(long)]
    pub trails: bool,
    /// Leave out the time / speed / action box.
    #[arg(long)]
    pub no_overlay: bool,
    /// GIF frame delay (ms); 67 ms is real time at 15 Hz.
    #[arg(long, default_value_t = 67)]
    pub frame_delay_ms: u32,
    /// Also write the episode into this directory as a recorded-episode file (the schema of
    /// highway-env's recordings; `cppo conformance` replays it).
    #[arg(long, value_name = "DIR")]
    pub export: Option<PathBuf>,
    /// Let the policy drive this many controlled vehicles (1-4), one per approach from the
    /// south; every one is drawn as an ego.
    #[arg(long, value_name = "K", conflicts_with = "export")]
    pub controlled_vehicles: Option<usize>,
}

/// The timesteps of `--snapshots`.
#[derive(Debug, Clone, PartialEq)]
pub enum Snapshots {
    /// Four evenly spaced timesteps of the episode: the first, two between, the last.
    Auto,
    /// These policy timesteps.
    Steps(Vec<usize>),
}

impl Snapshots {
    /// The timesteps for an episode of `decisions` policy steps (timesteps 0..=decisions).
    pub fn resolve(&self, decisions: usize) -> Vec<usize> {
        match self {
            Snapshots::Steps(steps) => steps.clone(),
            Snapshots::Auto => {
                let mut steps: Vec<usize> = (0..4).map(|i| (i * decisions + 1) / 3).collect();
                steps.dedup();
                steps
            }
        }
    }
}

/// `auto` or a comma-separated list of 1 to 12 timesteps.
fn parse_snapshots(s: &str) -> Result<Snapshots, String> {
    if s.trim() == "auto" {
        return Ok(Snapshots::Auto);
    }
    let steps = s
        .split(',')
        .map(|t| {
            t.trim()
                .parse::<usize>()
                .map_err(|_| format!("expected `auto` or comma-separated timesteps, got {t:?}"))
        })
        .collect::<Result<Vec<_>, _>>()?;
    if steps.is_empty() || steps.len() > 12 {
        return Err("expected 1 to 12 timesteps".into());
    }
    Ok(Snapshots::Steps(steps))
}

/// Apply the command-line overrides of the ego's start and goal.
fn override_task(mut cfg: TaskConfig, args: &Args) -> Result<TaskConfig, CliError> {
    if let Some(g) = &args.goal {
        let exit = match g.as_str() {
            "west" => Exit::West,
            "north" => Exit::North,
            "east" => Exit::East,
            other => {
                return Err(CliError::input(format!(
                    "--goal: expected west, north or east, got {other:?}"
                )))
            }
        };
        cfg.ego.goal_exits = vec![exit];
    }
    if let Some(l) = args.goal_lane {
        cfg.ego.goal_lane = LaneChoice::Fixed(l);
    }
    if let Some(l) = args.start_lane {
        cfg.ego.start_lane = LaneChoice::Fixed(l);
    }
    cfg.validate()
        .map_err(|e| CliError::input(format!("--goal/--goal-lane/--start-lane: {e}")))?;
    Ok(cfg)
}

/// Record one episode of the driver named by `spec`.
pub fn record(
    spec: &DriverSpec,
    cfg: &TaskConfig,
    vehicles: Option<u32>,
    seed: u64,
) -> Result<(TaskEnv, EpisodeRecording), CliError> {
    let mut env = TaskEnv::new(cfg.clone()).map_err(|e| CliError::input(e.to_string()))?;
    env.set_vehicle_count(vehicles);
    let mut driver: Box<dyn Driver> = match spec {
        DriverSpec::Rule => Box::new(RuleDriver::default()),
        DriverSpec::Random => Box::new(RandomDriver::new()),
        DriverSpec::Policy(dir) => {
            let policy = load_policy(dir, cfg).map_err(|e| CliError::input(e.to_string()))?;
            Box::new(PolicyDriver::new(policy, dir.display().to_string()))
        }
    };
    let rec = record_episode(&mut env, driver.as_mut(), seed)
        .map_err(|e| CliError::runtime(e.to_string()))?;
    Ok((env, rec))
}

/// Record one episode of a policy driving `agents` controlled vehicles; the [`TaskEnv`] is
/// the task's, for its network.
fn record_multi_agent(
    spec: &DriverSpec,
    cfg: &TaskConfig,
    agents: usize,
    vehicles: Option<u32>,
    seed: u64,
) -> Result<(TaskEnv, EpisodeRecording), CliError> {
    let DriverSpec::Policy(dir) = spec else {
        return Err(CliError::input(
            "--controlled-vehicles: expected --policy to be a policy directory",
        ));
    };
    let mut env = MultiAgentTaskEnv::new(cfg.clone(), agents)
        .map_err(|e| CliError::input(format!("--controlled-vehicles: {e}")))?;
    env.set_vehicle_count(vehicles);
    let mut policy = load_policy(dir, cfg).map_err(|e| CliError::input(e.to_string()))?;
    let mut act = |obs: &[f32], actions: &mut [u32]| {
        policy.greedy_actions(obs, actions.len(), actions);
    };
    let rec = record_multi_agent_episode(&mut env, &mut act, seed)
        .map_err(|e| CliError::runtime(e.to_string()))?;
    let task_env = TaskEnv::new(cfg.clone()).map_err(|e| CliError::input(e.to_string()))?;
    Ok((task_env, rec))
}

/// Write the requested picture of `rec`.
pub fn write_outputs(
    out: &Path,
    env: &TaskEnv,
    rec: &EpisodeRecording,
    snapshots: Option<&[usize]>,
    opts: &RenderOptions,
    frame_delay_ms: u32,
    deco: Decorations,
) -> Result<String, CliError> {
    let ext = out
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    let network = &env.world().network;
    match (ext.as_str(), snapshots) {
        ("png" | "svg", Some(steps)) => {
            write_panels(out, network, rec, steps, opts, deco)?;
            Ok(format!("{} panels", steps.len()))
        }
        ("gif", None) => {
            let n = write_gif(out, network, rec, opts, frame_delay_ms, deco)?;
            Ok(format!("{n} frames"))
        }
        ("png" | "svg", None) => {
            write_frame(out, network, rec, rec.frames.len() - 1, opts, deco)?;
            Ok("the last frame".into())
        }
        ("gif", Some(_)) => Err(CliError::input("--snapshots needs a .png or .svg --out")),
        _ => Err(CliError::input(format!(
            "--out {}: expected a .gif, .png or .svg file",
            out.display()
        ))),
    }
}

pub fn run(args: Args) -> Result<ExitCode, CliError> {
    let spec = DriverSpec::parse(&args.policy);
    crate::policy_dir::check(&spec)?;
    let base = match (&args.config, &spec) {
        (Some(path), _) => load_task_config(Some(path))?,
        (None, DriverSpec::Policy(dir)) => {
            policy_task_config(dir).map_err(|e| CliError::input(e.to_string()))?
        }
        (None, _) => TaskConfig::default(),
    };
    let cfg = override_task(base, &args)?;
    let opts = RenderOptions {
        width_px: args.width,
        height_px: args.height,
        show_trails: args.trails,
        show_overlay: !args.no_overlay,
        ..RenderOptions::default()
    };
    opts.validate()
        .map_err(|e| CliError::input(format!("--width/--height: {e}")))?;
    if let Some(dir) = &args.export {
        crate::export::prepare_dir(dir)?;
    }
    let (env, rec) = match args.controlled_vehicles {
        Some(agents) => record_multi_agent(&spec, &cfg, agents, args.vehicles, args.seed)?,
        None => record(&spec, &cfg, args.vehicles, args.seed)?,
    };
    let deco = Decorations {
        trails: args.trails,
        overlay: !args.no_overlay,
    };
    let steps = args
        .snapshots
        .as_ref()
        .map(|s| s.resolve(rec.actions.len()));
    let what = write_outputs(
        &args.out,
        &env,
        &rec,
        steps.as_deref(),
        &opts,
        args.frame_delay_ms,
        deco,
    )?;
    eprintln!(
        "{}: {what} of a {}-decision episode ({}), seed {}",
        args.out.display(),
        rec.actions.len(),
        rec.outcome,
        args.seed
    );
    if let Some(dir) = &args.export {
        let name = crate::export::export_one(&spec, &cfg, args.vehicles, args.seed, dir)?;
        eprintln!("{}", dir.join(name).display());
    }
    Ok(ExitCode::SUCCESS)
}
