//! Checkpoints: a directory with
//!
//! * `model.safetensors` — f32 weights named and shaped as PyTorch's `nn.Sequential` of
//!   `nn.Linear` would (`actor.0.weight [out, in]`, `actor.0.bias`, `actor.2.weight`, …,
//!   `critic.0.weight`, …), loadable with `load_state_dict` or a few lines of numpy;
//! * `trainer_state.safetensors` — Adam moments (`actor.exp_avg`, `actor.exp_avg_sq`,
//!   `critic.exp_avg`, `critic.exp_avg_sq`, flat in the parameter order of `model.safetensors`)
//!   and `next_obs [num_envs, obs_dim]`, the observations the next rollout starts from;
//! * `env_state.bin` — the environment's own serialised state, when it provides one;
//! * `checkpoint.json` — format version, resolved config, environment description, seed,
//!   counters, Adam step counts, generator state, and the length and FNV-1a 64 digest of each
//!   other file (so a truncated, corrupt or mixed-up file is detected).
//!
//! Every file is written atomically (temporary file, fsync, rename); `checkpoint.json` is written
//! last, so a crash mid-save leaves either the old checkpoint or a detectable mismatch. Loading
//! never panics: it returns a [`CheckpointError`] naming the file and the problem.

use crate::adam::Adam;
use crate::config::PpoConfig;
pub use crate::error::CheckpointError;
use crate::network::{layer_sizes, MlpActorCritic, ParamGroup, PolicyValueNet, TensorSpec};
use crate::trainer::{Counters, Trainer};
use crate::vec_env::{EnvDescription, VecEnv};
use rand_pcg::Pcg64;
use safetensors::tensor::{Dtype, SafeTensors, TensorView};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashMap};
use std::path::Path;

/// File name of the weights.
pub const MODEL_FILE: &str = "model.safetensors";
/// File name of the optimizer moments and rollout observations.
pub const TRAINER_STATE_FILE: &str = "trainer_state.safetensors";
/// File name of the environment state.
pub const ENV_STATE_FILE: &str = "env_state.bin";
/// File name of the metadata.
pub const META_FILE: &str = "checkpoint.json";
/// `format` value of `checkpoint.json`.
pub const FORMAT_NAME: &str = "cppo-ppo-checkpoint";
/// Current `version` of `checkpoint.json`.
pub const FORMAT_VERSION: u32 = 1;
/// Largest observation length or action count a checkpoint may declare.
pub const MAX_CHECKPOINT_DIM: usize = 1 << 20;
/// Largest counter (updates, steps, episodes, Adam steps) a checkpoint may hold: 2^53,
/// far beyond any run, so that continuing never overflows.
pub const MAX_CHECKPOINT_COUNTER: u64 = 1 << 53;

/// Length and FNV-1a 64 digest of a checkpoint file.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct FileDigest {
    /// Size in bytes.
    pub bytes: u64,
    /// FNV-1a 64 of the contents, 16 hex digits.
    pub fnv1a64: String,
}

/// Contents of `checkpoint.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CheckpointMeta {
    /// Always [`FORMAT_NAME`].
    pub format: String,
    /// [`FORMAT_VERSION`] when written.
    pub version: u32,
    /// Resolved configuration. Checkpoints written while `PpoConfig` had a `clip` schedule
    /// still load: that key is ignored (ε is an argument of every update).
    #[serde(deserialize_with = "config_ignoring_legacy_clip")]
    pub config: PpoConfig,
    /// Observation length of the networks.
    pub obs_dim: usize,
    /// Action count of the networks.
    pub num_actions: usize,
    /// Description of the environment last trained on.
    pub env: Option<EnvDescription>,
    /// Seed (also in `config`, repeated for readers).
    pub seed: u64,
    /// Progress counters.
    pub counters: Counters,
    /// Actor Adam step count.
    pub actor_adam_step: u64,
    /// Critic Adam step count.
    pub critic_adam_step: u64,
    /// Generator state.
    pub rng: Pcg64,
    /// Whether `next_obs` (and `env_state.bin`) continue a running environment.
    pub env_ready: bool,
    /// Digest of every other file in the checkpoint, by file name.
    pub files: BTreeMap<String, FileDigest>,
}

