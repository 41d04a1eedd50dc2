//! The road-network file: JSON, one object per lane, in a schema close to the golden
//! `lanes[]` entries of `tests/golden/unit/lanes*.json`:
//!
//! ```json
//! {"format": "cppo-road-network", "version": 1, "lanes": [
//!   {"index": ["o0", "ir0", 0], "type": "straight", "width": 4.0, "line_types": [1, 2],
//!    "priority": 1, "speed_limit": 10.0, "forbidden": false,
//!    "start": [2.0, 111.0], "end": [2.0, 11.0]},
//!   {"index": ["ir0", "il3", 0], "type": "circular", "width": 4.0, "line_types": [0, 2],
//!    "priority": 1, "speed_limit": 10.0, "forbidden": false,
//!    "center": [11.0, 11.0], "radius": 9.0, "start_phase": 3.141592653589793,
//!    "end_phase": 4.71238898038469, "clockwise": true}
//! ]}
//! ```
//!
//! * Units: metres, radians, m/s. `line_types`: 0 none, 1 striped, 2 continuous,
//!   3 continuous line (left edge, right edge).
//! * Lanes of one road are listed with ids 0, 1, 2, ... in that order (highway-env's
//!   `add_lane` appends); the graph order is re-derived on load, so a file written by
//!   [`RoadNetwork::save`] (graph order) loads back identical, doubles included (floats
//!   are written as the shortest string that round-trips).
//! * Unknown keys are refused. A golden `lanes*.json` (recognised by its
//!   `highway_env_version` header and the absence of `format`) is also accepted: its
//!   derived per-lane fields (`length`, `heading`, `direction`, `direction_lateral`,
//!   `line_type_names`, `samples`, `points`) are ignored, except that `length` must agree
//!   with the geometry.
//! * Every error names the file and the field (`lanes[3] (o0->ir0#1).width`) on one line.
//!   Writes are atomic (`cppo_io::write_atomic`): a temporary file in the same folder,
//!   fsync, rename.

use crate::math::Vec2;
use crate::road::lane::{Lane, LaneGeometry, LineType};
use crate::road::network::{RoadNetwork, MAX_LANES_PER_ROAD, MAX_NODES};
use serde::Serialize;
use serde_json::{Map, Value};
use std::collections::{HashMap, HashSet};
use std::fs;
use std::io;
use std::path::Path;

/// The `format` tag of a network file.
pub const NETWORK_FILE_FORMAT: &str = "cppo-road-network";
/// The schema version this code writes and reads.
pub const NETWORK_FILE_VERSION: u64 = 1;

/// Name used in errors for text that did not come from a file.
const STRING_SOURCE: &str = "<string>";
/// Relative tolerance on a golden file's `length` versus the geometry's.
const GOLDEN_LENGTH_TOLERANCE: f64 = 1e-9;

const TOP_KEYS: &[&str] = &["format", "version", "lanes"];
const COMMON_LANE_KEYS: &[&str] = &[
    "index",
    "type",
    "width",
    "line_types",
    "priority",
    "speed_limit",
    "forbidden",
];
const STRAIGHT_KEYS: &[&str] = &["start", "end"];
const CIRCULAR_KEYS: &[&str] = &["center", "radius", "start_phase", "end_phase", "clockwise"];
/// Derived fields of the golden `lanes[]` entries, ignored on load.
const GOLDEN_EXTRA_KEYS: &[&str] = &[
    "length",
    "heading",
    "direction",
    "direction_lateral",
    "line_type_names",
    "samples",
    "points",
];

/// Why a network file could not be read, parsed or written.
#[derive(Debug, thiserror::Error)]
pub enum NetworkFileError {
    #[error("{file}: cannot read: {source}")]
    Read { file: String, source: io::Error },
    #[error("{file}: cannot write: {source}")]
    Write { file: String, source: io::Error },
    #[error("{file}: invalid JSON{}: {message}", if *.truncated { " (truncated?)" } else { "" })]
    Syntax {
        file: String,
        line: usize,
        column: usize,
        /// The input ended inside a value.
        truncated: bool,
        message: String,
    },
    #[error("{file}: {field}: {message}")]
    Invalid {
        file: String,
        /// Path of the offending field, e.g. `lanes[3] (o0->ir0#1).width`.
        field: String,
        message: String,
    },
}

