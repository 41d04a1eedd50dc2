//! numpy's `Generator` (`numpy/random/_generator.pyx` over `src/distributions/distributions.c`)
//! for the draws highway-env makes, on a [`Pcg64`].

use super::pcg64::Pcg64;
use super::seed_sequence::SeedSequence;
use super::ziggurat_tables::{FI, KI, NOR_INV_R, NOR_R, WI};
use serde::{Deserialize, Serialize};
use std::collections::HashSet;

/// An argument numpy rejects (with `ValueError`, or `OverflowError` for an infinite uniform
/// range): the argument and numpy's own message. Nothing is drawn when it is returned.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("invalid argument `{argument}`: {reason}")]
pub struct ArgumentError {
    /// The offending argument, by its name in numpy's signature (`high`, `scale`, `size`,
    /// `a`, `p`).
    pub argument: &'static str,
    /// numpy's message for it.
    pub reason: &'static str,
}

fn reject<T>(argument: &'static str, reason: &'static str) -> Result<T, ArgumentError> {
    Err(ArgumentError { argument, reason })
}

/// numpy's choice switches from Floyd's algorithm to a partial shuffle of the whole
/// population above this population size (when the sample is also large, see
/// [`Generator::choice_without_replacement_into`]).
const TAIL_SHUFFLE_MIN_POPULATION: usize = 10_000;
/// With `shuffle=True` (the default), the partial shuffle is used when
/// `size > population / 50`.
const TAIL_SHUFFLE_CUTOFF: usize = 50;
/// Floyd's membership test scans the picks so far up to this many, then uses a hash set.
const LINEAR_SCAN_MAX: usize = 64;

/// numpy's `Generator(PCG64(seed_sequence))`, the generator Gymnasium's `np_random(seed)`
/// returns and highway-env draws from (`env.np_random`, `road.np_random`).
///
/// Every method consumes the bit stream exactly as the numpy call named in its docs, so a
/// sequence of calls here reproduces the same sequence of calls in Python bit for bit. The
/// scalar draws do not allocate.
///
/// What each call consumes matters, because numpy's PCG64 keeps the unused half of a 64-bit
/// word for the next 32-bit draw, across calls:
/// * 64-bit words (the buffer is neither used nor cleared): `random`, `uniform`,
///   `standard_normal` / `normal`, `choice` with `p`, and `integers` whose range has more
///   than 2**32 values;
/// * 32-bit words (a kept half first): `integers` with at most 2**32 values (so
///   `integers(1, 4)`), `choice(n, size, replace=False)` (each Floyd and shuffle draw on
///   [0, j] with `j < 2**32`), `shuffle` / `permutation`;
/// * nothing: `integers` over a single value, `choice` of zero samples.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Generator {
    bit_generator: Pcg64,
}

impl Generator {
    /// Gymnasium's `gymnasium.utils.seeding.np_random(seed)`:
    /// `Generator(PCG64(SeedSequence(seed)))`.
    pub fn from_seed(seed: u64) -> Self {
        Self::from_seed_sequence(&SeedSequence::new(u128::from(seed)))
    }

    /// `Generator(PCG64(seed_sequence))`, for seeds beyond `u64` or given as words.
    pub fn from_seed_sequence(seed: &SeedSequence) -> Self {
        Self::new(Pcg64::new(seed))
    }

    /// `Generator(bit_generator)`.
    pub fn new(bit_generator: Pcg64) -> Self {
        Self { bit_generator }
    }

    /// The bit generator (numpy's `Generator.bit_generator`), for its state.
    pub fn bit_generator(&self) -> &Pcg64 {
        &self.bit_generator
    }

    /// The bit generator, to draw raw words (`bit_generator.random_raw()` is
    /// [`Pcg64::next_u64`]).
    pub fn bit_generator_mut(&mut self) -> &mut Pcg64 {
        &mut self.bit_generator
    }