/// Deserializes a [`PpoConfig`], skipping the `clip` key of checkpoints written before ε
/// became an argument of every update. Every other key (and its error path, e.g.
/// `config.seed`) is handled as by `PpoConfig`'s own `Deserialize`.
fn config_ignoring_legacy_clip<'de, D>(deserializer: D) -> Result<PpoConfig, D::Error>
where
    D: serde::Deserializer<'de>,
{
    PpoConfig::deserialize(legacy_clip::SkipClip(deserializer))
}

mod legacy_clip {
    use serde::de::{self, DeserializeSeed, IntoDeserializer, MapAccess, Visitor};

    /// The key dropped from a stored `PpoConfig`.
    const LEGACY_KEY: &str = "clip";

    /// A deserializer (or visitor, or map) that passes everything through except the
    /// [`LEGACY_KEY`] entry of the map.
    pub(super) struct SkipClip<T>(pub(super) T);

    impl<'de, D: de::Deserializer<'de>> de::Deserializer<'de> for SkipClip<D> {
        type Error = D::Error;

        fn deserialize_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, D::Error> {
            self.0.deserialize_any(SkipClip(visitor))
        }

        fn deserialize_struct<V: Visitor<'de>>(
            self,
            name: &'static str,
            fields: &'static [&'static str],
            visitor: V,
        ) -> Result<V::Value, D::Error> {
            self.0.deserialize_struct(name, fields, SkipClip(visitor))
        }

        serde::forward_to_deserialize_any! {
            bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes
            byte_buf option unit unit_struct newtype_struct seq tuple tuple_struct map enum
            identifier ignored_any
        }
    }

    impl<'de, V: Visitor<'de>> Visitor<'de> for SkipClip<V> {
        type Value = V::Value;

        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            self.0.expecting(f)
        }

        fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<V::Value, A::Error> {
            self.0.visit_map(SkipClip(map))
        }
    }

    impl<'de, A: MapAccess<'de>> MapAccess<'de> for SkipClip<A> {
        type Error = A::Error;

        fn next_key_seed<K: DeserializeSeed<'de>>(
            &mut self,
            seed: K,
        ) -> Result<Option<K::Value>, A::Error> {
            while let Some(key) = self.0.next_key::<String>()? {
                if key == LEGACY_KEY {
                    self.0.next_value::<de::IgnoredAny>()?;
                    continue;
                }
                return seed.deserialize(key.into_deserializer()).map(Some);
            }
            Ok(None)
        }

        fn next_value_seed<S: DeserializeSeed<'de>>(
            &mut self,
            seed: S,
        ) -> Result<S::Value, A::Error> {
            self.0.next_value_seed(seed)
        }
    }
}

/// A trainer restored from a checkpoint, with the environment state to resume from.
pub struct LoadedTrainer {
    /// The trainer, exactly as saved.
    pub trainer: Trainer<MlpActorCritic>,
    /// The environment's saved state, if it had one; pass to [`Trainer::resume_env`].
    pub env_state: Option<Vec<u8>>,
    /// The parsed `checkpoint.json`.
    pub meta: CheckpointMeta,
}

impl LoadedTrainer {
    /// Continues on `env` (restores its saved state, or resets it when there is none) after
    /// checking that it fits; errors name `checkpoint.json` and the mismatch.
    pub fn resume_env<E: VecEnv + ?Sized>(
        &mut self,
        dir: &Path,
        env: &mut E,
    ) -> Result<(), crate::PpoError> {
        check_env_fits(&self.meta, &dir.join(META_FILE), env)?;
        let state = self.env_state.as_deref();
        self.trainer.resume_env(env, state)
    }
}

/// FNV-1a 64-bit hash.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