impl NetworkFileError {
    /// The field path of an [`NetworkFileError::Invalid`] error.
    pub fn field(&self) -> Option<&str> {
        match self {
            NetworkFileError::Invalid { field, .. } => Some(field),
            _ => None,
        }
    }
}

/// A field-level problem, before the file name is attached.
struct FieldError {
    field: String,
    message: String,
}

fn field_error(field: impl Into<String>, message: impl Into<String>) -> FieldError {
    FieldError {
        field: field.into(),
        message: message.into(),
    }
}

impl FieldError {
    fn in_file(self, file: &str) -> NetworkFileError {
        NetworkFileError::Invalid {
            file: file.to_owned(),
            field: self.field,
            message: self.message,
        }
    }
}

impl RoadNetwork {
    /// The network as a network file (see the module docs), lanes in graph order.
    pub fn to_json_string(&self) -> String {
        let mut out = String::new();
        out.push_str(&format!(
            "{{\"format\": \"{NETWORK_FILE_FORMAT}\", \"version\": {NETWORK_FILE_VERSION}, \"lanes\": ["
        ));
        for (k, (index, lane)) in self.lanes().enumerate() {
            let record = lane_to_json(
                self.node_name(index.from),
                self.node_name(index.to),
                index.id,
                lane,
            );
            out.push_str(if k == 0 { "\n  " } else { ",\n  " });
            out.push_str(&record);
        }
        out.push_str("\n]}\n");
        out
    }

    /// Parses a network file's text (errors name the source `<string>`).
    pub fn from_json_str(text: &str) -> Result<RoadNetwork, NetworkFileError> {
        parse_network(text, STRING_SOURCE)
    }

    /// Writes the network atomically. Refuses a network that would not load back.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<(), NetworkFileError> {
        let path = path.as_ref();
        let file = path.display().to_string();
        self.check_lanes().map_err(|e| e.in_file(&file))?;
        cppo_io::write_atomic(path, self.to_json_string().as_bytes())
            .map_err(|source| NetworkFileError::Write { file, source })
    }

    /// Reads a network file, or a golden `lanes*.json`.
    pub fn load(path: impl AsRef<Path>) -> Result<RoadNetwork, NetworkFileError> {
        let path = path.as_ref();
        let file = path.display().to_string();
        let text = fs::read_to_string(path).map_err(|source| NetworkFileError::Read {
            file: file.clone(),
            source,
        })?;
        parse_network(&text, &file)
    }

    /// The checks `load` applies to every lane, on a network built in code.
    fn check_lanes(&self) -> Result<(), FieldError> {
        if self.lane_count_total() == 0 {
            return Err(field_error("lanes", "the network has no lanes"));
        }
        for (k, (index, lane)) in self.lanes().enumerate() {
            let at = format!("lanes[{k}] ({})", self.describe_lane_index(index));
            check_lane(lane, &at)?;
        }
        Ok(())
    }
}

/// A lane as written, fields in schema order.
#[derive(Serialize)]
struct LaneRecord<'a> {
    index: (&'a str, &'a str, u8),
    #[serde(rename = "type")]
    kind: &'static str,
    width: f64,
    line_types: [u8; 2],
    priority: i32,
    speed_limit: f64,
    forbidden: bool,
    #[serde(flatten)]
    shape: ShapeRecord,
}

#[derive(Serialize)]
#[serde(untagged)]
enum ShapeRecord {
    Straight {
        start: [f64; 2],
        end: [f64; 2],
    },
    Circular {
        center: [f64; 2],
        radius: f64,
        start_phase: f64,
        end_phase: f64,
        clockwise: bool,
    },
}

fn lane_to_json(from: &str, to: &str, id: u8, lane: &Lane) -> String {
    let (kind, shape) = match lane.geometry {
        LaneGeometry::Straight { start, end } => (
            "straight",
            ShapeRecord::Straight {
                start: start.into(),
                end: end.into(),
            },
        ),
        LaneGeometry::Circular {
            center,
            radius,
            start_phase,
            end_phase,
            clockwise,
        } => (
            "circular",
            ShapeRecord::Circular {
                center: center.into(),
                radius,
                start_phase,
                end_phase,
                clockwise,
            },
        ),
    };
    let record = LaneRecord {
        index: (from, to, id),
        kind,
        width: lane.width_m,
        line_types: [lane.line_types[0].code(), lane.line_types[1].code()],
        priority: lane.priority,
        speed_limit: lane.speed_limit_mps,
        forbidden: lane.forbidden,
        shape,
    };
    // Only strings, integers, booleans and floats: serialisation cannot fail (a
    // non-finite float would be written as null, which `save` refuses beforehand).
    serde_json::to_string(&record).expect("lane record serialises")
}

