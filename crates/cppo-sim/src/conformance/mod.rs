//! Replay of a recorded episode from its initial state and actions, and the comparison
//! with the recording (the conformance check of the simulator against highway-env 1.12.1).
//!
//! The replay rebuilds the network from the config, re-creates every vehicle in road order
//! from `initial_state` alone, sets the regulated road's counter, and plays the recorded
//! actions through the stock `IntersectionEnv.step` logic with
//! [`Quirks::highway_env_1_12`]: time, frames, observation, reward (−5·collision +
//! high speed, arrival override, on-road factor), termination, truncation, info, then the
//! clean-up of leaving vehicles (after observation and reward). Reward, termination and
//! info come from [`highway_env_intersection_reward`], the function the environment
//! [`crate::envs::intersection::IntersectionEnv`] uses. The spawn at the end of a
//! step draws nothing with `spawn_probability = 0`, the only value a replay accepts.
//!
//! The comparison uses the tolerances of `tests/golden/README.md` ([`Tolerances`]).
//! Position error is the larger of |Δx| and |Δy|.
//!
//! | file | contents |
//! |---|---|
//! | `replay.rs` | the rebuild of the initial world and the replay through intersection-v0's step logic; the replayed types |
//! | `compare.rs` | [`Tolerances`], the frame-by-frame comparison, [`ConformanceReport`] |

pub mod compare;
pub mod replay;

pub use compare::{compare, ConformanceReport, Divergence, Tolerances};
pub use replay::{
    available_action_indices, replay, replay_with, ReplayResult, ReplayedFrame, ReplayedInfo,
    ReplayedStep, VehicleSnapshot,
};

pub use crate::episode::initial_world;
use crate::episode::{load_episode, EpisodeError};
use std::path::Path;

/// Load, validate, replay and compare one episode file with the default tolerances.
pub fn check_episode_file(path: &Path) -> Result<ConformanceReport, EpisodeError> {
    let file = load_episode(path)?;
    let replayed = replay(&file, path)?;
    let name = path.file_name().map_or_else(
        || path.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    );
    Ok(compare(&file, &replayed, &name, Tolerances::default()))
}
