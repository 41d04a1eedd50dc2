//! The PPO losses of one minibatch and their gradients with respect to the network outputs.

/// Per-minibatch loss statistics (means over the minibatch).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PolicyLossStats {
    /// Clipped surrogate loss `mean(max(−Â ρ, −Â clip(ρ, 1−ε, 1+ε)))`.
    pub policy_loss: f64,
    /// Mean policy entropy.
    pub entropy: f64,
    /// `mean((ρ − 1) − log ρ)`.
    pub approx_kl: f64,
    /// Share of samples with `|ρ − 1| > ε`.
    pub clip_fraction: f64,
}

/// Stable log-softmax of one row into `out`.
pub fn log_softmax(logits: &[f32], out: &mut [f64]) {
    let max = logits.iter().fold(f32::NEG_INFINITY, |m, &z| m.max(z)) as f64;
    let sum: f64 = logits.iter().map(|&z| (z as f64 - max).exp()).sum();
    let lse = max + sum.ln();
    for (o, &z) in out.iter_mut().zip(logits) {
        *o = z as f64 - lse;
    }
}

/// Clipped-surrogate and entropy losses of a minibatch and `∂(L_clip − c₂ H)/∂logits`.
///
/// `logits [rows × num_actions]`; `advantages` already normalised if configured. Gradients are
/// of the minibatch *mean*; `d_logits` is overwritten.
#[allow(clippy::too_many_arguments)]
pub fn policy_loss_and_grad(
    logits: &[f32],
    num_actions: usize,
    actions: &[u32],
    old_log_probs: &[f32],
    advantages: &[f32],
    clip_epsilon: f32,
    entropy_coef: f32,
    d_logits: &mut [f32],
    log_probs_scratch: &mut [f64],
) -> PolicyLossStats {
    let inv_rows = 1.0 / actions.len() as f64;
    policy_loss_and_grad_part(
        logits,
        num_actions,
        actions,
        old_log_probs,
        advantages,
        clip_epsilon,
        entropy_coef,
        inv_rows,
        d_logits,
        log_probs_scratch,
    )
}

/// [`policy_loss_and_grad`] of a part (chunk) of a minibatch of `1 / inv_rows` rows: the
/// statistics are this part's share of the minibatch means (the parts' statistics sum to the
/// minibatch's) and the gradients are those of the minibatch mean.
#[allow(clippy::too_many_arguments)]
pub fn policy_loss_and_grad_part(
    logits: &[f32],
    num_actions: usize,
    actions: &[u32],
    old_log_probs: &[f32],
    advantages: &[f32],
    clip_epsilon: f32,
    entropy_coef: f32,
    inv_rows: f64,
    d_logits: &mut [f32],
    log_probs_scratch: &mut [f64],
) -> PolicyLossStats {
    let rows = actions.len();
    let eps = clip_epsilon as f64;
    let ent_coef = entropy_coef as f64;
    let mut stats = PolicyLossStats::default();
    let logp = &mut log_probs_scratch[..num_actions];
    for r in 0..rows {
        let z = &logits[r * num_actions..(r + 1) * num_actions];
        log_softmax(z, logp);
        let a = actions[r] as usize;
        let entropy: f64 = -logp.iter().map(|&lp| lp.exp() * lp).sum::<f64>();
        let log_ratio = logp[a] - old_log_probs[r] as f64;
        let ratio = log_ratio.exp();
        let adv = advantages[r] as f64;
        let unclipped = -adv * ratio;
        let clipped = -adv * ratio.clamp(1.0 - eps, 1.0 + eps);
        // max(unclipped, clipped): the gradient flows only through the unclipped branch.
        let d_logp = if unclipped >= clipped {
            -adv * ratio
        } else {
            0.0
        };
        stats.policy_loss += unclipped.max(clipped);
        stats.entropy += entropy;
        stats.approx_kl += (ratio - 1.0) - log_ratio;
        if (ratio - 1.0).abs() > eps {
            stats.clip_fraction += 1.0;
        }
        // ∂logp_a/∂z_k = 1[k = a] − p_k ;  ∂H/∂z_k = −p_k (log p_k + H).
        let d = &mut d_logits[r * num_actions..(r + 1) * num_actions];
        for k in 0..num_actions {
            let p = logp[k].exp();
            let indicator = if k == a { 1.0 } else { 0.0 };
            let g_pg = d_logp * (indicator - p);
            let g_ent = ent_coef * p * (logp[k] + entropy);
            d[k] = ((g_pg + g_ent) * inv_rows) as f32;
        }
    }
    stats.policy_loss *= inv_rows;
    stats.entropy *= inv_rows;
    stats.approx_kl *= inv_rows;
    stats.clip_fraction *= inv_rows;
    stats
}

/// Value loss `0.5 · mean((V − R)²)`, or with clipping range `c`
/// `0.5 · mean(max((V − R)², (V_old + clip(V − V_old, −c, c) − R)²))`, and
/// `∂(c₁ L_V)/∂V` into `d_values` (overwritten). Returns the (unscaled) loss.
pub fn value_loss_and_grad(
    values: &[f32],
    returns: &[f32],
    old_values: &[f32],
    value_clip: Option<f32>,
    value_coef: f32,
    d_values: &mut [f32],
) -> f64 {
    let inv_rows = 1.0 / values.len() as f64;
    value_loss_and_grad_part(
        values, returns, old_values, value_clip, value_coef, inv_rows, d_values,
    )
}