fn parse_network(text: &str, file: &str) -> Result<RoadNetwork, NetworkFileError> {
    let root: Value = serde_json::from_str(text).map_err(|e| NetworkFileError::Syntax {
        file: file.to_owned(),
        line: e.line(),
        column: e.column(),
        truncated: e.is_eof(),
        message: e.to_string(),
    })?;
    network_from_value(&root).map_err(|e| e.in_file(file))
}

fn network_from_value(root: &Value) -> Result<RoadNetwork, FieldError> {
    let Value::Object(top) = root else {
        return Err(field_error(
            "(top level)",
            format!("expected an object, got {}", kind(root)),
        ));
    };
    let golden = !top.contains_key("format") && top.contains_key("highway_env_version");
    if !golden {
        check_keys(top, "(top level)", &[TOP_KEYS])?;
        match top.get("format") {
            Some(Value::String(s)) if s == NETWORK_FILE_FORMAT => {}
            Some(other) => {
                return Err(field_error(
                    "format",
                    format!("expected \"{NETWORK_FILE_FORMAT}\", got {}", short(other)),
                ))
            }
            None => {
                return Err(field_error(
                    "format",
                    format!("missing (expected \"{NETWORK_FILE_FORMAT}\")"),
                ))
            }
        }
        match top.get("version") {
            Some(v) if v.as_u64() == Some(NETWORK_FILE_VERSION) => {}
            Some(other) => {
                return Err(field_error(
                    "version",
                    format!("expected {NETWORK_FILE_VERSION}, got {}", short(other)),
                ))
            }
            None => return Err(field_error("version", "missing")),
        }
    }
    let lanes = match top.get("lanes") {
        Some(Value::Array(lanes)) => lanes,
        Some(other) => {
            return Err(field_error(
                "lanes",
                format!("expected an array, got {}", kind(other)),
            ))
        }
        None => return Err(field_error("lanes", "missing")),
    };
    if lanes.is_empty() {
        return Err(field_error("lanes", "the network has no lanes"));
    }

    let mut net = RoadNetwork::new();
    let mut road_sizes: HashMap<(&str, &str), usize> = HashMap::new();
    let mut names: HashSet<&str> = HashSet::new();
    for (k, record) in lanes.iter().enumerate() {
        let at = format!("lanes[{k}]");
        let Value::Object(m) = record else {
            return Err(field_error(
                at,
                format!("expected an object, got {}", kind(record)),
            ));
        };
        let (from, to, id) = parse_index(m.get("index"), &at)?;
        let at = format!("{at} ({from}->{to}#{id})");
        let count = road_sizes.entry((from, to)).or_insert(0);
        if (id as usize) < *count {
            return Err(field_error(format!("{at}.index"), "duplicate lane index"));
        }
        if id as usize != *count {
            return Err(field_error(
                format!("{at}.index"),
                format!(
                    "lane ids of a road must be 0, 1, 2, ... in file order: expected id {count}, got {id}"
                ),
            ));
        }
        if *count >= MAX_LANES_PER_ROAD {
            return Err(field_error(
                format!("{at}.index"),
                "more than 256 lanes on one road",
            ));
        }
        *count += 1;
        names.insert(from);
        names.insert(to);
        if names.len() > MAX_NODES {
            return Err(field_error(
                format!("{at}.index"),
                format!("more than {MAX_NODES} nodes"),
            ));
        }
        let lane = parse_lane(m, &at, golden)?;
        net.add_lane(from, to, lane);
    }
    Ok(net)
}

fn parse_index<'a>(
    value: Option<&'a Value>,
    at: &str,
) -> Result<(&'a str, &'a str, u8), FieldError> {
    let field = format!("{at}.index");
    let expected = "expected [from, to, id] (two non-empty strings and an integer 0-255)";
    let Some(Value::Array(parts)) = value else {
        return Err(field_error(
            field,
            format!("{expected}, got {}", value.map_or("nothing".into(), short)),
        ));
    };
    match parts.as_slice() {
        [Value::String(from), Value::String(to), id] if !from.is_empty() && !to.is_empty() => {
            match id.as_u64() {
                Some(id) if id <= u8::MAX as u64 => Ok((from, to, id as u8)),
                _ => Err(field_error(
                    field,
                    format!("{expected}, got id {}", short(id)),
                )),
            }
        }
        _ => Err(field_error(
            field,
            format!("{expected}, got {}", short(value.unwrap())),
        )),
    }
}

