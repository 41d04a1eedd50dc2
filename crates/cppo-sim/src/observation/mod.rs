//! highway-env's observation types (`envs/common/observation.py`), each written into a
//! caller's `&mut [f32]` without allocating once its scratch has grown, so that any
//! highway-env scenario built on [`crate::world::World`] can reuse them.
//!
//! * [`kinematics`]: `KinematicObservation` (`"Kinematics"`), rows of vehicle features.

pub mod kinematics;

pub use kinematics::*;
