//! Episode seeds: every episode of every environment gets its own seed, derived from the
//! run seed by a fixed bijective mix, so that results depend neither on the number of
//! threads nor on the order in which environments finish.
//!
//! * Training: episode k of env i of a run seeded with `s` is [`episode_seed`]`(s, i, k)`.
//! * Evaluation: episode k is `episode_seed(s, EVAL_STREAM, k)`, with an env index reserved
//!   for evaluation (`evaluate.rs`), so evaluation never replays a training episode.
//! * A single environment first reset with seed `s`: episode k is [`follow_on_seed`]`(s, k)`,
//!   whose episode 0 is `s` itself, so any reported episode seed replays that episode.

/// SplitMix64 finaliser: a bijective 64-bit mix.
fn mix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of episode `episode` of env `env_index` in a run seeded with `run_seed`.
pub fn episode_seed(run_seed: u64, env_index: u64, episode: u64) -> u64 {
    mix64(mix64(mix64(run_seed) ^ env_index) ^ episode)
}

/// The seed of episode `episode` of a single environment first reset with `seed`: episode 0
/// is `seed` itself (so any episode seed reported by an evaluation replays that episode), the
/// following ones are drawn from the stream `seed` names.
pub fn follow_on_seed(seed: u64, episode: u64) -> u64 {
    if episode == 0 {
        seed
    } else {
        episode_seed(seed, 0, episode)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn episode_seeds_differ_across_envs_and_episodes() {
        let s: std::collections::HashSet<u64> = (0..50)
            .flat_map(|i| (0..50).map(move |k| episode_seed(1, i, k)))
            .collect();
        assert_eq!(s.len(), 2500);
    }

    #[test]
    fn follow_on_seeds_start_at_the_seed_itself() {
        assert_eq!(follow_on_seed(42, 0), 42);
        assert_eq!(follow_on_seed(42, 1), episode_seed(42, 0, 1));
        assert_ne!(follow_on_seed(42, 1), follow_on_seed(42, 2));
    }

    #[test]
    fn mix64_is_splitmix64() {
        // SplitMix64's first output from state 0 (Vigna's reference implementation).
        assert_eq!(mix64(0), 0xE220_A839_7B1D_CDAF);
    }
}
