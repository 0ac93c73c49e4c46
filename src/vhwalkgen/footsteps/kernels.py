"""Compiled sampling of a footstep plan (Numba): the phase and support-centre weights at many times.

:meth:`vhwalkgen.footsteps.plan.FootstepPlan.window` samples the plan at some twenty times every
control tick (the preview steps, the extra ZMP samples, now and the next tick): one loop here,
with the arithmetic of the plan's own :meth:`~vhwalkgen.footsteps.plan.FootstepPlan.phase_at`
and centre weights (which serve other shapes of times), so the results are equal bit for bit
(``tests/test_footstep_plan.py``). Loaded through :class:`vhwalkgen._compiled.KernelSet`.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
from numpy.typing import NDArray

from vhwalkgen._compiled import KernelSet

__all__ = ["load"]


# Plain Python written for Numba (nopython mode); jitted by load(), never run uncompiled.
def sample_window(
    times: NDArray[np.float64],
    starts: NDArray[np.float64],
    tolerance: float,
    fixed: NDArray[np.float64],
    moving_rows: NDArray[np.float64],
    moving: bool,
    first: int,
    index: NDArray[np.int64],
    weights: NDArray[np.float64],
) -> None:
    """Phase of every time, and the support centre's weights at the times from ``first`` on.

    Args:
        times: ``(T,)`` times [s], finite.
        starts: ``(P,)`` start of each phase [s], increasing.
        tolerance: A time within this of a switch belongs to the phase that starts there [s].
        fixed: ``(P, 2)`` left and right foot's weight per phase (the paper's centre).
        moving_rows: ``(P, 6)`` per phase: start [s], duration [s], weights at its start (2) and
            at its end (2): the moving centre.
        moving: Sample the moving centre (else ``fixed``).
        first: The first time with weights (the window's first time, now, needs only its phase).
        index: ``(T,)`` output: ``max(searchsorted(starts, t + tolerance, "right") - 1, 0)``.
        weights: ``(T - first, 2)`` output: the weights at ``times[first:]``.
    """
    P = starts.shape[0]
    for k in range(times.shape[0]):
        x = times[k] + tolerance
        lo, hi = 0, P
        while lo < hi:  # the number of starts <= x
            mid = (lo + hi) // 2
            if starts[mid] <= x:
                lo = mid + 1
            else:
                hi = mid
        phase = lo - 1 if lo > 0 else 0
        index[k] = phase
        if k < first:
            continue
        row = k - first
        if not moving:
            weights[row, 0] = fixed[phase, 0]
            weights[row, 1] = fixed[phase, 1]
            continue
        s = (times[k] - moving_rows[phase, 0]) / moving_rows[phase, 1]
        s = min(max(s, 0.0), 1.0)
        for side in range(2):
            weights[row, side] = (1.0 - s) * moving_rows[phase, 2 + side] + s * moving_rows[phase, 4 + side]


def _warm_up(k: SimpleNamespace) -> None:
    """Call the kernel on the hot path's types (compiles or loads it)."""
    times, starts = np.array([0.0, 0.1]), np.array([0.0, 1.0])
    rows = np.zeros((2, 6))
    rows[:, 1] = 1.0
    for moving in (False, True):
        index, weights = np.zeros(2, dtype=np.int64), np.zeros((1, 2))
        k.sample_window(times, starts, 1e-9, np.zeros((2, 2)), rows, moving, 1, index, weights)


_KERNEL_SET = KernelSet({"sample_window": sample_window}, "the footstep plan's sampling kernel is", _warm_up)


def load() -> SimpleNamespace:
    """The compiled loop."""
    return _KERNEL_SET.load()
