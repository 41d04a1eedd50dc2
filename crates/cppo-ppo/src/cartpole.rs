//! CartPole with gymnasium `CartPole-v1` dynamics, as a [`VecEnv`].
//!
//! Explicit Euler integration (gymnasium's default `kinematics_integrator = "euler"`); force
//! ±10 N; τ = 0.02 s; terminated when |x| > 2.4 m or |θ| > 12°; reward 1 on every step
//! (including the terminating one); truncated after 500 steps; reset state uniform in
//! ±0.05. State is f64 like gymnasium's numpy state; observations are its f32 cast.

use crate::vec_env::{EnvDescription, EnvError, EnvGroup, EpisodeStats, StepBuffers, VecEnv};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

/// Gravity (m/s²).
pub const GRAVITY_MPS2: f64 = 9.8;
/// Cart mass (kg).
pub const CART_MASS_KG: f64 = 1.0;
/// Pole mass (kg).
pub const POLE_MASS_KG: f64 = 0.1;
/// Half the pole's length (m), gymnasium's `length`.
pub const POLE_HALF_LENGTH_M: f64 = 0.5;
/// Magnitude of the push (N).
pub const FORCE_N: f64 = 10.0;
/// Time step (s).
pub const TAU_S: f64 = 0.02;
/// Pole angle beyond which the episode terminates (rad): 12°.
pub const THETA_THRESHOLD_RAD: f64 = 12.0 * 2.0 * std::f64::consts::PI / 360.0;
/// Cart position beyond which the episode terminates (m).
pub const X_THRESHOLD_M: f64 = 2.4;
/// Time limit of CartPole-v1 (steps).
pub const MAX_EPISODE_STEPS: u32 = 500;
/// Half-width of the uniform reset distribution of each state component.
pub const RESET_HALF_RANGE: f64 = 0.05;

/// One CartPole: state `[x, ẋ, θ, θ̇]` and its running episode.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CartPole {
    /// `[x (m), ẋ (m/s), θ (rad), θ̇ (rad/s)]`.
    pub state: [f64; 4],
    /// Steps taken in the current episode.
    pub steps: u32,
    /// Return of the current episode so far.
    pub episode_return: f64,
    rng: Pcg64,
}

impl CartPole {
    /// A cart seeded with `seed`, already reset.
    pub fn new(seed: u64) -> Self {
        let mut cart = Self {
            state: [0.0; 4],
            steps: 0,
            episode_return: 0.0,
            rng: Pcg64::seed_from_u64(seed),
        };
        cart.reset();
        cart
    }

    /// Starts a new episode from the cart's own generator.
    pub fn reset(&mut self) {
        for s in &mut self.state {
            *s = self.rng.gen_range(-RESET_HALF_RANGE..RESET_HALF_RANGE);
        }
        self.steps = 0;
        self.episode_return = 0.0;
    }

    /// Observation (f32 cast of the state).
    pub fn observe(&self, out: &mut [f32]) {
        for (o, s) in out.iter_mut().zip(&self.state) {
            *o = *s as f32;
        }
    }

    /// Advances one step with action 0 (push left) or 1 (push right); returns
    /// `(reward, terminated, truncated)`.
    pub fn step(&mut self, action: u32) -> (f32, bool, bool) {
        let [x, x_dot, theta, theta_dot] = self.state;
        let force = if action == 1 { FORCE_N } else { -FORCE_N };
        let total_mass = CART_MASS_KG + POLE_MASS_KG;
        let polemass_length = POLE_MASS_KG * POLE_HALF_LENGTH_M;
        let (sin, cos) = theta.sin_cos();
        let temp = (force + polemass_length * theta_dot * theta_dot * sin) / total_mass;
        let theta_acc = (GRAVITY_MPS2 * sin - cos * temp)
            / (POLE_HALF_LENGTH_M * (4.0 / 3.0 - POLE_MASS_KG * cos * cos / total_mass));
        let x_acc = temp - polemass_length * theta_acc * cos / total_mass;
        self.state = [
            x + TAU_S * x_dot,
            x_dot + TAU_S * x_acc,
            theta + TAU_S * theta_dot,
            theta_dot + TAU_S * theta_acc,
        ];
        self.steps += 1;
        let [x, _, theta, _] = self.state;
        let terminated = !(-X_THRESHOLD_M..=X_THRESHOLD_M).contains(&x)
            || !(-THETA_THRESHOLD_RAD..=THETA_THRESHOLD_RAD).contains(&theta);
        let truncated = self.steps >= MAX_EPISODE_STEPS;
        let reward = 1.0;
        self.episode_return += reward as f64;
        (reward, terminated, truncated && !terminated)
    }
}

