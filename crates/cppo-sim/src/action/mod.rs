//! highway-env's action types (`envs/common/action.py`) that any highway-env scenario can
//! reuse: which type a config names, and how `ContinuousAction` / `DiscreteAction` (with
//! `dynamical: False`) turn an agent's action into the low-level command of a plain
//! commanded `Vehicle`. `DiscreteMetaAction`'s meta-actions and the `MDPVehicle` that executes
//! them are in [`crate::vehicle::controller`].
//!
//! * [`continuous`]: `ContinuousAction.get_action` and `DiscreteAction`'s action table,
//!   with numpy's float32 arithmetic where highway-env's inputs are float32.

pub mod continuous;

pub use continuous::*;

use serde::{Deserialize, Serialize};

/// `config["action"]["type"]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum ActionKind {
    /// Meta-actions (SLOWER, IDLE, FASTER, LANE_LEFT, LANE_RIGHT) of an `MDPVehicle`.
    #[default]
    DiscreteMetaAction,
    /// Acceleration and / or steering in [−1, 1], mapped to the configured ranges.
    ContinuousAction,
    /// `ContinuousAction` on a grid of `actions_per_axis` values per axis.
    DiscreteAction,
}

impl ActionKind {
    /// highway-env's name of the type.
    pub fn name(self) -> &'static str {
        match self {
            ActionKind::DiscreteMetaAction => "DiscreteMetaAction",
            ActionKind::ContinuousAction => "ContinuousAction",
            ActionKind::DiscreteAction => "DiscreteAction",
        }
    }
}
