//! The network interface the PPO loop needs, and its MLP implementation (the paper's networks).

use crate::activation::Activation;
use crate::mlp::{Mlp, MlpScratch};
use rand::Rng;

/// Which parameter group (each group has its own optimizer and learning rate).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ParamGroup {
    /// Policy network parameters.
    Actor,
    /// Value network parameters.
    Critic,
}

/// One named tensor of a network: a slice `[offset, offset + numel)` of a group's flat
/// parameters, named and shaped as PyTorch would (`actor.0.weight`, `[out, in]`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TensorSpec {
    /// PyTorch `state_dict` key.
    pub name: String,
    /// Shape, PyTorch order.
    pub shape: Vec<usize>,
    /// Group whose flat parameter vector holds it.
    pub group: ParamGroup,
    /// Offset in that flat vector.
    pub offset: usize,
}

impl TensorSpec {
    /// Number of elements.
    pub fn numel(&self) -> usize {
        self.shape.iter().product()
    }
}

/// A separate policy network (observations → action logits) and value network
/// (observations → one value), with flat parameter and gradient vectors per group.
///
/// The PPO loop only talks to this trait, so another backend (for example a general framework
/// for other architectures) can be added without touching it. Contract: `*_backward` follows
/// the matching `*_forward` on the same observations and overwrites that group's gradients.
///
/// The `*_with` methods are the same passes with the caller's [`PolicyValueNet::Scratch`] and
/// gradient buffers: they only read the network, so the data-parallel minibatch gradient runs
/// them on several threads at once (one scratch per chunk of rows).
pub trait PolicyValueNet: Sync {
    /// What one forward pass keeps for its backward pass, for both networks.
    type Scratch: Send;
    /// An empty scratch.
    fn new_scratch(&self) -> Self::Scratch;
    /// [`PolicyValueNet::actor_forward`] into the caller's scratch.
    fn actor_forward_with(
        &self,
        s: &mut Self::Scratch,
        obs: &[f32],
        rows: usize,
        logits: &mut [f32],
    );
    /// [`PolicyValueNet::critic_forward`] into the caller's scratch.
    fn critic_forward_with(
        &self,
        s: &mut Self::Scratch,
        obs: &[f32],
        rows: usize,
        values: &mut [f32],
    );
    /// Actor gradients (the length of the actor's parameters, overwritten) after
    /// [`PolicyValueNet::actor_forward_with`] on the same observations and scratch.
    fn actor_backward_with(
        &self,
        s: &mut Self::Scratch,
        obs: &[f32],
        d_logits: &[f32],
        grads: &mut [f32],
    );
    /// Critic gradients, as [`PolicyValueNet::actor_backward_with`].
    fn critic_backward_with(
        &self,
        s: &mut Self::Scratch,
        obs: &[f32],
        d_values: &[f32],
        grads: &mut [f32],
    );
    /// Observation features per row.
    fn obs_dim(&self) -> usize;
    /// Number of discrete actions (logits per row).
    fn num_actions(&self) -> usize;
    /// Logits `[rows, num_actions]` for observations `[rows, obs_dim]`.
    fn actor_forward(&mut self, obs: &[f32], rows: usize, logits: &mut [f32]);
    /// Values `[rows]` for observations `[rows, obs_dim]`.
    fn critic_forward(&mut self, obs: &[f32], rows: usize, values: &mut [f32]);
    /// Actor gradients from `∂L/∂logits [rows, num_actions]`.
    fn actor_backward(&mut self, obs: &[f32], d_logits: &[f32]);
    /// Critic gradients from `∂L/∂values [rows]`.
    fn critic_backward(&mut self, obs: &[f32], d_values: &[f32]);
    /// Flat parameters of a group.
    fn params(&self, group: ParamGroup) -> &[f32];
    /// Flat parameters (mutable) and gradients of a group.
    fn params_and_grads_mut(&mut self, group: ParamGroup) -> (&mut [f32], &mut [f32]);
    /// Named tensors covering every parameter, in `state_dict` order.
    fn tensor_specs(&self) -> Vec<TensorSpec>;
    /// Re-initialises the critic (for a curriculum that wants a fresh value function).
    fn reset_critic(&mut self, rng: &mut dyn rand::RngCore);
}

/// Orthogonal-init gain of hidden layers (CleanRL: √2).
pub const HIDDEN_GAIN: f64 = std::f64::consts::SQRT_2;
/// Orthogonal-init gain of the policy head (CleanRL: 0.01, near-uniform initial policy).
pub const POLICY_HEAD_GAIN: f64 = 0.01;
/// Orthogonal-init gain of the value head (CleanRL: 1).
pub const VALUE_HEAD_GAIN: f64 = 1.0;

/// The paper's networks: actor `obs → 128 → A`, critic `obs → 64 → 1` by default, hidden
/// activation tanh, orthogonal initialisation, exported as `actor.*` / `critic.*`.
#[derive(Clone, Debug)]
pub struct MlpActorCritic {
    /// Policy network.
    pub actor: Mlp,
    /// Value network.
    pub critic: Mlp,
}

impl MlpActorCritic {
    /// Builds and initialises both networks from `rng` (actor first, then critic).
    pub fn new<R: Rng + ?Sized>(
        obs_dim: usize,
        num_actions: usize,
        actor_hidden: &[usize],
        critic_hidden: &[usize],
        activation: Activation,
        rng: &mut R,
    ) -> Self {
        let mut actor = Mlp::new(&layer_sizes(obs_dim, actor_hidden, num_actions), activation);
        let mut critic = Mlp::new(&layer_sizes(obs_dim, critic_hidden, 1), activation);
        actor.init_orthogonal(rng, HIDDEN_GAIN, POLICY_HEAD_GAIN);
        critic.init_orthogonal(rng, HIDDEN_GAIN, VALUE_HEAD_GAIN);
        Self { actor, critic }
    }

