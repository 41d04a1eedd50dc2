//! A lane fixed or drawn per episode (`ego.start_lane`, `ego.goal_lane`).

use serde::{Deserialize, Serialize};

/// A lane id that is either fixed or drawn uniformly per episode. TOML: `"random"` or `0`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(untagged, expecting = "expected \"random\" or a lane id (0, 1, ...)")]
pub enum LaneChoice {
    Fixed(u8),
    Random(RandomTag),
}

/// The literal string `"random"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RandomTag {
    Random,
}

impl LaneChoice {
    pub const RANDOM: LaneChoice = LaneChoice::Random(RandomTag::Random);
}
