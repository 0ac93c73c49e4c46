r"""The jerk-driven triple integrator of eq. 7-13 and its stacked predictions.

Each axis of the COM carries the state :math:`\bar x = [x, \dot x, \ddot x]` and is driven by a
jerk that is constant over each interval of length :math:`\Delta T`:

.. math::
    \bar x(k+1) = A \bar x(k) + B \dddot x(k), \quad
    A = \begin{bmatrix}1 & \Delta T & \Delta T^2/2\\ 0 & 1 & \Delta T\\ 0 & 0 & 1\end{bmatrix}, \quad
    B = \begin{bmatrix}\Delta T^3/6\\ \Delta T^2/2\\ \Delta T\end{bmatrix}.

Stacking N steps gives position, velocity and acceleration at steps 1..N as affine functions
of the initial state and the jerks (eq. 10-13): ``P_s @ state0 + P_u @ jerks``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["PredictionMatrices", "prediction_matrices", "sample_matrices", "propagate", "transition"]

Array = NDArray[np.float64]


def transition(dt: float) -> tuple[Array, Array]:
    """Return the exact ``(A, B)`` of the triple integrator over ``dt`` [s].

    Returns:
        ``A`` with shape ``(3, 3)`` and ``B`` with shape ``(3,)``.
    """
    A = np.array([[1.0, dt, 0.5 * dt * dt], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
    B = np.array([dt**3 / 6.0, 0.5 * dt * dt, dt])
    return A, B


def propagate(state: Array, jerk: Array, dt: float) -> Array:
    """Advance COM states by a constant jerk over ``dt`` [s], exactly.

    Args:
        state: ``(..., 3)`` rows of position [m], velocity [m/s], acceleration [m/s^2].
        jerk: ``(...)`` jerk [m/s^3], broadcast against ``state[..., 0]``.
        dt: Duration [s].

    Returns:
        ``(..., 3)`` state after ``dt``.
    """
    A, B = transition(dt)
    return np.asarray(state) @ A.T + np.asarray(jerk)[..., None] * B


@dataclass(frozen=True)
class PredictionMatrices:
    """Stacked predictions of one axis over N steps (eq. 10-13), shared by x, y and z.

    For an initial state ``s0`` (shape ``(3,)``) and jerks ``u`` (shape ``(N,)``):
    positions at steps 1..N are ``pos_s @ s0 + pos_u @ u`` [m], and likewise ``vel_*`` [m/s]
    and ``acc_*`` [m/s^2].

    Attributes:
        dt: Preview step [s].
        pos_s, vel_s, acc_s: ``(N, 3)`` state-to-output matrices (``P_ps``, ``P_vs``, ``P_as``).
        pos_u, vel_u, acc_u: ``(N, N)`` lower-triangular jerk-to-output matrices
            (``P_pu``, ``P_vu``, ``P_au``).
    """

    dt: float
    pos_s: Array
    vel_s: Array
    acc_s: Array
    pos_u: Array
    vel_u: Array
    acc_u: Array

    @property
    def steps(self) -> int:
        """Number of preview steps N."""
        return int(self.pos_u.shape[0])


def prediction_matrices(steps: int, dt: float) -> PredictionMatrices:
    """Build the prediction matrices of eq. 11-13 for ``steps`` steps of ``dt`` [s]."""
    A, B = transition(dt)
    powers = [np.eye(3)]
    for _ in range(steps):
        powers.append(powers[-1] @ A)
    state_rows = np.stack([powers[j] for j in range(1, steps + 1)])  # (N, 3, 3): A^j
    impulse = np.stack([powers[m] @ B for m in range(steps)])  # (N, 3): A^m B
    lag = np.arange(steps)[:, None] - np.arange(steps)[None, :]  # i - k
    lower = lag >= 0
    jerk_rows = np.where(lower[..., None], impulse[np.clip(lag, 0, None)], 0.0)  # (N, N, 3)
    return PredictionMatrices(
        dt=float(dt),
        pos_s=state_rows[:, 0, :].copy(),
        vel_s=state_rows[:, 1, :].copy(),
        acc_s=state_rows[:, 2, :].copy(),
        pos_u=jerk_rows[..., 0].copy(),
        vel_u=jerk_rows[..., 1].copy(),
        acc_u=jerk_rows[..., 2].copy(),
    )


def sample_matrices(times: NDArray[np.float64], steps: int, dt: float) -> PredictionMatrices:
    """Prediction rows at arbitrary times ``0 < t <= steps * dt`` [s] (not only on the grid).

    A sample in interval i (``i dt < t <= (i+1) dt``) is the state at step i advanced by the
    constant jerk ``u_i`` over ``t - i dt``. Rows come in the order of ``times``.
    """
    times = np.asarray(times, dtype=float).reshape(-1)
    grid = prediction_matrices(steps, dt)
    rows: dict[str, list[Array]] = {k: [] for k in ("pos_s", "vel_s", "acc_s", "pos_u", "vel_u", "acc_u")}
    for t in times:
        i = min(max(int(np.ceil(t / dt - 1e-9)) - 1, 0), steps - 1)
        tau = t - i * dt
        A, B = transition(tau)
        if i == 0:
            state_s, state_u = np.eye(3), np.zeros((3, steps))
        else:
            state_s = np.stack([grid.pos_s[i - 1], grid.vel_s[i - 1], grid.acc_s[i - 1]])
            state_u = np.stack([grid.pos_u[i - 1], grid.vel_u[i - 1], grid.acc_u[i - 1]])
        out_s = A @ state_s
        out_u = A @ state_u
        out_u[:, i] += B
        for k, name in enumerate(("pos", "vel", "acc")):
            rows[f"{name}_s"].append(out_s[k])
            rows[f"{name}_u"].append(out_u[k])
    shape_s, shape_u = (len(times), 3), (len(times), steps)
    return PredictionMatrices(
        dt=float(dt),
        **{k: (np.array(v).reshape(shape_s if k.endswith("_s") else shape_u)) for k, v in rows.items()},
    )
