"""The optional dependencies say what is wrong and what to install: ``cppo.study`` (the
``study`` extra) at import, ``python -m cppo.bench``'s highway-env row."""

from __future__ import annotations

import subprocess
import sys
from importlib import metadata

import pytest

from cppo.bench import HIGHWAY_ENV_VERSION, highway_env_problem
from cppo.study.dependencies import (
    StudyDependencyError,
    check_study_dependencies,
    study_dependency_problems,
)


def versions(**overrides):
    """A version lookup: the installed versions, with some replaced (None: not installed)."""

    def lookup(dist):
        key = dist.replace("-", "_")
        if key in overrides:
            if overrides[key] is None:
                raise metadata.PackageNotFoundError(dist)
            return overrides[key]
        return metadata.version(dist)

    return lookup


def test_the_installed_study_extra_passes():
    assert study_dependency_problems() == []


def test_pandas_3_is_named_with_the_reason_and_the_extra():
    """Regression: `pip install cppo rliable` brought pandas 3, and the study died inside arch
    with `deprecate_kwarg() missing 1 required positional argument`."""
    with pytest.raises(StudyDependencyError) as err:
        check_study_dependencies(versions(pandas="3.0.1"))
    message = str(err.value)
    assert "pandas 3.0.1 is installed, but arch < 8 breaks with pandas 3" in message
    assert 'pip install "cppo[study]"' in message


def test_every_missing_dependency_is_named():
    problems = study_dependency_problems(versions(ray=None, rliable=None, arch="8.0.0"))
    assert "ray is not installed" in problems
    assert "rliable is not installed" in problems
    assert "arch 8.0.0 is installed, but rliable 1.2 needs arch < 8" in problems


def test_python_m_cppo_study_says_what_is_missing_without_a_traceback(tmp_path):
    # A stand-in `rliable` distribution that is not installed: hide the real one by making
    # importlib.metadata report it missing in a child interpreter.
    code = (
        "import sys, runpy\n"
        "from importlib import metadata\n"
        "real = metadata.version\n"
        "def fake(d):\n"
        "    if d == 'rliable':\n"
        "        raise metadata.PackageNotFoundError(d)\n"
        "    return real(d)\n"
        "metadata.version = fake\n"
        "sys.argv = ['-m', 'run', 'x.toml']\n"
        "import cppo.study\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 2, out.stderr
    assert out.stderr.startswith("error: cppo.study: rliable is not installed;"), out.stderr
    assert "cppo[study]" in out.stderr and "Traceback" not in out.stderr


def test_highway_env_row_names_a_wrong_or_missing_version():
    missing = highway_env_problem(versions(highway_env=None))
    assert (
        missing == f"highway-env is not installed (pip install highway-env=={HIGHWAY_ENV_VERSION})"
    )
    other = highway_env_problem(versions(highway_env="1.10.1"))
    assert other.startswith("highway-env 1.10.1 is installed, the row needs 1.12.1")
