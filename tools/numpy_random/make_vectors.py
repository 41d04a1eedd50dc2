"""Write `crates/cppo-sim/tests/golden/numpy_random/vectors.json`: numpy's own draws, for the
bit-exact test of the Rust port (`crates/cppo-sim/tests/numpy_random.rs`).

Every generator is Gymnasium's `np_random(seed)` (numpy's `Generator(PCG64(SeedSequence(seed)))`),
the generator highway-env draws from. For each seed the file holds the seeding (the
`SeedSequence` pool and `generate_state` words, the PCG64 state) and a list of cases; a case is
a program of calls run on a fresh generator, each call written with its arguments and numpy's
result, so the Rust test replays the same calls in the same order and compares every bit.
Programs mix 32-bit and 64-bit consumers so that numpy's one-word `next_uint32` buffer is
carried across calls as in highway-env (`integers(1, 4)`, then `normal`, then ...).

    .venv/bin/python tools/numpy_random/make_vectors.py [--out PATH]

Output is deterministic: two runs write identical bytes. Floats are written with `repr`
(`json` does), which round-trips; integers beyond 2**64 (seeds, PCG64 state) as decimal strings.
"""

from __future__ import annotations

import argparse
import json
import random
from pathlib import Path

import gymnasium
import numpy as np
from gymnasium.utils.seeding import np_random

ROOT = Path(__file__).resolve().parents[2]
DEFAULT_OUT = ROOT / "crates/cppo-sim/tests/golden/numpy_random/vectors.json"

# numpy's ziggurat (random_standard_normal) reads the low 8 bits of its first 64-bit word as
# the strip; strip 0 is the base strip, whose slow path is the tail.
ZIGGURAT_STRIP_MASK = 0xFF
HEAVY_NORMAL_DRAWS = 8000
HEAVY_NORMAL_SEEDS = 4


def u32_words(n: int) -> list[int]:
    """numpy's `_coerce_to_uint32_array` for a non-negative int: 32-bit words, lowest first."""
    words = [n & 0xFFFFFFFF]
    n >>= 32
    while n:
        words.append(n & 0xFFFFFFFF)
        n >>= 32
    return words


def seeds() -> list[int]:
    """The seeds: small ones, word and type boundaries, then fixed pseudo-random ones."""
    out = list(range(128))
    out += [
        1000,
        12345,
        123456789,
        2**31 - 1,
        2**31,
        2**32 - 1,
        2**32,
        2**32 + 1,
        2**53,
        2**53 + 1,
        2**63 - 1,
        2**63,
        2**64 - 1,
        2**64,
        2**96 + 5,
        2**127,
        2**128 - 1,
    ]
    pick = random.Random(20_260_401)
    out += [pick.getrandbits(32) for _ in range(16)]
    out += [pick.getrandbits(64) for _ in range(32)]
    out += [pick.getrandbits(128) for _ in range(16)]
    assert len(set(out)) == len(out)
    return out


def pcg_state(rng: np.random.Generator) -> dict:
    st = rng.bit_generator.state
    return {
        "state": str(st["state"]["state"]),
        "inc": str(st["state"]["inc"]),
        "has_uint32": int(st["has_uint32"]),
        "uinteger": int(st["uinteger"]),
    }


