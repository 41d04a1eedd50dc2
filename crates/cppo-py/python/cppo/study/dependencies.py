"""What ``cppo.study`` needs beyond ``cppo`` itself, checked when it is imported.

The study extra (``pip install "cppo[study]"``) pins what works together: rliable 1.2 imports
``arch``, ``arch`` < 8 breaks with pandas 3 (it dies at import with ``deprecate_kwarg() missing
1 required positional argument``), so a plain ``pip install cppo rliable`` gives a set that
cannot run. The check reads installed versions only (``importlib.metadata``), so importing
``cppo.study`` stays cheap; it does not import Ray.
"""

from __future__ import annotations

import sys
from importlib import metadata

INSTALL_HINT = (
    'install the study extra: pip install "cppo[study]" '
    '(from a checkout: pip install "./crates/cppo-py[study]")'
)

# distribution -> (first major version that does not work, why), or None when any works.
REQUIREMENTS: dict[str, tuple[int, str] | None] = {
    "ray": None,
    "rliable": None,
    "arch": (8, "rliable 1.2 needs arch < 8"),
    "pandas": (3, "arch < 8 breaks with pandas 3"),
    "matplotlib": None,
}
if sys.version_info < (3, 11):
    REQUIREMENTS["tomli"] = None


class StudyDependencyError(ImportError):
    """A dependency of ``cppo.study`` is missing or has a version that cannot work."""


def _major(version: str) -> int | None:
    head = version.split(".", 1)[0]
    return int(head) if head.isdigit() else None


def study_dependency_problems(version=metadata.version) -> list[str]:
    """One sentence per missing or incompatible dependency (empty when all is well).
    ``version`` looks up an installed distribution's version (tests pass their own)."""
    problems = []
    for dist, bound in REQUIREMENTS.items():
        try:
            installed = version(dist)
        except metadata.PackageNotFoundError:
            problems.append(f"{dist} is not installed")
            continue
        if bound is not None:
            first_bad, why = bound
            major = _major(installed)
            if major is not None and major >= first_bad:
                problems.append(f"{dist} {installed} is installed, but {why}")
    return problems


def check_study_dependencies(version=metadata.version) -> None:
    """Raises :class:`StudyDependencyError` naming every problem and the install command."""
    problems = study_dependency_problems(version)
    if problems:
        raise StudyDependencyError(f"cppo.study: {'; '.join(problems)}; {INSTALL_HINT}")