fn parse_lane(m: &Map<String, Value>, at: &str, golden: bool) -> Result<Lane, FieldError> {
    let kind_name = match m.get("type") {
        Some(Value::String(s)) if s == "straight" || s == "circular" => s.as_str(),
        Some(other) => {
            return Err(field_error(
                format!("{at}.type"),
                format!(
                    "expected \"straight\" or \"circular\", got {}",
                    short(other)
                ),
            ))
        }
        None => return Err(field_error(format!("{at}.type"), "missing")),
    };
    let specific = if kind_name == "straight" {
        STRAIGHT_KEYS
    } else {
        CIRCULAR_KEYS
    };
    let extra: &[&str] = if golden { GOLDEN_EXTRA_KEYS } else { &[] };
    check_keys(m, at, &[COMMON_LANE_KEYS, specific, extra])?;

    let width = number(m, at, "width")?;
    let line_types = parse_line_types(m, at)?;
    let priority = {
        let v = get(m, at, "priority")?;
        match v.as_i64() {
            Some(p) if i32::try_from(p).is_ok() => p as i32,
            _ => {
                return Err(field_error(
                    format!("{at}.priority"),
                    format!("expected an integer, got {}", short(v)),
                ))
            }
        }
    };
    let speed_limit = number(m, at, "speed_limit")?;
    let forbidden = boolean(m, at, "forbidden")?;
    let lane = if kind_name == "straight" {
        let start = point(m, at, "start")?;
        let end = point(m, at, "end")?;
        Lane::straight(start, end, width, line_types)
    } else {
        let center = point(m, at, "center")?;
        let radius = number(m, at, "radius")?;
        let start_phase = number(m, at, "start_phase")?;
        let end_phase = number(m, at, "end_phase")?;
        let clockwise = boolean(m, at, "clockwise")?;
        Lane::circular(
            center,
            radius,
            start_phase,
            end_phase,
            clockwise,
            width,
            line_types,
        )
    }
    .with_priority(priority)
    .with_speed_limit(speed_limit)
    .with_forbidden(forbidden);
    check_lane(&lane, at)?;
    if golden {
        if let Some(v) = m.get("length") {
            let stated = v.as_f64().ok_or_else(|| {
                field_error(
                    format!("{at}.length"),
                    format!("expected a number, got {}", short(v)),
                )
            })?;
            let diff = (stated - lane.length_m).abs();
            if diff > GOLDEN_LENGTH_TOLERANCE * (1.0 + stated.abs()) {
                return Err(field_error(
                    format!("{at}.length"),
                    format!("{stated} disagrees with the geometry's {}", lane.length_m),
                ));
            }
        }
    }
    Ok(lane)
}

/// Checks a lane's values: finite, positive width, radius and length.
fn check_lane(lane: &Lane, at: &str) -> Result<(), FieldError> {
    let positive = |name: &str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(field_error(
                format!("{at}.{name}"),
                format!("expected a finite number > 0, got {v}"),
            ))
        }
    };
    let finite_point = |name: &str, p: Vec2| {
        if p.is_finite() {
            Ok(())
        } else {
            Err(field_error(
                format!("{at}.{name}"),
                format!("expected finite coordinates, got [{}, {}]", p.x, p.y),
            ))
        }
    };
    positive("width", lane.width_m)?;
    positive("speed_limit", lane.speed_limit_mps)?;
    match lane.geometry {
        LaneGeometry::Straight { start, end } => {
            finite_point("start", start)?;
            finite_point("end", end)?;
            if !(lane.length_m > 0.0 && lane.length_m.is_finite()) {
                return Err(field_error(
                    format!("{at}.end"),
                    format!(
                        "zero-length lane: end equals start ({}, {})",
                        start.x, start.y
                    ),
                ));
            }
        }
        LaneGeometry::Circular {
            center,
            radius,
            start_phase,
            end_phase,
            clockwise,
        } => {
            finite_point("center", center)?;
            positive("radius", radius)?;
            for (name, v) in [("start_phase", start_phase), ("end_phase", end_phase)] {
                if !v.is_finite() {
                    return Err(field_error(
                        format!("{at}.{name}"),
                        format!("expected a finite number, got {v}"),
                    ));
                }
            }
            if !(lane.length_m > 0.0 && lane.length_m.is_finite()) {
                let wanted = if clockwise { "above" } else { "below" };
                return Err(field_error(
                    format!("{at}.end_phase"),
                    format!(
                        "the arc has length {} m: with clockwise = {clockwise}, end_phase must be {wanted} start_phase",
                        lane.length_m
                    ),
                ));
            }
        }
    }
    Ok(())
}

