//! numpy's random generator, bit for bit: the numbers highway-env 1.12.1 draws through
//! Gymnasium's `np_random`.
//!
//! Gymnasium's `gymnasium.utils.seeding.np_random(seed)` returns
//! `numpy.random.Generator(PCG64(SeedSequence(seed)))`; [`Generator::from_seed`] builds the
//! same generator, and a sequence of calls on it returns the same doubles and integers as the
//! same sequence of calls in Python (numpy 2.x; checked against numpy 2.4.6 by
//! `tests/numpy_random.rs` with vectors that `tools/numpy_random/make_vectors.py` writes
//! from numpy itself).
//!
//! Reproduced:
//! * [`SeedSequence`] from a non-negative integer (up to `u128`) or from its 32-bit words
//!   (any length, so any Python int or list of ints), `generate_state` in 32- and 64-bit
//!   words; pool size 4.
//! * [`Pcg64`]: seeding, the 128-bit LCG step, the XSL-RR output, `next_double`, and
//!   `next_uint32` with numpy's one-word buffer (the high half of a 64-bit draw is kept for
//!   the next 32-bit draw; 64-bit draws and doubles neither use nor clear it). The state
//!   can be set and read as numpy's `bit_generator.state` and is serde-serializable, so an
//!   episode can be resumed mid-stream.
//! * [`Generator`]: `random`, `integers` (int64, half-open or `endpoint=True`),
//!   `uniform`, `standard_normal` (the ziggurat, tail and wedges included), `normal`,
//!   `choice(n, size, replace=False)` (Floyd's algorithm + shuffle, and the partial shuffle
//!   numpy switches to for large populations), `choice(len(p), size, p=p)`, `permutation`,
//!   `shuffle`; the `size=` forms as slices. The arguments numpy rejects return an
//!   [`ArgumentError`] naming the argument.
//!
//! Not reproduced: other bit generators (MT19937, Philox, SFC64, PCG64DXSM) and the legacy
//! `RandomState`; `PCG64.advance`/`jumped`; `SeedSequence` spawning, spawn keys and pool
//! sizes other than 4; float32 draws; integer dtypes other than int64 (numpy's int32 and
//! smaller types draw differently: they buffer 8- and 16-bit words themselves); the other
//! distributions; `choice` with `replace=False` *and* `p`, with `shuffle=False`, or over
//! arrays other than `range(n)` (take `a[i]` of the returned indices); `shuffle` along an
//! axis of a multi-dimensional array.
//!
//! One dependency outside numpy's code: the ziggurat's rare slow paths (about 0.7% of normal
//! draws) compare against `exp` and `log1p`, which numpy takes from the C library. Rust's
//! `f64::exp` / `f64::ln_1p` call the same C library (glibc on Linux), so the results agree
//! wherever the two link the same `libm`; elsewhere they could differ only when a draw falls
//! within an ulp of the density.

mod generator;
mod pcg64;
mod seed_sequence;
mod ziggurat_tables;

pub use generator::{ArgumentError, Generator};
pub use pcg64::Pcg64;
pub use seed_sequence::SeedSequence;