    // ----- floats -------------------------------------------------------------------------

    /// `random()`: a double in [0, 1) from one 64-bit draw.
    pub fn random(&mut self) -> f64 {
        self.bit_generator.next_double()
    }

    /// `random(size=out.len())`: the same draws as that many `random()` calls.
    pub fn random_n(&mut self, out: &mut [f64]) {
        for x in out {
            *x = self.random();
        }
    }

    /// `uniform(low, high)`: `low + (high - low) * random()`, in [low, high) up to rounding
    /// (the product can round up to `high` itself for some ranges, as in numpy).
    ///
    /// numpy rejects a range `high - low` that is not finite (`OverflowError`) or negative,
    /// `-0.0` included (`ValueError`); `high == low` is allowed and returns `low`.
    pub fn uniform(&mut self, low: f64, high: f64) -> Result<f64, ArgumentError> {
        let range = uniform_range(low, high)?;
        Ok(self.uniform_unchecked(low, range))
    }

    /// `uniform(low, high, size=out.len())`: the same draws as that many `uniform` calls.
    /// Nothing is drawn when the arguments are rejected.
    pub fn uniform_n(&mut self, low: f64, high: f64, out: &mut [f64]) -> Result<(), ArgumentError> {
        let range = uniform_range(low, high)?;
        for x in out {
            *x = self.uniform_unchecked(low, range);
        }
        Ok(())
    }

    /// numpy's `random_uniform`. Written as a separate multiply and add: numpy's C is not
    /// compiled to a fused multiply-add, and Rust never contracts one implicitly.
    fn uniform_unchecked(&mut self, low: f64, range: f64) -> f64 {
        low + range * self.bit_generator.next_double()
    }

    /// `standard_normal()`: numpy's 256-strip ziggurat (`random_standard_normal`).
    ///
    /// One 64-bit draw gives the strip (low 8 bits), the sign (bit 8) and a 52-bit magnitude
    /// (bits 9..61); 99.3% of draws end there. The rest are decided with further doubles:
    /// the base strip's tail by Marsaglia's exponential method, the other strips' wedges by
    /// comparing against the density. A rejected wedge starts over with a new 64-bit draw.
    pub fn standard_normal(&mut self) -> f64 {
        loop {
            let r = self.bit_generator.next_u64();
            let idx = (r & 0xff) as usize;
            let r = r >> 8;
            let negative = r & 1 == 1;
            let rabs = (r >> 1) & 0x000f_ffff_ffff_ffff;
            // `rabs` has 52 bits, so the conversion is exact.
            let mut x = rabs as f64 * WI[idx];
            if negative {
                x = -x;
            }
            if rabs < KI[idx] {
                return x;
            }
            if idx == 0 {
                // The tail beyond NOR_R. numpy draws `1 - U` (log1p(-U)) so that the log
                // never sees 0; the tail's sign comes from bit 8 of the magnitude, not from
                // the sign bit used above.
                loop {
                    let xx = -NOR_INV_R * (-self.bit_generator.next_double()).ln_1p();
                    let yy = -(-self.bit_generator.next_double()).ln_1p();
                    if yy + yy > xx * xx {
                        return if (rabs >> 8) & 1 == 1 {
                            -(NOR_R + xx)
                        } else {
                            NOR_R + xx
                        };
                    }
                }
            }
            // The wedge between the strip's rectangle and the curve. `-0.5 * x * x` is
            // `(-0.5 * x) * x`, the C expression's order.
            let u = self.bit_generator.next_double();
            if (FI[idx - 1] - FI[idx]) * u + FI[idx] < (-0.5 * x * x).exp() {
                return x;
            }
        }
    }

    /// `standard_normal(size=out.len())`: the same draws as that many `standard_normal()`.
    pub fn standard_normal_n(&mut self, out: &mut [f64]) {
        for x in out {
            *x = self.standard_normal();
        }
    }

