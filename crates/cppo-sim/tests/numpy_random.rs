//! `cppo_sim::numpy_random` against numpy's own draws, bit for bit:
//! `tests/golden/numpy_random/vectors.json`, written by `tools/numpy_random/make_vectors.py`
//! from numpy through Gymnasium's `np_random(seed)`.
//!
//! Every case of the file is a program of numpy calls run on a fresh generator; it is replayed
//! here call by call on `Generator::from_seed`, comparing doubles by their bits and integers
//! exactly, and where recorded the final PCG64 state (LCG and 32-bit buffer) as well.

use cppo_sim::numpy_random::{Generator, Pcg64, SeedSequence};
use serde_json::Value;
use std::sync::OnceLock;

fn vectors() -> &'static Value {
    static VECTORS: OnceLock<Value> = OnceLock::new();
    VECTORS.get_or_init(|| {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/golden/numpy_random/vectors.json"
        );
        let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
        serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"))
    })
}

fn list<'a>(v: &'a Value, key: &str) -> &'a [Value] {
    v[key]
        .as_array()
        .unwrap_or_else(|| panic!("`{key}` is not a list"))
}

fn big(v: &Value) -> u128 {
    let text = v.as_str().expect("big integers are decimal strings");
    text.parse().unwrap_or_else(|e| panic!("{text}: {e}"))
}

fn u32s(v: &Value) -> Vec<u32> {
    v.as_array()
        .expect("a list of words")
        .iter()
        .map(|w| u32::try_from(w.as_u64().expect("a word")).expect("a 32-bit word"))
        .collect()
}

fn u64s(v: &Value) -> Vec<u64> {
    v.as_array()
        .expect("a list of words")
        .iter()
        .map(|w| w.as_u64().expect("a 64-bit word"))
        .collect()
}

fn f64_of(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("{v} is not a number"))
}

fn i64_of(v: &Value) -> i64 {
    v.as_i64().unwrap_or_else(|| panic!("{v} is not an int64"))
}

fn usize_of(v: &Value) -> usize {
    usize::try_from(v.as_u64().unwrap_or_else(|| panic!("{v} is not a size"))).expect("fits usize")
}

/// The generator of `np_random(seed)`: through `from_seed` where the seed fits `u64`
/// (Gymnasium's seeds do), through the `SeedSequence` of the full integer otherwise.
fn generator_for(seed: u128) -> Generator {
    match u64::try_from(seed) {
        Ok(seed) => Generator::from_seed(seed),
        Err(_) => Generator::from_seed_sequence(&SeedSequence::new(seed)),
    }
}

fn pcg64_of(state: &Value) -> Pcg64 {
    Pcg64::from_state(
        big(&state["state"]),
        big(&state["inc"]),
        state["has_uint32"].as_u64() == Some(1),
        u32::try_from(state["uinteger"].as_u64().expect("uinteger")).expect("a 32-bit word"),
    )
}

fn assert_f64(got: f64, want: &Value, ctx: &str) {
    let want = f64_of(want);
    assert_eq!(
        got.to_bits(),
        want.to_bits(),
        "{ctx}: got {got:?}, numpy {want:?}"
    );
}

fn assert_f64s(got: &[f64], want: &Value, ctx: &str) {
    let want = want.as_array().expect("a list of doubles");
    assert_eq!(got.len(), want.len(), "{ctx}: length");
    for (k, (g, w)) in got.iter().zip(want).enumerate() {
        assert_f64(*g, w, &format!("{ctx}[{k}]"));
    }
}

fn assert_indices(got: &[usize], want: &Value, ctx: &str) {
    let want: Vec<usize> = want
        .as_array()
        .expect("a list of ints")
        .iter()
        .map(usize_of)
        .collect();
    assert_eq!(got, want.as_slice(), "{ctx}");
}

