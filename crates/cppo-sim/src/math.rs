//! Small numeric helpers shared by the whole simulator.
//!
//! They follow highway-env's `utils.py` operation for operation (same formulas, same
//! order), so that results agree with the Python package to the last few ULPs.

use serde::{Deserialize, Serialize};
use std::ops::{Add, AddAssign, Mul, Neg, Sub};

/// A 2-D vector in the world frame (metres or m/s). The world frame is highway-env's
/// screen frame: +x to the right, **+y downwards**.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(from = "[f64; 2]", into = "[f64; 2]")]
pub struct Vec2 {
    pub x: f64,
    pub y: f64,
}

impl Vec2 {
    pub const ZERO: Vec2 = Vec2 { x: 0.0, y: 0.0 };

    #[inline]
    pub const fn new(x: f64, y: f64) -> Self {
        Vec2 { x, y }
    }

    /// Unit vector of heading `h` (radians).
    #[inline]
    pub fn from_heading(h: f64) -> Self {
        Vec2::new(h.cos(), h.sin())
    }

    /// Dot product as numpy/OpenBLAS evaluates `np.dot` on 2-vectors on the recording
    /// machine: `fma(y, o.y, x·o.x)`. The fused form keeps replays of chaotic low-speed
    /// scenes bit-exact (a plain sum drifts by 1 ULP, which the steering loop amplifies).
    #[inline]
    pub fn dot(self, o: Vec2) -> f64 {
        fused_mul_add(self.y, o.y, self.x * o.x)
    }

    /// Euclidean norm as `np.linalg.norm` evaluates it on a 2-vector: `sqrt(fma(y, y, x²))`.
    #[inline]
    pub fn norm(self) -> f64 {
        fused_mul_add(self.y, self.y, self.x * self.x).sqrt()
    }

    #[inline]
    pub fn is_finite(self) -> bool {
        self.x.is_finite() && self.y.is_finite()
    }
}

/// `a · b + c` rounded once, exactly `f64::mul_add`, but inline on the CPU's FMA instruction
/// when it has one (checked at run time, cached). Without the `fma` target feature (the
/// default x86-64 target) `mul_add` is an out-of-line call into the fma routine, which cost
/// about 2 % of a training run and more of a simulator benchmark (docs/PERFORMANCE.md);
/// the instruction computes the same correctly rounded result, so results are bit-identical
/// with and without it (tested below).
#[inline(always)]
pub fn fused_mul_add(a: f64, b: f64, c: f64) -> f64 {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("fma") {
            let mut acc = c;
            // SAFETY: the CPU has FMA3 (checked above); the instruction reads and writes only
            // the three registers, `acc = a · b + acc` with one rounding.
            unsafe {
                std::arch::asm!(
                    "vfmadd231sd {acc}, {a}, {b}",
                    acc = inout(xmm_reg) acc,
                    a = in(xmm_reg) a,
                    b = in(xmm_reg) b,
                    options(pure, nomem, nostack, preserves_flags),
                );
            }
            return acc;
        }
    }
    a.mul_add(b, c)
}

impl From<[f64; 2]> for Vec2 {
    fn from(a: [f64; 2]) -> Self {
        Vec2::new(a[0], a[1])
    }
}

impl From<Vec2> for [f64; 2] {
    fn from(v: Vec2) -> Self {
        [v.x, v.y]
    }
}

impl Add for Vec2 {
    type Output = Vec2;
    #[inline]
    fn add(self, o: Vec2) -> Vec2 {
        Vec2::new(self.x + o.x, self.y + o.y)
    }
}

impl AddAssign for Vec2 {
    #[inline]
    fn add_assign(&mut self, o: Vec2) {
        self.x += o.x;
        self.y += o.y;
    }
}

impl Sub for Vec2 {
    type Output = Vec2;
    #[inline]
    fn sub(self, o: Vec2) -> Vec2 {
        Vec2::new(self.x - o.x, self.y - o.y)
    }
}

impl Mul<f64> for Vec2 {
    type Output = Vec2;
    #[inline]
    fn mul(self, k: f64) -> Vec2 {
        Vec2::new(self.x * k, self.y * k)
    }
}