class Program:
    """Calls on one generator, each recorded as `[name, args, result]`."""

    def __init__(self, seed: int) -> None:
        self.rng, _ = np_random(seed)
        self.ops: list[list] = []

    def rec(self, name: str, args: list, result) -> None:
        self.ops.append([name, args, result])

    def raw(self) -> None:
        self.rec("raw", [], int(self.rng.bit_generator.random_raw()))

    def random(self, n: int | None = None) -> None:
        if n is None:
            self.rec("random", [], float(self.rng.random()))
        else:
            self.rec("random_n", [n], [float(x) for x in self.rng.random(n)])

    def integers(self, low: int, high: int, n: int | None = None, closed: bool = False) -> None:
        if n is None:
            x = self.rng.integers(low, high, endpoint=closed)
            self.rec("integers_closed" if closed else "integers", [low, high], int(x))
        else:
            xs = self.rng.integers(low, high, size=n)
            self.rec("integers_n", [low, high, n], [int(x) for x in xs])

    def uniform(self, low: float | None = None, high: float | None = None, n=None) -> None:
        if low is None:
            # highway-env's `np_random.uniform()`: numpy's defaults.
            self.rec("uniform", [0.0, 1.0], float(self.rng.uniform()))
        elif n is None:
            self.rec("uniform", [low, high], float(self.rng.uniform(low, high)))
        else:
            xs = self.rng.uniform(low, high, size=n)
            self.rec("uniform_n", [low, high, n], [float(x) for x in xs])

    def standard_normal(self, n: int | None = None) -> None:
        if n is None:
            self.rec("standard_normal", [], float(self.rng.standard_normal()))
        else:
            xs = self.rng.standard_normal(n)
            self.rec("standard_normal_n", [n], [float(x) for x in xs])

    def normal(self, loc: float | None = None, scale: float = 1.0) -> None:
        if loc is None:
            # highway-env's `np_random.normal()`.
            self.rec("normal", [0.0, 1.0], float(self.rng.normal()))
        else:
            self.rec("normal", [loc, scale], float(self.rng.normal(loc, scale)))

    def choice_wo(self, pop: int, size: int) -> None:
        # highway-env writes `choice(range(4), size=2, replace=False)`; numpy turns the range
        # into an array and returns its elements at the chosen indices, i.e. the indices.
        # The int form draws the same and does not build the population (2**33 here).
        a = range(pop) if pop <= 100 else pop
        xs = self.rng.choice(a, size=size, replace=False)
        self.rec("choice_wo", [pop, size], [int(x) for x in xs])

    def choice_p(self, p: list[float], size: int) -> None:
        xs = self.rng.choice(len(p), size=size, p=p)
        self.rec("choice_p", [p, size], [int(x) for x in xs])

    def permutation(self, n: int) -> None:
        self.rec("permutation", [n], [int(x) for x in self.rng.permutation(n)])

    def shuffle(self, items: list[int]) -> None:
        shuffled = list(items)
        self.rng.shuffle(shuffled)
        self.rec("shuffle", [items], shuffled)


def spawn_vehicle(prog: Program, go_straight: bool = False) -> None:
    """highway-env 1.12.1's `IntersectionEnv._spawn_vehicle` draws, in order (the spawn
    probability test, the route, position and speed noise, `IDMVehicle.randomize_behavior`)."""
    prog.uniform()
    prog.choice_wo(4, 2)
    prog.normal()
    prog.normal()
    if not go_straight:
        prog.uniform(3.5, 4.5)


def highway_reset(prog: Program) -> None:
    """The shape of intersection-v0's `_make_vehicles`: a few spawns, the challenger, the
    ego's destination and position noise, then spawns during the episode."""
    for _ in range(3):
        spawn_vehicle(prog)
    spawn_vehicle(prog, go_straight=True)
    prog.integers(1, 4)
    prog.normal(1.0)
    for _ in range(4):
        spawn_vehicle(prog)


# One call of every kind, with arguments chosen per call by `mixed_program`.
MIX_P = [[0.1, 0.2, 0.3, 0.4], [0.0, 0.5, 0.0, 0.5], [1.0], [0.25] * 4, [0.7, 0.3]]
MIX_INT_RANGES = [(1, 4), (0, 2), (0, 3), (-5, 5), (0, 2**40), (0, 2**32), (7, 8), (0, 1000)]


def mixed_program(prog: Program, pick: random.Random, length: int) -> None:
    for _ in range(length):
        kind = pick.randrange(11)
        if kind == 0:
            prog.raw()
        elif kind == 1:
            prog.random()
        elif kind == 2:
            low, high = pick.choice(MIX_INT_RANGES)
            prog.integers(low, high)
        elif kind == 3:
            low, high = pick.choice(MIX_INT_RANGES[:4])
            prog.integers(low, high, n=pick.randrange(1, 4))
        elif kind == 4:
            prog.uniform(pick.choice([0.0, -2.0, 3.5]), pick.choice([4.5, 10.0]))
        elif kind == 5:
            prog.uniform(-1.0, 1.0, n=pick.randrange(1, 4))
        elif kind == 6:
            prog.normal(pick.choice([0.0, 1.0, 8.0]), pick.choice([1.0, 0.1, 5.0]))
        elif kind == 7:
            prog.standard_normal()
        elif kind == 8:
            prog.choice_wo(pick.choice([4, 5, 10]), pick.randrange(0, 4))
        elif kind == 9:
            prog.choice_p(pick.choice(MIX_P), pick.randrange(1, 3))
        else:
            prog.permutation(pick.randrange(0, 6))


