"""``python -m cppo.study.overhead``: what Ray costs. The runs of a study (by default
``studies/paper.toml``'s three methods × 4 seeds at a 10,000-episode budget) three ways, in
one process tree, one after another on the same machine:

1. one after another with the ``cppo`` command line (``cppo train`` then ``cppo eval`` per
   run, ``RAYON_NUM_THREADS=1``): the reference;
2. as a study on a local Ray with 1 CPU: Ray's overhead per run is
   ``wall(study, 1 CPU) / wall(sequential) - 1``;
3. as a study on a local Ray with ``--cpus`` CPUs (default 2): the speed-up over (1).

Prints one JSON object per line (``scenario``, ``runs``, ``cpus``, ``wall_s``,
``ray_start_s`` — the time to start the local Ray, paid once per study — and the derived
``overhead_per_run`` (start-up excluded), ``overhead_with_start`` and ``speedup``). The
machine should be otherwise idle.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import tempfile
import time
from dataclasses import replace
from pathlib import Path

from cppo.study.runner import run
from cppo.study.spec import VariantSpec, load_study
from cppo.training import resolved_experiment_config


def _cppo_binary(explicit: str | None) -> str:
    found = explicit or os.environ.get("CPPO_BIN") or shutil.which("cppo")
    if not found:
        raise SystemExit("the cppo binary is needed: --cppo PATH, CPPO_BIN or cppo on PATH")
    return found


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m cppo.study.overhead", description=__doc__)
    p.add_argument("study", nargs="?", default="studies/paper.toml")
    p.add_argument("--seeds", type=int, default=4)
    p.add_argument("--total-episodes", type=int, default=10_000)
    p.add_argument("--cpus", type=int, default=2)
    p.add_argument("--cppo", help="the cppo binary (default: CPPO_BIN, else PATH)")
    p.add_argument("--work", help="working folder (default: a temporary one, removed)")
    args = p.parse_args(argv)
    binary = _cppo_binary(args.cppo)

    spec = load_study(args.study).with_seeds(args.seeds)
    base = spec.variants[0]
    variant = VariantSpec(
        name=f"{args.total_episodes // 1000}k",
        total_episodes=args.total_episodes,
        overrides=base.overrides,
        method_overrides=base.method_overrides,
        evaluation=base.evaluation,
    )
    spec = replace(spec, variants=(variant,))
    runs = spec.runs()
    work = Path(args.work or tempfile.mkdtemp(prefix="cppo-overhead-"))
    work.mkdir(parents=True, exist_ok=True)
    try:
        # 1. Sequential, with the command line.
        env = {**os.environ, "RAYON_NUM_THREADS": "1"}
        t0 = time.perf_counter()
        for r in runs:
            cfg = work / "configs" / (r.id.replace("/", "__") + ".toml")
            cfg.parent.mkdir(parents=True, exist_ok=True)
            cfg.write_text(
                resolved_experiment_config(
                    method=r.builtin, config=r.config, overrides=r.overrides or None, seed=r.seed
                )
            )
            out = work / "sequential" / r.id
            subprocess.run(
                [binary, "train", "--config", str(cfg), "--out", str(out), "--quiet"],
                check=True,
                env=env,
                stdout=subprocess.DEVNULL,
            )
            ev = r.evaluation
            policy = json.loads((out / "summary.json").read_text())["final_policy"]
            subprocess.run(
                [binary, "eval", "--policy", policy]
                + ["--vehicles", ",".join(map(str, ev.vehicles))]
                + ["--episodes", str(ev.episodes), "--seed", str(ev.seed), "--json"],
                check=True,
                env=env,
                stdout=subprocess.DEVNULL,
            )
        sequential = time.perf_counter() - t0
        print(
            json.dumps(
                {
                    "scenario": "sequential cppo train + eval",
                    "runs": len(runs),
                    "cpus": 1,
                    "wall_s": round(sequential, 2),
                }
            ),
            flush=True,
        )

        # 2. and 3. The study on a local Ray with 1 and with --cpus CPUs.
        for cpus in (1, args.cpus):
            t0 = time.perf_counter()
            run(spec, work / f"study-{cpus}cpu", num_cpus=cpus, report=False)
            wall = time.perf_counter() - t0
            calls = (work / f"study-{cpus}cpu" / "executions.jsonl").read_text().splitlines()
            start = json.loads(calls[-1])["cluster"]["ray_start_s"]
            row = {
                "scenario": "cppo.study on a local Ray",
                "runs": len(runs),
                "cpus": cpus,
                "wall_s": round(wall, 2),
                "ray_start_s": round(start, 2),
            }
            if cpus == 1:
                # Ray's start-up is paid once per study; the rest is per run.
                row["overhead_per_run"] = round((wall - start) / sequential - 1.0, 4)
                row["overhead_with_start"] = round(wall / sequential - 1.0, 4)
            row["speedup"] = round(sequential / wall, 3)
            print(json.dumps(row), flush=True)
    finally:
        if not args.work:
            shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
