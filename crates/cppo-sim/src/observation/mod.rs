//! highway-env's observation types (`envs/common/observation.py`), each written into a
//! caller's `&mut [f32]` without allocating once its scratch has grown, so that any
//! highway-env scenario built on [`crate::world::World`] can reuse them.
//!
//! * [`kinematics`]: `KinematicObservation` (`"Kinematics"`), rows of vehicle features.
//! * [`occupancy_grid`]: `OccupancyGridObservation` (`"OccupancyGrid"`), vehicle features
//!   and the road on a grid of cells around the observer.
//! * [`time_to_collision`]: `TimeToCollisionObservation` (`"TimeToCollision"`), predicted
//!   collisions per ego speed, lane and time step.
//! * [`lidar`]: `LidarObservation` (`"LidarObservation"`), distance and relative speed of
//!   the nearest obstacle per angular sector.

pub mod kinematics;
pub mod lidar;
pub mod occupancy_grid;
#[cfg(test)]
mod test_scene;
pub mod time_to_collision;

pub use kinematics::*;

use serde::{Deserialize, Serialize};

/// `config["observation"]["type"]`: highway-env's observation types of one controlled
/// vehicle that this crate computes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum ObservationKind {
    /// Rows of vehicle features (`KinematicObservation`).
    #[default]
    Kinematics,
    /// Vehicle features and the road on a grid around the observer.
    OccupancyGrid,
    /// Time-to-collision per ego speed, lane and time step.
    TimeToCollision,
    /// Distance and closing speed per angular sector.
    LidarObservation,
}

impl ObservationKind {
    /// highway-env's name of the type.
    pub fn name(self) -> &'static str {
        match self {
            ObservationKind::Kinematics => "Kinematics",
            ObservationKind::OccupancyGrid => "OccupancyGrid",
            ObservationKind::TimeToCollision => "TimeToCollision",
            ObservationKind::LidarObservation => "LidarObservation",
        }
    }
}