    /// `normal(loc, scale)`: `loc + scale * standard_normal()`. numpy rejects a negative
    /// `scale`, `-0.0` included; a NaN scale is allowed (and gives NaN).
    pub fn normal(&mut self, loc: f64, scale: f64) -> Result<f64, ArgumentError> {
        check_scale(scale)?;
        Ok(loc + scale * self.standard_normal())
    }

    /// `normal(loc, scale, size=out.len())`: the same draws as that many `normal` calls.
    pub fn normal_n(&mut self, loc: f64, scale: f64, out: &mut [f64]) -> Result<(), ArgumentError> {
        check_scale(scale)?;
        for x in out {
            *x = loc + scale * self.standard_normal();
        }
        Ok(())
    }

    // ----- integers -----------------------------------------------------------------------

    /// `integers(low, high)` with numpy's default dtype int64: uniform on [low, high).
    ///
    /// Ranges of up to 2**32 values use 32-bit draws ([`Pcg64::next_u32`], which keeps the
    /// other half of a 64-bit draw for the next 32-bit draw), larger ones 64-bit draws;
    /// both by Lemire's multiply-and-reject. A range of one value draws nothing.
    pub fn integers(&mut self, low: i64, high: i64) -> Result<i64, ArgumentError> {
        if low >= high {
            return reject("high", if low == 0 { "high <= 0" } else { "low >= high" });
        }
        Ok(self.closed_i64(low, high - 1))
    }

    /// `integers(low, high, endpoint=True)`: uniform on [low, high].
    pub fn integers_closed(&mut self, low: i64, high: i64) -> Result<i64, ArgumentError> {
        if low > high {
            return reject("high", if low == 0 { "high < 0" } else { "low > high" });
        }
        Ok(self.closed_i64(low, high))
    }

    /// `integers(low, high, size=out.len())`: the same draws as that many `integers` calls
    /// (numpy's fill loop draws one 32-bit word per value through the same buffer).
    pub fn integers_n(
        &mut self,
        low: i64,
        high: i64,
        out: &mut [i64],
    ) -> Result<(), ArgumentError> {
        if low >= high {
            return reject("high", if low == 0 { "high <= 0" } else { "low >= high" });
        }
        for x in out {
            *x = self.closed_i64(low, high - 1);
        }
        Ok(())
    }

    /// numpy's int64 path: the offset and the inclusive range as unsigned 64-bit words
    /// (two's complement, so any `low <= high` works), then `off + bounded(rng)`.
    fn closed_i64(&mut self, low: i64, high: i64) -> i64 {
        let off = low as u64;
        let rng = (high as u64).wrapping_sub(off);
        off.wrapping_add(self.bounded_u64(rng)) as i64
    }

    /// numpy's `random_bounded_uint64` (Lemire, not masked): uniform on [0, rng].
    fn bounded_u64(&mut self, rng: u64) -> u64 {
        if rng == 0 {
            0
        } else if rng < u64::from(u32::MAX) {
            u64::from(self.lemire_u32(rng as u32))
        } else if rng == u64::from(u32::MAX) {
            // Lemire needs `rng + 1` to fit: the full 32-bit range is one raw 32-bit draw.
            u64::from(self.bit_generator.next_u32())
        } else if rng == u64::MAX {
            self.bit_generator.next_u64()
        } else {
            self.lemire_u64(rng)
        }
    }

    /// Lemire's method on 32-bit words: the high half of `word * (rng + 1)` is uniform once
    /// the few low halves below `2**32 mod (rng + 1)` are rejected. The threshold's modulo
    /// is only computed when the cheap bound `rng + 1` says a rejection is possible.
    fn lemire_u32(&mut self, rng: u32) -> u32 {
        let rng_excl = rng + 1;
        let mut m = u64::from(self.bit_generator.next_u32()) * u64::from(rng_excl);
        let mut leftover = m as u32;
        if leftover < rng_excl {
            let threshold = (u32::MAX - rng) % rng_excl;
            while leftover < threshold {
                m = u64::from(self.bit_generator.next_u32()) * u64::from(rng_excl);
                leftover = m as u32;
            }
        }
        (m >> 32) as u32
    }

