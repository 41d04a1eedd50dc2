//! A trained policy on its own: the actor network, loadable from a checkpoint directory.

use crate::checkpoint::{self, CheckpointError, META_FILE, MODEL_FILE};
use crate::mlp::Mlp;
use crate::network::{layer_sizes, mlp_tensor_specs, ParamGroup};
use crate::ppo_loss::log_softmax;
use crate::rollout_collection::sample_categorical;
use crate::trainer::Trainer;
use crate::vec_env::{EnvDescription, VecEnv};
use crate::MlpActorCritic;
use rand::Rng;
use safetensors::SafeTensors;
use std::path::{Path, PathBuf};

/// How a policy turns logits into an action.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ActionMode {
    /// The most probable action (lowest index on ties).
    Greedy,
    /// A draw from the policy's categorical distribution.
    Sampled,
}

/// The actor of a trained agent: `act(obs) → action`.
#[derive(Clone, Debug)]
pub struct Policy {
    actor: Mlp,
    description: Option<EnvDescription>,
    source: Option<PathBuf>,
    logits: Vec<f32>,
    log_probs: Vec<f64>,
}

impl Policy {
    /// Loads the actor from the checkpoint in `dir` (`checkpoint.json` and `model.safetensors`),
    /// checking digests, tensor names and shapes.
    pub fn load(dir: &Path) -> Result<Self, CheckpointError> {
        let meta = checkpoint::read_meta(dir)?;
        let bytes = checkpoint::read_model_bytes(dir, &meta)?;
        checkpoint::check_networks_fit_model_file(dir, &meta, bytes.len(), false)?;
        let path = dir.join(MODEL_FILE);
        let sizes = layer_sizes(meta.obs_dim, &meta.config.actor_hidden, meta.num_actions);
        let mut actor = Mlp::new(&sizes, meta.config.activation);
        let st = SafeTensors::deserialize(&bytes).map_err(|e| CheckpointError::Corrupt {
            path: path.clone(),
            reason: format!("not a valid safetensors file: {e:?}"),
        })?;
        for spec in mlp_tensor_specs(&actor, "actor", ParamGroup::Actor) {
            let view = st
                .tensor(&spec.name)
                .map_err(|_| CheckpointError::MissingTensor {
                    path: path.clone(),
                    name: spec.name.clone(),
                })?;
            if view.shape() != spec.shape.as_slice() || view.dtype() != safetensors::Dtype::F32 {
                return Err(CheckpointError::WrongShape {
                    path: path.clone(),
                    name: spec.name.clone(),
                    expected: spec.shape.clone(),
                    found: view.shape().to_vec(),
                });
            }
            let out = &mut actor.params_mut()[spec.offset..spec.offset + spec.numel()];
            for (o, c) in out.iter_mut().zip(view.data().chunks_exact(4)) {
                *o = f32::from_le_bytes([c[0], c[1], c[2], c[3]]);
            }
        }
        Ok(Self::from_actor(actor, meta.env, Some(dir.join(META_FILE))))
    }

    /// The current policy of a trainer.
    pub fn from_trainer(trainer: &Trainer<MlpActorCritic>) -> Self {
        Self::from_actor(
            trainer.network().actor.clone(),
            trainer.env_description.clone(),
            None,
        )
    }

    fn from_actor(
        actor: Mlp,
        description: Option<EnvDescription>,
        source: Option<PathBuf>,
    ) -> Self {
        let a = actor.outputs();
        Self {
            actor,
            description,
            source,
            logits: Vec::new(),
            log_probs: vec![0.0; a],
        }
    }

    /// Observation length.
    pub fn obs_dim(&self) -> usize {
        self.actor.inputs()
    }

    /// Number of actions.
    pub fn num_actions(&self) -> usize {
        self.actor.outputs()
    }

    /// The environment description saved with the policy.
    pub fn description(&self) -> Option<&EnvDescription> {
        self.description.as_ref()
    }

    /// The actor network.
    pub fn actor(&self) -> &Mlp {
        &self.actor
    }

    /// Checks that `env` has this policy's observation length and action count; the error
    /// names the checkpoint file (when loaded from one) and the mismatch.
    pub fn check_env<E: VecEnv + ?Sized>(&self, env: &E) -> Result<(), CheckpointError> {
        self.check_shape(env.obs_dim(), env.num_actions())
    }

    /// [`Policy::check_env`] for an environment with observations of `obs_dim` and
    /// `num_actions` actions.
    pub fn check_shape(&self, obs_dim: usize, num_actions: usize) -> Result<(), CheckpointError> {
        let path = self
            .source
            .clone()
            .unwrap_or_else(|| PathBuf::from("<in-memory policy>"));
        let reason = if obs_dim != self.obs_dim() {
            format!(
                "observation length {} in the policy, {obs_dim} in the environment",
                self.obs_dim(),
            )
        } else if num_actions != self.num_actions() {
            format!(
                "{} actions in the policy, {num_actions} in the environment",
                self.num_actions(),
            )
        } else {
            return Ok(());
        };
        Err(CheckpointError::Incompatible { path, reason })
    }

    /// Logits `[rows × num_actions]` of observations `[rows × obs_dim]`.
    pub fn logits(&mut self, obs: &[f32], rows: usize, out: &mut [f32]) {
        self.actor.forward(obs, rows, out);
    }

    /// Greedy action for one observation.
    pub fn act(&mut self, obs: &[f32]) -> u32 {
        let mut out = [0u32];
        self.greedy_actions(obs, 1, &mut out);
        out[0]
    }

    /// The greedy action of each row of `obs [rows × obs_dim]` into `actions`.
    pub fn greedy_actions(&mut self, obs: &[f32], rows: usize, actions: &mut [u32]) {
        // Greedy acting draws nothing: the generator is never used.
        let mut unused = rand::rngs::mock::StepRng::new(0, 0);
        self.act_batch(obs, rows, ActionMode::Greedy, &mut unused, actions);
    }

    /// One action per row of `obs [rows × obs_dim]` into `actions`; `rng` is used only for
    /// [`ActionMode::Sampled`].
    pub fn act_batch<R: Rng + ?Sized>(
        &mut self,
        obs: &[f32],
        rows: usize,
        mode: ActionMode,
        rng: &mut R,
        actions: &mut [u32],
    ) {
        let a = self.num_actions();
        if self.logits.len() < rows * a {
            self.logits.resize(rows * a, 0.0);
        }
        self.actor.forward(obs, rows, &mut self.logits);
        for (r, action) in actions.iter_mut().enumerate().take(rows) {
            let z = &self.logits[r * a..(r + 1) * a];
            *action = match mode {
                ActionMode::Greedy => {
                    let mut best = 0;
                    for k in 1..a {
                        if z[k] > z[best] {
                            best = k;
                        }
                    }
                    best as u32
                }
                ActionMode::Sampled => {
                    log_softmax(z, &mut self.log_probs);
                    sample_categorical(&self.log_probs, rng.gen::<f64>()) as u32
                }
            };
        }
    }
}