INT_RANGES = [
    (1, 4),
    (0, 2),
    (0, 3),
    (0, 4),
    (-5, 5),
    (0, 7),
    (10, 11),
    (0, 1000),
    (0, 2**31),
    # 2**31 + 1 values: Lemire rejects almost half of the 32-bit words (the retry loop).
    (0, 2**31 + 1),
    (0, 2**32 - 1),
    (0, 2**32),
    (0, 2**32 + 1),
    (0, 2**40),
    (-(2**62), 2**62),
    # 2**63 + 1 values: the same for 64-bit words.
    (-(2**62), 2**62 + 1),
    (-(2**63), 2**63 - 1),
]
INT_CLOSED_RANGES = [(0, 2**32 - 1), (-(2**63), 2**63 - 1), (1, 3), (5, 5)]
SMALL_CHOICES = [(4, 2), (4, 4), (4, 1), (4, 0), (1, 1), (3, 2), (10, 3), (100, 10)]


def integer_program(prog: Program) -> None:
    """Every range three times in a row, the closed ranges, the `size=` form; raw draws in
    between show whether a range took a 32-bit draw (buffered half) or none at all."""
    for low, high in INT_RANGES:
        for _ in range(3):
            prog.integers(low, high)
        if low == 0 and high == 2:
            prog.raw()
    for low, high in INT_CLOSED_RANGES:
        for _ in range(2):
            prog.integers(low, high, closed=True)
    prog.integers(1, 4, n=7)
    prog.raw()
    prog.integers(0, 2**40, n=3)
    prog.raw()


def small_choice_program(prog: Program) -> None:
    for pop, size in SMALL_CHOICES:
        prog.choice_wo(pop, size)
        prog.choice_wo(pop, size)
    prog.raw()


def p_choice_program(prog: Program) -> None:
    odd = [x / 7.0 for x in (1.0, 2.0, 0.5, 3.5)]  # sums to 1 within numpy's tolerance only
    for weights in MIX_P + [odd]:
        prog.choice_p(weights, 5)
        prog.choice_p(weights, 1)
    prog.raw()


def cases_for_seed(seed: int, index: int) -> list[dict]:
    cases: list[dict] = []

    def case(name: str, build, final_state: bool = False) -> None:
        prog = Program(seed)
        build(prog)
        entry = {"name": name, "ops": prog.ops}
        if final_state:
            entry["final_state"] = pcg_state(prog.rng)
        cases.append(entry)

    case("raw", lambda p: [p.raw() for _ in range(8)])
    case("random", lambda p: [p.random() for _ in range(6)] + [p.random(4)])
    case("integers", integer_program, final_state=True)
    case(
        "uniform",
        lambda p: (
            [p.uniform(), p.uniform(), p.uniform(3.5, 4.5), p.uniform(3.5, 4.5)]
            + [p.uniform(-10.0, 10.0), p.uniform(1e-3, 1e-3), p.uniform(-2.5, 7.25, n=5)]
        ),
    )
    case(
        "normal",
        lambda p: (
            [p.standard_normal(), p.standard_normal(), p.normal(), p.normal(1.0)]
            + [p.normal(8.0, 0.1), p.normal(-3.0, 0.0), p.standard_normal(6)]
        ),
    )
    case("choice(range(n), k, replace=False)", small_choice_program, final_state=True)
    if index % 8 == 0:
        # Larger samples: Floyd with 64-bit draws (population beyond 2**32), Floyd with
        # numpy's hash set, and numpy's partial shuffle of the population (size > pop / 50).
        for pop, size in [(2**33, 3), (60, 40), (20_000, 300), (20_001, 401)]:
            case(
                f"choice({pop}, {size}, replace=False)",
                lambda p, n=pop, k=size: [p.choice_wo(n, k), p.raw()],
            )
    if index == 0:
        # The whole population beyond 10 000: the partial shuffle stops before position 0.
        case("choice(10001, 10001, replace=False)", lambda p: [p.choice_wo(10_001, 10_001)])
    case("choice(n, p=p)", p_choice_program, final_state=True)
    if index % 32 == 0:
        case("choice(1000, p=...)", lambda p: [p.choice_p([1e-3] * 1000, 20), p.raw()])
    case(
        "permutation, shuffle",
        lambda p: (
            [p.permutation(n) for n in (0, 1, 2, 5, 10)]
            + [p.shuffle([10, 20, 30, 40, 50, 60, 70]), p.raw()]
        ),
    )
    case("highway-env reset", highway_reset, final_state=True)
    case(
        "mixed",
        lambda p: mixed_program(p, random.Random(index), 40),
        final_state=True,
    )
    return cases


