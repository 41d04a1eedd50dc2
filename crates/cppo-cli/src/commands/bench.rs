//! `cppo bench`: throughput of highway-env's stock intersection, the CPPO task (one env and
//! batched), CPPO training (PPO updates included) and GIF rendering, measured in one run so
//! that their ratios are comparable. (The PPO update alone is timed by `cargo bench -p cppo-ppo`.)
//!
//! One row per measurement, in this order: `intersection-v0` (highway-env's defaults, 1
//! thread), `task` at N_sv 0 / 4 / 8 (1 thread), `task-batched` (`--envs` envs, N_sv 4, 1 and 2
//! threads), `train` (the built-in cppo config for `--train-updates` updates, its no-traffic
//! first stage, 1 and 2 threads), `train-traffic` (the same with the built-in `ppo_eps0.15`
//! config, which trains on CPPO's final 0–6-vehicle traffic from the start) and `render-gif`.
//! Every row has `scenario`, `vehicles` (null where the count is not fixed), `threads`,
//! `agent_steps_per_s` (decisions per second; frames per second for `render-gif`) and
//! `peak_rss_mb` (the process's peak resident memory so far, null where the OS does not report
//! it), plus a few row-specific fields. `--json` prints each row as one JSON object per line;
//! the default is a table of the same rows.
//!
//! Each rate but `render-gif`'s is measured `--repeats` times (the 1- and 2-thread runs of a
//! pair interleaved) and `agent_steps_per_s` is the best of them: on a shared machine other
//! work only ever slows a run down, so the fastest run is the closest to what the code itself
//! costs. Every row also gives `median_agent_steps_per_s` and `repeats`.

use crate::episode_render::{write_gif, Decorations};
use crate::error::CliError;
use clap::Args as ClapArgs;
use cppo_env::config::TaskConfig;
use cppo_env::driver::RuleDriver;
use cppo_env::env::TaskEnv;
use cppo_env::record::record_episode;
use cppo_env::throughput::{
    batched_decisions_per_s, peak_rss_mb, single_env_decisions_per_s, stock_env_steps_per_s,
};
use cppo_experiments::training_run::{train, NoObserver, RunOptions};
use cppo_experiments::Method;
use cppo_render::RenderOptions;
use cppo_sim::envs::intersection::IntersectionConfig;
use serde_json::{json, Value};
use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

#[derive(ClapArgs, Debug)]
pub struct Args {
    /// Decisions (agent steps) per environment measurement.
    #[arg(long, default_value_t = 20_000)]
    pub decisions: u64,
    /// Environments in the batched measurement.
    #[arg(long, default_value_t = 16)]
    pub envs: usize,
    /// PPO updates of each training measurement (4,096 decisions each with the cppo config).
    #[arg(long, default_value_t = 10)]
    pub train_updates: u64,
    /// Runs of each measurement; the best is reported, with the median beside it.
    #[arg(long, default_value_t = 3)]
    pub repeats: usize,
    /// Print one JSON object per row, one per line.
    #[arg(long)]
    pub json: bool,
}

/// The rates of repeated runs of one measurement.
#[derive(Debug, Default)]
struct Rates(Vec<f64>);

impl Rates {
    /// The fastest run.
    fn best(&self) -> f64 {
        self.0.iter().copied().fold(f64::NAN, f64::max)
    }

    /// The median run (the mean of the middle two for an even count).
    fn median(&self) -> f64 {
        let mut sorted = self.0.clone();
        sorted.sort_by(f64::total_cmp);
        let n = sorted.len();
        match n {
            0 => f64::NAN,
            _ if n % 2 == 1 => sorted[n / 2],
            _ => (sorted[n / 2 - 1] + sorted[n / 2]) / 2.0,
        }
    }
}

/// `measure` run `repeats` times.
fn repeated(
    repeats: usize,
    mut measure: impl FnMut() -> Result<f64, CliError>,
) -> Result<Rates, CliError> {
    (0..repeats)
        .map(|_| measure())
        .collect::<Result<_, _>>()
        .map(Rates)
}

/// One measurement.
struct Row {
    scenario: &'static str,
    vehicles: Option<u32>,
    threads: usize,
    agent_steps_per_s: f64,
    peak_rss_mb: Option<f64>,
    /// Row-specific fields, in print order.
    extra: Vec<(&'static str, Value)>,
}

impl Row {
    fn new(scenario: &'static str, vehicles: Option<u32>, threads: usize, rates: &Rates) -> Row {
        Row {
            scenario,
            vehicles,
            threads,
            agent_steps_per_s: rates.best(),
            peak_rss_mb: peak_rss_mb(),
            extra: vec![
                ("median_agent_steps_per_s", json!(rates.median())),
                ("repeats", json!(rates.0.len())),
            ],
        }
    }

