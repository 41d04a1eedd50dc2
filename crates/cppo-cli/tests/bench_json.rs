//! `cppo bench --json`: one JSON object per line, every row with the common keys, the rows of
//! the documented scenarios on the documented thread counts.

use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_cppo");

#[test]
fn bench_json_prints_only_json_lines_with_the_common_keys() {
    let out = Command::new(BIN)
        .args([
            "bench",
            "--json",
            "--decisions",
            "200",
            "--train-updates",
            "1",
            "--repeats",
            "2",
        ])
        .output()
        .expect("cppo runs");
    assert!(
        out.status.success(),
        "cppo bench failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8(out.stdout).expect("UTF-8 output");
    let mut seen = Vec::new();
    let mut last_rss = 0.0;
    for line in stdout.lines() {
        let row: serde_json::Value = serde_json::from_str(line)
            .unwrap_or_else(|e| panic!("not a JSON line ({e}): {line:?}"));
        let obj = row
            .as_object()
            .unwrap_or_else(|| panic!("not an object: {line}"));
        for key in [
            "scenario",
            "vehicles",
            "threads",
            "agent_steps_per_s",
            "peak_rss_mb",
            "median_agent_steps_per_s",
            "repeats",
        ] {
            assert!(obj.contains_key(key), "{key} missing from {line}");
        }
        let scenario = obj["scenario"].as_str().expect("scenario is a string");
        let threads = obj["threads"].as_u64().expect("threads is a count");
        let vehicles = obj["vehicles"].as_u64();
        assert!(obj["vehicles"].is_null() || vehicles.is_some(), "{line}");
        let rate = obj["agent_steps_per_s"].as_f64().expect("a rate");
        assert!(rate.is_finite() && rate > 0.0, "{line}");
        // The best of the runs is at least their median; all rows but the GIF are repeated.
        let median = obj["median_agent_steps_per_s"].as_f64().expect("a median");
        assert!(median > 0.0 && median <= rate, "{line}");
        let repeats = if scenario == "render-gif" { 1 } else { 2 };
        assert_eq!(obj["repeats"].as_u64(), Some(repeats), "{line}");
        if cfg!(target_os = "linux") {
            let rss = obj["peak_rss_mb"].as_f64().expect("peak RSS on Linux");
            assert!(rss > 0.0 && rss >= last_rss, "peak RSS went down: {line}");
            last_rss = rss;
        }
        seen.push((scenario.to_owned(), vehicles, threads));
    }
    let want: Vec<(String, Option<u64>, u64)> = [
        ("intersection-v0", None, 1),
        ("task", Some(0), 1),
        ("task", Some(4), 1),
        ("task", Some(8), 1),
        ("task-batched", Some(4), 1),
        ("task-batched", Some(4), 2),
        ("train", None, 1),
        ("train", None, 2),
        ("train-traffic", None, 1),
        ("train-traffic", None, 2),
        ("render-gif", Some(4), 1),
    ]
    .into_iter()
    .map(|(s, v, t)| (s.to_owned(), v, t))
    .collect();
    assert_eq!(seen, want);
}