/// [`value_loss_and_grad`] of a part of a minibatch of `1 / inv_rows` rows: returns this part's
/// share of the minibatch loss; the gradients are those of the minibatch loss.
pub fn value_loss_and_grad_part(
    values: &[f32],
    returns: &[f32],
    old_values: &[f32],
    value_clip: Option<f32>,
    value_coef: f32,
    inv_rows: f64,
    d_values: &mut [f32],
) -> f64 {
    let rows = values.len();
    let scale = value_coef as f64 * inv_rows;
    let mut loss = 0.0f64;
    for r in 0..rows {
        let v = values[r] as f64;
        let ret = returns[r] as f64;
        let err = v - ret;
        let unclipped = err * err;
        let (sample_loss, grad) = match value_clip {
            None => (unclipped, err),
            Some(c) => {
                let old = old_values[r] as f64;
                let c = c as f64;
                let v_clipped = old + (v - old).clamp(-c, c);
                let clipped = (v_clipped - ret) * (v_clipped - ret);
                if unclipped >= clipped {
                    (unclipped, err)
                } else {
                    // The clipped branch is constant in V once clipping is active.
                    (clipped, 0.0)
                }
            }
        };
        loss += 0.5 * sample_loss;
        d_values[r] = (grad * scale) as f32;
    }
    loss * inv_rows
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn policy_gradient_matches_finite_differences() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(9);
        let (rows, na) = (16, 5);
        let logits: Vec<f32> = (0..rows * na).map(|_| rng.gen_range(-1.0..1.0)).collect();
        let actions: Vec<u32> = (0..rows).map(|_| rng.gen_range(0..na as u32)).collect();
        let adv: Vec<f32> = (0..rows).map(|_| rng.gen_range(-2.0..2.0)).collect();
        // Old log-probs near the current ones so that samples fall in all three regimes.
        let mut scratch = vec![0.0f64; na];
        let old: Vec<f32> = (0..rows)
            .map(|r| {
                log_softmax(&logits[r * na..(r + 1) * na], &mut scratch);
                (scratch[actions[r] as usize] + rng.gen_range(-0.4..0.4)) as f32
            })
            .collect();
        let total = |z: &[f32]| {
            let mut d = vec![0.0f32; rows * na];
            let mut s = vec![0.0f64; na];
            let st = policy_loss_and_grad(z, na, &actions, &old, &adv, 0.2, 0.05, &mut d, &mut s);
            (st.policy_loss - 0.05 * st.entropy, d)
        };
        let (_, grad) = total(&logits);
        let h = 1e-3f32;
        for i in 0..logits.len() {
            let mut up = logits.clone();
            up[i] += h;
            let mut down = logits.clone();
            down[i] -= h;
            let numeric = (total(&up).0 - total(&down).0) / (up[i] - down[i]) as f64;
            assert!(
                (numeric - grad[i] as f64).abs() < 1e-3,
                "logit {i}: numeric {numeric} analytic {}",
                grad[i]
            );
        }
    }

    #[test]
    fn value_gradient_matches_finite_differences_with_and_without_clipping() {
        let values = [0.5f32, -1.0, 2.0, 0.1];
        let returns = [1.0f32, -0.5, 0.0, 0.3];
        let old = [0.45f32, -0.2, 2.5, 0.05];
        for clip in [None, Some(0.2f32)] {
            let mut d = [0.0f32; 4];
            value_loss_and_grad(&values, &returns, &old, clip, 0.5, &mut d);
            for i in 0..4 {
                let h = 1e-3f32;
                let mut up = values;
                up[i] += h;
                let mut down = values;
                down[i] -= h;
                let mut tmp = [0.0f32; 4];
                let lu = 0.5 * value_loss_and_grad(&up, &returns, &old, clip, 0.5, &mut tmp);
                let ld = 0.5 * value_loss_and_grad(&down, &returns, &old, clip, 0.5, &mut tmp);
                let numeric = (lu - ld) / (up[i] - down[i]) as f64;
                assert!(
                    (numeric - d[i] as f64).abs() < 1e-3,
                    "{clip:?} {i}: {numeric} vs {}",
                    d[i]
                );
            }
        }
    }

    #[test]
    fn identical_policies_give_zero_kl_and_no_clipping() {
        let logits = [0.1f32, 0.2, -0.3, 1.0, 0.0, 0.5];
        let mut s = [0.0f64; 3];
        let old: Vec<f32> = (0..2)
            .map(|r| {
                log_softmax(&logits[r * 3..r * 3 + 3], &mut s);
                s[r] as f32
            })
            .collect();
        let mut d = [0.0f32; 6];
        let st = policy_loss_and_grad(
            &logits,
            3,
            &[0, 1],
            &old,
            &[1.0, -1.0],
            0.2,
            0.0,
            &mut d,
            &mut s,
        );
        assert!(st.approx_kl.abs() < 1e-7);
        assert_eq!(st.clip_fraction, 0.0);
        let mut expect = 0.0;
        for r in 0..2 {
            log_softmax(&logits[r * 3..r * 3 + 3], &mut s);
            expect -= s.iter().map(|lp| lp.exp() * lp).sum::<f64>() / 2.0;
        }
        assert!((st.entropy - expect).abs() < 1e-12);
        assert!(st.entropy > 0.0 && st.entropy < 3f64.ln());
    }
}