    fn with(mut self, key: &'static str, value: Value) -> Row {
        self.extra.push((key, value));
        self
    }

    /// One JSON object, keys in a fixed order.
    fn json_line(&self) -> String {
        let mut fields: Vec<(&str, Value)> = vec![
            ("scenario", json!(self.scenario)),
            ("vehicles", json!(self.vehicles)),
            ("threads", json!(self.threads)),
            ("agent_steps_per_s", json!(self.agent_steps_per_s)),
            ("peak_rss_mb", json!(self.peak_rss_mb)),
        ];
        fields.extend(self.extra.iter().cloned());
        let body: Vec<String> = fields
            .iter()
            .map(|(k, v)| format!("{}:{v}", json!(k)))
            .collect();
        format!("{{{}}}", body.join(","))
    }
}

/// Runs `f` on a fresh thread that is itself one of a pool of `threads` threads (rayon's
/// `use_current_thread`), as the `cppo` program's main thread is of the global pool: a
/// parallel step then runs part of its work on the calling thread instead of handing all of
/// it to a worker and sleeping until it is done (with one thread that hand-off cost about
/// 40 % of training time).
fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> Result<T, CliError> {
    std::thread::scope(|scope| {
        scope
            .spawn(|| {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .use_current_thread()
                    .build()
                    .map_err(|e| {
                        CliError::runtime(format!("rayon pool of {threads} threads: {e}"))
                    })?;
                Ok(pool.install(f))
            })
            .join()
            .unwrap_or_else(|panic| std::panic::resume_unwind(panic))
    })
}

/// The thread counts of the rows measured on several.
const THREAD_COUNTS: [usize; 2] = [1, 2];

/// `measure(threads)` for every count of [`THREAD_COUNTS`], `repeats` rounds with the counts
/// interleaved (so a slow spell of the machine hits both alike); the rates per count.
fn by_thread_count(
    repeats: usize,
    mut measure: impl FnMut(usize) -> Result<f64, CliError>,
) -> Result<Vec<Rates>, CliError> {
    let mut rates: Vec<Rates> = THREAD_COUNTS.iter().map(|_| Rates::default()).collect();
    for _ in 0..repeats {
        for (k, &threads) in THREAD_COUNTS.iter().enumerate() {
            rates[k].0.push(measure(threads)?);
        }
    }
    Ok(rates)
}

/// Training with the built-in config of `method` for `updates` updates inside a pool of
/// `threads`: (decisions per second of training time, decisions, updates).
fn train_rate(
    dir: &Path,
    method: Method,
    threads: usize,
    updates: u64,
) -> Result<(f64, u64, u64), CliError> {
    let cfg = method.config();
    let out = dir.join(format!("train-{}-{threads}threads", method.name()));
    let opts = RunOptions {
        progress: false,
        stop_after_updates: Some(updates),
    };
    let summary = in_pool(threads, || train(&cfg, &out, &opts, &mut NoObserver))?
        .map_err(|e| CliError::runtime(e.to_string()))?;
    let _ = std::fs::remove_dir_all(&out);
    Ok((
        summary.env_steps as f64 / summary.train_seconds,
        summary.env_steps,
        summary.updates,
    ))
}

pub fn run(args: Args) -> Result<ExitCode, CliError> {
    if args.decisions == 0 || args.envs == 0 || args.train_updates == 0 || args.repeats == 0 {
        return Err(CliError::input(
            "--decisions, --envs, --train-updates and --repeats must be at least 1",
        ));
    }
    let dir = std::env::temp_dir().join(format!("cppo-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir)
        .map_err(|e| CliError::runtime(format!("{}: {e}", dir.display())))?;
    let rows = measure(&args, &dir);
    let _ = std::fs::remove_dir_all(&dir);
    let rows = rows?;

    if args.json {
        for row in &rows {
            println!("{}", row.json_line());
        }
    } else {
        println!("| scenario | vehicles | threads | agent steps/s | peak RSS (MB) | notes |");
        println!("|---|---:|---:|---:|---:|---|");
        for row in &rows {
            let notes: Vec<String> = row
                .extra
                .iter()
                .map(|(k, v)| match v.as_f64().filter(|_| v.is_f64()) {
                    Some(x) => format!("{k}={x:.3}"),
                    None => format!("{k}={v}"),
                })
                .collect();
            println!(
                "| {} | {} | {} | {:.1} | {} | {} |",
                row.scenario,
                row.vehicles.map_or_else(|| "-".into(), |n| n.to_string()),
                row.threads,
                row.agent_steps_per_s,
                row.peak_rss_mb
                    .map_or_else(|| "-".into(), |m| format!("{m:.1}")),
                notes.join(" "),
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn measure(args: &Args, dir: &Path) -> Result<Vec<Row>, CliError> {
    let cfg = TaskConfig::default();
    let frames_per_decision = cfg.simulation.frames_per_action() as f64;
    let mut rows = Vec::new();

    let rates = repeated(args.repeats, || {
        stock_env_steps_per_s(&IntersectionConfig::default(), args.decisions)
            .map_err(|e| CliError::runtime(e.to_string()))
    })?;
    rows.push(Row::new("intersection-v0", None, 1, &rates).with("steps", json!(args.decisions)));

    for n in [0u32, 4, 8] {
        let rates = repeated(args.repeats, || {
            single_env_decisions_per_s(&cfg, n, args.decisions)
                .map_err(|e| CliError::input(e.to_string()))
        })?;
        rows.push(
            Row::new("task", Some(n), 1, &rates)
                .with("decisions", json!(args.decisions))
                .with(
                    "sim_frames_per_s",
                    json!(rates.best() * frames_per_decision),
                ),
        );
    }

    let batched = by_thread_count(args.repeats, |threads| {
        in_pool(threads, || {
            batched_decisions_per_s(&cfg, args.envs, 4, args.decisions)
        })?
        .map_err(|e| CliError::runtime(e.to_string()))
    })?;
    for (threads, rates) in THREAD_COUNTS.into_iter().zip(&batched) {
        rows.push(
            Row::new("task-batched", Some(4), threads, rates)
                .with("envs", json!(args.envs))
                .with("decisions", json!(args.decisions)),
        );
    }

    // `train`: CPPO's first updates, in its no-traffic stage; `train-traffic`: the PPO₁
    // baseline, which trains on CPPO's stage-3 traffic (0–6 vehicles) from the start, as most
    // of a full CPPO run does.
    for (scenario, method, traffic) in [
        ("train", Method::Cppo, "none (CPPO stage 1)"),
        (
            "train-traffic",
            Method::PpoEps015,
            "0-6 vehicles (CPPO stage 3)",
        ),
    ] {
        let mut runs = (0, 0);
        let trained = by_thread_count(args.repeats, |threads| {
            let (rate, decisions, updates) = train_rate(dir, method, threads, args.train_updates)?;
            runs = (decisions, updates);
            Ok(rate)
        })?;
        let (decisions, updates) = runs;
        for (threads, rates) in THREAD_COUNTS.into_iter().zip(&trained) {
            rows.push(
                Row::new(scenario, None, threads, rates)
                    .with("method", json!(method.name()))
                    .with("traffic", json!(traffic))
                    .with("updates", json!(updates))
                    .with("decisions", json!(decisions))
                    .with("train_seconds", json!(decisions as f64 / rates.best())),
            );
        }
    }

    let mut env = TaskEnv::new(cfg.clone()).expect("default config is valid");
    env.set_vehicle_count(Some(4));
    let rec = record_episode(&mut env, &mut RuleDriver::default(), 3)
        .map_err(|e| CliError::runtime(e.to_string()))?;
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
    rows.push(
        Row::new(
            "render-gif",
            Some(4),
            1,
            &Rates(vec![frames as f64 / gif_s]),
        )
        .with("frames", json!(frames))
        .with("ms_per_frame", json!(gif_s * 1000.0 / frames as f64))
        .with("size_px", json!(RenderOptions::default().width_px)),
    );
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rates_give_the_fastest_run_and_the_median() {
        let odd = Rates(vec![3.0, 9.0, 1.0]);
        assert_eq!((odd.best(), odd.median()), (9.0, 3.0));
        let even = Rates(vec![4.0, 1.0, 2.0, 8.0]);
        assert_eq!((even.best(), even.median()), (8.0, 3.0));
    }

    #[test]
    fn thread_counts_are_interleaved_round_by_round() {
        let mut order = Vec::new();
        let rates = by_thread_count(2, |threads| {
            order.push(threads);
            Ok(order.len() as f64)
        })
        .unwrap();
        assert_eq!(order, [1, 2, 1, 2]);
        assert_eq!(rates[0].0, [1.0, 3.0]);
        assert_eq!(rates[1].0, [2.0, 4.0]);
    }
}
