"""README.md's promises: the quick start's shell and Python blocks and the switching example run
as written (with their /tmp paths moved into a temporary folder), the two fresh-machine
commands are there, and every figure block carries the commit and date of the run that
measured it (`tools/readme_figures.py`)."""

from __future__ import annotations

import re
import subprocess
import sys

import pytest

from conftest import REPO, cppo_binary

README = (REPO / "README.md").read_text()
sys.path.insert(0, str(REPO / "tools"))

import readme_figures  # noqa: E402


def section(title: str) -> str:
    start = README.index(f"\n## {title}\n")
    end = README.find("\n## ", start + 1)
    return README[start : end if end != -1 else len(README)]


def blocks(text: str, lang: str) -> list[str]:
    return re.findall(rf"```{lang}\n(.*?)```", text, re.S)


def test_the_readme_is_a_front_page():
    # A front page: the two commands, the figures, the switch from highway-env, the CLI table.
    assert len(README.splitlines()) <= 170
    assert "./target/release/cppo reproduce\n" in README
    assert "bash .ci/test\n" in README


def test_quick_start_shell_block_runs(tmp_path):
    (script,) = blocks(section("Quick start"), "sh")
    # The README's /tmp paths first: the binary itself may live under /tmp.
    script = script.replace("/tmp/", f"{tmp_path}/")
    script = script.replace("./target/release/cppo", str(cppo_binary()))
    out = subprocess.run(
        ["bash", "-euo", "pipefail", "-c", script], capture_output=True, text=True, cwd=REPO
    )
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "cppo-ep.gif").stat().st_size > 0
    assert "success" in out.stdout


@pytest.mark.parametrize("title", ["Quick start", "Switching from highway-env"])
def test_python_blocks_run(tmp_path, title):
    (code,) = blocks(section(title), "python")
    code = code.replace("/tmp/", f"{tmp_path}/")
    namespace: dict = {}
    exec(compile(code, f"README.md: {title}", "exec"), namespace)  # noqa: S102
    assert "obs" in namespace


def test_every_figure_block_is_stamped():
    found = list(readme_figures.BLOCK.finditer(README))
    names = {m.group("name") for m in found}
    assert names == {"speed", "results", "dropin", "curriculum", "multiagent"}
    for m in found:
        assert re.search(r"commit `[0-9a-f]{7,}`", m.group("body")), m.group("name")
        assert re.search(r"\d{4}-\d{2}-\d{2} \d{2}:\d{2} UTC", m.group("body")), m.group("name")


def test_replace_blocks_rewrites_only_the_named_blocks():
    text = "a\n<!-- figures:x -->\nold\n<!-- /figures:x -->\nb\n<!-- figures:y -->\nkeep\n"
    text += "<!-- /figures:y -->\n"
    new = readme_figures.replace_blocks(text, {"x": "new"})
    assert "<!-- figures:x -->\nnew\n<!-- /figures:x -->" in new
    assert "keep" in new and "old" not in new
    with pytest.raises(SystemExit, match="no block"):
        readme_figures.replace_blocks(text, {"z": "new"})


def test_dropin_block_lists_each_id_beside_highway_env():
    rows = [
        {"scenario": "intersection-v0", "via": "python", "agent_steps_per_s": 1},
        {
            "scenario": "intersection-v0 Kinematics",
            "agent_steps_per_s": 9000,
            "highway_env_steps_per_s": 9.0,
            "speedup_over_highway_env": 1000.0,
        },
        {
            "scenario": "intersection-v1",
            "agent_steps_per_s": 12000,
            "highway_env_steps_per_s": None,
            "speedup_over_highway_env": None,
        },
        {"scenario": "intersection-v0 LidarObservation", "agent_steps_per_s": 5},
    ]
    block = readme_figures.dropin_block(rows, "commit `abc1234`, 2026-12-22 10:00 UTC")
    assert "| `intersection-v0` | 9.0 k | 9.0 | 1,000 |" in block
    assert "| `intersection-v1` (dynamical bicycle) | 12.0 k | not measured | – |" in block
    assert "Lidar" not in block
    assert "commit `abc1234`" in block


def test_multi_agent_block_reads_the_evaluation():
    cell = {"all_arrived_pct": 90.0, "agent_success_pct": 95.5}
    report = {
        "cells": [{"agents": 2, "n_sv": n, **cell} for n in (0, 2, 4, 6)]
        + [{"agents": 3, "n_sv": 4, "all_arrived_pct": 70.0, "agent_success_pct": 88.0}]
    }
    block = readme_figures.multi_agent_lines(report, "commit `abc1234`, 2026-12-22 10:00 UTC")
    assert "| 2 | 90.0 / 90.0 / 90.0 / 90.0 | 95.5 |" in block
    assert "| 3 | 70.0 | 88.0 |" in block
    assert "docs/multi_agent.gif" in block and "commit `abc1234`" in block


def test_training_times_read_table_ii():
    table = "| method | ours (h:mm:ss) | ours (s) | episodes | env steps | paper (h:mm:ss) |\n"
    table += "|---|---:|---:|---:|---:|---:|\n| CPPO | 0:01:00 | 60.0 | 1 | 2 | 3:34:28 |"
    assert readme_figures.training_times(table) == "Training time: CPPO 60 s (paper 3:34:28)."


def test_report_table_takes_the_first_table_under_a_heading():
    report = "## A\n\ntext\n\n| h |\n|---|\n| 1 |\n\nafter\n\n| other |\n"
    assert readme_figures.report_table(report, "A") == "| h |\n|---|\n| 1 |"
