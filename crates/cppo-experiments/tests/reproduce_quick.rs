//! End to end: `reproduce` with the quick budgets into a temporary directory writes every
//! output file, and `results.json` has exactly the schema of the issue.

use cppo_experiments::evaluation::{evaluate_driver, DriverSpec};
use cppo_experiments::reproduce::{built_in_methods, reproduce, ReproduceConfig, ReproduceOptions};
use serde_json::Value;

#[test]
fn quick_reproduction_writes_every_output_with_the_results_schema() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("repro");
    let mut cfg = ReproduceConfig::quick();
    cfg.eval.episodes = 4;
    let outcome = reproduce(
        &out,
        &cfg,
        &built_in_methods(true),
        true,
        &ReproduceOptions::default(),
    )
    .unwrap();
    let out = outcome.out.clone();
    for f in [
        "report.md",
        "results.json",
        "reward_curves.png",
        "reward_curves.svg",
        "reward_curves.csv",
        "success_rate.png",
        "success_rate.svg",
        "eval.csv",
        "eval.md",
        "reproduce.toml",
        "rule/eval.json",
    ] {
        assert!(out.join(f).is_file(), "missing {f}");
    }
    for (method, stages) in [("cppo", 3), ("ppo_eps0.15", 1), ("ppo_eps0.25", 1)] {
        let run = out.join(method).join("seed0");
        for f in [
            "experiment.toml",
            "task.toml",
            "episodes.csv",
            "updates.csv",
            "validation.csv",
            "summary.json",
            "eval.md",
            "eval.csv",
            "eval.json",
            "checkpoint/checkpoint.json",
            "checkpoint/run_state.json",
        ] {
            assert!(run.join(f).is_file(), "missing {method}/seed0/{f}");
        }
        for k in 1..=stages {
            assert!(
                run.join(format!("pi{k}/model.safetensors")).is_file(),
                "{method} pi{k}"
            );
        }
        assert!(!run.join(format!("pi{}", stages + 1)).exists());
    }

    let results: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    let methods = results.as_object().unwrap();
    let mut names: Vec<&str> = methods.keys().map(|k| k.as_str()).collect();
    names.sort();
    assert_eq!(names, ["cppo", "ppo_eps0.15", "ppo_eps0.25", "rule"]);
    for (name, m) in methods {
        let m = m.as_object().unwrap();
        let mut keys: Vec<&str> = m.keys().map(|k| k.as_str()).collect();
        keys.sort();
        assert_eq!(keys, ["eval", "policy", "train_seconds"], "{name}");
        let secs = m["train_seconds"].as_f64().unwrap();
        let policy = m["policy"].as_str().unwrap();
        if name == "rule" {
            assert_eq!((secs, policy), (0.0, "rule"));
        } else {
            assert!(secs > 0.0, "{name}");
            // The policy directory works with `eval --policy`.
            let rep = evaluate_driver(&DriverSpec::parse(policy), None, &[1], 2, 0).unwrap();
            assert_eq!(rep.rows[0].episodes, 2);
        }
        let rows = m["eval"].as_array().unwrap();
        assert_eq!(rows.len(), 7, "{name}: N_sv 0..=6");
        for (i, row) in rows.iter().enumerate() {
            let row = row.as_object().unwrap();
            let mut keys: Vec<&str> = row.keys().map(|k| k.as_str()).collect();
            keys.sort();
            assert_eq!(
                keys,
                [
                    "collision",
                    "episodes",
                    "n_sv",
                    "offroad",
                    "success",
                    "timeout"
                ]
            );
            assert_eq!(row["n_sv"].as_u64(), Some(i as u64));
            assert_eq!(row["episodes"].as_u64(), Some(4));
            let sum: f64 = ["success", "collision", "timeout", "offroad"]
                .iter()
                .map(|k| row[*k].as_f64().unwrap())
                .sum();
            assert!((sum - 100.0).abs() < 1e-9, "{name} row {i}: {sum}");
        }
    }
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    for needle in [
        "Table II",
        "Table III",
        "3:34:28",
        "90.5",
        "rule-based driver",
        "reward_curves.png",
    ] {
        assert!(report.contains(needle), "report.md lacks {needle:?}");
    }
    assert!(
        !report.contains("demo.gif"),
        "no demo section without a demo"
    );

    // Rerunning into the same directory reuses the finished runs.
    let again = reproduce(
        &out,
        &cfg,
        &built_in_methods(true),
        true,
        &ReproduceOptions::default(),
    )
    .unwrap();
    assert_eq!(
        again.methods[0].runs[0].summary.train_seconds,
        outcome.methods[0].runs[0].summary.train_seconds
    );
}