def normal_paths(seed: int, draws: int) -> tuple[list[float], dict]:
    """`draws` standard normals and how each left numpy's ziggurat, classified from the
    64-bit words it consumed: one word is the fast path; more, with strip 0 first, the tail;
    otherwise the wedge, accepted after two words or rejected and retried after more."""
    rng, _ = np_random(seed)
    shadow, _ = np_random(seed)
    counts = {"fast": 0, "wedge_accepted": 0, "wedge_rejected": 0, "tail": 0}
    values = []
    for _ in range(draws):
        values.append(float(rng.standard_normal()))
        target = rng.bit_generator.state["state"]["state"]
        first = int(shadow.bit_generator.random_raw())
        used = 1
        while shadow.bit_generator.state["state"]["state"] != target:
            shadow.bit_generator.random_raw()
            used += 1
        if used == 1:
            counts["fast"] += 1
        elif first & ZIGGURAT_STRIP_MASK == 0:
            counts["tail"] += 1
        elif used == 2:
            counts["wedge_accepted"] += 1
        else:
            counts["wedge_rejected"] += 1
    return values, counts


def heavy_normals() -> list[dict]:
    """Long standard-normal streams from the first seeds (counting up from 0) whose streams
    reach the ziggurat's tail at least twice, so that every slow path is exercised."""
    out = []
    seed = 0
    while len(out) < HEAVY_NORMAL_SEEDS:
        values, counts = normal_paths(seed, HEAVY_NORMAL_DRAWS)
        if counts["tail"] >= 2 or seed == 0:
            out.append({"seed": str(seed), "paths": counts, "values": values})
        seed += 1
    return out


def seed_sequences() -> list[dict]:
    """SeedSequence entropies beyond single seeds: lists, long integers, empty."""
    entropies: list = [0, 1, 2**32 - 1, 2**32, 2**64 - 1, 2**128 - 1, 2**200 + 7, 3**100]
    entropies += [[], [0], [1, 2, 3], [2**40, 5], [7, 0, 0], [7, 0, 0, 0, 0], list(range(9))]
    out = []
    for entropy in entropies:
        seq = np.random.SeedSequence(entropy)
        if isinstance(entropy, list):
            words = [w for e in entropy for w in u32_words(e)]
        else:
            words = u32_words(entropy)
        coerce = getattr(np.random.bit_generator, "_coerce_to_uint32_array", None)
        if coerce is not None:
            assert [int(w) for w in coerce(entropy)] == words, entropy
        out.append(
            {
                "entropy": repr(entropy),
                "words": words,
                "pool": [int(w) for w in seq.pool],
                "state_u32": [int(w) for w in seq.generate_state(9, np.uint32)],
                "state_u64": [int(w) for w in seq.generate_state(5, np.uint64)],
            }
        )
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    args = parser.parse_args()

    per_seed = []
    for index, seed in enumerate(seeds()):
        seq = np.random.SeedSequence(seed)
        rng, _ = np_random(seed)
        assert rng.bit_generator.state == np.random.PCG64(seq).state
        per_seed.append(
            {
                "seed": str(seed),
                "pool": [int(w) for w in seq.pool],
                "state_u32": [int(w) for w in seq.generate_state(8, np.uint32)],
                "state_u64": [int(w) for w in seq.generate_state(4, np.uint64)],
                "pcg64": pcg_state(rng),
                "cases": cases_for_seed(seed, index),
            }
        )

    header = {
        "generator": "tools/numpy_random/make_vectors.py",
        "numpy_version": np.__version__,
        "gymnasium_version": gymnasium.__version__,
        "generator_kind": "gymnasium.utils.seeding.np_random(seed): Generator(PCG64(SeedSequence))",
    }
    sections = {
        "seed_sequences": seed_sequences(),
        "heavy_normals": heavy_normals(),
        "seeds": per_seed,
    }
    # One list entry per line: compact, yet a diff shows which seed changed.
    parts = [json.dumps(header)[:-1]]
    for key, entries in sections.items():
        body = ",\n".join(json.dumps(e, separators=(",", ":")) for e in entries)
        parts.append(f', "{key}": [\n{body}\n]')
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text("".join(parts) + "}\n")
    json.loads(args.out.read_text())
    size = args.out.stat().st_size
    print(f"wrote {args.out} ({size / 1e6:.2f} MB, {len(per_seed)} seeds)")


if __name__ == "__main__":
    main()