    /// [`Self::lemire_u32`] on 64-bit words with a 128-bit product.
    fn lemire_u64(&mut self, rng: u64) -> u64 {
        let rng_excl = rng + 1;
        let mut m = u128::from(self.bit_generator.next_u64()) * u128::from(rng_excl);
        let mut leftover = m as u64;
        if leftover < rng_excl {
            let threshold = (u64::MAX - rng) % rng_excl;
            while leftover < threshold {
                m = u128::from(self.bit_generator.next_u64()) * u128::from(rng_excl);
                leftover = m as u64;
            }
        }
        (m >> 64) as u64
    }

    /// numpy's `random_interval` (masked rejection, used by `shuffle` and `permutation`):
    /// uniform on [0, max] by drawing words masked to `max`'s bit length until one is not
    /// above `max`. 32-bit draws when `max` fits in 32 bits.
    fn interval(&mut self, max: u64) -> u64 {
        if max == 0 {
            return 0;
        }
        let mask = u64::MAX >> max.leading_zeros();
        if max <= u64::from(u32::MAX) {
            loop {
                let value = u64::from(self.bit_generator.next_u32()) & mask;
                if value <= max {
                    return value;
                }
            }
        }
        loop {
            let value = self.bit_generator.next_u64() & mask;
            if value <= max {
                return value;
            }
        }
    }

    // ----- choice, permutation, shuffle ---------------------------------------------------

    /// `choice(population, size=size, replace=False)` (with numpy's default
    /// `shuffle=True`): `size` distinct values of `0..population`, in random order. This is
    /// highway-env's `choice(range(4), size=2, replace=False)`.
    pub fn choice_without_replacement(
        &mut self,
        population: usize,
        size: usize,
    ) -> Result<Vec<usize>, ArgumentError> {
        let mut out = vec![0; size];
        self.choice_without_replacement_into(population, &mut out)?;
        Ok(out)
    }

    /// [`Self::choice_without_replacement`] with `size = out.len()`, written into `out`.
    ///
    /// numpy's two algorithms, chosen as numpy chooses them:
    /// * Floyd's: for `j` in `population - size .. population`, draw `v` in [0, j]; take `v`
    ///   unless already taken, else `j`. Then a Fisher-Yates shuffle of the picks (with
    ///   Lemire draws, unlike [`Self::shuffle`]). Allocation-free up to 64 picks.
    /// * above 10 000 values with `size > population / 50`: a Fisher-Yates shuffle of
    ///   `0..population` stopped after its last `size` positions, which are the sample
    ///   (allocates the population, as numpy does).
    ///
    /// Rejected, as by numpy: `population == 0` with `size > 0` (`a`), `size > population`
    /// (`size`).
    pub fn choice_without_replacement_into(
        &mut self,
        population: usize,
        out: &mut [usize],
    ) -> Result<(), ArgumentError> {
        let size = out.len();
        if population == 0 && size != 0 {
            return reject(
                "a",
                "a must be a positive integer unless no samples are taken",
            );
        }
        if size > population {
            return reject(
                "size",
                "Cannot take a larger sample than population when replace is False",
            );
        }
        if population > TAIL_SHUFFLE_MIN_POPULATION && size > population / TAIL_SHUFFLE_CUTOFF {
            let mut all: Vec<usize> = (0..population).collect();
            let first = (population - size).max(1);
            for i in (first..population).rev() {
                let j = self.bounded_u64(i as u64) as usize;
                all.swap(i, j);
            }
            out.copy_from_slice(&all[population - size..]);
            return Ok(());
        }
        // Floyd's algorithm. numpy keeps the picks in an open-addressing hash set; only
        // membership matters, so a scan of the picks so far (or a std set) is the same.
        let mut seen = (size > LINEAR_SCAN_MAX).then(|| HashSet::with_capacity(size));
        for (t, j) in (population - size..population).enumerate() {
            let val = self.bounded_u64(j as u64) as usize;
            out[t] = match &mut seen {
                Some(set) => {
                    if set.insert(val) {
                        val
                    } else {
                        set.insert(j);
                        j
                    }
                }
                None if out[..t].contains(&val) => j,
                None => val,
            };
        }
        for i in (1..size).rev() {
            let j = self.bounded_u64(i as u64) as usize;
            out.swap(i, j);
        }
        Ok(())
    }

