"""Regenerate every figure of README.md, in one run, and stamp it with the commit and the date.

    python tools/readme_figures.py            # measure, then rewrite README.md's figure blocks
    python tools/readme_figures.py --dry-run  # measure and print the blocks only
    python tools/readme_figures.py --reproduction DIR  # reuse `cppo reproduce --out DIR`
    python tools/readme_figures.py --skip-results --skip-multi-agent  # speed and drop-in only
    python tools/readme_figures.py --skip-speed --skip-results --studies DIR...  # the answer
    python tools/readme_figures.py --skip-speed --skip-results --multi-agent-run DIR

It measures:
* speed and drop-in: `python -m cppo.bench` (our steps per second from Python beside highway-env
  1.12.1's own, same scenario, and per observation / action type of `cppo/intersection-v0`;
  needs `pip install ./crates/cppo-py highway-env==1.12.1`);
* results: `cppo reproduce --out DIR` (the default reproduction: one seed per method, a few
  minutes on 2 cores), whose report.md holds Tables II and III beside the paper's; the README
  shows Table III and the training times;
* curriculum: with `--studies DIR...` (finished `python -m cppo.study run` directories), where
  a curriculum beats PPO with a fixed ε (`cppo.study.answer`), one line per regime, and
  `docs/studies/answer.md|json|png` rewritten from the same studies;
* multiagent (unless `--skip-multi-agent`): `cppo train --config configs/cppo_multi_agent.toml`
  (about 3 minutes; `--multi-agent-run DIR` reuses a finished run), `cppo eval
  --controlled-vehicles 2-4 --vehicles 0-6` of its shipped policy, and `docs/multi_agent.gif`
  (`cppo render --controlled-vehicles 2`).

README.md holds each block between `<!-- figures:NAME -->` and `<!-- /figures:NAME -->`; text
outside the blocks is left as it is. Needs the release binary (`cargo build --release -p
cppo-cli`, or `CPPO_BIN`).
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
README = REPO / "README.md"
BLOCK = re.compile(
    r"(<!-- figures:(?P<name>[a-z_]+) -->\n)(?P<body>.*?)(<!-- /figures:(?P=name) -->)", re.S
)


def cppo_bin() -> str:
    return os.environ.get("CPPO_BIN", str(REPO / "target" / "release" / "cppo"))


def stamp() -> str:
    commit = subprocess.run(
        ["git", "-C", str(REPO), "rev-parse", "--short", "HEAD"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    # Uncommitted changes to what is measured (the docs, this README included, are not).
    dirty = subprocess.run(
        ["git", "-C", str(REPO), "status", "--porcelain", "--untracked-files=no", "--", "."]
        + [":(exclude)README.md", ":(exclude)docs"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    when = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    return f"commit `{commit}`{' (with uncommitted changes)' if dirty else ''}, {when}"


def measure_speed() -> list[dict]:
    out = subprocess.run(
        [sys.executable, "-m", "cppo.bench"], capture_output=True, text=True, check=True
    )
    return [json.loads(line) for line in out.stdout.splitlines() if line.startswith("{")]


def _k(rate: float) -> str:
    return f"{rate / 1000:,.1f} k" if rate >= 1000 else f"{rate:,.1f}"


def speed_block(rows: list[dict], when: str) -> str:
    """Our Python steps per second, and highway-env's on the same scenario."""
    he = next(r for r in rows if r["via"] == "highway-env")
    ours = next(r for r in rows if r["scenario"] == "intersection-v0" and r["via"] == "python")
    lines = [
        "| what (agent steps/s from Python, 1 thread unless said) | steps/s |",
        "|---|---:|",
    ]
    for r in rows:
        rate = r.get("agent_steps_per_s")
        if rate is None or r["via"] not in ("python", "python-VectorEnv"):
            continue
        if r["scenario"] == "intersection-v0":
            what = "highway-env's intersection-v0 scenario, ours (`cppo/IntersectionStock-v0`)"
        elif r["via"] == "python-VectorEnv":
            plural = "s" if r["threads"] > 1 else ""
            what = f"the CPPO task, `VectorEnv` of 16, N_sv = {r['vehicles']}, "
            what += f"{r['threads']} thread{plural}"
        else:
            what = f"the CPPO task (`cppo/Intersection-v0`), N_sv = {r['vehicles']}"
        lines.append(f"| {what} | {_k(rate)} |")
    if he["agent_steps_per_s"] is None:
        lines.append(f"| highway-env 1.12.1 itself | not measured: {he['note']} |")
        ratio = "(highway-env not measured)"
    else:
        factor = ours["agent_steps_per_s"] / he["agent_steps_per_s"]
        lines.append(
            f"| the same scenario in highway-env 1.12.1 itself | {_k(he['agent_steps_per_s'])} |"
        )
        ratio = f"**{factor:,.0f} ×** highway-env's steps per second on its own scenario"
    lines += ["", f"Ours: {ratio}. `python -m cppo.bench`, {when}."]
    return "\n".join(lines)


