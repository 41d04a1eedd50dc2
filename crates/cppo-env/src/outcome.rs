//! How an episode ends.

use serde::{Deserialize, Serialize};

/// The outcome of an episode. Exactly one per finished episode; rates over episodes of the
/// four outcomes sum to 100 %.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Outcome {
    /// The ego reached its goal exit (and goal lane, if required) 25 m into the exit road.
    Success,
    /// The ego collided with another vehicle.
    Collision,
    /// The time limit was reached.
    Timeout,
    /// The ego left the road.
    Offroad,
}

impl Outcome {
    pub const ALL: [Outcome; 4] = [
        Outcome::Success,
        Outcome::Collision,
        Outcome::Timeout,
        Outcome::Offroad,
    ];

    /// Stable numeric code (0 success, 1 collision, 2 time-out, 3 off-road), used in
    /// per-episode statistics buffers.
    pub fn code(self) -> u8 {
        match self {
            Outcome::Success => 0,
            Outcome::Collision => 1,
            Outcome::Timeout => 2,
            Outcome::Offroad => 3,
        }
    }

    pub fn from_code(code: u8) -> Option<Outcome> {
        Outcome::ALL.get(code as usize).copied()
    }

    pub fn name(self) -> &'static str {
        match self {
            Outcome::Success => "success",
            Outcome::Collision => "collision",
            Outcome::Timeout => "timeout",
            Outcome::Offroad => "offroad",
        }
    }
}

impl std::fmt::Display for Outcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}