    /// `choice(len(p), size=size, p=p)` (with replacement): indices drawn with
    /// probabilities `p`.
    pub fn choice_with_p(&mut self, p: &[f64], size: usize) -> Result<Vec<usize>, ArgumentError> {
        check_probabilities(p, size)?;
        // numpy's `cdf = p.cumsum(); cdf /= cdf[-1]`: a sequential running sum, each entry
        // then divided by the last.
        let mut sum = 0.0;
        let mut cdf: Vec<f64> = p
            .iter()
            .enumerate()
            .map(|(i, &x)| {
                sum = if i == 0 { x } else { sum + x };
                sum
            })
            .collect();
        let total = cdf[cdf.len() - 1];
        for c in &mut cdf {
            *c /= total;
        }
        // `cdf.searchsorted(random(size), side='right')`: the first entry above the draw.
        Ok((0..size)
            .map(|_| {
                let u = self.random();
                cdf.partition_point(|&c| c <= u)
            })
            .collect())
    }

    /// [`Self::choice_with_p`] with `size = out.len()`, written into `out` without
    /// allocating: the cumulative sums are recomputed per draw, in the same order, so they
    /// are the same doubles (a linear scan per draw: meant for short `p`).
    pub fn choice_with_p_into(
        &mut self,
        p: &[f64],
        out: &mut [usize],
    ) -> Result<(), ArgumentError> {
        check_probabilities(p, out.len())?;
        let total = p.iter().skip(1).fold(p[0], |sum, &x| sum + x);
        for o in out {
            let u = self.random();
            let mut sum = 0.0;
            let mut index = p.len() - 1;
            for (i, &x) in p.iter().enumerate() {
                sum = if i == 0 { x } else { sum + x };
                if sum / total > u {
                    index = i;
                    break;
                }
            }
            *o = index;
        }
        Ok(())
    }

    /// `permutation(n)`: `arange(n)` shuffled by [`Self::shuffle`].
    pub fn permutation(&mut self, n: usize) -> Vec<usize> {
        let mut out: Vec<usize> = (0..n).collect();
        self.shuffle(&mut out);
        out
    }

    /// `shuffle(x)` of a 1-d array or a list: Fisher-Yates from the last position down, the
    /// partner of position `i` drawn on [0, i] by masked rejection (numpy's
    /// `random_interval`, not the Lemire draws of `integers` and `choice`).
    pub fn shuffle<T>(&mut self, x: &mut [T]) {
        for i in (1..x.len()).rev() {
            let j = self.interval(i as u64) as usize;
            x.swap(i, j);
        }
    }
}

/// numpy's checks of `uniform`'s range: finite, and not negative (numpy tests the sign bit,
/// so `-0.0` is rejected too).
fn uniform_range(low: f64, high: f64) -> Result<f64, ArgumentError> {
    let range = high - low;
    if !range.is_finite() {
        return reject("high", "high - low range exceeds valid bounds");
    }
    if range.is_sign_negative() {
        return reject("high", "high - low < 0");
    }
    Ok(range)
}

