//! `cppo bench`: throughput figures of the simulator, the task environment and rendering,
//! measured in one run so that their ratios are comparable. (The PPO update is timed by
//! `cargo bench -p cppo-ppo`.)

use crate::episode_render::{write_gif, Decorations};
use crate::error::CliError;
use clap::Args as ClapArgs;
use cppo_env::batched::BatchedEnv;
use cppo_env::config::TaskConfig;
use cppo_env::driver::RuleDriver;
use cppo_env::env::TaskEnv;
use cppo_env::record::record_episode;
use cppo_render::RenderOptions;
use std::process::ExitCode;
use std::time::Instant;

#[derive(ClapArgs, Debug)]
pub struct Args {
    /// Decisions per measurement.
    #[arg(long, default_value_t = 20_000)]
    pub decisions: u64,
    /// Environments in the batched measurement.
    #[arg(long, default_value_t = 16)]
    pub envs: usize,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Decisions per second of one environment with `n_sv` vehicles and a fixed action cycle.
fn single_env_rate(cfg: &TaskConfig, n_sv: u32, decisions: u64) -> f64 {
    let mut env = TaskEnv::new(cfg.clone()).expect("default config is valid");
    env.set_vehicle_count(Some(n_sv));
    let mut obs = vec![0.0; env.obs_dim()];
    let mut seed = 0;
    env.reset(seed, &mut obs).expect("sized buffer");
    let start = Instant::now();
    for t in 0..decisions {
        let info = env.step((t % 5) as u32, &mut obs).expect("running");
        if info.outcome.is_some() {
            seed += 1;
            env.reset(seed, &mut obs).expect("sized buffer");
        }
    }
    decisions as f64 / start.elapsed().as_secs_f64()
}

pub fn run(args: Args) -> Result<ExitCode, CliError> {
    if args.decisions == 0 || args.envs == 0 {
        return Err(CliError::input("--decisions and --envs must be at least 1"));
    }
    let cfg = TaskConfig::default();
    let frames_per_decision = cfg.simulation.frames_per_action() as f64;
    let mut rows: Vec<(String, f64, &str)> = Vec::new();
    for n in [0u32, 4, 8] {
        let rate = single_env_rate(&cfg, n, args.decisions);
        rows.push((
            format!("env_decisions_per_s_nsv{n}_1thread"),
            rate,
            "decisions/s",
        ));
        rows.push((
            format!("sim_frames_per_s_nsv{n}_1thread"),
            rate * frames_per_decision,
            "frames/s",
        ));
    }
    let mut batch = BatchedEnv::new(&cfg, args.envs).map_err(|e| CliError::input(e.to_string()))?;
    batch.set_vehicle_count(Some(4));
    batch.reset(1);
    // The single-env action cycle in every copy, so that this row compares with those above.
    let mut actions = vec![0u32; args.envs];
    let steps = (args.decisions / args.envs as u64).max(1);
    let start = Instant::now();
    for t in 0..steps {
        actions.fill((t % 5) as u32);
        batch
            .step(&actions)
            .map_err(|e| CliError::runtime(e.to_string()))?;
    }
    let rate = (steps * args.envs as u64) as f64 / start.elapsed().as_secs_f64();
    rows.push((
        format!(
            "batched_decisions_per_s_nsv4_{}envs_{}threads",
            args.envs,
            rayon::current_num_threads()
        ),
        rate,
        "decisions/s",
    ));

    let mut env = TaskEnv::new(cfg.clone()).expect("default config is valid");
    env.set_vehicle_count(Some(4));
    let rec = record_episode(&mut env, &mut RuleDriver::default(), 3)
        .map_err(|e| CliError::runtime(e.to_string()))?;
    let dir = std::env::temp_dir().join(format!("cppo-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir)
        .map_err(|e| CliError::runtime(format!("{}: {e}", dir.display())))?;
    let path = dir.join("episode.gif");
    let start = Instant::now();
    let frames = write_gif(
        &path,
        &env.world().network,
        &rec,
        &RenderOptions::default(),
        67,
        Decorations {
            trails: true,
            overlay: true,
        },
    )?;
    let gif_s = start.elapsed().as_secs_f64();
    let _ = std::fs::remove_dir_all(&dir);
    rows.push((
        format!("render_episode_gif_600px_{frames}frames"),
        gif_s * 1000.0,
        "ms",
    ));
    rows.push((
        "render_gif_per_frame".into(),
        gif_s * 1000.0 / frames as f64,
        "ms",
    ));

    if args.json {
        let obj: serde_json::Map<String, serde_json::Value> = rows
            .iter()
            .map(|(k, v, _)| (k.clone(), serde_json::json!(v)))
            .collect();
        println!("{}", serde_json::Value::Object(obj));
    } else {
        println!("| measurement | value | unit |");
        println!("|---|---:|---|");
        for (k, v, unit) in &rows {
            println!("| {k} | {v:.1} | {unit} |");
        }
    }
    Ok(ExitCode::SUCCESS)
}
