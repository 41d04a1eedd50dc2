//! Hidden-layer activations and their derivatives expressed through the activation's output.

use serde::{Deserialize, Serialize};

/// Hidden-layer activation of the MLPs (the output layers are linear).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Activation {
    /// Hyperbolic tangent (default, as in CleanRL and Stable-Baselines3), computed with a
    /// rational approximation (max abs error < 5e-7, a few f32 ulps, checked in tests).
    #[default]
    Tanh,
    /// Rectified linear unit `max(x, 0)`.
    Relu,
}

impl Activation {
    /// Applies the activation in place.
    pub fn apply(self, x: &mut [f32]) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (checked above).
            unsafe { apply_avx2(self, x) };
            return;
        }
        apply_generic(self, x);
    }

    /// Multiplies `grad` by the derivative, given the activation's output `y` (post-activation).
    pub fn backprop(self, y: &[f32], grad: &mut [f32]) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (checked above).
            unsafe { backprop_avx2(self, y, grad) };
            return;
        }
        backprop_generic(self, y, grad);
    }

    /// PyTorch module name, used in docs and checkpoint metadata (`nn.Tanh`, `nn.ReLU`).
    pub fn torch_name(self) -> &'static str {
        match self {
            Activation::Tanh => "Tanh",
            Activation::Relu => "ReLU",
        }
    }
}

// Multiversioning: the same loops compiled for AVX2 (8 lanes instead of SSE2's 4), chosen at
// run time. Only the vector width differs: Rust never fuses a multiply and an add on its own,
// and every operation (multiply, add, IEEE division, min/max, compare) rounds as in the
// scalar code, so the results are bit-identical on both paths (tested below).

#[inline(always)]
fn apply_generic(act: Activation, x: &mut [f32]) {
    match act {
        Activation::Tanh => x.iter_mut().for_each(|v| *v = fast_tanh(*v)),
        Activation::Relu => x.iter_mut().for_each(|v| *v = v.max(0.0)),
    }
}

#[inline(always)]
fn backprop_generic(act: Activation, y: &[f32], grad: &mut [f32]) {
    match act {
        Activation::Tanh => grad.iter_mut().zip(y).for_each(|(g, &y)| *g *= 1.0 - y * y),
        Activation::Relu => grad
            .iter_mut()
            .zip(y)
            .for_each(|(g, &y)| *g = if y > 0.0 { *g } else { 0.0 }),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn apply_avx2(act: Activation, x: &mut [f32]) {
    apply_generic(act, x)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn backprop_avx2(act: Activation, y: &[f32], grad: &mut [f32]) {
    backprop_generic(act, y, grad)
}

/// Branch-free rational approximation of tanh (Eigen's `generic_fast_tanh_float`), which the
/// compiler vectorises; `std`'s scalar `tanhf` would dominate the hidden-layer cost.
#[inline(always)]
pub fn fast_tanh(x: f32) -> f32 {
    // Beyond ±7.905... the approximation equals ±1 in f32.
    const CLAMP: f32 = 7.905_311;
    const A1: f32 = 4.893_524_6e-3;
    const A3: f32 = 6.372_619_3e-4;
    const A5: f32 = 1.485_722_4e-5;
    const A7: f32 = 5.122_297e-8;
    const A9: f32 = -8.604_672e-11;
    const A11: f32 = 2.000_188e-13;
    const A13: f32 = -2.760_768_5e-16;
    const B0: f32 = 4.893_525e-3;
    const B2: f32 = 2.268_434_7e-3;
    const B4: f32 = 1.185_347_1e-4;
    const B6: f32 = 1.198_258_4e-6;
    let c = x.clamp(-CLAMP, CLAMP);
    let x2 = c * c;
    let mut p = x2 * A13 + A11;
    p = p * x2 + A9;
    p = p * x2 + A7;
    p = p * x2 + A5;
    p = p * x2 + A3;
    p = p * x2 + A1;
    p *= c;
    let mut q = x2 * B6 + B4;
    q = q * x2 + B2;
    q = q * x2 + B0;
    let y = p / q;
    // Tiny inputs: tanh(x) = x to f32 precision, and the ratio would lose the sign of -0.
    if x.abs() < 4e-4 {
        x
    } else {
        y
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_tanh_matches_std_tanh() {
        let mut worst = 0.0f64;
        let mut x = -12.0f32;
        while x <= 12.0 {
            let err = (fast_tanh(x) as f64 - (x as f64).tanh()).abs();
            worst = worst.max(err);
            x += 1e-3;
        }
        assert!(worst < 5e-7, "max abs error {worst}");
        assert_eq!(fast_tanh(0.0), 0.0);
        assert_eq!(fast_tanh(100.0), 1.0);
        assert_eq!(fast_tanh(-100.0), -1.0);
    }

    #[test]
    fn the_avx2_path_is_bit_identical_to_the_generic_one() {
        let x: Vec<f32> = (0..4099)
            .map(|i| (i as f32 - 2049.0) * 7.3e-3)
            .chain([0.0, -0.0, 1e-5, -3e-4, 8.0, -100.0, f32::NAN, f32::INFINITY])
            .collect();
        for act in [Activation::Tanh, Activation::Relu] {
            let (mut fast, mut plain) = (x.clone(), x.clone());
            act.apply(&mut fast);
            apply_generic(act, &mut plain);
            let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&fast), bits(&plain), "{act:?} apply");
            let (mut g_fast, mut g_plain) = (x.clone(), x.clone());
            act.backprop(&plain, &mut g_fast);
            backprop_generic(act, &plain, &mut g_plain);
            assert_eq!(bits(&g_fast), bits(&g_plain), "{act:?} backprop");
        }
    }

    #[test]
    fn derivatives_follow_outputs() {
        let y = [0.5f32, -0.25, 0.0];
        let mut g = [2.0f32; 3];
        Activation::Tanh.backprop(&y, &mut g);
        assert_eq!(g, [1.5, 1.875, 2.0]);
        let mut g = [2.0f32; 3];
        Activation::Relu.backprop(&y, &mut g);
        assert_eq!(g, [2.0, 0.0, 0.0]);
    }
}
