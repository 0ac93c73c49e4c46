"""Regression against stored closed-loop trajectories (tests/golden/*.npz).

Tolerance: 1e-6 m on positions and the ZMP, 1e-5 on velocities and accelerations (relative to
1 m/s, 1 m/s^2): far above the run-to-run differences of BLAS builds, far below any change of
behaviour. Regenerate with ``python tests/golden/regenerate.py`` after a deliberate change.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent / "golden"))
from regenerate import COLUMNS, GOLDEN, HERE, run  # noqa: E402


@pytest.mark.parametrize("name", sorted(GOLDEN))
def test_matches_golden_trajectory(name):
    stored = np.load(HERE / f"{name}.npz")
    now = run(name)
    for column in COLUMNS:
        tolerance = 1e-5 if column.startswith(("com_v", "com_a")) else 1e-6
        error = np.max(np.abs(now[column] - stored[column]))
        assert error <= tolerance, f"{name}: {column} differs by {error:.3e}"
