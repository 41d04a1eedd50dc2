//! numpy's `PCG64` bit generator (`numpy/random/_pcg64.pyx`, `src/pcg64/pcg64.{h,c}`):
//! Melissa O'Neill's PCG XSL-RR 128/64, a 128-bit LCG whose state is folded to 64 output bits.

use super::seed_sequence::SeedSequence;
use serde::{Deserialize, Serialize};

/// PCG's default 128-bit LCG multiplier (`PCG_DEFAULT_MULTIPLIER_128`).
const MULTIPLIER: u128 = (2_549_297_995_355_413_924u128 << 64) | 4_865_540_595_714_422_341u128;

/// numpy's `PCG64` state: the LCG (`state`, odd increment `inc`) and the 32-bit buffer.
///
/// `next_u32` takes 32-bit words from a 64-bit draw two at a time: the low half is returned
/// and the high half kept in `uinteger` with `has_uint32` set, for the next `next_u32`.
/// `next_u64` and `next_double` neither use nor clear that buffer, so 32-bit and 64-bit draws
/// interleave as in numpy. The field names are those of numpy's `bit_generator.state`.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Pcg64 {
    state: u128,
    inc: u128,
    has_uint32: bool,
    uinteger: u32,
}

impl Pcg64 {
    /// `PCG64(seed_sequence)`: four 64-bit words of `generate_state` make the initial state
    /// (words 0, 1: high, low) and the stream selector (words 2, 3), as numpy's
    /// `pcg64_set_seed` reads them; the buffer starts empty.
    pub fn new(seed: &SeedSequence) -> Self {
        let mut words = [0u64; 4];
        seed.generate_state_u64(&mut words);
        let initstate = (u128::from(words[0]) << 64) | u128::from(words[1]);
        let initseq = (u128::from(words[2]) << 64) | u128::from(words[3]);
        Self::from_seed_words(initstate, initseq)
    }

    /// PCG's `srandom_r`: the increment is the stream selector made odd, and the seed is
    /// added between two LCG steps so that nearby seeds do not give nearby states.
    fn from_seed_words(initstate: u128, initseq: u128) -> Self {
        let mut rng = Self {
            state: 0,
            inc: (initseq << 1) | 1,
            has_uint32: false,
            uinteger: 0,
        };
        rng.step();
        rng.state = rng.state.wrapping_add(initstate);
        rng.step();
        rng
    }

    /// The generator of numpy's `bit_generator.state` dict: `state["state"]["state"]`,
    /// `state["state"]["inc"]`, `has_uint32` (0 or 1 there) and `uinteger`.
    ///
    /// numpy accepts any increment here and so does this: an even one is kept as is (numpy's
    /// `pcg64_set_state` does not force it odd either).
    pub fn from_state(state: u128, inc: u128, has_uint32: bool, uinteger: u32) -> Self {
        Self {
            state,
            inc,
            has_uint32,
            uinteger,
        }
    }

    /// The LCG state (numpy's `state["state"]["state"]`).
    pub fn state(&self) -> u128 {
        self.state
    }

    /// The LCG increment (numpy's `state["state"]["inc"]`).
    pub fn inc(&self) -> u128 {
        self.inc
    }

    /// The 32-bit buffer: `Some(word)` when the next `next_u32` returns a kept high half
    /// (numpy's `has_uint32` = 1, `uinteger` = word).
    pub fn buffered_u32(&self) -> Option<u32> {
        self.has_uint32.then_some(self.uinteger)
    }

    /// numpy's raw `uinteger` field, kept after the buffered word is used (it is stale then,
    /// but it is part of numpy's state dict).
    pub fn uinteger(&self) -> u32 {
        self.uinteger
    }

    fn step(&mut self) {
        self.state = self.state.wrapping_mul(MULTIPLIER).wrapping_add(self.inc);
    }

    /// numpy's `next_uint64` (and `random_raw`): step first, then output the new state by
    /// XSL-RR: xor the halves and rotate right by the top six bits.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.step();
        let high = (self.state >> 64) as u64;
        let low = self.state as u64;
        (high ^ low).rotate_right((high >> 58) as u32)
    }

    /// numpy's `next_uint32`: the buffered high half if one is kept, otherwise the low half
    /// of a fresh 64-bit draw, keeping its high half.
    #[inline]
    pub fn next_u32(&mut self) -> u32 {
        if self.has_uint32 {
            self.has_uint32 = false;
            return self.uinteger;
        }
        let next = self.next_u64();
        self.has_uint32 = true;
        self.uinteger = (next >> 32) as u32;
        next as u32
    }

    /// numpy's `next_double`: the top 53 bits of a 64-bit draw over 2**53, in [0, 1).
    /// Does not touch the 32-bit buffer.
    #[inline]
    pub fn next_double(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / 9_007_199_254_740_992.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn next_u32_splits_one_draw_low_half_first() {
        let mut a = Pcg64::new(&SeedSequence::new(5));
        let mut b = a.clone();
        let word = b.next_u64();
        assert_eq!(a.next_u32(), word as u32);
        assert_eq!(a.buffered_u32(), Some((word >> 32) as u32));
        assert_eq!(a.next_u32(), (word >> 32) as u32);
        assert_eq!(a.buffered_u32(), None);
        assert_eq!(a, {
            let mut c = b.clone();
            c.has_uint32 = false;
            c.uinteger = (word >> 32) as u32;
            c
        });
    }

    #[test]
    fn sixty_four_bit_draws_leave_the_buffer_alone() {
        let mut a = Pcg64::new(&SeedSequence::new(9));
        let low = a.next_u32();
        let kept = a.buffered_u32();
        let _ = a.next_u64();
        let _ = a.next_double();
        assert_eq!(a.buffered_u32(), kept);
        assert_ne!(kept, Some(low));
    }

    #[test]
    fn next_double_is_in_unit_interval_and_uses_the_top_bits() {
        let mut a = Pcg64::from_state(0, 1, false, 0);
        let mut b = a.clone();
        for _ in 0..1000 {
            let x = a.next_double();
            assert!((0.0..1.0).contains(&x));
            assert_eq!(x, (b.next_u64() >> 11) as f64 / 2f64.powi(53));
        }
    }

    #[test]
    fn state_round_trips_through_json() {
        let mut rng = Pcg64::new(&SeedSequence::new(u128::MAX));
        let _ = rng.next_u32();
        let text = serde_json::to_string(&rng).unwrap();
        let back: Pcg64 = serde_json::from_str(&text).unwrap();
        assert_eq!(back, rng);
        assert!(rng.state() > u128::from(u64::MAX) && rng.inc() > u128::from(u64::MAX));
    }
}