/// `num_envs` CartPoles; copy `i` is seeded from `seed` and `i` (see [`VecEnv::reset`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CartPoleVecEnv {
    carts: Vec<CartPole>,
}

/// Observation features of CartPole.
pub const CARTPOLE_OBS_DIM: usize = 4;

/// Seed of copy `index` of a batch reset with `seed` (distinct streams per copy).
fn copy_seed(seed: u64, index: usize) -> u64 {
    // SplitMix64-style mixing so that nearby seeds and indices give unrelated streams.
    let mut z = seed ^ (index as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl CartPoleVecEnv {
    /// `num_envs` carts (reset with seed 0 until [`VecEnv::reset`] is called).
    pub fn new(num_envs: usize) -> Self {
        Self {
            carts: (0..num_envs)
                .map(|i| CartPole::new(copy_seed(0, i)))
                .collect(),
        }
    }

    /// The carts.
    pub fn carts(&self) -> &[CartPole] {
        &self.carts
    }
}

/// Steps `carts` (copies `first..`) with one action each into `out` (sized for them).
fn step_carts(
    first: usize,
    carts: &mut [CartPole],
    actions: &[u32],
    out: &mut StepBuffers,
) -> Result<(), EnvError> {
    if actions.len() != carts.len() {
        return Err(EnvError::new(format!(
            "CartPole: {} actions for {} envs",
            actions.len(),
            carts.len()
        )));
    }
    out.clear_episodes();
    for (i, (cart, &action)) in carts.iter_mut().zip(actions).enumerate() {
        if action > 1 {
            return Err(EnvError::new(format!(
                "CartPole: action {action} not in 0..2"
            )));
        }
        let (reward, terminated, truncated) = cart.step(action);
        out.rewards[i] = reward;
        out.terminated[i] = terminated;
        out.truncated[i] = truncated;
        let row = i * CARTPOLE_OBS_DIM..(i + 1) * CARTPOLE_OBS_DIM;
        if terminated || truncated {
            cart.observe(&mut out.final_obs[row.clone()]);
            out.push_episode(
                EpisodeStats {
                    env_index: first + i,
                    episode_return: cart.episode_return,
                    length: cart.steps,
                },
                &[],
            );
            cart.reset();
        }
        cart.observe(&mut out.obs[row]);
    }
    Ok(())
}

/// Consecutive carts of a [`CartPoleVecEnv`], stepped on their own.
struct CartPoleGroup<'a> {
    first: usize,
    carts: &'a mut [CartPole],
}

impl EnvGroup for CartPoleGroup<'_> {
    fn first_env(&self) -> usize {
        self.first
    }

    fn num_envs(&self) -> usize {
        self.carts.len()
    }

    fn step(&mut self, actions: &[u32], out: &mut StepBuffers) -> Result<(), EnvError> {
        step_carts(self.first, self.carts, actions, out)
    }
}

impl VecEnv for CartPoleVecEnv {
    fn description(&self) -> EnvDescription {
        EnvDescription {
            name: "CartPole-v1".into(),
            obs_shape: vec![CARTPOLE_OBS_DIM],
            action_names: vec!["push_left".into(), "push_right".into()],
            episode_info: vec![],
            outcome: None,
            extra: serde_json::json!({
                "obs_features": ["cart_position_m", "cart_velocity_mps", "pole_angle_rad",
                                 "pole_angular_velocity_radps"],
                "max_episode_steps": MAX_EPISODE_STEPS,
            }),
        }
    }

    fn num_envs(&self) -> usize {
        self.carts.len()
    }

    fn obs_dim(&self) -> usize {
        CARTPOLE_OBS_DIM
    }

    fn num_actions(&self) -> usize {
        2
    }

    fn reset(&mut self, seed: u64, obs: &mut [f32]) -> Result<(), EnvError> {
        for (i, (cart, row)) in self
            .carts
            .iter_mut()
            .zip(obs.chunks_exact_mut(CARTPOLE_OBS_DIM))
            .enumerate()
        {
            *cart = CartPole::new(copy_seed(seed, i));
            cart.observe(row);
        }
        Ok(())
    }

    fn step(&mut self, actions: &[u32], out: &mut StepBuffers) -> Result<(), EnvError> {
        step_carts(0, &mut self.carts, actions, out)
    }

