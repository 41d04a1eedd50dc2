//! The road-network file: exact round trips through disk, atomic writes, and one test per
//! class of bad file (each must give a one-line error naming the file and the field).

use cppo_sim::road::file::NetworkFileError;
use cppo_sim::road::network::RoadNetwork;
use serde_json::{json, Value};
use std::f64::consts::FRAC_PI_2;
use std::path::PathBuf;

/// A fresh folder under the system temp dir, removed when dropped.
struct TempDir(PathBuf);

impl TempDir {
    fn new(tag: &str) -> Self {
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap()
            .as_nanos();
        let dir =
            std::env::temp_dir().join(format!("cppo-netfile-{tag}-{}-{nanos}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        TempDir(dir)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn straight_lane(from: &str, to: &str, id: u64) -> Value {
    json!({
        "index": [from, to, id], "type": "straight", "width": 4.0, "line_types": [1, 2],
        "priority": 1, "speed_limit": 10.0, "forbidden": false,
        "start": [0.0, 4.0 * id as f64], "end": [100.0, 4.0 * id as f64]
    })
}

fn circular_lane() -> Value {
    json!({
        "index": ["b", "c", 0], "type": "circular", "width": 4.0, "line_types": [0, 2],
        "priority": 0, "speed_limit": 10.0, "forbidden": false,
        "center": [100.0, 9.0], "radius": 9.0, "start_phase": -FRAC_PI_2,
        "end_phase": 0.0, "clockwise": true
    })
}

fn file_with(lanes: Vec<Value>) -> Value {
    json!({"format": "cppo-road-network", "version": 1, "lanes": lanes})
}

fn valid() -> Value {
    file_with(vec![
        straight_lane("a", "b", 0),
        straight_lane("a", "b", 1),
        circular_lane(),
    ])
}

/// Loads `text` from a file and returns the error, checking it is one line naming the file.
fn load_error(text: &str) -> (String, NetworkFileError) {
    let dir = TempDir::new("bad");
    let path = dir.0.join("bad.json");
    std::fs::write(&path, text).unwrap();
    let err = RoadNetwork::load(&path).expect_err("bad file must be refused");
    let msg = err.to_string();
    assert!(!msg.contains('\n'), "multi-line error: {msg}");
    assert!(
        msg.starts_with(&path.display().to_string()),
        "error does not name the file: {msg}"
    );
    // The same text from a string gives the same error, under `<string>`.
    let from_str = RoadNetwork::from_json_str(text).expect_err("bad text must be refused");
    assert!(from_str.to_string().starts_with("<string>: "), "{from_str}");
    (msg, err)
}

fn assert_field_error(value: &Value, field: &str, message_part: &str) {
    let (msg, err) = load_error(&value.to_string());
    assert_eq!(err.field(), Some(field), "{msg}");
    assert!(
        msg.contains(message_part),
        "expected {message_part:?} in: {msg}"
    );
}

fn with_lane_field(field: &str, v: Value) -> Value {
    let mut f = valid();
    f["lanes"][2][field] = v;
    f
}

#[test]
fn the_valid_example_loads() {
    let net = RoadNetwork::from_json_str(&valid().to_string()).unwrap();
    assert_eq!(net.lane_count_total(), 3);
    assert_eq!(net.lane_index("a", "b", 1).map(|k| k.id), Some(1));
    assert!(net.lane(net.lane_index("b", "c", 0).unwrap()).is_circular());
}

#[test]
fn saved_networks_load_back_identical() {
    let dir = TempDir::new("roundtrip");
    for n in [1, 2, 3] {
        let net = RoadNetwork::intersection(n);
        let path = dir.0.join(format!("net{n}.json"));
        net.save(&path).unwrap();
        let back = RoadNetwork::load(&path).unwrap();
        assert!(back == net, "N = {n}");
        for ((ka, la), (kb, lb)) in back.lanes().zip(net.lanes()) {
            assert_eq!(back.node_name(ka.from), net.node_name(kb.from));
            assert_eq!(la, lb);
        }
        assert_eq!(back.to_json_string(), net.to_json_string());
    }
    // Overwriting replaces the file and leaves no temporary file behind.
    let path = dir.0.join("net1.json");
    RoadNetwork::intersection(2).save(&path).unwrap();
    assert_eq!(RoadNetwork::load(&path).unwrap().lane_count_total(), 32);
    let names: Vec<String> = std::fs::read_dir(&dir.0)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), 3, "stray files: {names:?}");
}

#[test]
fn save_into_a_missing_folder_is_a_write_error() {
    let dir = TempDir::new("missing");
    let path = dir.0.join("no/such/folder/net.json");
    let err = RoadNetwork::intersection(1).save(&path).unwrap_err();
    assert!(matches!(err, NetworkFileError::Write { .. }), "{err}");
    assert!(err.to_string().contains("cannot write"), "{err}");
}

#[test]
fn save_refuses_a_network_that_would_not_load() {
    let dir = TempDir::new("empty");
    let err = RoadNetwork::new().save(dir.0.join("net.json")).unwrap_err();
    assert_eq!(err.field(), Some("lanes"), "{err}");
}

#[test]
fn missing_file_is_a_read_error() {
    let err = RoadNetwork::load("/nonexistent/cppo/net.json").unwrap_err();
    assert!(matches!(err, NetworkFileError::Read { .. }), "{err}");
    assert!(
        err.to_string()
            .starts_with("/nonexistent/cppo/net.json: cannot read"),
        "{err}"
    );
}

#[test]
fn truncated_json_is_refused() {
    let text = valid().to_string();
    let (msg, err) = load_error(&text[..text.len() / 2]);
    assert!(
        matches!(
            err,
            NetworkFileError::Syntax {
                truncated: true,
                ..
            }
        ),
        "{msg}"
    );
    assert!(msg.contains("truncated"), "{msg}");
    let (msg, _) = load_error("");
    assert!(msg.contains("invalid JSON"), "{msg}");
}

#[test]
fn malformed_json_is_refused_with_its_position() {
    let (msg, err) = load_error("{\"format\": \"cppo-road-network\",\n \"version\": 1, lanes: []}");
    match err {
        NetworkFileError::Syntax {
            line, truncated, ..
        } => {
            assert_eq!(line, 2, "{msg}");
            assert!(!truncated);
        }
        other => panic!("expected a syntax error, got {other}"),
    }
}

#[test]
fn non_finite_numbers_are_refused() {
    // JSON has no NaN or Inf; an overflowing literal is the way one gets in.
    let text = valid()
        .to_string()
        .replacen("\"radius\":9.0", "\"radius\":1e999", 1);
    let (msg, _) = load_error(&text);
    assert!(msg.contains("out of range"), "{msg}");
    assert_field_error(
        &with_lane_field("radius", json!("NaN")),
        "lanes[2] (b->c#0).radius",
        "finite number",
    );
    assert_field_error(
        &with_lane_field("center", json!([1.0, null])),
        "lanes[2] (b->c#0).center",
        "finite",
    );
}

#[test]
fn non_positive_width_is_refused() {
    assert_field_error(
        &with_lane_field("width", json!(0.0)),
        "lanes[2] (b->c#0).width",
        "> 0",
    );
    assert_field_error(
        &with_lane_field("width", json!(-4)),
        "lanes[2] (b->c#0).width",
        "> 0",
    );
}

#[test]
fn non_positive_radius_is_refused() {
    assert_field_error(
        &with_lane_field("radius", json!(0.0)),
        "lanes[2] (b->c#0).radius",
        "> 0",
    );
    assert_field_error(
        &with_lane_field("radius", json!(-9.0)),
        "lanes[2] (b->c#0).radius",
        "> 0",
    );
}

#[test]
fn non_positive_speed_limit_is_refused() {
    assert_field_error(
        &with_lane_field("speed_limit", json!(0.0)),
        "lanes[2] (b->c#0).speed_limit",
        "> 0",
    );
}

#[test]
fn zero_length_lanes_are_refused() {
    let mut f = valid();
    f["lanes"][0]["end"] = json!([0.0, 0.0]);
    assert_field_error(&f, "lanes[0] (a->b#0).end", "zero-length");
    assert_field_error(
        &with_lane_field("end_phase", json!(-FRAC_PI_2)),
        "lanes[2] (b->c#0).end_phase",
        "length 0",
    );
    // An arc running against its direction flag has negative length.
    assert_field_error(
        &with_lane_field("clockwise", json!(false)),
        "lanes[2] (b->c#0).end_phase",
        "below start_phase",
    );
}

#[test]
fn lane_ids_must_be_contiguous_per_road() {
    let f = file_with(vec![straight_lane("a", "b", 0), straight_lane("a", "b", 2)]);
    assert_field_error(&f, "lanes[1] (a->b#2).index", "expected id 1");
    let f = file_with(vec![straight_lane("a", "b", 1)]);
    assert_field_error(&f, "lanes[0] (a->b#1).index", "expected id 0");
}

#[test]
fn duplicate_indices_are_refused() {
    let f = file_with(vec![
        straight_lane("a", "b", 0),
        straight_lane("x", "y", 0),
        straight_lane("a", "b", 0),
    ]);
    assert_field_error(&f, "lanes[2] (a->b#0).index", "duplicate");
}

#[test]
fn wrong_types_are_refused() {
    assert_field_error(
        &with_lane_field("priority", json!(1.5)),
        "lanes[2] (b->c#0).priority",
        "integer",
    );
    assert_field_error(
        &with_lane_field("clockwise", json!(1)),
        "lanes[2] (b->c#0).clockwise",
        "true or false",
    );
    assert_field_error(
        &with_lane_field("line_types", json!([0, 7])),
        "lanes[2] (b->c#0).line_types",
        "0-3",
    );
    assert_field_error(
        &with_lane_field("line_types", json!([0])),
        "lanes[2] (b->c#0).line_types",
        "two",
    );
    assert_field_error(
        &with_lane_field("type", json!("spiral")),
        "lanes[2] (b->c#0).type",
        "straight",
    );
    assert_field_error(
        &with_lane_field("index", json!(["b", "c"])),
        "lanes[2].index",
        "[from, to, id]",
    );
    assert_field_error(
        &with_lane_field("index", json!(["b", "c", -1])),
        "lanes[2].index",
        "got id -1",
    );
    assert_field_error(
        &with_lane_field("index", json!(["", "c", 0])),
        "lanes[2].index",
        "non-empty",
    );
    let mut f = valid();
    f["lanes"] = json!({"a": 1});
    assert_field_error(&f, "lanes", "array");
    f["lanes"] = json!([]);
    assert_field_error(&f, "lanes", "no lanes");
    f["lanes"] = json!([3]);
    assert_field_error(&f, "lanes[0]", "object");
    assert_field_error(&json!([1, 2]), "(top level)", "object");
}

#[test]
fn missing_fields_are_refused() {
    let mut f = valid();
    f["lanes"][2].as_object_mut().unwrap().remove("radius");
    assert_field_error(&f, "lanes[2] (b->c#0).radius", "missing");
    let mut f = valid();
    f.as_object_mut().unwrap().remove("version");
    assert_field_error(&f, "version", "missing");
    let mut f = valid();
    f.as_object_mut().unwrap().remove("format");
    assert_field_error(&f, "format", "missing");
}

#[test]
fn unknown_keys_are_refused_in_our_format() {
    assert_field_error(
        &with_lane_field("samples", json!([])),
        "lanes[2] (b->c#0).samples",
        "unknown field",
    );
    // A straight-lane field on an arc is unknown too.
    assert_field_error(
        &with_lane_field("start", json!([0.0, 0.0])),
        "lanes[2] (b->c#0).start",
        "unknown field",
    );
    let mut f = valid();
    f["comment"] = json!("hi");
    assert_field_error(&f, "(top level).comment", "unknown field");
}

#[test]
fn wrong_format_or_version_is_refused() {
    let mut f = valid();
    f["format"] = json!("something-else");
    assert_field_error(&f, "format", "cppo-road-network");
    let mut f = valid();
    f["version"] = json!(2);
    assert_field_error(&f, "version", "expected 1");
}

#[test]
fn golden_style_files_ignore_derived_fields_but_check_length() {
    let mut f = valid();
    let top = f.as_object_mut().unwrap();
    top.remove("format");
    top.remove("version");
    top.insert("highway_env_version".into(), json!("1.12.1"));
    f["lanes"][0]["samples"] = json!([{"s": 0.0}]);
    f["lanes"][0]["length"] = json!(100.0);
    assert!(RoadNetwork::from_json_str(&f.to_string()).is_ok());
    f["lanes"][0]["length"] = json!(99.0);
    assert_field_error(&f, "lanes[0] (a->b#0).length", "disagrees");
    f["lanes"][0]["length"] = json!(100.0);
    f["lanes"][0]["colour"] = json!("red");
    assert_field_error(&f, "lanes[0] (a->b#0).colour", "unknown field");
}
