//! Fuzzing of checkpoint loading (`load_trainer`, `Policy::load`): a real checkpoint's
//! `checkpoint.json` mutated byte- and value-wise, its safetensors files mutated byte-wise
//! and in their JSON headers (shapes, dtypes, offsets, names), with the digests in
//! `checkpoint.json` updated so that the mutated bytes reach the parsers. Every case must
//! give `Ok` or a `CheckpointError`, never a panic; an accepted checkpoint must resume on
//! CartPole for one update and act.
//!
//! Cases per target: 256 by default; `PROPTEST_CASES=N` runs more (see docs/RELIABILITY.md).

#[path = "../../cppo-sim/tests/fuzz_support/mod.rs"]
mod fuzz_support;

use cppo_ppo::checkpoint::{fnv1a64, META_FILE, MODEL_FILE, TRAINER_STATE_FILE};
use cppo_ppo::{load_trainer, CartPoleVecEnv, Policy, PpoConfig, Trainer};
use fuzz_support::{
    apply_byte_edits, apply_json_edits, byte_edits, cases, config, no_panic, tree_edits,
};
use proptest::prelude::*;
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::OnceLock;

/// The files of one small, trained checkpoint.
struct Seed {
    files: BTreeMap<String, Vec<u8>>,
}

fn scratch_root() -> PathBuf {
    std::env::temp_dir().join(format!("cppo-fuzz-checkpoint-{}", std::process::id()))
}

fn seed() -> &'static Seed {
    static SEED: OnceLock<Seed> = OnceLock::new();
    SEED.get_or_init(|| {
        let cfg = PpoConfig {
            num_envs: 2,
            rollout_steps: 8,
            minibatch_size: 8,
            epochs: 1,
            actor_hidden: vec![8],
            critic_hidden: vec![8],
            ..PpoConfig::cartpole()
        };
        let mut env = CartPoleVecEnv::new(2);
        let mut t = Trainer::new(cfg, 4, 2).unwrap();
        t.collect_and_update(&mut env, 0.2).unwrap();
        let dir = scratch_root().join("seed");
        t.save_checkpoint(&dir, Some(&env)).unwrap();
        let files = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| {
                let p = e.unwrap().path();
                let name = p.file_name().unwrap().to_string_lossy().into_owned();
                (name, std::fs::read(&p).unwrap())
            })
            .collect();
        let _ = std::fs::remove_dir_all(&dir);
        Seed { files }
    })
}

/// A fresh directory per case.
fn case_dir() -> PathBuf {
    static NEXT: AtomicU64 = AtomicU64::new(0);
    let dir = scratch_root().join(format!("case-{}", NEXT.fetch_add(1, Ordering::Relaxed)));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Sets the recorded length and digest of `name` in the meta JSON to those of `bytes`.
fn redigest(meta: &mut Value, name: &str, bytes: &[u8]) {
    if let Some(entry) = meta.get_mut("files").and_then(|f| f.get_mut(name)) {
        entry["bytes"] = serde_json::json!(bytes.len());
        entry["fnv1a64"] = serde_json::json!(format!("{:016x}", fnv1a64(bytes)));
    }
}

/// Writes the files, loads them both ways and uses what loads; any panic fails.
fn load_all(files: &BTreeMap<String, Vec<u8>>, what: &str) -> Result<(), TestCaseError> {
    let dir = case_dir();
    for (name, bytes) in files {
        std::fs::write(dir.join(name), bytes).unwrap();
    }
    let result = no_panic(what, || {
        check_one_line(Policy::load(&dir).map(|mut p| {
            let obs = vec![0.1f32; p.obs_dim()];
            p.act(&obs);
        }))?;
        match load_trainer(&dir) {
            Ok(mut loaded) => {
                let c = loaded.trainer.config().clone();
                // Only what runs in milliseconds (the seed: batch 16, 1 epoch, 8-unit layers); a
                // corrupt but valid config may ask for hours of training.
                if c.num_envs <= 64
                    && c.batch_size() <= 4096
                    && c.epochs <= 20
                    && loaded.meta.obs_dim == 4
                {
                    let mut env = CartPoleVecEnv::new(c.num_envs);
                    if loaded.resume_env(&dir, &mut env).is_ok() {
                        let _ = loaded.trainer.collect_and_update(&mut env, 0.2);
                    }
                }
                Ok(())
            }
            Err(e) => check_one_line(Err::<(), _>(e)),
        }
    });
    let _ = std::fs::remove_dir_all(&dir);
    result
}

fn check_one_line<T>(r: Result<T, cppo_ppo::CheckpointError>) -> Result<(), String> {
    match r {
        Ok(_) => Ok(()),
        Err(e) => {
            let msg = e.to_string();
            if msg.contains('\n') || !msg.contains("checkpoint file `") {
                Err(format!("error is not one line naming the file: {msg}"))
            } else {
                Ok(())
            }
        }
    }
}

/// Stands in for the generator state, whose u128 numbers `serde_json::Value` cannot hold.
const RNG_PLACEHOLDER: &str = "\"__rng__\"";

/// The raw `"rng":{...}` object of the seed's meta.
fn raw_rng() -> &'static str {
    static RAW: OnceLock<String> = OnceLock::new();
    RAW.get_or_init(|| {
        let text = String::from_utf8(seed().files[META_FILE].clone()).unwrap();
        let start = text.find("\"rng\"").expect("meta has rng") + 5;
        let open = start + text[start..].find('{').unwrap();
        let close = open + text[open..].find('}').unwrap();
        text[open..=close].to_string()
    })
}