impl Mul<Vec2> for f64 {
    type Output = Vec2;
    #[inline]
    fn mul(self, v: Vec2) -> Vec2 {
        Vec2::new(self * v.x, self * v.y)
    }
}

impl Neg for Vec2 {
    type Output = Vec2;
    #[inline]
    fn neg(self) -> Vec2 {
        Vec2::new(-self.x, -self.y)
    }
}

/// Python's floored float modulo `a % b` (the result takes the sign of `b`).
#[inline]
pub fn py_mod(a: f64, b: f64) -> f64 {
    // Fast path, exact: fmod(a, b) = a when 0 ≤ a < b (the common case of wrap_to_pi).
    if 0.0 <= a && a < b {
        return a;
    }
    let m = a % b;
    if m != 0.0 && ((b < 0.0) != (m < 0.0)) {
        m + b
    } else {
        m
    }
}

/// `wrap_to_pi(x) = ((x + π) mod 2π) − π` with the floored modulo; result in [−π, π).
#[inline]
pub fn wrap_to_pi(x: f64) -> f64 {
    py_mod(x + std::f64::consts::PI, 2.0 * std::f64::consts::PI) - std::f64::consts::PI
}

/// highway-env's `not_zero`: `x` if |x| > 0.01, otherwise ±0.01 with the sign of `x`
/// (+0.01 for x = 0). Guards divisions by speeds and gaps.
#[inline]
pub fn not_zero(x: f64) -> f64 {
    const EPS: f64 = 0.01;
    if x.abs() > EPS {
        x
    } else if x >= 0.0 {
        EPS
    } else {
        -EPS
    }
}

/// Linear map of `v` from [a0, a1] to [b0, b1], without clipping.
#[inline]
pub fn lmap(v: f64, a: [f64; 2], b: [f64; 2]) -> f64 {
    b[0] + (v - a[0]) * (b[1] - b[0]) / (a[1] - a[0])
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn fused_mul_add_is_bit_identical_to_mul_add() {
        // Cases where one rounding and two roundings differ, signed zeros, infinities, NaN,
        // subnormals, plus a deterministic spread of ordinary values.
        let mut cases = vec![
            (1.0 + f64::EPSILON, 1.0 - f64::EPSILON, -1.0),
            (0.1, 10.0, -1.0),
            (-0.0, 0.0, -0.0),
            (f64::INFINITY, 0.0, 1.0),
            (f64::NAN, 1.0, 1.0),
            (f64::MIN_POSITIVE, 0.5, 0.0),
            (1e308, 10.0, -1e308),
        ];
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        for _ in 0..10_000 {
            let mut next = || {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                f64::from_bits((x & 0x000f_ffff_ffff_ffff) | 0x3fe0_0000_0000_0000) - 0.75
            };
            cases.push((next(), next() * 37.0, next()));
        }
        let mut differs_from_unfused = 0;
        for (a, b, c) in cases {
            let (got, want) = (fused_mul_add(a, b, c), a.mul_add(b, c));
            assert!(
                got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan()),
                "fma({a:e}, {b:e}, {c:e}) = {got:e}, mul_add gives {want:e}"
            );
            differs_from_unfused += usize::from(got != a * b + c);
        }
        // The cases do exercise the single rounding.
        assert!(differs_from_unfused > 100, "{differs_from_unfused}");
    }

    #[test]
    fn wrap_is_floored_and_half_open() {
        assert_eq!(wrap_to_pi(PI), -PI);
        assert!((wrap_to_pi(-PI - 0.1) - (PI - 0.1)).abs() < 1e-12);
        assert!((wrap_to_pi(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-12);
        assert_eq!(wrap_to_pi(0.0), 0.0);
    }

    #[test]
    fn py_mod_takes_sign_of_divisor() {
        assert_eq!(py_mod(-0.25, 1.0), 0.75);
        assert_eq!(py_mod(1.25, 1.0), 0.25);
    }

    #[test]
    fn not_zero_keeps_sign() {
        assert_eq!(not_zero(0.0), 0.01);
        assert_eq!(not_zero(-0.001), -0.01);
        assert_eq!(not_zero(0.5), 0.5);
    }
}