fn check_keys(m: &Map<String, Value>, at: &str, allowed: &[&[&str]]) -> Result<(), FieldError> {
    for key in m.keys() {
        if !allowed.iter().any(|set| set.contains(&key.as_str())) {
            let expected: Vec<&str> = allowed.iter().flat_map(|s| s.iter().copied()).collect();
            return Err(field_error(
                format!("{at}.{key}"),
                format!("unknown field (expected one of: {})", expected.join(", ")),
            ));
        }
    }
    Ok(())
}

fn get<'a>(m: &'a Map<String, Value>, at: &str, name: &str) -> Result<&'a Value, FieldError> {
    m.get(name)
        .ok_or_else(|| field_error(format!("{at}.{name}"), "missing"))
}

fn number(m: &Map<String, Value>, at: &str, name: &str) -> Result<f64, FieldError> {
    let v = get(m, at, name)?;
    match v.as_f64() {
        Some(x) if x.is_finite() => Ok(x),
        _ => Err(field_error(
            format!("{at}.{name}"),
            format!("expected a finite number, got {}", short(v)),
        )),
    }
}

fn boolean(m: &Map<String, Value>, at: &str, name: &str) -> Result<bool, FieldError> {
    let v = get(m, at, name)?;
    v.as_bool().ok_or_else(|| {
        field_error(
            format!("{at}.{name}"),
            format!("expected true or false, got {}", short(v)),
        )
    })
}

fn point(m: &Map<String, Value>, at: &str, name: &str) -> Result<Vec2, FieldError> {
    let v = get(m, at, name)?;
    if let Value::Array(xy) = v {
        if let [x, y] = xy.as_slice() {
            if let (Some(x), Some(y)) = (x.as_f64(), y.as_f64()) {
                if x.is_finite() && y.is_finite() {
                    return Ok(Vec2::new(x, y));
                }
            }
        }
    }
    Err(field_error(
        format!("{at}.{name}"),
        format!("expected [x, y] (two finite numbers), got {}", short(v)),
    ))
}

fn parse_line_types(m: &Map<String, Value>, at: &str) -> Result<[LineType; 2], FieldError> {
    let v = get(m, at, "line_types")?;
    let code = |x: &Value| {
        x.as_u64()
            .and_then(|c| u8::try_from(c).ok())
            .and_then(LineType::from_code)
    };
    if let Value::Array(codes) = v {
        if let [a, b] = codes.as_slice() {
            if let (Some(a), Some(b)) = (code(a), code(b)) {
                return Ok([a, b]);
            }
        }
    }
    Err(field_error(
        format!("{at}.line_types"),
        format!(
            "expected two integer codes 0-3 (none, striped, continuous, continuous_line), got {}",
            short(v)
        ),
    ))
}

fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

/// A value for an error message, cut to a readable length.
fn short(v: &Value) -> String {
    const MAX_CHARS: usize = 60;
    let text = v.to_string();
    if text.chars().count() <= MAX_CHARS {
        text
    } else {
        format!(
            "{}... ({})",
            text.chars().take(MAX_CHARS).collect::<String>(),
            kind(v)
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_is_exact() {
        for n in [1, 2] {
            let net = RoadNetwork::intersection(n);
            let text = net.to_json_string();
            let back = RoadNetwork::from_json_str(&text).unwrap();
            assert!(back == net);
            assert_eq!(back.to_json_string(), text);
        }
    }

    #[test]
    fn errors_are_one_line_and_name_the_field() {
        let text = RoadNetwork::intersection(1).to_json_string().replacen(
            "\"width\":4.0",
            "\"width\":0.0",
            1,
        );
        let err = RoadNetwork::from_json_str(&text).unwrap_err();
        let msg = err.to_string();
        assert!(!msg.contains('\n'), "{msg}");
        assert!(
            msg.starts_with("<string>: lanes[0] (o0->ir0#0).width: "),
            "{msg}"
        );
    }
}
