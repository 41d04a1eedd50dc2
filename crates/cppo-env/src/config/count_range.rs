//! A count fixed or drawn per episode (`traffic.vehicles`).

use serde::{Deserialize, Serialize};

/// A count that is either fixed or drawn uniformly from an inclusive range per episode.
/// TOML: `vehicles = 3` or `vehicles = { min = 0, max = 6 }`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(
    untagged,
    expecting = "expected a count (e.g. 4) or { min = 0, max = 6 }"
)]
pub enum CountRange {
    Fixed(u32),
    Range { min: u32, max: u32 },
}

impl CountRange {
    pub fn bounds(self) -> (u32, u32) {
        match self {
            CountRange::Fixed(n) => (n, n),
            CountRange::Range { min, max } => (min, max),
        }
    }
}
