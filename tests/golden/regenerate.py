"""Regenerate the golden closed-loop trajectories: ``python tests/golden/regenerate.py``.

Run it only after a deliberate change of behaviour, and say why in the commit message.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from vhwalkgen.scenario import load_scenario
from vhwalkgen.sim.run import simulate

HERE = Path(__file__).parent
#: name -> (scenario, paper_faithful, duration [s])
GOLDEN = {
    "paper-sim1-inside-3s": ("paper-sim1", False, 3.0),
    "paper-sim2-paper-3s": ("paper-sim2", True, 3.0),
}
COLUMNS = [
    "t",
    "com_x",
    "com_y",
    "com_z",
    "com_vx",
    "com_vy",
    "com_vz",
    "com_ax",
    "com_ay",
    "com_az",
    "zmp_x",
    "zmp_y",
    "left_x",
    "left_y",
    "left_z",
    "right_x",
    "right_y",
    "right_z",
]


def run(name: str) -> dict[str, np.ndarray]:
    """The columns of one golden run, recomputed with the current code."""
    scenario, faithful, duration = GOLDEN[name]
    result = simulate(load_scenario(scenario).replace(paper_faithful=faithful, duration=duration))
    return {c: np.array(result.log[c], dtype=float) for c in COLUMNS}


if __name__ == "__main__":
    for name in GOLDEN:
        np.savez_compressed(HERE / f"{name}.npz", **run(name))
        print(f"wrote {name}.npz")