#: The drop-in rows of the README (the other observation and action types are in `python -m
#: cppo.bench`'s output): each id at its defaults (multi-agent-v1 is multi-agent-v0 in a
#: wrapper that re-reads the info).
DROPIN_ROWS = {
    "intersection-v0 Kinematics": "`intersection-v0`",
    "intersection-v1": "`intersection-v1` (dynamical bicycle)",
    "intersection-v2": "`intersection-v2`",
    "intersection-multi-agent-v0": "`intersection-multi-agent-v0` (2 vehicles)",
    "intersection-multi-agent-v2": "`intersection-multi-agent-v2`",
}


def dropin_block(rows: list[dict], when: str) -> str:
    """`cppo/<id>` beside highway-env's `<id>` with the same config, per id and type."""
    lines = [
        "| id (`cppo/<id>` from Python; defaults unless said) | ours, steps/s | highway-env | × |",
        "|---|---:|---:|---:|",
    ]
    by_scenario = {r["scenario"]: r for r in rows}
    for scenario, label in DROPIN_ROWS.items():
        r = by_scenario.get(scenario)
        if r is None:
            continue
        he = r.get("highway_env_steps_per_s")
        theirs = "not measured" if he is None else _k(he)
        factor = "–" if he is None else f"{r['speedup_over_highway_env']:,.0f}"
        lines.append(f"| {label} | {_k(r['agent_steps_per_s'])} | {theirs} | {factor} |")
    lines += ["", f"`python -m cppo.bench`, {when}."]
    return "\n".join(lines)


MULTI_AGENT_GIF = REPO / "docs" / "multi_agent.gif"