/// One recorded call `[name, args, numpy's result]`, replayed on `g`.
fn replay_op(g: &mut Generator, op: &Value, ctx: &str) {
    let name = op[0].as_str().expect("op name");
    let args = op[1].as_array().expect("op args");
    let want = &op[2];
    let ctx = &format!("{ctx} {name}{}", op[1]);
    match name {
        "raw" => assert_eq!(
            g.bit_generator_mut().next_u64(),
            want.as_u64().expect("u64"),
            "{ctx}"
        ),
        "random" => assert_f64(g.random(), want, ctx),
        "random_n" => {
            let mut out = vec![0.0; usize_of(&args[0])];
            g.random_n(&mut out);
            assert_f64s(&out, want, ctx);
        }
        "integers" => {
            let x = g.integers(i64_of(&args[0]), i64_of(&args[1])).unwrap();
            assert_eq!(x, i64_of(want), "{ctx}");
        }
        "integers_closed" => {
            let x = g
                .integers_closed(i64_of(&args[0]), i64_of(&args[1]))
                .unwrap();
            assert_eq!(x, i64_of(want), "{ctx}");
        }
        "integers_n" => {
            let mut out = vec![0; usize_of(&args[2])];
            g.integers_n(i64_of(&args[0]), i64_of(&args[1]), &mut out)
                .unwrap();
            let want: Vec<i64> = want.as_array().unwrap().iter().map(i64_of).collect();
            assert_eq!(out, want, "{ctx}");
        }
        "uniform" => {
            let x = g.uniform(f64_of(&args[0]), f64_of(&args[1])).unwrap();
            assert_f64(x, want, ctx);
        }
        "uniform_n" => {
            let mut out = vec![0.0; usize_of(&args[2])];
            g.uniform_n(f64_of(&args[0]), f64_of(&args[1]), &mut out)
                .unwrap();
            assert_f64s(&out, want, ctx);
        }
        "standard_normal" => assert_f64(g.standard_normal(), want, ctx),
        "standard_normal_n" => {
            let mut out = vec![0.0; usize_of(&args[0])];
            g.standard_normal_n(&mut out);
            assert_f64s(&out, want, ctx);
        }
        "normal" => {
            let x = g.normal(f64_of(&args[0]), f64_of(&args[1])).unwrap();
            assert_f64(x, want, ctx);
        }
        "choice_wo" => {
            let got = g
                .choice_without_replacement(usize_of(&args[0]), usize_of(&args[1]))
                .unwrap();
            assert_indices(&got, want, ctx);
        }
        "choice_p" => {
            let p: Vec<f64> = args[0].as_array().unwrap().iter().map(f64_of).collect();
            let size = usize_of(&args[1]);
            // Both forms, from the same state: the allocation-free one must agree.
            let mut other = g.clone();
            let mut into = vec![0; size];
            other.choice_with_p_into(&p, &mut into).unwrap();
            let got = g.choice_with_p(&p, size).unwrap();
            assert_indices(&got, want, ctx);
            assert_eq!(into, got, "{ctx}: choice_with_p_into");
            assert_eq!(&other, g, "{ctx}: choice_with_p_into's state");
        }
        "permutation" => {
            let got = g.permutation(usize_of(&args[0]));
            assert_indices(&got, want, ctx);
        }
        "shuffle" => {
            let mut items: Vec<i64> = args[0].as_array().unwrap().iter().map(i64_of).collect();
            g.shuffle(&mut items);
            let want: Vec<i64> = want.as_array().unwrap().iter().map(i64_of).collect();
            assert_eq!(items, want, "{ctx}");
        }
        other => panic!("{ctx}: unknown op {other}"),
    }
}

#[test]
fn the_vectors_cover_what_they_claim() {
    let v = vectors();
    assert_eq!(
        v["numpy_version"].as_str().map(|s| s.starts_with("2.")),
        Some(true)
    );
    let seeds: Vec<u128> = list(v, "seeds").iter().map(|s| big(&s["seed"])).collect();
    assert!(seeds.len() >= 200, "{} seeds", seeds.len());
    for required in [
        0,
        1,
        (1u128 << 32) - 1,
        1 << 63,
        u128::from(u64::MAX),
        u128::MAX,
    ] {
        assert!(seeds.contains(&required), "seed {required} missing");
    }
    let ops: usize = list(v, "seeds")
        .iter()
        .flat_map(|s| list(s, "cases"))
        .map(|c| list(c, "ops").len())
        .sum();
    assert!(ops > 40_000, "{ops} recorded calls");
}

