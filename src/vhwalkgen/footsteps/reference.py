r"""A COM reference consistent with the pendulum dynamics of the plan.

The paper sets the COM reference to the support centre, a step function that no COM can follow
while its ZMP stays in a tight box. This reference is instead the bounded solution of the linear
inverted pendulum :math:`\ddot x = \omega^2 (x - c(t))` driven by the plan's support centre c(t):

.. math::
    x^{ref}(t) = \frac{\omega}{2} \int_{-\infty}^{\infty} e^{-\omega |t - s|}\, c(s)\, ds ,

the unique solution that neither diverges forwards nor backwards in time. Its ZMP is exactly the
centre, so a COM that follows it keeps the ZMP in the middle of the box. The same filter smooths
the height reference (support-centre height plus the nominal COM height).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.signal import fftconvolve

from vhwalkgen.footsteps.plan import FootstepPlan

__all__ = ["PendulumComReference"]

Array = NDArray[np.float64]


class PendulumComReference:
    """COM reference of a footstep plan, tabulated once and interpolated per call.

    Args:
        plan: The footstep plan (its reference footholds and timing).
        omega: Natural frequency sqrt(g / h) [1/s].
        com_height: Nominal COM height above the support centre [m].
        moving: Use the moving double-support centre.
        until: Last time the table must cover [s] (it starts at the plan's first phase).
        resolution: Table step [s].
        span: How far the kernel reaches on each side [s].
    """

    def __init__(
        self,
        plan: FootstepPlan,
        omega: float,
        com_height: float,
        *,
        moving: bool = True,
        until: float = 30.0,
        resolution: float = 0.005,
        span: float = 4.0,
    ) -> None:
        self.resolution = resolution
        pad = int(np.ceil(span / resolution))
        first = plan.phases[0].start
        self._t0 = first - pad * resolution
        count = int(np.ceil(max(until - first, 0.0) / resolution)) + 2 * pad + 1
        times = self._t0 + resolution * np.arange(count)
        centre = plan.centre(np.maximum(times, first), moving=moving)
        lags = resolution * np.arange(-pad, pad + 1)
        kernel = 0.5 * omega * np.exp(-omega * np.abs(lags)) * resolution
        kernel /= kernel.sum()
        smooth = fftconvolve(centre, kernel[:, None], mode="same", axes=0)
        smooth[:, 2] += com_height
        self._times = times
        # One row per table interval: start time, (3,) value there, (3,) slope to the next row
        # (np.interp's arithmetic), so that a lookup is a single fancy index.
        slope = np.diff(smooth, axis=0) / np.diff(times)[:, None]
        self._rows = np.column_stack([times[:-1], smooth[:-1], slope])
        self._valid = (float(times[pad]), float(times[-pad - 1]))

    def __call__(self, t: Array) -> Array:
        """``(K, 3)`` COM reference [m] at times ``t`` ``(K,)`` [s]."""
        # Clamped to the table (minimum of maximum: np.clip's result for finite times, cheaper).
        t = np.minimum(np.maximum(np.asarray(t, dtype=float), self._valid[0]), self._valid[1])
        # Linear interpolation of all three axes at once.
        row = self._rows[np.minimum(self._times.searchsorted(t, side="right") - 1, len(self._rows) - 1)]
        return row[..., 4:] * (t - row[..., 0])[..., None] + row[..., 1:4]