/// The seed's meta as a JSON value, the generator state replaced by a placeholder.
fn meta_value() -> Value {
    let text = String::from_utf8(seed().files[META_FILE].clone()).unwrap();
    serde_json::from_str(&text.replace(raw_rng(), RNG_PLACEHOLDER)).unwrap()
}

/// `meta` as checkpoint.json text, the generator state put back.
fn meta_text(meta: &Value) -> String {
    meta.to_string().replace(RNG_PLACEHOLDER, raw_rng())
}

/// Splits a safetensors file into its JSON header and its data.
fn split_safetensors(bytes: &[u8]) -> (Value, Vec<u8>) {
    let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    let header = serde_json::from_slice(&bytes[8..8 + n]).unwrap();
    (header, bytes[8 + n..].to_vec())
}

fn join_safetensors(header: &Value, data: &[u8]) -> Vec<u8> {
    let h = header.to_string().into_bytes();
    let mut out = (h.len() as u64).to_le_bytes().to_vec();
    out.extend_from_slice(&h);
    out.extend_from_slice(data);
    out
}

#[test]
fn the_seed_checkpoint_loads() {
    let files = seed().files.clone();
    let dir = case_dir();
    for (name, bytes) in &files {
        std::fs::write(dir.join(name), bytes).unwrap();
    }
    load_trainer(&dir).unwrap();
    Policy::load(&dir).unwrap();
    // The header round trip used below keeps a file loadable.
    let (h, d) = split_safetensors(&files[MODEL_FILE]);
    let model = join_safetensors(&h, &d);
    let mut meta = meta_value();
    redigest(&mut meta, MODEL_FILE, &model);
    std::fs::write(dir.join(MODEL_FILE), &model).unwrap();
    std::fs::write(dir.join(META_FILE), meta_text(&meta)).unwrap();
    load_trainer(&dir).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
}

proptest! {
    #![proptest_config(config(cases(256)))]

    #[test]
    fn value_mutated_meta_never_panics(edits in tree_edits(5)) {
        let mut meta = meta_value();
        apply_json_edits(&mut meta, &edits);
        let mut files = seed().files.clone();
        let text = meta_text(&meta);
        files.insert(META_FILE.into(), text.clone().into_bytes());
        load_all(&files, &text)?;
    }

    #[test]
    fn byte_mutated_meta_never_panics(edits in byte_edits(6)) {
        let mut files = seed().files.clone();
        let bytes = apply_byte_edits(files[META_FILE].clone(), &edits);
        let text = String::from_utf8_lossy(&bytes).into_owned();
        files.insert(META_FILE.into(), bytes);
        load_all(&files, &text)?;
    }

    #[test]
    fn byte_mutated_tensor_files_never_panic(
        which in prop::sample::select(vec![MODEL_FILE, TRAINER_STATE_FILE]),
        edits in byte_edits(6),
        keep_digest in any::<bool>(),
    ) {
        let mut files = seed().files.clone();
        let bytes = apply_byte_edits(files[which].clone(), &edits);
        let mut meta = meta_value();
        if !keep_digest {
            redigest(&mut meta, which, &bytes);
        }
        files.insert(which.into(), bytes);
        files.insert(META_FILE.into(), meta_text(&meta).into_bytes());
        load_all(&files, &format!("{which} edits {edits:?}"))?;
    }

    #[test]
    fn mutated_tensor_headers_never_panic(
        which in prop::sample::select(vec![MODEL_FILE, TRAINER_STATE_FILE]),
        edits in tree_edits(4),
    ) {
        let mut files = seed().files.clone();
        let (mut header, data) = split_safetensors(&files[which]);
        apply_json_edits(&mut header, &edits);
        let bytes = join_safetensors(&header, &data);
        let mut meta = meta_value();
        redigest(&mut meta, which, &bytes);
        files.insert(which.into(), bytes);
        files.insert(META_FILE.into(), meta_text(&meta).into_bytes());
        load_all(&files, &format!("{which} header {header}"))?;
    }
}

