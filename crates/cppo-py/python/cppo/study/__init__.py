"""``cppo.study``: many-seed studies on Ray, with rliable statistics.

A study file (``studies/*.toml``) names methods, seeds and variants; :func:`run` trains every
run of the grid as a Ray task (a local Ray by default, any cluster with ``address``), resumes
or skips what an earlier call did, evaluates every final policy and writes ``study.md``,
``study.json`` and figures. From a shell: ``python -m cppo.study run STUDY.toml --out DIR``.

Needs the ``study`` extra: ``pip install "cppo[study]"`` (ray, rliable, matplotlib).
"""

from __future__ import annotations

import sys

from cppo.study.dependencies import StudyDependencyError, check_study_dependencies

try:
    check_study_dependencies()
except StudyDependencyError as error:
    # `python -m cppo.study` imports this package first: a one-line error, not a traceback.
    if sys.argv[:1] == ["-m"]:
        sys.stderr.write(f"error: {error}\n")
        raise SystemExit(2) from None
    raise

from cppo.study.runner import run  # noqa: E402
from cppo.study.spec import (  # noqa: E402
    RunSpec,
    StudyError,
    StudySpec,
    load_study,
    parse_study,
)

__all__ = [
    "RunSpec",
    "StudyDependencyError",
    "StudyError",
    "StudySpec",
    "load_study",
    "parse_study",
    "report",
    "run",
]


def report(out: str) -> dict:
    """Rewrites the report of the study in ``out`` from its results (no training)."""
    import json
    from pathlib import Path

    from cppo.study.report import write_report
    from cppo.study.runner import STUDY_FILE, load_results

    out_path = Path(out)
    resolved = out_path / STUDY_FILE
    if not resolved.exists():
        raise FileNotFoundError(f"{resolved}: not a study directory (run the study first)")
    spec = StudySpec.from_dict(json.loads(resolved.read_text()))
    runs = spec.runs()
    results = load_results(out_path, runs)
    missing = [r.id for r in runs if r.id not in results]
    if missing:
        raise ValueError(f"{out}: {len(missing)} run(s) not finished, first {missing[0]}")
    return write_report(spec, [results[r.id] for r in runs], out_path)