    fn groups(&mut self, group_envs: usize) -> Option<Vec<Box<dyn EnvGroup + Send + '_>>> {
        let groups = self
            .carts
            .chunks_mut(group_envs.max(1))
            .enumerate()
            .map(|(g, carts)| {
                Box::new(CartPoleGroup {
                    first: g * group_envs,
                    carts,
                }) as Box<dyn EnvGroup + Send + '_>
            })
            .collect();
        Some(groups)
    }

    fn save_state(&self) -> Option<Vec<u8>> {
        serde_json::to_vec(self).ok()
    }

    fn restore_state(&mut self, state: &[u8]) -> Result<(), EnvError> {
        let restored: CartPoleVecEnv = serde_json::from_slice(state)
            .map_err(|e| EnvError::new(format!("CartPole state: {e}")))?;
        if restored.carts.len() != self.carts.len() {
            return Err(EnvError::new(format!(
                "CartPole state has {} envs, this env has {}",
                restored.carts.len(),
                self.carts.len()
            )));
        }
        *self = restored;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_step_matches_gymnasium_equations() {
        let mut cart = CartPole::new(0);
        cart.state = [0.01, -0.02, 0.03, 0.04];
        let (r, term, trunc) = cart.step(1);
        // Hand-computed from gymnasium's cartpole.py with force = +10.
        let (s, c) = 0.03f64.sin_cos();
        let temp = (10.0 + 0.05 * 0.04 * 0.04 * s) / 1.1;
        let tacc = (9.8 * s - c * temp) / (0.5 * (4.0 / 3.0 - 0.1 * c * c / 1.1));
        let xacc = temp - 0.05 * tacc * c / 1.1;
        assert_eq!(
            cart.state,
            [
                0.01 + 0.02 * -0.02,
                -0.02 + 0.02 * xacc,
                0.03 + 0.02 * 0.04,
                0.04 + 0.02 * tacc
            ]
        );
        assert_eq!((r, term, trunc), (1.0, false, false));
    }

    #[test]
    fn terminates_past_thresholds_and_truncates_at_500() {
        let mut cart = CartPole::new(0);
        cart.state = [2.399, 1.0, 0.0, 0.0];
        assert!(cart.step(1).1);
        let mut cart = CartPole::new(0);
        cart.state = [0.0, 0.0, 0.2094, 1.0];
        assert!(cart.step(0).1);
        let mut cart = CartPole::new(0);
        cart.steps = MAX_EPISODE_STEPS - 1;
        assert_eq!(cart.step(0), (1.0, false, true));
    }

    #[test]
    fn vec_env_auto_resets_and_reports_episodes() {
        let mut env = CartPoleVecEnv::new(3);
        let mut obs = vec![0.0; 12];
        env.reset(7, &mut obs).unwrap();
        assert!(obs.iter().all(|o| o.abs() <= 0.05));
        let mut buf = StepBuffers::new(3, 4, 0);
        let mut finished = 0;
        let mut steps = 0;
        while finished < 3 {
            env.step(&[1, 1, 1], &mut buf).unwrap();
            steps += 1;
            for e in buf.episodes() {
                assert!(buf.terminated[e.env_index]);
                assert_eq!(e.episode_return, e.length as f64);
                assert!(buf.obs_row(e.env_index).iter().all(|o| o.abs() <= 0.05));
                finished += 1;
            }
        }
        assert!(steps < 100, "always pushing right fails quickly");
    }

    #[test]
    fn state_round_trips_and_continues_identically() {
        let mut env = CartPoleVecEnv::new(2);
        let mut obs = vec![0.0; 8];
        env.reset(1, &mut obs).unwrap();
        let mut buf = StepBuffers::new(2, 4, 0);
        for _ in 0..30 {
            env.step(&[0, 1], &mut buf).unwrap();
        }
        let saved = env.save_state().unwrap();
        let mut copy = CartPoleVecEnv::new(2);
        copy.restore_state(&saved).unwrap();
        let mut buf2 = StepBuffers::new(2, 4, 0);
        for t in 0..100 {
            let a = [(t % 2) as u32, 1];
            env.step(&a, &mut buf).unwrap();
            copy.step(&a, &mut buf2).unwrap();
            assert_eq!(buf.obs, buf2.obs);
        }
        assert!(CartPoleVecEnv::new(3).restore_state(&saved).is_err());
        assert!(copy.restore_state(b"{not json").is_err());
    }
}
