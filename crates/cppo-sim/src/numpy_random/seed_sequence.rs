//! numpy's `SeedSequence` (`numpy/random/bit_generator.pyx`): the hash that turns a seed into
//! the initial state of a bit generator.
//!
//! The entropy, a non-negative integer, is split into 32-bit words, lowest first; the words are
//! hashed into a pool of four words; `generate_state` hashes the pool, cycled, into as many
//! output words as asked. Everything is wrapping 32-bit arithmetic, as in numpy's `uint32_t`.

use serde::{Deserialize, Serialize};

/// numpy's default (and here only) pool size: 128 bits of pooled entropy.
const POOL_SIZE: usize = 4;

// numpy's hash constants (Melissa O'Neill's seed_seq_fe design).
const INIT_A: u32 = 0x43b0_d7e5;
const MULT_A: u32 = 0x931e_8875;
const INIT_B: u32 = 0x8b51_f9dd;
const MULT_B: u32 = 0x58f3_8ded;
const MIX_MULT_L: u32 = 0xca01_f9dd;
const MIX_MULT_R: u32 = 0x4973_f715;
/// Half the word width: the xorshift of every hash step.
const XSHIFT: u32 = 16;

/// numpy's `hashmix`: one hash of `value`, advancing the running multiplier `hash_const`.
///
/// The multiplier is updated *between* the xor and the multiply, so the first call xors with
/// `INIT_A` but multiplies by `INIT_A * MULT_A`.
fn hashmix(value: u32, hash_const: &mut u32) -> u32 {
    let mut value = value ^ *hash_const;
    *hash_const = hash_const.wrapping_mul(MULT_A);
    value = value.wrapping_mul(*hash_const);
    value ^ (value >> XSHIFT)
}

/// numpy's `mix`: combines two words so that either changes the result.
fn mix(x: u32, y: u32) -> u32 {
    let result = MIX_MULT_L
        .wrapping_mul(x)
        .wrapping_sub(MIX_MULT_R.wrapping_mul(y));
    result ^ (result >> XSHIFT)
}

/// numpy's `SeedSequence(entropy)` with the default pool size of 4 and no spawn key.
///
/// Only the mixed pool is kept: it is all `generate_state` reads. Spawning (`spawn_key`,
/// `spawn()`), other pool sizes and entropy drawn from the OS (`SeedSequence()`) are not
/// reproduced.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct SeedSequence {
    pool: [u32; POOL_SIZE],
}

impl SeedSequence {
    /// `SeedSequence(seed)` for a non-negative integer seed (Gymnasium's `np_random(seed)`
    /// passes its seed here unchanged).
    ///
    /// numpy splits the integer into 32-bit words, lowest first, with no leading zero words
    /// (zero is the single word `[0]`, which hashes like `[]`: short entropy is zero-padded).
    pub fn new(seed: u128) -> Self {
        let mut words = [0u32; 4];
        let mut len = 0;
        let mut rest = seed;
        loop {
            words[len] = rest as u32;
            len += 1;
            rest >>= 32;
            if rest == 0 {
                break;
            }
        }
        Self::from_words(&words[..len])
    }

    /// `SeedSequence(entropy)` from the entropy's 32-bit words as numpy's
    /// `_coerce_to_uint32_array` produces them: for an integer of any size, its words lowest
    /// first; for a sequence of integers, each element's words, concatenated. The empty
    /// slice is numpy's `SeedSequence([])`.
    pub fn from_words(entropy: &[u32]) -> Self {
        let mut pool = [0u32; POOL_SIZE];
        let mut hash_const = INIT_A;
        // The first words are hashed into the pool. Where the entropy is shorter than the
        // pool numpy keeps running the hash on zeros, so trailing zero words up to the pool
        // size do not change the result (`[7]` and `[7, 0, 0]` seed the same stream).
        for (i, slot) in pool.iter_mut().enumerate() {
            *slot = hashmix(entropy.get(i).copied().unwrap_or(0), &mut hash_const);
        }
        // Every pool word into every other one, so that late words affect early ones. The
        // hash of the source is taken afresh for each destination (the multiplier moves on).
        for src in 0..POOL_SIZE {
            for dst in 0..POOL_SIZE {
                if src != dst {
                    let hashed = hashmix(pool[src], &mut hash_const);
                    pool[dst] = mix(pool[dst], hashed);
                }
            }
        }
        // Entropy beyond the pool size is folded into every pool word.
        for &word in entropy.iter().skip(POOL_SIZE) {
            for slot in pool.iter_mut() {
                *slot = mix(*slot, hashmix(word, &mut hash_const));
            }
        }
        Self { pool }
    }