/// Writes the seed checkpoint with `edit` applied to its meta and returns the load errors
/// of `load_trainer` and `Policy::load`.
fn load_errors_with(edit: impl Fn(&mut Value)) -> (String, String) {
    let mut meta = meta_value();
    edit(&mut meta);
    let mut files = seed().files.clone();
    files.insert(META_FILE.into(), meta_text(&meta).into_bytes());
    let dir = case_dir();
    for (name, bytes) in &files {
        std::fs::write(dir.join(name), bytes).unwrap();
    }
    let t = load_trainer(&dir)
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    let p = Policy::load(&dir)
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    let _ = std::fs::remove_dir_all(&dir);
    (t, p)
}

/// Found by `value_mutated_meta_never_panics`: `config.num_envs = 2^64 − 1` overflowed
/// `num_envs × rollout_steps` in `PpoConfig::validate` ("attempt to multiply with
/// overflow"). The batch is now bounded by `MAX_BATCH_SIZE`, naming `rollout_steps`.
#[test]
fn regression_huge_num_envs_overflowed_the_batch_size() {
    let (t, p) = load_errors_with(|m| m["config"]["num_envs"] = serde_json::json!(u64::MAX));
    for msg in [t, p] {
        assert!(
            msg.contains(META_FILE) && msg.contains("rollout_steps"),
            "{msg}"
        );
    }
    let cfg = PpoConfig {
        num_envs: usize::MAX,
        ..PpoConfig::default()
    };
    assert_eq!(cfg.validate().unwrap_err().field, "rollout_steps");
}

/// Found by `value_mutated_meta_never_panics`: a hidden width of 2^64 − 1 overflowed the
/// layer layout in `Mlp::new`. Widths above `MAX_LAYER_WIDTH` are refused.
#[test]
fn regression_huge_layer_width_overflowed_the_mlp_layout() {
    let (t, p) = load_errors_with(|m| m["config"]["actor_hidden"] = serde_json::json!([u64::MAX]));
    for msg in [t, p] {
        assert!(msg.contains("actor_hidden[0]"), "{msg}");
    }
}

/// Found by `value_mutated_meta_never_panics`: `counters.global_step` (and the Adam step
/// counts) at 2^64 − 1 loaded, and the next update overflowed them. Counters above 2^53
/// are refused.
#[test]
fn regression_huge_counters_overflowed_on_the_next_update() {
    for field in ["global_step", "updates", "episodes", "step_in_stage"] {
        let (t, _) = load_errors_with(|m| m["counters"][field] = serde_json::json!(u64::MAX));
        assert!(
            t.contains(&format!("counters.{field}")) && t.contains("2^53"),
            "{t}"
        );
    }
    let (t, _) = load_errors_with(|m| m["actor_adam_step"] = serde_json::json!(u64::MAX));
    assert!(t.contains("actor_adam_step"), "{t}");
}

/// Found by `value_mutated_meta_never_panics`: an `obs_dim` of 2^64 − 1 overflowed the
/// network layout; a large but representable one made the loader allocate the networks it
/// describes before looking at the weights. The size is now checked against the model file.
#[test]
fn regression_huge_obs_dim_allocated_before_the_weights_were_checked() {
    let (t, p) = load_errors_with(|m| m["obs_dim"] = serde_json::json!(u64::MAX));
    for msg in [t, p] {
        assert!(msg.contains("obs_dim"), "{msg}");
    }
    let (t, p) = load_errors_with(|m| {
        m["obs_dim"] = serde_json::json!(1 << 20);
        m["config"]["actor_hidden"] = serde_json::json!([65536]);
    });
    for msg in [t, p] {
        assert!(
            msg.contains("describe networks larger than model.safetensors"),
            "{msg}"
        );
    }
}
