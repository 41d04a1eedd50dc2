//! Shared pieces of the proptest fuzz targets (`tests/fuzz_*.rs` of cppo-sim, cppo-env and
//! cppo-ppo include this file by path): the case count, byte-level edits, and value-level
//! edits of JSON documents.
//!
//! Cases per target: 256 by default (a few seconds in CI); `PROPTEST_CASES=N` runs more.

#![allow(dead_code)]

use proptest::prelude::*;
use proptest::test_runner::TestCaseError;
use serde_json::Value;
use std::panic::{catch_unwind, AssertUnwindSafe};

/// `PROPTEST_CASES`, or `default`.
pub fn cases(default: u32) -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

/// A proptest config with `cases` cases that writes no regression files into the source
/// tree (a failure is reported with its input).
pub fn config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// Runs `f`; a panic or an `Err` fails the case with `what` (the input, shortened).
pub fn no_panic(what: &str, f: impl FnOnce() -> Result<(), String>) -> Result<(), TestCaseError> {
    let shown: String = what.chars().take(4000).collect();
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(())) => Ok(()),
        Ok(Err(msg)) => Err(TestCaseError::fail(format!("{msg}\ninput:\n{shown}"))),
        Err(_) => Err(TestCaseError::fail(format!("panicked on input:\n{shown}"))),
    }
}

/// One byte-level edit: (kind, position, byte).
pub type ByteEdit = (u8, usize, u8);

/// Up to `max` byte edits.
pub fn byte_edits(max: usize) -> impl Strategy<Value = Vec<ByteEdit>> {
    proptest::collection::vec((any::<u8>(), any::<usize>(), any::<u8>()), 1..max)
}

/// Overwrites, flips, inserts, deletes, truncates or duplicates bytes.
pub fn apply_byte_edits(mut bytes: Vec<u8>, edits: &[ByteEdit]) -> Vec<u8> {
    for &(kind, pos, b) in edits {
        let at = if bytes.is_empty() {
            0
        } else {
            pos % bytes.len()
        };
        match kind % 6 {
            0 if !bytes.is_empty() => bytes[at] = b,
            1 if !bytes.is_empty() => bytes[at] ^= 1 << (b % 8),
            2 => bytes.insert(at, b),
            3 if !bytes.is_empty() => {
                bytes.remove(at);
            }
            4 => bytes.truncate(at),
            _ => {
                // Duplicate a chunk somewhere else (repeats keys, brackets, headers).
                let end = (at + 1 + b as usize).min(bytes.len());
                let chunk = bytes[at..end].to_vec();
                let to = pos.wrapping_mul(31) % (bytes.len() + 1);
                bytes.splice(to..to, chunk);
            }
        }
    }
    bytes
}

/// JSON values that break documents: wrong types, extremes, empty containers.
pub fn interesting_json(k: u8) -> Value {
    use serde_json::json;
    match k % 22 {
        0 => Value::Null,
        1 => json!(0),
        2 => json!(-1),
        3 => json!(1),
        4 => json!(255),
        5 => json!(256),
        6 => json!(u64::MAX),
        7 => json!(i64::MIN),
        8 => json!(1e308),
        9 => json!(-1e308),
        10 => json!(5e-324),
        11 => json!(-0.0),
        12 => json!(0.5),
        13 => json!(""),
        14 => json!("x"),
        15 => json!(true),
        16 => json!([]),
        17 => json!({}),
        18 => json!([0, 0, 0]),
        19 => json!([1e308, -1e308]),
        20 => json!(["o0", "ir0", 0]),
        _ => json!(1e15),
    }
}

/// Nodes of a JSON tree.
pub fn count_json_nodes(v: &Value) -> usize {
    1 + match v {
        Value::Object(m) => m.values().map(count_json_nodes).sum(),
        Value::Array(a) => a.iter().map(count_json_nodes).sum(),
        _ => 0,
    }
}

/// Calls `f` on the `target`-th node in pre-order; whether it was found.
pub fn edit_json_node(v: &mut Value, target: &mut usize, f: &mut dyn FnMut(&mut Value)) -> bool {
    if *target == 0 {
        f(v);
        return true;
    }
    *target -= 1;
    match v {
        Value::Object(m) => m.iter_mut().any(|(_, c)| edit_json_node(c, target, f)),
        Value::Array(a) => a.iter_mut().any(|c| edit_json_node(c, target, f)),
        _ => false,
    }
}

/// One value-level edit: (kind, node, value).
pub type TreeEdit = (u8, usize, u8);

/// Up to `max` value-level edits.
pub fn tree_edits(max: usize) -> impl Strategy<Value = Vec<TreeEdit>> {
    proptest::collection::vec((any::<u8>(), any::<usize>(), any::<u8>()), 1..max)
}

/// Replaces values, removes or adds keys, duplicates, truncates or empties arrays, and
/// nudges numbers (so that mutated documents often stay valid enough to go deep).
pub fn apply_json_edits(root: &mut Value, edits: &[TreeEdit]) {
    for &(kind, node, val) in edits {
        let mut target = node % count_json_nodes(root);
        let is_root = target == 0;
        edit_json_node(root, &mut target, &mut |v| match (kind % 6, v) {
            (0, v) if !is_root => *v = interesting_json(val),
            (1, Value::Object(m)) if !m.is_empty() => {
                let key = m.keys().nth(val as usize % m.len()).cloned();
                if let Some(key) = key {
                    m.remove(&key);
                }
            }
            (2, Value::Object(m)) => {
                m.insert(format!("unknown_key_{val}"), interesting_json(val));
            }
            (3, Value::Array(a)) if !a.is_empty() => {
                let x = a[val as usize % a.len()].clone();
                a.push(x);
            }
            (4, Value::Array(a)) if !a.is_empty() => a.truncate(val as usize % a.len()),
            (_, Value::Number(n)) => {
                if let Some(x) = n.as_f64() {
                    let factor = [-1.0, 0.0, 0.5, 2.0, 1e6, 1.0 + 1e-9][val as usize % 6];
                    if let Some(y) = serde_json::Number::from_f64(x * factor) {
                        *n = y;
                    }
                }
            }
            _ => {}
        });
    }
}
