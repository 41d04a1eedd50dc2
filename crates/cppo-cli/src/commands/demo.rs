//! The demonstration of a trained policy that `reproduce` adds to its report: an
//! unprotected left turn like the paper's Fig. 3 (the ego starts on the right lane of the
//! south approach, its goal is the left lane of the west exit), as an animated GIF and a
//! one-row figure of four timesteps.

use crate::commands::render::{record, write_outputs};
use crate::episode_render::Decorations;
use cppo_env::config::{Exit, LaneChoice};
use cppo_env::outcome::Outcome;
use cppo_env::record::EpisodeRecording;
use cppo_experiments::evaluation::{policy_task_config, DriverSpec};
use cppo_render::RenderOptions;
use std::path::Path;

/// The paper's Fig. 3 timesteps.
pub const PAPER_SNAPSHOTS: [usize; 4] = [5, 25, 35, 55];
/// Surrounding vehicles in the demonstration.
pub const DEMO_VEHICLES: u32 = 4;
/// Seeds tried, in order, for a successful left turn.
pub const DEMO_SEEDS: u64 = 64;

/// Timesteps to show: the paper's when the episode is long enough, otherwise the same
/// fractions of the episode.
pub fn snapshot_steps(rec: &EpisodeRecording) -> Vec<usize> {
    let n = rec.actions.len();
    if n >= *PAPER_SNAPSHOTS.last().expect("non-empty") {
        return PAPER_SNAPSHOTS.to_vec();
    }
    let mut steps: Vec<usize> = PAPER_SNAPSHOTS
        .iter()
        .map(|&t| ((t * n) / 55).clamp(1, n))
        .collect();
    steps.dedup();
    steps
}

/// Write `demo.gif`, `demo_panels.png` and `demo_panels.svg` into `out_dir` for the policy
/// in `policy_dir`: the first seed whose left turn succeeds (or, if none does, seed 0).
pub fn write_demo(out_dir: &Path, policy_dir: &Path) -> Result<(), String> {
    let mut cfg = policy_task_config(policy_dir).map_err(|e| e.to_string())?;
    cfg.ego.goal_exits = vec![Exit::West];
    cfg.ego.goal_lane = LaneChoice::Fixed(0);
    cfg.ego.start_lane = LaneChoice::Fixed(cfg.scenario.lanes_per_direction as u8 - 1);
    cfg.validate().map_err(|e| e.to_string())?;
    let spec = DriverSpec::Policy(policy_dir.to_path_buf());
    let mut chosen = None;
    for seed in 0..DEMO_SEEDS {
        let (env, rec) =
            record(&spec, &cfg, Some(DEMO_VEHICLES), seed).map_err(|e| e.to_string())?;
        let success = rec.outcome == Outcome::Success;
        if success || chosen.is_none() {
            chosen = Some((env, rec));
        }
        if success {
            break;
        }
    }
    let (env, rec) = chosen.expect("at least one seed is tried");
    let deco = Decorations {
        trails: true,
        overlay: true,
    };
    let opts = RenderOptions {
        show_trails: true,
        ..RenderOptions::default()
    };
    let err = |e: crate::error::CliError| e.to_string();
    write_outputs(&out_dir.join("demo.gif"), &env, &rec, None, &opts, 67, deco).map_err(err)?;
    let steps = snapshot_steps(&rec);
    let panel_opts = RenderOptions {
        show_overlay: false,
        ..opts
    };
    let panels = Decorations {
        trails: true,
        overlay: false,
    };
    for name in ["demo_panels.png", "demo_panels.svg"] {
        write_outputs(
            &out_dir.join(name),
            &env,
            &rec,
            Some(&steps),
            &panel_opts,
            67,
            panels,
        )
        .map_err(err)?;
    }
    Ok(())
}