    fn mlp(&self, group: ParamGroup) -> &Mlp {
        match group {
            ParamGroup::Actor => &self.actor,
            ParamGroup::Critic => &self.critic,
        }
    }
}

/// `[inputs, hidden…, outputs]`.
pub fn layer_sizes(inputs: usize, hidden: &[usize], outputs: usize) -> Vec<usize> {
    let mut sizes = Vec::with_capacity(hidden.len() + 2);
    sizes.push(inputs);
    sizes.extend_from_slice(hidden);
    sizes.push(outputs);
    sizes
}

/// Tensor specs of one MLP as `nn.Sequential(Linear, act, Linear, …)` under `prefix`: the
/// `Linear` of layer `l` has Sequential index `2 l`.
pub fn mlp_tensor_specs(mlp: &Mlp, prefix: &str, group: ParamGroup) -> Vec<TensorSpec> {
    let mut specs = Vec::with_capacity(2 * mlp.layers().len());
    for (l, layout) in mlp.layers().iter().enumerate() {
        specs.push(TensorSpec {
            name: format!("{prefix}.{}.weight", 2 * l),
            shape: vec![layout.outputs, layout.inputs],
            group,
            offset: layout.weight_offset,
        });
        specs.push(TensorSpec {
            name: format!("{prefix}.{}.bias", 2 * l),
            shape: vec![layout.outputs],
            group,
            offset: layout.bias_offset,
        });
    }
    specs
}

/// Forward-pass state of both networks of [`MlpActorCritic`].
#[derive(Clone, Debug, Default)]
pub struct ActorCriticScratch {
    actor: MlpScratch,
    critic: MlpScratch,
}

impl PolicyValueNet for MlpActorCritic {
    type Scratch = ActorCriticScratch;

    fn new_scratch(&self) -> ActorCriticScratch {
        ActorCriticScratch {
            actor: self.actor.new_scratch(),
            critic: self.critic.new_scratch(),
        }
    }

    fn actor_forward_with(
        &self,
        s: &mut ActorCriticScratch,
        obs: &[f32],
        rows: usize,
        logits: &mut [f32],
    ) {
        self.actor.forward_with(&mut s.actor, obs, rows, logits);
    }

    fn critic_forward_with(
        &self,
        s: &mut ActorCriticScratch,
        obs: &[f32],
        rows: usize,
        values: &mut [f32],
    ) {
        self.critic.forward_with(&mut s.critic, obs, rows, values);
    }

    fn actor_backward_with(
        &self,
        s: &mut ActorCriticScratch,
        obs: &[f32],
        d_logits: &[f32],
        grads: &mut [f32],
    ) {
        self.actor.backward_with(&mut s.actor, obs, d_logits, grads);
    }

    fn critic_backward_with(
        &self,
        s: &mut ActorCriticScratch,
        obs: &[f32],
        d_values: &[f32],
        grads: &mut [f32],
    ) {
        self.critic
            .backward_with(&mut s.critic, obs, d_values, grads);
    }

    fn obs_dim(&self) -> usize {
        self.actor.inputs()
    }

    fn num_actions(&self) -> usize {
        self.actor.outputs()
    }

    fn actor_forward(&mut self, obs: &[f32], rows: usize, logits: &mut [f32]) {
        self.actor.forward(obs, rows, logits);
    }

    fn critic_forward(&mut self, obs: &[f32], rows: usize, values: &mut [f32]) {
        self.critic.forward(obs, rows, values);
    }

    fn actor_backward(&mut self, obs: &[f32], d_logits: &[f32]) {
        self.actor.backward(obs, d_logits);
    }

    fn critic_backward(&mut self, obs: &[f32], d_values: &[f32]) {
        self.critic.backward(obs, d_values);
    }

    fn params(&self, group: ParamGroup) -> &[f32] {
        self.mlp(group).params()
    }

    fn params_and_grads_mut(&mut self, group: ParamGroup) -> (&mut [f32], &mut [f32]) {
        match group {
            ParamGroup::Actor => self.actor.params_and_grads_mut(),
            ParamGroup::Critic => self.critic.params_and_grads_mut(),
        }
    }

    fn tensor_specs(&self) -> Vec<TensorSpec> {
        let mut specs = mlp_tensor_specs(&self.actor, "actor", ParamGroup::Actor);
        specs.extend(mlp_tensor_specs(&self.critic, "critic", ParamGroup::Critic));
        specs
    }

    fn reset_critic(&mut self, rng: &mut dyn rand::RngCore) {
        self.critic
            .init_orthogonal(rng, HIDDEN_GAIN, VALUE_HEAD_GAIN);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn tensor_names_follow_nn_sequential() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(0);
        let net = MlpActorCritic::new(105, 5, &[128], &[64], Activation::Tanh, &mut rng);
        let names: Vec<(String, Vec<usize>)> = net
            .tensor_specs()
            .into_iter()
            .map(|s| (s.name, s.shape))
            .collect();
        assert_eq!(
            names,
            vec![
                ("actor.0.weight".to_string(), vec![128, 105]),
                ("actor.0.bias".to_string(), vec![128]),
                ("actor.2.weight".to_string(), vec![5, 128]),
                ("actor.2.bias".to_string(), vec![5]),
                ("critic.0.weight".to_string(), vec![64, 105]),
                ("critic.0.bias".to_string(), vec![64]),
                ("critic.2.weight".to_string(), vec![1, 64]),
                ("critic.2.bias".to_string(), vec![1]),
            ]
        );
    }
}
