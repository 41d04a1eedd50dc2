//! # cppo-env
//!
//! The learning environment of the CPPO paper on top of `cppo-sim`: the ego starts on the
//! south approach of the two-lane intersection and must reach a goal lane of the west,
//! north or east exit through IDM/MOBIL traffic.
//!
//! Data flow: [`config`] → scenario spawning → world step (cppo-sim) → observation /
//! [`reward`] / [`outcome`] → batched environments.

pub mod batch_group;
pub mod batched;
pub mod config;
pub mod driver;
pub mod env;
pub mod episode_stats;
pub mod evaluate;
pub mod export;
pub mod multi_agent;
pub mod observation;
pub mod outcome;
pub mod record;
pub mod reward;
mod scenario_world;
pub mod seeding;
mod slot;
pub mod spawn;
pub mod throughput;
mod wrecks;
