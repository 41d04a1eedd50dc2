//! Adam optimizer over one flat parameter vector, numerically as `torch.optim.Adam`.

use serde::{Deserialize, Serialize};

/// Adam hyper-parameters (except the learning rate, which is passed per step for annealing).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AdamParams {
    /// First-moment decay β₁ (default 0.9).
    pub beta1: f32,
    /// Second-moment decay β₂ (default 0.999).
    pub beta2: f32,
    /// Denominator term ε (default 1e-5, as Stable-Baselines3 and CleanRL use for PPO).
    pub eps: f32,
}

impl Default for AdamParams {
    fn default() -> Self {
        Self {
            beta1: 0.9,
            beta2: 0.999,
            eps: 1e-5,
        }
    }
}

/// Adam state for one parameter group: step count and the two moment vectors.
#[derive(Clone, Debug, PartialEq)]
pub struct Adam {
    /// Completed steps `t`.
    pub step: u64,
    /// First moments `m` (PyTorch `exp_avg`).
    pub exp_avg: Vec<f32>,
    /// Second moments `v` (PyTorch `exp_avg_sq`).
    pub exp_avg_sq: Vec<f32>,
}

impl Adam {
    /// Fresh state for `len` parameters.
    pub fn new(len: usize) -> Self {
        Self {
            step: 0,
            exp_avg: vec![0.0; len],
            exp_avg_sq: vec![0.0; len],
        }
    }

    /// Forgets the moments and the step count.
    pub fn reset(&mut self) {
        self.step = 0;
        self.exp_avg.fill(0.0);
        self.exp_avg_sq.fill(0.0);
    }

    /// One step: `m ← β₁m + (1−β₁)g`, `v ← β₂v + (1−β₂)g²`,
    /// `θ ← θ − (lr / (1−β₁ᵗ)) · m / (√v / √(1−β₂ᵗ) + ε)`.
    pub fn update(&mut self, params: &mut [f32], grads: &[f32], lr: f32, hp: &AdamParams) {
        assert!(params.len() == grads.len() && params.len() == self.exp_avg.len());
        self.step += 1;
        let t = self.step as i32;
        let bias1 = 1.0 - hp.beta1.powi(t);
        let bias2_sqrt = (1.0 - hp.beta2.powi(t)).sqrt();
        let step_size = lr / bias1;
        let (b1, b2, eps) = (hp.beta1, hp.beta2, hp.eps);
        for (((p, &g), m), v) in params
            .iter_mut()
            .zip(grads)
            .zip(self.exp_avg.iter_mut())
            .zip(self.exp_avg_sq.iter_mut())
        {
            *m = flush_subnormal(b1 * *m + (1.0 - b1) * g);
            *v = flush_subnormal(b2 * *v + (1.0 - b2) * g * g);
            let denom = v.sqrt() / bias2_sqrt + eps;
            *p -= step_size * *m / denom;
        }
    }
}

/// Zero for subnormal numbers: a moment that decays under persistently zero gradients (dead
/// units, fully clipped samples) would otherwise become subnormal, and subnormal arithmetic is
/// about 100× slower on x86. The change is below 1.2e-38 and cannot affect the update.
#[inline(always)]
fn flush_subnormal(x: f32) -> f32 {
    if x.abs() < f32::MIN_POSITIVE {
        0.0
    } else {
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_step_moves_each_parameter_by_about_lr_against_its_gradient() {
        let mut p = vec![1.0f32, -2.0, 0.5];
        let g = vec![0.3f32, -4.0, 0.0];
        let mut adam = Adam::new(3);
        adam.update(&mut p, &g, 0.01, &AdamParams::default());
        // m̂ = g, v̂ = g², so the step is lr · g / (|g| + ε).
        assert!((p[0] - (1.0 - 0.01 * 0.3 / (0.3 + 1e-5))).abs() < 1e-6);
        assert!((p[1] - (-2.0 + 0.01 * 4.0 / (4.0 + 1e-5))).abs() < 1e-6);
        assert_eq!(p[2], 0.5);
        assert_eq!(adam.step, 1);
    }

    #[test]
    fn moments_under_zero_gradients_decay_to_exact_zero() {
        let mut p = vec![1.0f32];
        let mut adam = Adam::new(1);
        adam.update(&mut p, &[1e-3], 0.01, &AdamParams::default());
        for _ in 0..2000 {
            adam.update(&mut p, &[0.0], 0.01, &AdamParams::default());
        }
        assert_eq!(adam.exp_avg[0], 0.0);
        assert!(adam.exp_avg_sq[0] > 0.0 && adam.exp_avg_sq[0].is_normal());
    }

    #[test]
    fn minimises_a_quadratic() {
        let mut p = vec![3.0f32, -1.5];
        let mut adam = Adam::new(2);
        for _ in 0..2000 {
            let g: Vec<f32> = p.iter().map(|x| 2.0 * x).collect();
            adam.update(
                &mut p,
                &g,
                0.01,
                &AdamParams {
                    eps: 1e-8,
                    ..Default::default()
                },
            );
        }
        assert!(p.iter().all(|x| x.abs() < 1e-2), "{p:?}");
    }
}
