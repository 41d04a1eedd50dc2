//! The `train`, `eval` and `reproduce` subcommands: exit statuses, one-line errors naming the
//! file and field, JSON output, train → stop → resume, and `reproduce --quick` evaluating
//! every method on its trained task and on highway-env's dynamics.

use std::process::Output;

mod common;

use common::{cppo, scratch as temp_dir};

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn eval_prints_json_rows_that_sum_to_100() {
    let o = cppo(&[
        "eval",
        "--policy",
        "rule",
        "--vehicles",
        "0,3",
        "--episodes",
        "6",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 2);
    for r in rows {
        let sum: f64 = ["success", "collision", "timeout", "offroad"]
            .iter()
            .map(|k| r[*k].as_f64().unwrap())
            .sum();
        assert!((sum - 100.0).abs() < 1e-9);
        assert_eq!(r["episodes"], 6);
    }
}

#[test]
fn eval_failures_replay_with_render_to_the_same_outcome() {
    let o = cppo(&[
        "eval",
        "--policy",
        "random",
        "--vehicles",
        "3",
        "--episodes",
        "8",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let failures = v["failures"].as_array().unwrap();
    let row = &v["rows"][0];
    let failed_pct = 100.0 - row["success"].as_f64().unwrap();
    assert!((failures.len() as f64 * 100.0 / 8.0 - failed_pct).abs() < 1e-9);
    let first = failures
        .first()
        .expect("random actions fail some of 8 episodes");
    let seed = first["seed"].as_u64().unwrap().to_string();
    let outcome = first["outcome"].as_str().unwrap();
    let dir = temp_dir("failure-replay");
    let png = dir.join("f.png");
    let r = cppo(&[
        "render",
        "--policy",
        "random",
        "--vehicles",
        "3",
        "--seed",
        &seed,
        "--out",
        png.to_str().unwrap(),
    ]);
    assert!(r.status.success(), "{}", stderr(&r));
    let said = format!("{}{}", String::from_utf8_lossy(&r.stdout), stderr(&r));
    assert!(
        said.contains(&format!("({outcome})")),
        "{said} vs {outcome}"
    );
    // The Markdown listing names the same command.
    let md = cppo(&[
        "eval",
        "--policy",
        "random",
        "--vehicles",
        "3",
        "--episodes",
        "8",
        "--failures",
    ]);
    let text = String::from_utf8_lossy(&md.stdout);
    assert!(
        text.contains(&format!("--vehicles 3 --seed {seed}")),
        "{text}"
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn bad_input_is_a_one_line_error_with_status_2() {
    let dir = temp_dir("bad");
    let bad_cfg = dir.join("bad.toml");
    std::fs::write(
        &bad_cfg,
        "[[curriculum.stages]]\nvehicles = 0\nepisodes = 5\nclip = 1.5\n",
    )
    .unwrap();
    let bad_cfg = bad_cfg.to_str().unwrap().to_string();
    let cases: Vec<(Vec<&str>, Vec<&str>)> = vec![
        (
            vec!["eval", "--policy", "/no/such/policy/dir"],
            vec!["/no/such/policy/dir"],
        ),
        (
            vec!["eval", "--policy", "rule", "--vehicles", "99"],
            vec!["--vehicles"],
        ),
        (
            vec!["eval", "--policy", "rule", "--episodes", "0"],
            vec!["--episodes"],
        ),
        (
            vec!["train", "--config", &bad_cfg],
            vec!["bad.toml", "curriculum.stages[0].clip"],
        ),
        (vec!["train", "--method", "ppo"], vec!["--method"]),
        (
            vec!["train", "--resume", "/no/such/run"],
            vec!["/no/such/run"],
        ),
        (
            vec!["reproduce", "--seeds", "0", "--out", dir.to_str().unwrap()],
            vec!["--seeds"],
        ),
    ];
    for (args, needles) in cases {
        let o = cppo(&args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        for n in needles {
            assert!(err.contains(n), "{args:?}: {err:?} lacks {n:?}");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn train_stops_and_resumes_and_its_policy_evaluates() {
    let dir = temp_dir("train");
    let run = dir.join("run");
    let run_s = run.to_str().unwrap();
    let o = cppo(&[
        "train",
        "--method",
        "ppo_eps0.25",
        "--quick",
        "--out",
        run_s,
        "--max-updates",
        "2",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("--resume"));
    let o = cppo(&["train", "--resume", run_s, "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("final policy"));
    let policy = run.join("pi1");
    let o = cppo(&[
        "eval",
        "--policy",
        policy.to_str().unwrap(),
        "--vehicles",
        "2",
        "--episodes",
        "3",
        "--csv",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        String::from_utf8_lossy(&o.stdout).lines().count(),
        2,
        "header and one row"
    );
    // The same policy drives several vehicles at once: eval's cells and a rendered episode.
    let o = cppo(&[
        "eval",
        "--policy",
        policy.to_str().unwrap(),
        "--controlled-vehicles",
        "2-3",
        "--vehicles",
        "0,2",
        "--episodes",
        "3",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let cells = v["cells"].as_array().unwrap();
    assert_eq!(cells.len(), 4, "2 agent counts × 2 traffic counts");
    for c in cells {
        let k = c["agents"].as_u64().unwrap();
        let outcomes: u64 = [
            "agent_success",
            "agent_collision",
            "agent_timeout",
            "agent_offroad",
        ]
        .iter()
        .map(|f| c[*f].as_u64().unwrap())
        .sum();
        assert_eq!(outcomes, 3 * k);
    }
    let gif = dir.join("two.gif");
    let o = cppo(&[
        "render",
        "--policy",
        policy.to_str().unwrap(),
        "--controlled-vehicles",
        "2",
        "--out",
        gif.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::metadata(&gif).unwrap().len() > 0);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn reproduce_quick_reports_the_trained_task_and_highway_env_dynamics() {
    let dir = temp_dir("reproduce");
    let out = dir.join("rq");
    let o = cppo(&[
        "reproduce",
        "--quick",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let results: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    for name in ["cppo", "ppo_eps0.15", "ppo_eps0.25", "rule"] {
        for field in ["eval", "eval_highway_env"] {
            let rows = results[name][field].as_array().unwrap_or_else(|| {
                panic!("results.json lacks {name}.{field}");
            });
            assert_eq!(rows.len(), 7, "{name}.{field}");
            for row in rows {
                assert_eq!(row["episodes"].as_u64(), Some(10), "{name}.{field}");
            }
        }
    }
    for f in [
        "eval.csv",
        "eval_highway_env.csv",
        "rule/highway_env/eval.json",
        "cppo/seed0/highway_env/eval.json",
    ] {
        assert!(out.join(f).is_file(), "missing {f}");
    }
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    for needle in [
        "## Table III: outcome rates at N_sv = 0, 2, 4 on the trained task",
        "## Table III on highway-env's dynamics",
        "## Full evaluation on highway-env's dynamics",
    ] {
        assert!(report.contains(needle), "report.md lacks {needle:?}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
