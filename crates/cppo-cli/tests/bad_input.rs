//! Bad input to the `cppo` binary, one test per class: flags, task configs, experiment
//! configs, checkpoints (policy directories, `--resume` directories) and episode files.
//! Each must give exit status 2 and one line `error: ...` on stderr that names the file or
//! flag, the field and what was expected, with no panic and no backtrace (the tests run with
//! `RUST_BACKTRACE=1`, so a panic would show one). `cppo conformance` reports a bad file as
//! its one output line `NAME FAIL error: ...` (it checks many files in one run).
//!
//! Network files are not read by any subcommand; their bad input is tested in
//! `crates/cppo-sim/tests/network_file.rs` and fuzzed in `fuzz_network_file.rs`.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

mod common;

use common::{assert_bad_input, cppo, repo_file, text, TINY_RUN};

fn scratch(name: &str) -> PathBuf {
    common::scratch(&format!("bad-input-{name}"))
}

fn write(dir: &Path, name: &str, contents: impl AsRef<[u8]>) -> String {
    let path = dir.join(name);
    std::fs::write(&path, contents).unwrap();
    path.to_str().unwrap().to_string()
}

/// A trained run (its `pi1/` is a policy directory), made once.
fn trained_run() -> &'static Path {
    static RUN: OnceLock<PathBuf> = OnceLock::new();
    RUN.get_or_init(|| {
        let dir = scratch("trained");
        let cfg = write(&dir, "tiny.toml", TINY_RUN);
        let run = dir.join("run");
        let out = cppo(&[
            "train",
            "--config",
            &cfg,
            "--out",
            run.to_str().unwrap(),
            "--quiet",
        ]);
        assert!(out.status.success(), "{}", text(&out.stderr));
        run
    })
}

/// A copy of the trained policy directory, to be damaged.
fn policy_copy(name: &str) -> PathBuf {
    let dir = scratch(name).join("policy");
    std::fs::create_dir_all(&dir).unwrap();
    for e in std::fs::read_dir(trained_run().join("pi1")).unwrap() {
        let p = e.unwrap().path();
        std::fs::copy(&p, dir.join(p.file_name().unwrap())).unwrap();
    }
    dir
}

