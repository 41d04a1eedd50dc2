//! The recorded-episode format of `tests/golden/episodes/` (`highway-env-golden-episode/1`)
//! and its loading: serde types for everything a replay needs, validation with errors that
//! name the file, the field and the expectation, and the conversion of recorded vehicle
//! states into [`Vehicle`]s. The replay and comparison live in [`crate::conformance`].
//!
//! Fields the replay does not need (`meta`, `reset_trace`, rendering keys, ...) are
//! ignored. Lane indices are `[from, to, id]` with node names; in routes the id may be
//! `null` (lane not chosen yet).
//!
//! | file | contents |
//! |---|---|
//! | `schema.rs` | the serde types of the file, one per JSON object |
//! | `validate.rs` | [`EpisodeFile::validate`]: everything the replay relies on |
//! | `vehicle.rs` | [`vehicle_from_state`]: a recorded vehicle state as a [`crate::vehicle::Vehicle`] |

mod schema;
mod validate;
mod vehicle;
mod world;

pub use schema::*;
pub use vehicle::vehicle_from_state;
pub use world::initial_world;

use crate::road::intersection::IntersectionGeometry;
use crate::road::network::{LaneIndex, RoadNetwork, RouteEntry};
use std::path::{Path, PathBuf};

/// The `format` string this module reads.
pub const EPISODE_FORMAT: &str = "highway-env-golden-episode/1";
/// Largest accepted `config.observation.vehicles_count` (highway-env's default is 15; the
/// observation buffer is rows × features).
pub const MAX_OBSERVED_VEHICLES: usize = 1024;
/// Largest accepted frame counter of an initial state (2^53 frames at 15 Hz are 19 million
/// years; anything above is corrupt and would overflow during the replay).
pub const MAX_FRAME_COUNTER: u64 = 1 << 53;

/// Why an episode file cannot be replayed. The message is one line naming the file, the
/// field (as a JSON path) and what was expected.
#[derive(Debug, thiserror::Error)]
pub enum EpisodeError {
    #[error("{path}: cannot read the file: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: field `{field}`: {message}")]
    Parse {
        path: PathBuf,
        field: String,
        message: String,
    },
    #[error("{path}: field `{field}`: expected {expected}")]
    Invalid {
        path: PathBuf,
        field: String,
        expected: String,
    },
}

impl EpisodeError {
    pub(crate) fn invalid(
        path: &Path,
        field: impl Into<String>,
        expected: impl Into<String>,
    ) -> Self {
        EpisodeError::Invalid {
            path: path.to_path_buf(),
            field: field.into(),
            expected: expected.into(),
        }
    }
}

/// Read and parse an episode file; errors name the file and the JSON path of the field.
/// The content is checked by [`EpisodeFile::validate`] before a replay.
pub fn load_episode(path: &Path) -> Result<EpisodeFile, EpisodeError> {
    let text = std::fs::read_to_string(path).map_err(|source| EpisodeError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse_episode(&text, path)
}

/// Parse episode JSON text (`path` is only used in messages).
pub fn parse_episode(text: &str, path: &Path) -> Result<EpisodeFile, EpisodeError> {
    let mut de = serde_json::Deserializer::from_str(text);
    let file: EpisodeFile = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let field = e.path().to_string();
        EpisodeError::Parse {
            path: path.to_path_buf(),
            field: if field.is_empty() || field == "." {
                "<root>".into()
            } else {
                field
            },
            message: e.into_inner().to_string(),
        }
    })?;
    de.end().map_err(|e| EpisodeError::Parse {
        path: path.to_path_buf(),
        field: "<root>".into(),
        message: e.to_string(),
    })?;
    Ok(file)
}

/// The network an episode was recorded on (stock for `lanes_per_direction` 1 or absent).
pub fn build_network(config: &EpisodeConfig, path: &Path) -> Result<RoadNetwork, EpisodeError> {
    let lanes = config.lanes_per_direction.unwrap_or(1);
    let geometry = IntersectionGeometry {
        lanes_per_direction: lanes,
        ..IntersectionGeometry::default()
    };
    geometry
        .build()
        .map_err(|e| EpisodeError::invalid(path, "config.lanes_per_direction", e.to_string()))
}

/// Resolve a recorded lane index against the network.
pub fn lane_of(network: &RoadNetwork, lane: &LaneRef) -> Option<LaneIndex> {
    network.lane_index(&lane.0, &lane.1, lane.2)
}

/// Resolve a recorded route entry (its road must exist; a concrete id must exist on it).
pub fn route_entry_of(network: &RoadNetwork, entry: &RouteRef) -> Option<RouteEntry> {
    let from = network.node_id(&entry.0)?;
    let to = network.node_id(&entry.1)?;
    let count = network.lanes_count(from, to);
    if count == 0 || entry.2.is_some_and(|id| id as usize >= count) {
        return None;
    }
    Some(RouteEntry {
        from,
        to,
        id: entry.2,
    })
}

/// The highway-env actions of `DiscreteMetaAction` with the given axes, by index.
pub fn meta_action_names(lateral: bool, longitudinal: bool) -> &'static [&'static str] {
    match (lateral, longitudinal) {
        (true, true) => &["LANE_LEFT", "IDLE", "LANE_RIGHT", "FASTER", "SLOWER"],
        (false, true) => &["SLOWER", "IDLE", "FASTER"],
        (true, false) => &["LANE_LEFT", "IDLE", "LANE_RIGHT"],
        (false, false) => &[],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vehicle::controller::MetaAction;

    #[test]
    fn action_tables() {
        assert_eq!(meta_action_names(true, true).len(), 5);
        assert_eq!(
            meta_action_names(false, true),
            &["SLOWER", "IDLE", "FASTER"]
        );
        assert_eq!(
            meta_action_names(true, false),
            &["LANE_LEFT", "IDLE", "LANE_RIGHT"]
        );
        assert!(meta_action_names(false, false).is_empty());
        for name in meta_action_names(true, true) {
            assert!(MetaAction::from_name(name).is_some());
        }
    }
}
