"""The golden README's tolerances for comparing an episode with highway-env's (whole horizon).
`replay.py` and `side_by_side.py` share them."""

from __future__ import annotations

POSITION_TOL_M = 1e-6
HEADING_TOL_RAD = 1e-7
SPEED_TOL_MPS = 1e-7
COMMAND_TOL_ABS = 1e-6
COMMAND_TOL_REL = 1e-9
REWARD_TOL = 1e-9
# Observations: 1e-6 when normalised; 1e-5 absolute or 1e-6 relative when raw.
OBS_TOL_NORMALIZED = 1e-6
OBS_TOL_RAW_ABS = 1e-5
OBS_TOL_RAW_REL = 1e-6
# The sensitivity check: every initial position scaled by 1 + this.
SENSITIVITY_PERTURBATION = 1e-12


def close(a: float, b: float, abs_tol: float, rel_tol: float = 0.0) -> bool:
    return abs(a - b) <= abs_tol + rel_tol * abs(b)