    /// The mixed entropy pool (numpy's `SeedSequence.pool`).
    pub fn pool(&self) -> [u32; POOL_SIZE] {
        self.pool
    }

    /// numpy's `generate_state(len(out), np.uint32)`: fills `out` with hashed pool words.
    pub fn generate_state_u32(&self, out: &mut [u32]) {
        let mut hash_const = INIT_B;
        for (word, &pooled) in out.iter_mut().zip(self.pool.iter().cycle()) {
            // Same order as `hashmix`, with its own multiplier chain.
            let mut value = pooled ^ hash_const;
            hash_const = hash_const.wrapping_mul(MULT_B);
            value = value.wrapping_mul(hash_const);
            *word = value ^ (value >> XSHIFT);
        }
    }

    /// numpy's `generate_state(len(out), np.uint64)`: twice as many 32-bit words, paired
    /// little-endian (the first word of a pair is the low half), whatever the host's
    /// byte order.
    pub fn generate_state_u64(&self, out: &mut [u64]) {
        // The 32-bit stream is the same whatever its length, so generate it pair by pair
        // rather than into a buffer: word `2k` and `2k + 1` of `generate_state_u32`.
        let mut hash_const = INIT_B;
        let mut pooled = self.pool.iter().cycle();
        let mut next = || {
            let mut value = pooled.next().copied().unwrap_or(0) ^ hash_const;
            hash_const = hash_const.wrapping_mul(MULT_B);
            value = value.wrapping_mul(hash_const);
            value ^ (value >> XSHIFT)
        };
        for word in out.iter_mut() {
            let low = u64::from(next());
            let high = u64::from(next());
            *word = low | (high << 32);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seed_words_are_lowest_first_and_zero_is_one_word() {
        assert_eq!(SeedSequence::new(0), SeedSequence::from_words(&[0]));
        assert_eq!(SeedSequence::new(0), SeedSequence::from_words(&[]));
        assert_eq!(
            SeedSequence::new(0x0000_0002_0000_0001),
            SeedSequence::from_words(&[1, 2])
        );
        assert_eq!(
            SeedSequence::new(u128::MAX),
            SeedSequence::from_words(&[u32::MAX; 4])
        );
    }

    #[test]
    fn trailing_zero_words_within_the_pool_are_invisible() {
        // numpy pads short entropy with zeros before hashing, so these collide (numpy's
        // gh-16539, which it fixed only for spawned sequences).
        assert_eq!(
            SeedSequence::from_words(&[7]),
            SeedSequence::from_words(&[7, 0, 0])
        );
        assert_ne!(
            SeedSequence::from_words(&[7, 0, 0, 0]),
            SeedSequence::from_words(&[7, 0, 0, 0, 0])
        );
    }

    #[test]
    fn u64_state_pairs_the_u32_state_little_endian() {
        let seq = SeedSequence::new(12345);
        let mut words = [0u32; 10];
        let mut pairs = [0u64; 5];
        seq.generate_state_u32(&mut words);
        seq.generate_state_u64(&mut pairs);
        for (k, pair) in pairs.iter().enumerate() {
            assert_eq!(*pair as u32, words[2 * k]);
            assert_eq!((*pair >> 32) as u32, words[2 * k + 1]);
        }
        // A prefix of a longer request is the shorter request.
        let mut short = [0u32; 3];
        seq.generate_state_u32(&mut short);
        assert_eq!(short, words[..3]);
    }
}
