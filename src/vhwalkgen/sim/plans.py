"""Each tick's plan, kept compactly: the run folder's ``plans.npz``.

The closed loop keeps, per tick, what the horizon planned: the COM at the N preview steps and the
footholds of the M phases. Viewers draw it as "the horizon at the current tick". float32 (about
0.1 mm at 1 km from the origin) keeps a 15 s run near 1 MB before compression.

``plans.npz`` arrays:

* ``t``: ``(ticks,)`` tick times [s] (float64);
* ``com``: ``(ticks, N, 3)`` planned COM at preview steps 1..N [m] (float32);
* ``feet``: ``(ticks, M, 2, 3)`` planned position of each foot (left, right) per phase [m] (float32);
* ``dt``: ``()`` the preview step [s] (step k of tick i is at ``t[i] + (k + 1) * dt``).
"""

from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from vhwalkgen.errors import ConfigError

__all__ = ["PlanRecord", "PLANS_FILE"]

#: Name of the per-tick plan file in a run folder.
PLANS_FILE = "plans.npz"


@dataclass
class PlanRecord:
    """The plan of every tick of a run.

    Attributes:
        t: ``(ticks,)`` tick times [s].
        com: ``(ticks, N, 3)`` planned COM at preview steps 1..N [m].
        feet: ``(ticks, M, 2, 3)`` planned left and right foot per phase [m].
        dt: Preview step [s].
    """

    t: NDArray[np.float64]
    com: NDArray[np.float32]
    feet: NDArray[np.float32]
    dt: float

    @classmethod
    def empty(cls, ticks: int, steps: int, phases: int, dt: float) -> PlanRecord:
        """Zeroed storage for ``ticks`` ticks of an N = ``steps``, M = ``phases`` horizon."""
        return cls(
            np.zeros(ticks),
            np.zeros((ticks, steps, 3), dtype=np.float32),
            np.zeros((ticks, phases, 2, 3), dtype=np.float32),
            float(dt),
        )

    @property
    def ticks(self) -> int:
        """Number of ticks recorded."""
        return int(self.t.shape[0])

    def truncate(self, ticks: int) -> None:
        """Keep the first ``ticks`` ticks."""
        self.t, self.com, self.feet = self.t[:ticks], self.com[:ticks], self.feet[:ticks]

    def write(self, path: str | os.PathLike[str]) -> Path:
        """Write ``plans.npz`` (compressed) through a temporary sibling and a rename."""
        target = Path(path)
        fd, temporary = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
        try:
            with os.fdopen(fd, "wb") as handle:
                np.savez_compressed(handle, t=self.t, com=self.com, feet=self.feet, dt=np.float64(self.dt))
                handle.flush()
                os.fsync(handle.fileno())
            os.chmod(temporary, 0o644)
            os.replace(temporary, target)
        except BaseException:
            Path(temporary).unlink(missing_ok=True)
            raise
        return target

    @classmethod
    def read(cls, path: str | os.PathLike[str]) -> PlanRecord:
        """Read a ``plans.npz`` written by :meth:`write`.

        Raises:
            ConfigError: The file is missing or is not such a file.
        """
        try:
            with np.load(Path(path)) as data:
                record = cls(data["t"], data["com"], data["feet"], float(data["dt"]))
        except (OSError, KeyError, ValueError) as error:
            raise ConfigError(
                "plans file", str(path), f"a plans.npz written by vhwalkgen ({error})"
            ) from None
        if record.com.ndim != 3 or record.feet.ndim != 4 or len(record.com) != len(record.t):
            raise ConfigError(
                "plans file", str(path), "arrays t (ticks,), com (ticks, N, 3), feet (ticks, M, 2, 3)"
            )
        return record