def multi_agent_block(run: Path | None, when: str, write: bool = True) -> str:
    """The shipped policy of a two-vehicle run: every vehicle arriving, at 2, 3 and 4
    controlled vehicles and N_sv 0-6, and a GIF of one of its episodes."""
    with tempfile.TemporaryDirectory() as tmp:
        if run is None:
            run = Path(tmp) / "multi_agent"
            config = REPO / "configs" / "cppo_multi_agent.toml"
            subprocess.run(
                [cppo_bin(), "train", "--config", str(config), "--out", str(run), "--quiet"],
                check=True,
            )
        summary = json.loads((run / "summary.json").read_text())
        policy = run / summary.get("shipped_policy", summary["final_policy"])
        out = subprocess.run(
            [cppo_bin(), "eval", "--policy", str(policy), "--controlled-vehicles", "2-4"]
            + ["--vehicles", "0-6", "--episodes", "200", "--json"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout
        if write:
            subprocess.run(
                [cppo_bin(), "render", "--policy", str(policy), "--controlled-vehicles", "2"]
                + ["--vehicles", "4", "--seed", "3", "--out", str(MULTI_AGENT_GIF)],
                check=True,
            )
    return multi_agent_lines(json.loads(out), when)


def multi_agent_lines(report: dict, when: str) -> str:
    cells = {(c["agents"], c["n_sv"]): c for c in report["cells"]}
    lines = [
        "| controlled vehicles | every vehicle arrives, N_sv = 0 / 2 / 4 / 6 (%) | "
        "per-vehicle success, N_sv = 4 (%) |",
        "|---:|---|---:|",
    ]
    for agents in sorted({a for a, _ in cells}):
        shares = " / ".join(
            f"{cells[(agents, n)]['all_arrived_pct']:.1f}"
            for n in (0, 2, 4, 6)
            if (agents, n) in cells
        )
        per_vehicle = cells.get((agents, 4), {}).get("agent_success_pct")
        per = "–" if per_vehicle is None else f"{per_vehicle:.1f}"
        lines.append(f"| {agents} | {shares} | {per} |")
    lines += [
        "",
        "![two controlled vehicles, N_sv = 4](docs/multi_agent.gif)",
        "",
        "One policy trained with two controlled vehicles (`configs/cppo_multi_agent.toml`), "
        f"200 held-out episodes per cell (`cppo eval --controlled-vehicles 2-4`), {when}.",
    ]
    return "\n".join(lines)


def reproduce(out: Path) -> Path:
    subprocess.run([cppo_bin(), "reproduce", "--out", str(out)], check=True)
    return out


def report_table(report: str, heading: str) -> str:
    """The first Markdown table under `## heading` of report.md."""
    at = report.index(f"## {heading}")
    rows = []
    for line in report[at:].splitlines()[1:]:
        if line.startswith("|"):
            rows.append(line)
        elif rows:
            break
    return "\n".join(rows)


def training_times(table2: str) -> str:
    """One line from report.md's Table II: each method's training time beside the paper's."""
    parts = []
    for row in table2.splitlines()[2:]:
        cells = [c.strip() for c in row.strip("|").split("|")]
        method, seconds, paper = cells[0], float(cells[2]), cells[-1]
        parts.append(f"{method} {seconds:.0f} s (paper {paper})")
    return "Training time: " + "; ".join(parts) + "."


DEFAULT_RESULTS_CAPTION = "`cppo reproduce` (one training seed per method, 2 cores)"


def results_block(reproduction: Path, when: str, caption: str = DEFAULT_RESULTS_CAPTION) -> str:
    report = (reproduction / "report.md").read_text()
    table3 = report_table(report, "Table III: outcome rates")
    table2 = report_table(report, "Table II: training time")
    return "\n".join(
        [
            "Outcome rates over 200 held-out episodes per N_sv (ours / the paper's, %):",
            "",
            table3,
            "",
            training_times(table2),
            f"{caption}, {when}.",
        ]
    )


def curriculum_block(studies: list[Path], when: str, write: bool) -> str:
    from cppo.study.answer import answer, compact_markdown, regime_rows

    if write:
        rows = answer(studies, REPO / "docs" / "studies")["rows"]
    else:
        rows = [row for d in studies for row in regime_rows(d)]
    return "\n".join(
        [
            compact_markdown(rows),
            "",
            "![P(curriculum > fixed ε) by regime](docs/studies/answer.png)",
            "",
            f"`python -m cppo.study answer` over {', '.join(d.name for d in studies)} "
            f"(training seeds per method in brackets; 200 held-out episodes per N_sv), {when}.",
        ]
    )


def replace_blocks(text: str, blocks: dict[str, str]) -> str:
    found = {m.group("name") for m in BLOCK.finditer(text)}
    missing = set(blocks) - found
    if missing:
        raise SystemExit(f"error: README.md has no block for {sorted(missing)}")

    def sub(m: re.Match) -> str:
        name = m.group("name")
        if name not in blocks:
            return m.group(0)
        return f"{m.group(1)}{blocks[name]}\n{m.group(4)}"

    return BLOCK.sub(sub, text)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dry-run", action="store_true", help="print the blocks, write nothing")
    parser.add_argument("--reproduction", type=Path, help="a finished `cppo reproduce --out` dir")
    parser.add_argument(
        "--reproduction-caption",
        default=DEFAULT_RESULTS_CAPTION,
        help="how the --reproduction runs were made (the block's caption)",
    )
    parser.add_argument(
        "--skip-speed", action="store_true", help="leave the speed and drop-in blocks as they are"
    )
    parser.add_argument(
        "--skip-results", action="store_true", help="leave the results block as it is"
    )
    parser.add_argument(
        "--studies",
        type=Path,
        nargs="+",
        help="finished study directories: rewrite the curriculum block and docs/studies/answer.*",
    )
    parser.add_argument(
        "--skip-multi-agent", action="store_true", help="leave the multiagent block as it is"
    )
    parser.add_argument(
        "--multi-agent-run",
        type=Path,
        help="a finished `cppo train --config configs/cppo_multi_agent.toml` run to reuse",
    )
    args = parser.parse_args(argv)
    when = stamp()
    blocks = {}
    if not args.skip_speed:
        rows = measure_speed()
        blocks["speed"] = speed_block(rows, when)
        blocks["dropin"] = dropin_block(rows, when)
    if args.skip_results:
        pass
    elif args.reproduction is not None:
        blocks["results"] = results_block(args.reproduction, when, args.reproduction_caption)
    else:
        with tempfile.TemporaryDirectory() as tmp:
            blocks["results"] = results_block(reproduce(Path(tmp) / "reproduction"), when)
    if args.studies:
        blocks["curriculum"] = curriculum_block(args.studies, when, write=not args.dry_run)
    if not args.skip_multi_agent:
        blocks["multiagent"] = multi_agent_block(args.multi_agent_run, when, not args.dry_run)
    if args.dry_run:
        for name, body in blocks.items():
            print(f"<!-- figures:{name} -->\n{body}\n<!-- /figures:{name} -->\n")
        return 0
    README.write_text(replace_blocks(README.read_text(), blocks))
    print(f"README.md: rewrote {', '.join(sorted(blocks))} ({when})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