/// numpy's `CONS_NON_NEGATIVE` on `normal`'s scale: the sign bit, NaN exempt.
fn check_scale(scale: f64) -> Result<(), ArgumentError> {
    if !scale.is_nan() && scale.is_sign_negative() {
        return reject("scale", "scale < 0");
    }
    Ok(())
}

/// numpy's checks of `choice(len(p), size, p=p)`, in its order: a population of zero with
/// samples to take, then the sum of `p` (Kahan-summed) NaN, a negative entry, the sum off 1
/// by more than `sqrt(f64::EPSILON)`.
fn check_probabilities(p: &[f64], size: usize) -> Result<(), ArgumentError> {
    if p.is_empty() && size != 0 {
        return reject(
            "a",
            "a must be a positive integer unless no samples are taken",
        );
    }
    let sum = kahan_sum(p);
    if sum.is_nan() {
        return reject("p", "Probabilities contain NaN");
    }
    if p.iter().any(|&x| x < 0.0) {
        return reject("p", "Probabilities are not non-negative");
    }
    if (sum - 1.0).abs() > f64::EPSILON.sqrt() {
        return reject(
            "p",
            "Probabilities do not sum to 1. See Notes section of docstring for more information.",
        );
    }
    Ok(())
}

/// numpy's `kahan_sum` (compensated summation), used only to validate `p`.
fn kahan_sum(x: &[f64]) -> f64 {
    let Some((&first, rest)) = x.split_first() else {
        return 0.0;
    };
    let mut sum = first;
    let mut c = 0.0;
    for &v in rest {
        let y = v - c;
        let t = sum + y;
        c = (t - sum) - y;
        sum = t;
    }
    sum
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rng(seed: u64) -> Generator {
        Generator::from_seed(seed)
    }

    #[test]
    fn integers_stay_in_half_open_range() {
        let mut g = rng(1);
        for &(low, high) in &[
            (1, 4),
            (0, 2),
            (-5, 5),
            (0, 1 << 40),
            (0, 1 << 32),
            (i64::MIN, i64::MAX),
            (i64::MIN, i64::MIN + 1),
            (i64::MAX - 1, i64::MAX),
        ] {
            for _ in 0..500 {
                let x = g.integers(low, high).unwrap();
                assert!(low <= x && x < high, "{x} outside [{low}, {high})");
            }
        }
        for _ in 0..500 {
            let x = g.integers_closed(i64::MIN, i64::MAX).unwrap();
            let _ = x;
            let y = g.integers_closed(-3, 3).unwrap();
            assert!((-3..=3).contains(&y));
        }
    }

    #[test]
    fn every_small_integer_is_reached() {
        let mut g = rng(2);
        let mut seen = [false; 7];
        for _ in 0..1000 {
            seen[g.integers(0, 7).unwrap() as usize] = true;
        }
        assert!(seen.iter().all(|&s| s));
    }

    #[test]
    fn a_single_value_range_draws_nothing() {
        let mut g = rng(3);
        let before = g.clone();
        assert_eq!(g.integers(10, 11), Ok(10));
        assert_eq!(g.integers_closed(-4, -4), Ok(-4));
        assert_eq!(g, before);
    }

    #[test]
    fn small_integer_draws_share_one_64_bit_word() {
        let mut g = rng(4);
        let mut raw = g.clone();
        let word = raw.bit_generator_mut().next_u64();
        // The full 32-bit range returns the raw 32-bit words: low half, then high half.
        assert_eq!(g.integers(0, 1 << 32), Ok(i64::from(word as u32)));
        assert_eq!(g.integers(0, 1 << 32), Ok(i64::from((word >> 32) as u32)));
        assert_eq!(g.bit_generator().state(), raw.bit_generator().state());
    }

    #[test]
    fn uniform_stays_in_range() {
        let mut g = rng(5);
        for &(low, high) in &[(0.0, 1.0), (3.5, 4.5), (-10.0, 10.0), (1e-300, 2e-300)] {
            for _ in 0..1000 {
                let x = g.uniform(low, high).unwrap();
                assert!(low <= x && x < high, "{x} outside [{low}, {high})");
            }
        }
        assert_eq!(g.uniform(2.5, 2.5), Ok(2.5));
        let mut out = [0.0; 64];
        g.uniform_n(-1.0, 1.0, &mut out).unwrap();
        assert!(out.iter().all(|x| (-1.0..1.0).contains(x)));
        g.random_n(&mut out);
        assert!(out.iter().all(|x| (0.0..1.0).contains(x)));
    }

    #[test]
    fn normal_moments_are_plausible() {
        let mut g = rng(6);
        let mut out = vec![0.0; 200_000];
        g.standard_normal_n(&mut out);
        let n = out.len() as f64;
        let mean = out.iter().sum::<f64>() / n;
        let var = out.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / n;
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((var - 1.0).abs() < 0.01, "variance {var}");
        // The tail beyond the base strip is reached.
        assert!(out.iter().any(|x| x.abs() > NOR_R));
        let x = g.normal(60.0, 0.0).unwrap();
        assert_eq!(x, 60.0);
    }

    #[test]
    fn choice_without_replacement_gives_distinct_values_in_range() {
        let mut g = rng(7);
        for &(pop, size) in &[
            (4, 2),
            (4, 4),
            (1, 1),
            (100, 70),
            (20_000, 1_000),
            (20_000, 300),
        ] {
            for _ in 0..20 {
                let picks = g.choice_without_replacement(pop, size).unwrap();
                assert_eq!(picks.len(), size);
                let mut sorted = picks.clone();
                sorted.sort_unstable();
                sorted.dedup();
                assert_eq!(sorted.len(), size, "repeated value in {picks:?}");
                assert!(picks.iter().all(|&v| v < pop));
            }
        }
        assert_eq!(g.choice_without_replacement(0, 0), Ok(vec![]));
        assert_eq!(g.choice_without_replacement(5, 0), Ok(vec![]));
    }

    #[test]
    fn every_ordered_pair_of_four_is_chosen() {
        let mut g = rng(8);
        let mut seen = [[false; 4]; 4];
        for _ in 0..2000 {
            let route = g.choice_without_replacement(4, 2).unwrap();
            seen[route[0]][route[1]] = true;
        }
        for (a, row) in seen.iter().enumerate() {
            for (b, &s) in row.iter().enumerate() {
                assert_eq!(s, a != b, "pair ({a}, {b})");
            }
        }
    }

    #[test]
    fn choice_with_p_follows_the_weights_and_skips_zeros() {
        let mut g = rng(9);
        let p = [0.0, 0.25, 0.0, 0.75];
        let picks = g.choice_with_p(&p, 4000).unwrap();
        assert!(picks.iter().all(|&i| i == 1 || i == 3));
        let ones = picks.iter().filter(|&&i| i == 1).count();
        assert!((900..1100).contains(&ones), "{ones}");
        // The allocation-free form draws the same.
        let mut a = rng(10);
        let mut b = a.clone();
        let mut out = [0; 50];
        a.choice_with_p_into(&[0.1, 0.2, 0.3, 0.4], &mut out)
            .unwrap();
        assert_eq!(b.choice_with_p(&[0.1, 0.2, 0.3, 0.4], 50).unwrap(), out);
        assert_eq!(a, b);
    }

    #[test]
    fn permutation_and_shuffle_permute() {
        let mut g = rng(11);
        for n in [0, 1, 2, 5, 100] {
            let mut p = g.permutation(n);
            p.sort_unstable();
            assert_eq!(p, (0..n).collect::<Vec<_>>());
        }
        let before = g.clone();
        let mut one = ["only"];
        g.shuffle(&mut one);
        let mut none: [u8; 0] = [];
        g.shuffle(&mut none);
        assert_eq!(g, before, "shuffling 0 or 1 items draws nothing");
    }

    #[test]
    fn rejected_arguments_are_named_and_draw_nothing() {
        let mut g = rng(12);
        let before = g.clone();
        let err = |argument, reason| ArgumentError { argument, reason };
        let positive = "a must be a positive integer unless no samples are taken";
        let overflow = "high - low range exceeds valid bounds";
        let too_many = "Cannot take a larger sample than population when replace is False";
        let not_one =
            "Probabilities do not sum to 1. See Notes section of docstring for more information.";
        let cases: Vec<(Result<(), ArgumentError>, ArgumentError)> = vec![
            (g.integers(4, 4).map(drop), err("high", "low >= high")),
            (g.integers(0, 0).map(drop), err("high", "high <= 0")),
            (g.integers(0, -3).map(drop), err("high", "high <= 0")),
            (g.integers_closed(1, 0).map(drop), err("high", "low > high")),
            (g.integers_closed(0, -1).map(drop), err("high", "high < 0")),
            (g.integers_n(5, 2, &mut [0; 3]), err("high", "low >= high")),
            (g.uniform(1.0, 0.0).map(drop), err("high", "high - low < 0")),
            (
                g.uniform(0.0, -0.0).map(drop),
                err("high", "high - low < 0"),
            ),
            (
                g.uniform(-f64::MAX, f64::MAX).map(drop),
                err("high", overflow),
            ),
            (g.uniform(0.0, f64::NAN).map(drop), err("high", overflow)),
            (
                g.uniform_n(0.0, f64::INFINITY, &mut [0.0; 2]),
                err("high", overflow),
            ),
            (g.normal(0.0, -1.0).map(drop), err("scale", "scale < 0")),
            (g.normal(0.0, -0.0).map(drop), err("scale", "scale < 0")),
            (
                g.normal_n(0.0, -2.0, &mut [0.0; 2]),
                err("scale", "scale < 0"),
            ),
            (
                g.choice_without_replacement(4, 5).map(drop),
                err("size", too_many),
            ),
            (
                g.choice_without_replacement(0, 1).map(drop),
                err("a", positive),
            ),
            (
                g.choice_with_p(&[0.5, f64::NAN], 1).map(drop),
                err("p", "Probabilities contain NaN"),
            ),
            (
                g.choice_with_p(&[1.5, -0.5], 1).map(drop),
                err("p", "Probabilities are not non-negative"),
            ),
            (g.choice_with_p(&[0.5, 0.4], 1).map(drop), err("p", not_one)),
            (g.choice_with_p(&[], 0).map(drop), err("p", not_one)),
            (g.choice_with_p(&[], 2).map(drop), err("a", positive)),
            (
                g.choice_with_p_into(&[0.2; 4], &mut [0; 2]),
                err("p", not_one),
            ),
        ];
        for (i, (got, want)) in cases.into_iter().enumerate() {
            assert_eq!(got, Err(want), "case {i}");
        }
        assert_eq!(g, before);
        // numpy's tolerance: within sqrt(eps) of 1 is accepted; a NaN scale is allowed.
        assert!(g.choice_with_p(&[0.5, 0.5 + 1e-9], 1).is_ok());
        assert!(g.normal(0.0, f64::NAN).unwrap().is_nan());
        let message = g.integers(2, 1).unwrap_err().to_string();
        assert_eq!(message, "invalid argument `high`: low >= high");
    }

    #[test]
    fn generator_state_round_trips_through_json() {
        let mut g = rng(13);
        let _ = g.integers(1, 4).unwrap();
        let text = serde_json::to_string(&g).unwrap();
        let mut back: Generator = serde_json::from_str(&text).unwrap();
        assert_eq!(back, g);
        assert_eq!(back.integers(0, 100), g.integers(0, 100));
        assert_eq!(
            back.standard_normal().to_bits(),
            g.standard_normal().to_bits()
        );
    }
}