fn digest(bytes: &[u8]) -> FileDigest {
    FileDigest {
        bytes: bytes.len() as u64,
        fnv1a64: format!("{:016x}", fnv1a64(bytes)),
    }
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> CheckpointError + '_ {
    move |source| CheckpointError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Writes `bytes` to `path` atomically (`cppo_io::write_atomic`: temporary file in the same
/// directory, fsync, rename, fsync of the directory); the error names the path.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), CheckpointError> {
    cppo_io::write_atomic(path, bytes).map_err(io_err(path))
}

fn f32_bytes(values: &[f32]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

/// `{"format": "pt"}`: marks the file as a PyTorch state dict for Hugging Face tooling.
fn pt_metadata() -> Option<HashMap<String, String>> {
    Some(HashMap::from([("format".to_string(), "pt".to_string())]))
}

fn serialize_tensors(
    named: &[(String, Vec<usize>, Vec<u8>)],
    path: &Path,
) -> Result<Vec<u8>, CheckpointError> {
    let views: Result<Vec<(String, TensorView<'_>)>, _> = named
        .iter()
        .map(|(name, shape, bytes)| {
            TensorView::new(Dtype::F32, shape.clone(), bytes).map(|v| (name.clone(), v))
        })
        .collect();
    let corrupt = |e: safetensors::SafeTensorError| CheckpointError::Corrupt {
        path: path.to_path_buf(),
        reason: format!("cannot serialise: {e}"),
    };
    safetensors::tensor::serialize(views.map_err(corrupt)?, &pt_metadata()).map_err(corrupt)
}

/// The weights of `net` as `model.safetensors` bytes.
pub fn model_bytes<N: PolicyValueNet>(net: &N) -> Result<Vec<u8>, CheckpointError> {
    let named: Vec<(String, Vec<usize>, Vec<u8>)> = net
        .tensor_specs()
        .into_iter()
        .map(|s| {
            let data = &net.params(s.group)[s.offset..s.offset + s.numel()];
            (s.name, s.shape, f32_bytes(data))
        })
        .collect();
    serialize_tensors(&named, Path::new(MODEL_FILE))
}

impl<N: PolicyValueNet> Trainer<N> {
    /// Saves a checkpoint into `dir` (created if missing). Pass the environment to make the
    /// resume bit-identical (its [`VecEnv::save_state`] is stored).
    pub fn save_checkpoint(
        &self,
        dir: &Path,
        env: Option<&dyn VecEnv>,
    ) -> Result<(), CheckpointError> {
        std::fs::create_dir_all(dir).map_err(io_err(dir))?;
        let mut files = BTreeMap::new();

        let model = model_bytes(&self.net)?;
        write_atomic(&dir.join(MODEL_FILE), &model)?;
        files.insert(MODEL_FILE.to_string(), digest(&model));

        let state_path = dir.join(TRAINER_STATE_FILE);
        let (n, d) = (self.config.num_envs, self.net.obs_dim());
        let state = serialize_tensors(
            &[
                (
                    "actor.exp_avg".into(),
                    vec![self.actor_adam.exp_avg.len()],
                    f32_bytes(&self.actor_adam.exp_avg),
                ),
                (
                    "actor.exp_avg_sq".into(),
                    vec![self.actor_adam.exp_avg_sq.len()],
                    f32_bytes(&self.actor_adam.exp_avg_sq),
                ),
                (
                    "critic.exp_avg".into(),
                    vec![self.critic_adam.exp_avg.len()],
                    f32_bytes(&self.critic_adam.exp_avg),
                ),
                (
                    "critic.exp_avg_sq".into(),
                    vec![self.critic_adam.exp_avg_sq.len()],
                    f32_bytes(&self.critic_adam.exp_avg_sq),
                ),
                ("next_obs".into(), vec![n, d], f32_bytes(&self.next_obs)),
            ],
            &state_path,
        )?;
        write_atomic(&state_path, &state)?;
        files.insert(TRAINER_STATE_FILE.to_string(), digest(&state));

        let env_state = if self.env_ready {
            env.and_then(|e| e.save_state())
        } else {
            None
        };
        match &env_state {
            Some(bytes) => {
                write_atomic(&dir.join(ENV_STATE_FILE), bytes)?;
                files.insert(ENV_STATE_FILE.to_string(), digest(bytes));
            }
            None => {
                // A stale state from an earlier save must not be picked up.
                let stale = dir.join(ENV_STATE_FILE);
                if stale.exists() {
                    std::fs::remove_file(&stale).map_err(io_err(&stale))?;
                }
            }
        }

        let meta = CheckpointMeta {
            format: FORMAT_NAME.to_string(),
            version: FORMAT_VERSION,
            config: self.config.clone(),
            obs_dim: self.net.obs_dim(),
            num_actions: self.net.num_actions(),
            env: env
                .map(|e| e.description())
                .or_else(|| self.env_description.clone()),
            seed: self.config.seed,
            counters: self.counters,
            actor_adam_step: self.actor_adam.step,
            critic_adam_step: self.critic_adam.step,
            rng: self.rng.clone(),
            env_ready: self.env_ready,
            files,
        };
        let meta_path = dir.join(META_FILE);
        let json = serde_json::to_vec_pretty(&meta).map_err(|e| CheckpointError::Corrupt {
            path: meta_path.clone(),
            reason: format!("cannot serialise: {e}"),
        })?;
        write_atomic(&meta_path, &json)
    }
}

/// Reads and checks `checkpoint.json` of the checkpoint in `dir`.
pub fn read_meta(dir: &Path) -> Result<CheckpointMeta, CheckpointError> {
    let path = dir.join(META_FILE);
    let bytes = std::fs::read(&path).map_err(io_err(&path))?;
    // The path of the bad field (`obs_dim`) for type and missing-key errors.
    let meta: CheckpointMeta =
        serde_path_to_error::deserialize(&mut serde_json::Deserializer::from_slice(&bytes))
            .map_err(|e| {
                let field = e.path().to_string();
                let field = if field.is_empty() || field == "." {
                    String::new()
                } else {
                    format!("field `{field}`: ")
                };
                CheckpointError::Corrupt {
                    path: path.clone(),
                    reason: format!("not a valid checkpoint description: {field}{}", e.inner()),
                }
            })?;
    if meta.format != FORMAT_NAME || meta.version != FORMAT_VERSION {
        return Err(CheckpointError::Corrupt {
            path,
            reason: format!(
                "format `{}` version {}, expected `{FORMAT_NAME}` version {FORMAT_VERSION}",
                meta.format, meta.version
            ),
        });
    }
    meta.config
        .validate()
        .map_err(|source| CheckpointError::Config {
            path: path.clone(),
            source,
        })?;
    let corrupt = |field: &str, expected: String| CheckpointError::Corrupt {
        path: path.clone(),
        reason: format!("field `{field}`: expected {expected}"),
    };
    for (field, v) in [("obs_dim", meta.obs_dim), ("num_actions", meta.num_actions)] {
        if v == 0 || v > MAX_CHECKPOINT_DIM {
            return Err(corrupt(field, format!("1..={MAX_CHECKPOINT_DIM}, got {v}")));
        }
    }
    let c = &meta.counters;
    for (field, v) in [
        ("counters.updates", c.updates),
        ("counters.global_step", c.global_step),
        ("counters.episodes", c.episodes),
        ("counters.step_in_stage", c.step_in_stage),
        ("actor_adam_step", meta.actor_adam_step),
        ("critic_adam_step", meta.critic_adam_step),
    ] {
        if v > MAX_CHECKPOINT_COUNTER {
            return Err(corrupt(field, format!("at most 2^53, got {v}")));
        }
    }
    Ok(meta)
}

/// Parameters of an MLP with these layer sizes; `None` on overflow.
fn mlp_param_count(sizes: &[usize]) -> Option<usize> {
    sizes.windows(2).try_fold(0usize, |acc, w| {
        acc.checked_add(w[0].checked_mul(w[1])?.checked_add(w[1])?)
    })
}

/// Checks, before the networks are allocated, that the networks `meta` describes (the
/// actor, and the critic with `with_critic`) fit in the `model_bytes` bytes of the
/// (digest-checked) model file: a corrupt `checkpoint.json` must not ask for terabytes.
pub(crate) fn check_networks_fit_model_file(
    dir: &Path,
    meta: &CheckpointMeta,
    model_bytes: usize,
    with_critic: bool,
) -> Result<(), CheckpointError> {
    let c = &meta.config;
    let actor = mlp_param_count(&layer_sizes(
        meta.obs_dim,
        &c.actor_hidden,
        meta.num_actions,
    ));
    let critic = if with_critic {
        mlp_param_count(&layer_sizes(meta.obs_dim, &c.critic_hidden, 1))
    } else {
        Some(0)
    };
    let bytes = actor
        .zip(critic)
        .and_then(|(a, c)| a.checked_add(c))
        .and_then(|n| n.checked_mul(4));
    match bytes {
        Some(n) if n <= model_bytes => Ok(()),
        _ => Err(CheckpointError::Corrupt {
            path: dir.join(META_FILE),
            reason: format!(
                "fields `obs_dim`, `num_actions`, `config.actor_hidden`, `config.critic_hidden`: \
                 describe networks larger than {MODEL_FILE} ({model_bytes} bytes)"
            ),
        }),
    }
}

/// Reads file `name` of the checkpoint and checks it against its digest in `meta`.
fn read_checked(dir: &Path, meta: &CheckpointMeta, name: &str) -> Result<Vec<u8>, CheckpointError> {
    let path = dir.join(name);
    let expected = meta
        .files
        .get(name)
        .ok_or_else(|| CheckpointError::Corrupt {
            path: dir.join(META_FILE),
            reason: format!("no digest recorded for `{name}`"),
        })?;
    let bytes = std::fs::read(&path).map_err(io_err(&path))?;
    let found = digest(&bytes);
    if found != *expected {
        return Err(CheckpointError::Corrupt {
            path,
            reason: format!(
                "{} bytes with digest {}, checkpoint.json records {} bytes with digest {} \
                 (truncated, modified, or from another save)",
                found.bytes, found.fnv1a64, expected.bytes, expected.fnv1a64
            ),
        });
    }
    Ok(bytes)
}

fn parse_safetensors<'a>(bytes: &'a [u8], path: &Path) -> Result<SafeTensors<'a>, CheckpointError> {
    SafeTensors::deserialize(bytes).map_err(|e| CheckpointError::Corrupt {
        path: path.to_path_buf(),
        reason: format!("not a valid safetensors file: {e:?}"),
    })
}

/// Copies tensor `name` of shape `shape` (f32) from `st` into `out`.
fn read_tensor(
    st: &SafeTensors<'_>,
    path: &Path,
    name: &str,
    shape: &[usize],
    out: &mut [f32],
) -> Result<(), CheckpointError> {
    let view = st
        .tensor(name)
        .map_err(|_| CheckpointError::MissingTensor {
            path: path.to_path_buf(),
            name: name.to_string(),
        })?;
    if view.dtype() != Dtype::F32 {
        return Err(CheckpointError::BadTensor {
            path: path.to_path_buf(),
            name: name.to_string(),
            reason: format!("dtype {:?}, expected F32", view.dtype()),
        });
    }
    if view.shape() != shape {
        return Err(CheckpointError::WrongShape {
            path: path.to_path_buf(),
            name: name.to_string(),
            expected: shape.to_vec(),
            found: view.shape().to_vec(),
        });
    }
    for (o, chunk) in out.iter_mut().zip(view.data().chunks_exact(4)) {
        *o = f32::from_le_bytes([chunk[0], chunk[1], chunk[2], chunk[3]]);
    }
    Ok(())
}

/// Loads the weights in `model.safetensors` bytes into `net`, strictly: every tensor of the
/// network must be present with its shape, and no other tensor may be.
pub fn load_model_into<N: PolicyValueNet>(
    net: &mut N,
    bytes: &[u8],
    path: &Path,
) -> Result<(), CheckpointError> {
    let st = parse_safetensors(bytes, path)?;
    let specs: Vec<TensorSpec> = net.tensor_specs();
    for name in st.names() {
        if !specs.iter().any(|s| &s.name == name) {
            return Err(CheckpointError::BadTensor {
                path: path.to_path_buf(),
                name: name.clone(),
                reason: "not a tensor of this network".into(),
            });
        }
    }
    for spec in &specs {
        let n = spec.numel();
        let params = net.params_and_grads_mut(spec.group).0;
        read_tensor(
            &st,
            path,
            &spec.name,
            &spec.shape,
            &mut params[spec.offset..spec.offset + n],
        )?;
    }
    Ok(())
}

/// Checks that an environment fits a checkpoint (observation length, action count).
pub fn check_env_fits<E: VecEnv + ?Sized>(
    meta: &CheckpointMeta,
    meta_path: &Path,
    env: &E,
) -> Result<(), CheckpointError> {
    let incompatible = |reason: String| CheckpointError::Incompatible {
        path: meta_path.to_path_buf(),
        reason,
    };
    if env.obs_dim() != meta.obs_dim {
        return Err(incompatible(format!(
            "observation length {} in the checkpoint, {} in the environment",
            meta.obs_dim,
            env.obs_dim()
        )));
    }
    if env.num_actions() != meta.num_actions {
        return Err(incompatible(format!(
            "{} actions in the checkpoint, {} in the environment",
            meta.num_actions,
            env.num_actions()
        )));
    }
    Ok(())
}

/// Loads the full trainer state saved by [`Trainer::save_checkpoint`] from `dir`.
pub fn load_trainer(dir: &Path) -> Result<LoadedTrainer, CheckpointError> {
    let meta = read_meta(dir)?;
    let model = read_checked(dir, &meta, MODEL_FILE)?;
    check_networks_fit_model_file(dir, &meta, model.len(), true)?;
    let meta_path = dir.join(META_FILE);
    let mut trainer =
        Trainer::new(meta.config.clone(), meta.obs_dim, meta.num_actions).map_err(|e| {
            CheckpointError::Corrupt {
                path: meta_path.clone(),
                reason: e.to_string(),
            }
        })?;

    let model_path = dir.join(MODEL_FILE);
    load_model_into(&mut trainer.net, &model, &model_path)?;

    let state_path = dir.join(TRAINER_STATE_FILE);
    let state = read_checked(dir, &meta, TRAINER_STATE_FILE)?;
    let st = parse_safetensors(&state, &state_path)?;
    let load_adam = |prefix: &str, adam: &mut Adam, step: u64| -> Result<(), CheckpointError> {
        let len = adam.exp_avg.len();
        read_tensor(
            &st,
            &state_path,
            &format!("{prefix}.exp_avg"),
            &[len],
            &mut adam.exp_avg,
        )?;
        read_tensor(
            &st,
            &state_path,
            &format!("{prefix}.exp_avg_sq"),
            &[len],
            &mut adam.exp_avg_sq,
        )?;
        adam.step = step;
        Ok(())
    };
    load_adam("actor", &mut trainer.actor_adam, meta.actor_adam_step)?;
    load_adam("critic", &mut trainer.critic_adam, meta.critic_adam_step)?;
    let (n, d) = (meta.config.num_envs, meta.obs_dim);
    read_tensor(&st, &state_path, "next_obs", &[n, d], &mut trainer.next_obs)?;

    let env_state = if meta.files.contains_key(ENV_STATE_FILE) {
        Some(read_checked(dir, &meta, ENV_STATE_FILE)?)
    } else {
        None
    };
    trainer.rng = meta.rng.clone();
    trainer.counters = meta.counters;
    trainer.env_ready = meta.env_ready;
    trainer.env_description = meta.env.clone();
    if trainer
        .net
        .params(ParamGroup::Actor)
        .iter()
        .chain(trainer.net.params(ParamGroup::Critic))
        .any(|p| !p.is_finite())
    {
        return Err(CheckpointError::Corrupt {
            path: model_path,
            reason: "non-finite weights".into(),
        });
    }
    Ok(LoadedTrainer {
        trainer,
        env_state,
        meta,
    })
}

/// Reads the bytes of the checkpoint's weights after checking their digest.
pub(crate) fn read_model_bytes(
    dir: &Path,
    meta: &CheckpointMeta,
) -> Result<Vec<u8>, CheckpointError> {
    read_checked(dir, meta, MODEL_FILE)
}
