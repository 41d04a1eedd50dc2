//! # cppo-sim
//!
//! A fast, number-exact Rust port of the highway-env 1.12.1 unsignalized intersection:
//! road network, kinematic bicycle vehicles, lane-following controllers, IDM/MOBIL traffic
//! with right-of-way regulation, rotated-rectangle collisions, and a world step that
//! receives all the state it touches explicitly.
//!
//! Data flow: [`road`] (lanes, graph) → [`vehicle`] (state and per-vehicle logic) →
//! [`world`] (one simulation frame, one policy step) → [`episode`] (recorded episodes
//! and their replay, the conformance check; [`episode_export`] writes them); [`envs`] holds highway-env's own environments
//! built on them (intersection-v0).

pub mod action;
pub mod conformance;
pub mod envs;
pub mod episode;
pub mod episode_export;
pub mod math;
pub mod numpy_random;
pub mod observation;
pub mod quirks;
pub mod road;
pub mod vehicle;
pub mod world;