#[test]
fn seed_sequences_match_numpy() {
    for entry in list(vectors(), "seed_sequences") {
        let ctx = format!("SeedSequence({})", entry["entropy"]);
        let seq = SeedSequence::from_words(&u32s(&entry["words"]));
        assert_eq!(seq.pool().to_vec(), u32s(&entry["pool"]), "{ctx}: pool");
        let mut words = vec![0; entry["state_u32"].as_array().unwrap().len()];
        seq.generate_state_u32(&mut words);
        assert_eq!(
            words,
            u32s(&entry["state_u32"]),
            "{ctx}: generate_state u32"
        );
        let mut pairs = vec![0; entry["state_u64"].as_array().unwrap().len()];
        seq.generate_state_u64(&mut pairs);
        assert_eq!(
            pairs,
            u64s(&entry["state_u64"]),
            "{ctx}: generate_state u64"
        );
    }
}

#[test]
fn seeding_matches_numpy() {
    for entry in list(vectors(), "seeds") {
        let seed = big(&entry["seed"]);
        let ctx = format!("seed {seed}");
        let seq = SeedSequence::new(seed);
        assert_eq!(seq.pool().to_vec(), u32s(&entry["pool"]), "{ctx}: pool");
        let mut words = [0; 8];
        seq.generate_state_u32(&mut words);
        assert_eq!(
            words.to_vec(),
            u32s(&entry["state_u32"]),
            "{ctx}: u32 state"
        );
        let mut pairs = [0; 4];
        seq.generate_state_u64(&mut pairs);
        assert_eq!(
            pairs.to_vec(),
            u64s(&entry["state_u64"]),
            "{ctx}: u64 state"
        );
        let want = pcg64_of(&entry["pcg64"]);
        assert_eq!(Pcg64::new(&seq), want, "{ctx}: PCG64 state");
        assert_eq!(
            generator_for(seed).bit_generator(),
            &want,
            "{ctx}: np_random"
        );
    }
}

#[test]
fn every_recorded_call_matches_numpy() {
    let mut cases = 0;
    for entry in list(vectors(), "seeds") {
        let seed = big(&entry["seed"]);
        for case in list(entry, "cases") {
            let ctx = format!("seed {seed}, {}", case["name"]);
            let mut g = generator_for(seed);
            let ops = list(case, "ops");
            for (k, op) in ops.iter().enumerate() {
                if k == ops.len() / 2 {
                    // Resume mid-stream from the serialized state, buffer included.
                    let text = serde_json::to_string(&g).unwrap();
                    g = serde_json::from_str(&text).unwrap();
                }
                replay_op(&mut g, op, &format!("{ctx}, call {k}"));
            }
            if let Some(state) = case.get("final_state") {
                assert_eq!(g.bit_generator(), &pcg64_of(state), "{ctx}: final state");
            }
            cases += 1;
        }
    }
    assert!(cases > 2000, "{cases} cases");
}

/// How a normal draw left the ziggurat, from the 64-bit words it consumed: the same
/// classification the vector script records from numpy.
fn ziggurat_path(before: &Generator, after: &Generator) -> &'static str {
    let mut shadow = before.clone();
    let first = shadow.bit_generator_mut().next_u64();
    let mut used = 1;
    while shadow.bit_generator().state() != after.bit_generator().state() {
        let _ = shadow.bit_generator_mut().next_u64();
        used += 1;
        assert!(used < 1000, "the draw did not come from this stream");
    }
    match (used, first & 0xff) {
        (1, _) => "fast",
        (_, 0) => "tail",
        (2, _) => "wedge_accepted",
        _ => "wedge_rejected",
    }
}

#[test]
fn long_normal_streams_match_numpy_through_every_ziggurat_path() {
    let mut total = std::collections::BTreeMap::new();
    for entry in list(vectors(), "heavy_normals") {
        let seed = big(&entry["seed"]);
        let mut g = generator_for(seed);
        let mut paths = std::collections::BTreeMap::new();
        for (k, want) in list(entry, "values").iter().enumerate() {
            let before = g.clone();
            let x = g.standard_normal();
            assert_f64(x, want, &format!("seed {seed}, standard_normal #{k}"));
            *paths.entry(ziggurat_path(&before, &g)).or_insert(0u64) += 1;
        }
        for (path, count) in entry["paths"].as_object().expect("path counts") {
            let here = paths.get(path.as_str()).copied().unwrap_or(0);
            assert_eq!(Some(here), count.as_u64(), "seed {seed}: {path} draws");
            *total.entry(path.clone()).or_insert(0) += here;
        }
    }
    for path in ["fast", "wedge_accepted", "wedge_rejected", "tail"] {
        assert!(
            total.get(path).copied().unwrap_or(0) > 0,
            "no {path} draw: {total:?}"
        );
    }
}
