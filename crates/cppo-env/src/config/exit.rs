//! The exits of the intersection the ego's goal is drawn from (`ego.goal_exits`).

use serde::{Deserialize, Serialize};

/// An exit arm of the intersection, as seen from the ego on the south approach.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Exit {
    /// Arm 1 (x < 0): a left turn for the ego.
    West,
    /// Arm 2 (y < 0): straight on.
    North,
    /// Arm 3 (x > 0): a right turn.
    East,
}

impl Exit {
    pub const ALL: [Exit; 3] = [Exit::West, Exit::North, Exit::East];

    /// highway-env arm number (0 south, 1 west, 2 north, 3 east).
    pub fn arm(self) -> u8 {
        match self {
            Exit::West => 1,
            Exit::North => 2,
            Exit::East => 3,
        }
    }

    pub fn from_arm(arm: u8) -> Option<Exit> {
        match arm {
            1 => Some(Exit::West),
            2 => Some(Exit::North),
            3 => Some(Exit::East),
            _ => None,
        }
    }

    /// Position in [`Exit::ALL`] (used by the one-hot goal features).
    pub fn ordinal(self) -> usize {
        self.arm() as usize - 1
    }
}