fn eval_args(policy: &Path) -> Vec<String> {
    [
        "eval",
        "--policy",
        policy.to_str().unwrap(),
        "--vehicles",
        "0",
        "--episodes",
        "1",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect()
}

fn strs(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

// ---------------------------------------------------------------------------------------
// Flags

#[test]
fn flags_unknown_flag_in_every_subcommand() {
    for sub in [
        "simulate",
        "train",
        "eval",
        "reproduce",
        "render",
        "bench",
        "conformance",
    ] {
        assert_bad_input(&[sub, "--bogus"], &["--bogus"]);
    }
    assert_bad_input(&["fly"], &["fly"]);
}

#[test]
fn flags_wrong_type() {
    assert_bad_input(&["simulate", "--episodes", "many"], &["--episodes", "many"]);
    assert_bad_input(&["train", "--seed", "x"], &["--seed"]);
    assert_bad_input(
        &["eval", "--policy", "rule", "--vehicles", "a,b"],
        &["--vehicles"],
    );
    assert_bad_input(
        &[
            "render", "--policy", "rule", "--out", "x.png", "--width", "big",
        ],
        &["--width"],
    );
    assert_bad_input(&["bench", "--envs", "x"], &["--envs"]);
}

#[test]
fn flags_missing_required() {
    assert_bad_input(&["eval"], &["--policy"]);
    assert_bad_input(&["render", "--policy", "rule"], &["--out"]);
    assert_bad_input(&["conformance"], &["FILE"]);
}

#[test]
fn flags_out_of_range() {
    assert_bad_input(
        &["simulate", "--episodes", "0"],
        &["--episodes", "at least 1"],
    );
    assert_bad_input(
        &["simulate", "--vehicles", "99"],
        &["--vehicles", "at most 24"],
    );
    assert_bad_input(
        &["eval", "--policy", "rule", "--episodes", "0"],
        &["--episodes"],
    );
    assert_bad_input(
        &["eval", "--policy", "rule", "--vehicles", "0,25"],
        &["--vehicles", "25"],
    );
    assert_bad_input(
        &["eval", "--policy", "rule", "--controlled-vehicles", "2"],
        &["--controlled-vehicles", "policy directory"],
    );
    let policy = policy_copy("multi-agent-range");
    let policy = policy.to_str().unwrap();
    assert_bad_input(
        &["eval", "--policy", policy, "--controlled-vehicles", "2,5"],
        &["--controlled-vehicles", "1-4", "5"],
    );
    // Regression: `render --vehicles 99` once drew 99 vehicles where simulate and eval stop.
    assert_bad_input(
        &[
            "render",
            "--policy",
            "rule",
            "--vehicles",
            "99",
            "--out",
            "x.gif",
        ],
        &["--vehicles", "at most 24"],
    );
    assert_bad_input(&["reproduce", "--seeds", "0"], &["--seeds", "at least 1"]);
    assert_bad_input(&["bench", "--decisions", "0"], &["--decisions"]);
    assert_bad_input(&["bench", "--repeats", "0"], &["--repeats"]);
    let out = scratch("render-range");
    let png = out.join("x.png");
    let png = png.to_str().unwrap();
    assert_bad_input(
        &["render", "--policy", "rule", "--out", png, "--width", "0"],
        &["--width", "width_px", "1..=8192"],
    );
    assert_bad_input(
        &[
            "render",
            "--policy",
            "rule",
            "--out",
            png,
            "--start-lane",
            "7",
        ],
        &["--start-lane", "ego.start_lane"],
    );
    assert_bad_input(
        &[
            "render",
            "--policy",
            "rule",
            "--out",
            png,
            "--snapshots",
            "5000",
        ],
        &["--snapshots", "5000", "past the end"],
    );
}

#[test]
fn flags_bad_choice_and_conflicts() {
    assert_bad_input(
        &["simulate", "--driver", "bogus"],
        &["--policy bogus", "`rule`, `random` or a policy directory"],
    );
    assert_bad_input(
        &["train", "--method", "foo", "--quiet"],
        &["--method", "cppo"],
    );
    assert_bad_input(
        &[
            "render", "--policy", "rule", "--out", "x.png", "--goal", "south",
        ],
        &["--goal", "west, north or east"],
    );
    assert_bad_input(
        &["render", "--policy", "rule", "--out", "x.bmp"],
        &["x.bmp", ".gif, .png or .svg"],
    );
    assert_bad_input(
        &[
            "render",
            "--policy",
            "rule",
            "--out",
            "x.gif",
            "--snapshots",
            "5",
        ],
        &["--snapshots", ".png or .svg"],
    );
    assert_bad_input(
        &["train", "--config", "a.toml", "--resume", "r"],
        &["--config", "--resume"],
    );
    assert_bad_input(
        &["eval", "--policy", "rule", "--json", "--csv"],
        &["--json", "--csv"],
    );
}

// ---------------------------------------------------------------------------------------
// Task configs (`--config` of simulate, eval, render: one loader)

#[test]
fn task_config_unknown_key() {
    let d = scratch("task-unknown");
    let f = write(&d, "t.toml", "[ego]\nmax_acel_mps2 = 3.0\n");
    assert_bad_input(
        &["simulate", "--config", &f, "--episodes", "1"],
        &[&f, "ego.max_acel_mps2", "unknown field", "max_accel_mps2"],
    );
    let f = write(&d, "s.toml", "[egoo]\n");
    assert_bad_input(
        &[
            "render", "--policy", "rule", "--config", &f, "--out", "x.png",
        ],
        &[&f, "egoo"],
    );
}

#[test]
fn task_config_wrong_type() {
    let d = scratch("task-type");
    for (body, field, expected) in [
        (
            "[simulation]\nduration_s = \"long\"\n",
            "simulation.duration_s",
            "expected f64",
        ),
        (
            "[traffic]\nvehicles = { min = 0, max = \"6\" }\n",
            "traffic.vehicles",
            "{ min = 0, max = 6 }",
        ),
        (
            "[ego]\nstart_lane = \"left\"\n",
            "ego.start_lane",
            "\"random\" or a lane id",
        ),
        (
            "[ego]\ngoal_exits = [\"south\"]\n",
            "ego.goal_exits",
            "west",
        ),
        ("scenario = 2\n", "scenario", "struct"),
    ] {
        let f = write(&d, "t.toml", body);
        assert_bad_input(
            &["simulate", "--config", &f, "--episodes", "1"],
            &[&f, field, expected],
        );
    }
}

#[test]
fn task_config_bad_quirks() {
    let d = scratch("task-quirks");
    for (body, expected) in [
        (
            "[simulation.quirks]\ncollision_eraly_crash = true\n",
            "unknown quirk `collision_eraly_crash`",
        ),
        ("[simulation]\nquirks = \"all\"\n", "\"highway_env_1_12\""),
        (
            "[simulation]\nquirks = { collision_early_crash = 1 }\n",
            "invalid type",
        ),
    ] {
        let f = write(&d, "t.toml", body);
        assert_bad_input(
            &["simulate", "--config", &f, "--episodes", "1"],
            &[&f, "field `simulation.quirks", expected],
        );
    }
}

#[test]
fn task_config_out_of_range() {
    let d = scratch("task-range");
    for (body, field) in [
        (
            "[scenario]\nlanes_per_direction = 9\n",
            "scenario.lanes_per_direction",
        ),
        (
            "[scenario]\ncontrolled_vehicles = 5\n",
            "scenario.controlled_vehicles",
        ),
        ("[traffic]\nvehicles = 99\n", "traffic.vehicles"),
        (
            "[ego]\nstart_s_range_m = [40.0, 120.0]\n",
            "ego.start_s_range_m",
        ),
        ("[reward]\ncollision = -1.0\n", "reward.collision"),
        ("[traffic]\nmin_spacing_m = 0.0\n", "traffic.min_spacing_m"),
        (
            "[simulation]\nsimulation_frequency_hz = 4294967296\n",
            "simulation.simulation_frequency_hz",
        ),
    ] {
        let f = write(&d, "t.toml", body);
        assert_bad_input(
            &["simulate", "--config", &f, "--episodes", "1"],
            &[&f, field, "expected"],
        );
    }
}

#[test]
fn task_config_nan_and_infinity() {
    let d = scratch("task-nan");
    for (body, field) in [
        ("[ego]\nmax_steering_deg = nan\n", "ego.max_steering_deg"),
        ("[simulation]\nduration_s = inf\n", "simulation.duration_s"),
        (
            "[ego]\ntarget_speeds_mps = [0.0, -inf]\n",
            "ego.target_speeds_mps",
        ),
        (
            "[observation]\nposition_range_m = -nan\n",
            "observation.position_range_m",
        ),
    ] {
        let f = write(&d, "t.toml", body);
        assert_bad_input(
            &["simulate", "--config", &f, "--episodes", "1"],
            &[&f, field, "expected"],
        );
    }
}

#[test]
fn task_config_inconsistent_values() {
    let d = scratch("task-inconsistent");
    for (body, field, expected) in [
        (
            "[simulation]\npolicy_frequency_hz = 4\n",
            "simulation.policy_frequency_hz",
            "divisor",
        ),
        (
            "[traffic]\nvehicles = { min = 5, max = 2 }\n",
            "traffic.vehicles",
            "min <= max",
        ),
        (
            "[scenario]\nlanes_per_direction = 1\n[ego]\nstart_lane = 1\n",
            "ego.start_lane",
            "below scenario.lanes_per_direction",
        ),
        (
            "[ego]\ntarget_speeds_mps = [9.0, 4.5]\n",
            "ego.target_speeds_mps",
            "increasing",
        ),
        (
            "[traffic]\nspeed_range_mps = [9.0, 6.0]\n",
            "traffic.speed_range_mps",
            "min <= max",
        ),
    ] {
        let f = write(&d, "t.toml", body);
        assert_bad_input(
            &["simulate", "--config", &f, "--episodes", "1"],
            &[&f, field, expected],
        );
    }
}

#[test]
fn task_config_empty_truncated_and_not_text() {
    let d = scratch("task-files");
    // An empty file is the default task (every key has a default), by design.
    let empty = write(&d, "empty.toml", "");
    let out = cppo(&["simulate", "--config", &empty, "--episodes", "1", "--json"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let f = write(&d, "trunc.toml", "[traffic]\nvehicles = { min = 0, ma");
    assert_bad_input(&["simulate", "--config", &f], &[&f, "line 2"]);
    let f = write(&d, "trunc2.toml", "[simulat");
    assert_bad_input(&["simulate", "--config", &f], &[&f, "line 1"]);
    let f = write(&d, "bin.toml", b"\xff\xfe[ego]\n\x00");
    assert_bad_input(&["simulate", "--config", &f], &[&f, "UTF-8"]);
}

#[test]
fn task_config_missing_file_and_directory() {
    let d = scratch("task-paths");
    let missing = d.join("missing.toml");
    let missing = missing.to_str().unwrap();
    assert_bad_input(
        &["simulate", "--config", missing],
        &[missing, "cannot read"],
    );
    let dir = d.to_str().unwrap();
    assert_bad_input(&["simulate", "--config", dir], &[dir, "cannot read"]);
    assert_bad_input(
        &["eval", "--policy", "rule", "--config", missing],
        &[missing],
    );
    assert_bad_input(
        &[
            "render", "--policy", "rule", "--config", dir, "--out", "x.png",
        ],
        &[dir],
    );
}

// ---------------------------------------------------------------------------------------
// Experiment configs (`train --config`)

#[test]
fn experiment_config_unknown_keys_and_wrong_types() {
    let d = scratch("exp-keys");
    let out = d.join("run");
    let out = out.to_str().unwrap();
    for (body, parts) in [
        (
            TINY_RUN.replace("epochs = 1", "epoch = 1"),
            vec!["ppo.epoch", "unknown field", "epochs"],
        ),
        (
            TINY_RUN.replace("epochs = 1", "epochs = \"many\""),
            vec!["ppo.epochs", "expected usize"],
        ),
        (
            TINY_RUN.replace("clip = 0.2", "clip = \"x\""),
            vec!["curriculum.stages[0].clip", "clipping"],
        ),
        (
            TINY_RUN.replace("vehicles = 1", "vehicles = -1"),
            vec!["curriculum.stages[0].vehicles"],
        ),
        (
            format!("{TINY_RUN}\n[task.ego]\nmax_acel_mps2 = 3\n"),
            vec!["task.ego.max_acel_mps2"],
        ),
    ] {
        let f = write(&d, "e.toml", body);
        let mut want = vec![f.as_str()];
        want.extend(parts);
        assert_bad_input(&["train", "--config", &f, "--out", out, "--quiet"], &want);
    }
}

#[test]
fn experiment_config_missing_and_inconsistent_values() {
    let d = scratch("exp-values");
    let out = d.join("run");
    let out = out.to_str().unwrap();
    for (body, parts) in [
        ("".to_string(), vec!["missing field `curriculum`"]),
        (
            "[curriculum]\n".to_string(),
            vec!["curriculum", "missing field `stages`"],
        ),
        (
            TINY_RUN.replace("clip = 0.2\n", ""),
            vec!["curriculum.stages[0]", "missing field `clip`"],
        ),
        (
            TINY_RUN.replace("episodes = 1", "episodes = 1\nsteps = 64"),
            vec!["curriculum.stages[0]", "not both"],
        ),
        (
            TINY_RUN.replace("clip = 0.2", "clip = nan"),
            vec!["curriculum.stages[0].clip", "(0, 1)"],
        ),
        (
            TINY_RUN.replace("num_envs = 2", "num_envs = 0"),
            vec!["num_envs", "positive"],
        ),
        (
            TINY_RUN
                .replace("num_envs = 2", "num_envs = 3")
                .replace("minibatch_size = 64", "minibatch_size = 32")
                + "\n[task.scenario]\ncontrolled_vehicles = 2\n",
            vec!["ppo.num_envs", "multiple of scenario.controlled_vehicles"],
        ),
        (
            TINY_RUN.replace("minibatch_size = 64", "minibatch_size = 48"),
            vec!["minibatch_size", "divisor"],
        ),
        (
            TINY_RUN.replace("rollout_steps = 32", "rollout_steps = 18446744073709551615"),
            vec!["rollout_steps"],
        ),
        (
            format!("{TINY_RUN}\n[task.simulation]\nduration_s = -1.0\n"),
            vec!["simulation.duration_s"],
        ),
        (
            TINY_RUN.replace("[ppo]", "[ppo]\nclip = 0.2"),
            vec!["ppo.clip"],
        ),
        (
            TINY_RUN.replace("epochs = 1", "epochs = 1\nactor_hidden = [0]"),
            vec!["actor_hidden[0]"],
        ),
    ] {
        let f = write(&d, "e.toml", body);
        let mut want = vec![f.as_str()];
        want.extend(parts);
        assert_bad_input(&["train", "--config", &f, "--out", out, "--quiet"], &want);
    }
}

#[test]
fn experiment_config_files_task_file_and_truncation() {
    let d = scratch("exp-files");
    let out = d.join("run");
    let out = out.to_str().unwrap();
    let missing = d.join("nope.toml");
    let missing = missing.to_str().unwrap();
    assert_bad_input(
        &["train", "--config", missing, "--out", out],
        &[missing, "cannot read"],
    );
    let dir = d.to_str().unwrap();
    assert_bad_input(
        &["train", "--config", dir, "--out", out],
        &[dir, "cannot read"],
    );
    let f = write(&d, "trunc.toml", &TINY_RUN[..TINY_RUN.len() / 2]);
    assert_bad_input(&["train", "--config", &f, "--out", out], &[&f, "line"]);
    let f = write(
        &d,
        "tf.toml",
        format!("task_file = \"absent.toml\"\n{TINY_RUN}"),
    );
    assert_bad_input(
        &["train", "--config", &f, "--out", out],
        &[&f, "task_file", "absent.toml"],
    );
    let task = write(&d, "task.toml", "[simulation]\nduration_s = \"long\"\n");
    let f = write(
        &d,
        "tf2.toml",
        format!("task_file = \"task.toml\"\n{TINY_RUN}"),
    );
    let out2 = cppo(&["train", "--config", &f, "--out", out]);
    let stderr = text(&out2.stderr);
    assert_eq!(out2.status.code(), Some(2), "{stderr}");
    assert_eq!(
        stderr.matches(task.as_str()).count(),
        1,
        "the task file is named once: {stderr}"
    );
    assert!(stderr.contains("simulation.duration_s"), "{stderr}");
}

// ---------------------------------------------------------------------------------------
// Checkpoints: policy directories (eval, render) and run directories (train --resume)

#[test]
fn checkpoint_missing_or_not_a_directory() {
    let d = scratch("ckpt-paths");
    let missing = d.join("none");
    let missing = missing.to_str().unwrap();
    assert_bad_input(
        &["eval", "--policy", missing],
        &[missing, "checkpoint.json"],
    );
    let file = write(&d, "file", "x");
    assert_bad_input(&["eval", "--policy", &file], &[&file]);
    assert_bad_input(
        &["render", "--policy", missing, "--out", "x.png"],
        &[missing],
    );
    assert_bad_input(
        &["train", "--resume", missing],
        &[missing, "not a training run directory"],
    );
}

#[test]
fn checkpoint_truncated_model_file() {
    let p = policy_copy("ckpt-truncated");
    let model = p.join("model.safetensors");
    let bytes = std::fs::read(&model).unwrap();
    std::fs::write(&model, &bytes[..bytes.len() / 2]).unwrap();
    assert_bad_input(&strs(&eval_args(&p)), &["model.safetensors", "truncated"]);
    std::fs::write(&model, b"").unwrap();
    assert_bad_input(&strs(&eval_args(&p)), &["model.safetensors", "0 bytes"]);
}

#[test]
fn checkpoint_corrupt_bytes() {
    let p = policy_copy("ckpt-corrupt");
    let model = p.join("model.safetensors");
    let mut bytes = std::fs::read(&model).unwrap();
    let n = bytes.len();
    bytes[n - 7] ^= 0x5a;
    std::fs::write(&model, &bytes).unwrap();
    assert_bad_input(
        &strs(&eval_args(&p)),
        &["model.safetensors", "corrupt", "digest"],
    );
    std::fs::remove_file(&model).unwrap();
    assert_bad_input(&strs(&eval_args(&p)), &["model.safetensors"]);
}

#[test]
fn checkpoint_corrupt_or_empty_json() {
    let p = policy_copy("ckpt-json");
    let meta = p.join("checkpoint.json");
    let original = std::fs::read_to_string(&meta).unwrap();
    std::fs::write(&meta, &original[..original.len() / 2]).unwrap();
    assert_bad_input(&strs(&eval_args(&p)), &["checkpoint.json", "corrupt"]);
    std::fs::write(&meta, "").unwrap();
    assert_bad_input(&strs(&eval_args(&p)), &["checkpoint.json", "corrupt"]);
    let meta_json: serde_json::Value = serde_json::from_str(&original).unwrap();
    let obs_dim = meta_json["obs_dim"]
        .as_u64()
        .expect("checkpoint.json has obs_dim");
    let quoted = original.replace(
        &format!("\"obs_dim\": {obs_dim}"),
        &format!("\"obs_dim\": \"{obs_dim}\""),
    );
    assert_ne!(quoted, original);
    std::fs::write(&meta, quoted).unwrap();
    assert_bad_input(&strs(&eval_args(&p)), &["checkpoint.json", "obs_dim"]);
    std::fs::write(
        &meta,
        original.replace("cppo-ppo-checkpoint", "other-format"),
    )
    .unwrap();
    assert_bad_input(
        &strs(&eval_args(&p)),
        &["checkpoint.json", "other-format", "expected"],
    );
    // The policy's task file is a task config like any other.
    std::fs::write(&meta, &original).unwrap();
    let task = write(&p, "task.toml", "garbage = 1\n");
    assert_bad_input(&strs(&eval_args(&p)), &[&task, "garbage"]);
}

/// Rewrites the shape of tensor `name` in a safetensors file and records the new digest in
/// `checkpoint.json`, as a checkpoint of another network would have it.
fn reshape_tensor(policy: &Path, name: &str, shape: [usize; 2]) {
    let model = policy.join("model.safetensors");
    let bytes = std::fs::read(&model).unwrap();
    let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    let mut header: Value = serde_json::from_slice(&bytes[8..8 + n]).unwrap();
    header[name]["shape"] = serde_json::json!(shape);
    let h = header.to_string().into_bytes();
    let mut out = (h.len() as u64).to_le_bytes().to_vec();
    out.extend_from_slice(&h);
    out.extend_from_slice(&bytes[8 + n..]);
    std::fs::write(&model, &out).unwrap();
    let meta_path = policy.join("checkpoint.json");
    let meta = std::fs::read_to_string(&meta_path).unwrap();
    // Patch the digest entry textually (the generator state does not survive a Value).
    let start = meta.find("\"model.safetensors\"").unwrap();
    let end = start + meta[start..].find('}').unwrap() + 1;
    let digest = format!(
        "\"model.safetensors\": {{\n      \"bytes\": {},\n      \"fnv1a64\": \"{:016x}\"\n    }}",
        out.len(),
        cppo_fnv1a64(&out)
    );
    std::fs::write(
        &meta_path,
        format!("{}{digest}{}", &meta[..start], &meta[end..]),
    )
    .unwrap();
}

/// FNV-1a 64 (the checkpoint digest).
fn cppo_fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

#[test]
fn checkpoint_wrong_tensor_shape() {
    let p = policy_copy("ckpt-shape");
    // Same number of values, transposed: only the shape check can tell.
    let header_shape = {
        let bytes = std::fs::read(p.join("model.safetensors")).unwrap();
        let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
        let header: Value = serde_json::from_slice(&bytes[8..8 + n]).unwrap();
        let s = header["actor.0.weight"]["shape"]
            .as_array()
            .unwrap()
            .clone();
        [
            s[0].as_u64().unwrap() as usize,
            s[1].as_u64().unwrap() as usize,
        ]
    };
    reshape_tensor(&p, "actor.0.weight", [header_shape[1], header_shape[0]]);
    assert_bad_input(
        &strs(&eval_args(&p)),
        &["model.safetensors", "actor.0.weight", "shape", "expected"],
    );
}

#[test]
fn checkpoint_of_another_observation_or_action_shape() {
    let p = trained_run().join("pi1");
    // The policy was trained on the default task (goal features on); the paper's bare
    // state matrix is shorter.
    let mut args = eval_args(&p);
    args.extend(["--config".to_string(), repo_file("configs/paper.toml")]);
    assert_bad_input(
        &strs(&args),
        &["checkpoint.json", "does not fit", "observation length"],
    );
    let mut args = vec!["render", "--policy", p.to_str().unwrap(), "--out", "x.png"];
    let paper = repo_file("configs/paper.toml");
    args.extend(["--config", &paper]);
    assert_bad_input(&args, &["observation length"]);
    // A checkpoint that says it has another number of actions.
    let q = policy_copy("ckpt-actions");
    let meta_path = q.join("checkpoint.json");
    let meta = std::fs::read_to_string(&meta_path).unwrap();
    std::fs::write(
        &meta_path,
        meta.replace("\"num_actions\": 5", "\"num_actions\": 3"),
    )
    .unwrap();
    assert_bad_input(&strs(&eval_args(&q)), &["actor.2", "shape", "expected"]);
}

#[test]
fn resume_of_a_damaged_run_directory() {
    let d = scratch("resume");
    let cfg = write(
        &d,
        "tiny.toml",
        TINY_RUN.replace(
            "checkpoint_every_updates = 0",
            "checkpoint_every_updates = 1",
        ),
    );
    let run = d.join("run");
    let run_s = run.to_str().unwrap();
    let out = cppo(&[
        "train",
        "--config",
        &cfg,
        "--out",
        run_s,
        "--max-updates",
        "1",
        "--quiet",
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let state = run.join("checkpoint/run_state.json");
    let original = std::fs::read_to_string(&state).unwrap();
    std::fs::write(&state, &original[..original.len() / 2]).unwrap();
    assert_bad_input(
        &["train", "--resume", run_s, "--quiet"],
        &["run_state.json", "not a run state"],
    );
    std::fs::write(&state, original.replace("\"updates\": 1", "\"updates\": 7")).unwrap();
    assert_bad_input(
        &["train", "--resume", run_s, "--quiet"],
        &["run_state.json", "updates"],
    );
    std::fs::write(&state, &original).unwrap();
    let model = run.join("checkpoint/model.safetensors");
    let bytes = std::fs::read(&model).unwrap();
    std::fs::write(&model, &bytes[..100]).unwrap();
    assert_bad_input(
        &["train", "--resume", run_s, "--quiet"],
        &["model.safetensors", "truncated"],
    );
    write(&run, "experiment.toml", "[curriculum]\n");
    assert_bad_input(
        &["train", "--resume", run_s, "--quiet"],
        &["experiment.toml", "stages"],
    );
    // An existing run is not overwritten by a new one.
    assert_bad_input(
        &["train", "--config", &cfg, "--out", run_s, "--quiet"],
        &[run_s, "already holds a training run"],
    );
}

// ---------------------------------------------------------------------------------------
// Episode files (`cppo conformance FILE...`)

fn golden_episode() -> String {
    repo_file("crates/cppo-sim/tests/golden/episodes/two_lane_seed2000_crashed.json")
}

/// `cppo conformance FILE`: exit 2, one stdout line `NAME FAIL error: ...` with `parts`.
fn assert_bad_episode(file: &str, parts: &[&str]) {
    let out = cppo(&["conformance", file]);
    let (stdout, stderr) = (text(&out.stdout), text(&out.stderr));
    assert_eq!(out.status.code(), Some(2), "{file}: {stdout} {stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.len(), 1, "{stdout}");
    assert!(lines[0].contains(" FAIL error: "), "{stdout}");
    for p in parts {
        assert!(stdout.contains(p), "{p:?} missing in {stdout}");
    }
}

#[test]
fn episode_missing_directory_empty_truncated() {
    let d = scratch("episodes");
    let missing = d.join("none.json");
    let missing = missing.to_str().unwrap();
    assert_bad_episode(missing, &[missing, "cannot read"]);
    let dir = d.to_str().unwrap();
    assert_bad_episode(dir, &[dir, "cannot read"]);
    let f = write(&d, "empty.json", "");
    assert_bad_episode(&f, &[&f, "EOF"]);
    let golden = std::fs::read(golden_episode()).unwrap();
    let f = write(&d, "trunc.json", &golden[..golden.len() / 3]);
    assert_bad_episode(&f, &[&f, "EOF"]);
    // JSON has no NaN: the token is a syntax error at the field.
    let compact = serde_json::from_slice::<Value>(&golden)
        .unwrap()
        .to_string();
    let start = compact.find("\"duration\":").unwrap() + "\"duration\":".len();
    let end = start + compact[start..].find([',', '}']).unwrap();
    let f = write(
        &d,
        "nan.json",
        format!("{}NaN{}", &compact[..start], &compact[end..]),
    );
    assert_bad_episode(&f, &[&f, "config.duration"]);
}

#[test]
fn episode_wrong_types_and_values() {
    let d = scratch("episode-values");
    let golden: Value =
        serde_json::from_str(&std::fs::read_to_string(golden_episode()).unwrap()).unwrap();
    type Edit = fn(&mut Value);
    let cases: [(Edit, &str); 5] = [
        (
            |v| v["config"]["simulation_frequency"] = serde_json::json!("fast"),
            "config.simulation_frequency",
        ),
        (|v| v["actions"][0] = serde_json::json!(9), "actions[0]"),
        (|v| v["format"] = serde_json::json!("other/1"), "format"),
        (
            |v| v["initial_state"]["vehicles"][0]["constants"]["ACC_MAX"] = serde_json::json!(-6.0),
            "ACC_MAX",
        ),
        (
            |v| v["config"]["observation"]["vehicles_count"] = serde_json::json!(1u64 << 40),
            "vehicles_count",
        ),
    ];
    for (k, (edit, field)) in cases.into_iter().enumerate() {
        let mut v = golden.clone();
        edit(&mut v);
        let f = write(&d, &format!("e{k}.json"), v.to_string());
        assert_bad_episode(&f, &[&f, field, "expected"]);
    }
}

// ---------------------------------------------------------------------------------------
// Regressions found by the tests above

/// clap printed usage errors over four to six lines (error, tip, usage block, pointer to
/// --help); `main` now folds them into one.
#[test]
fn regression_usage_errors_spanned_several_lines() {
    assert_bad_input(
        &["simulate", "--vehicle", "3"],
        &["--vehicle", "tip", "--vehicles", "--help"],
    );
    assert_bad_input(&["eval"], &["required", "--policy"]);
    // --help still prints the full text, with status 0.
    let out = cppo(&["simulate", "--help"]);
    assert!(out.status.success() && text(&out.stdout).lines().count() > 5);
}

/// A wrongly typed TOML value gave `invalid type: string "long", expected f64 (at byte 26)`
/// without the key; errors now carry the field path, the line and the source line.
#[test]
fn regression_toml_type_errors_did_not_name_the_field() {
    let d = scratch("regression-toml");
    let f = write(
        &d,
        "t.toml",
        "[ego]\nmax_accel_mps2 = 8.0\n[simulation]\nduration_s = \"long\"\n",
    );
    assert_bad_input(
        &["simulate", "--config", &f],
        &[
            "field `simulation.duration_s`",
            "line 4",
            "duration_s = \"long\"",
        ],
    );
    let f = write(&d, "e.toml", TINY_RUN.replace("epochs = 1", "epochs = 1.5"));
    assert_bad_input(
        &["train", "--config", &f, "--out", "unused"],
        &["field `ppo.epochs`"],
    );
    let f = write(&d, "h.toml", "[simulat");
    assert_bad_input(
        &["simulate", "--config", &f],
        &["invalid table header", "line 1"],
    );
}

/// A wrongly typed `checkpoint.json` value gave `invalid type: string "68", expected usize
/// at line 40 column 17` without the key.
#[test]
fn regression_checkpoint_json_type_errors_did_not_name_the_field() {
    let p = policy_copy("regression-meta");
    let meta = p.join("checkpoint.json");
    let text = std::fs::read_to_string(&meta).unwrap();
    std::fs::write(
        &meta,
        text.replacen("\"seed\": 1,", "\"seed\": \"one\",", 1),
    )
    .unwrap();
    assert_bad_input(
        &strs(&eval_args(&p)),
        &["checkpoint.json", "field `config.seed`", "expected u64"],
    );
}

/// An error in a `task_file` or a policy's `task.toml` named the file twice
/// (`t.toml: t.toml: ...`).
#[test]
fn regression_task_file_errors_named_the_file_twice() {
    let p = policy_copy("regression-twice");
    let task = write(&p, "task.toml", "[ego]\nstart_lane = 9\n");
    let out = cppo(&strs(&eval_args(&p)));
    let stderr = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert_eq!(stderr.matches(task.as_str()).count(), 1, "{stderr}");
}
