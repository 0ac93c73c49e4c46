r"""A Kalman filter on the COM in front of the generator: the sensor noise kept out of the plan.

The physics loop measures the COM position and velocity every control tick, with the sensor
noise of ``[physics]`` (``noise_position``, ``noise_velocity``). Planned from as measured, each
tick's plan starts from a state that jumps by the noise, and so do the whole-body IK's COM
target and the joint references: 1 mm and 1 cm/s of noise made the flat walk fall
(docs/physics.md). :class:`ComEstimator` filters the measurement instead, on each axis
independently, with the state :math:`x = (c, \dot c)` (position [m], velocity [m/s]):

* **prediction**: the plan the generator sent over the tick is the known input. Its jerk
  :math:`j` and the acceleration :math:`a` it starts from move the estimate exactly
  (:func:`~vhwalkgen.model.integrator.propagate`):
  :math:`c^- = c + T \dot c + T^2 a / 2 + T^3 j / 6`, :math:`\dot c^- = \dot c + T a + T^2 j / 2`,
  and the covariance :math:`P^- = A P A^T + Q` with :math:`A = [[1, T], [0, 1]]`;
* what the robot does beyond the plan (tracking error, contact forces, a push) is an unknown
  acceleration, constant over a tick, of standard deviation ``sigma_a``
  (``physics.estimator_acceleration``): :math:`Q = \sigma_a^2 g g^T`, :math:`g = (T^2/2, T)`;
* **update** with the measured position and velocity, of standard deviations ``noise_position``
  and ``noise_velocity``: :math:`R = \mathrm{diag}(\sigma_p^2, \sigma_v^2)`,
  :math:`K = P^- (P^- + R)^{-1}`, :math:`x = x^- + K (y - x^-)`, :math:`P = (I - K) P^-`.

With no noise (:math:`R = 0`) the gain is the identity and the estimate is the measurement. The
three axes share one covariance (same model, same noise), so ``P`` is ``(2, 2)``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from vhwalkgen import _validate as v
from vhwalkgen.model.integrator import propagate

__all__ = ["ComEstimator"]

Array = NDArray[np.float64]


class ComEstimator:
    """The COM position and velocity from noisy measurements and the plan (module notes).

    Args:
        tick: The filter's period [s] (the control tick).
        noise_position: Standard deviation of the measured position's noise [m].
        noise_velocity: Of the measured velocity's noise [m/s].
        acceleration: ``sigma_a``, standard deviation of the COM acceleration the plan does not
            predict, constant over a tick [m/s^2].
    """

    def __init__(
        self, tick: float, noise_position: float, noise_velocity: float, acceleration: float
    ) -> None:
        self.tick = v.real("tick", tick, minimum=0.0, exclusive=True)
        sp = v.real("physics.noise_position", noise_position, minimum=0.0)
        sv = v.real("physics.noise_velocity", noise_velocity, minimum=0.0)
        sa = v.real("physics.estimator_acceleration", acceleration, minimum=0.0)
        T = self.tick
        self._A = np.array([[1.0, T], [0.0, 1.0]])
        g = np.array([T * T / 2.0, T])
        self._Q = sa * sa * np.outer(g, g)
        self._R = np.diag([sp * sp, sv * sv])
        self.position = np.zeros(3)
        self.velocity = np.zeros(3)
        self.covariance = self._R.copy()  # (2, 2) [m^2, m^2/s, m^2/s^2]

    def reset(self, position: Array, velocity: Array) -> None:
        """Start at ``position`` ``(3,)`` [m], ``velocity`` ``(3,)`` [m/s], uncertain as a measurement."""
        self.position = np.array(position, dtype=float)
        self.velocity = np.array(velocity, dtype=float)
        self.covariance = self._R.copy()

    def predict(self, acceleration: Array, jerk: Array) -> None:
        """Move the estimate over one tick by the plan.

        Args:
            acceleration: ``(3,)`` the plan's COM acceleration at the tick's start [m/s^2].
            jerk: ``(3,)`` the jerk applied over the tick [m/s^3].
        """
        state = np.column_stack([self.position, self.velocity, np.asarray(acceleration, dtype=float)])
        nxt = propagate(state, np.asarray(jerk, dtype=float), self.tick)  # (3 axes, 3)
        self.position, self.velocity = nxt[:, 0].copy(), nxt[:, 1].copy()
        self.covariance = self._A @ self.covariance @ self._A.T + self._Q

    def update(self, position: Array, velocity: Array) -> tuple[Array, Array]:
        """Correct by the measured ``position`` ``(3,)`` [m] and ``velocity`` ``(3,)`` [m/s].

        Returns:
            The estimated position ``(3,)`` [m] and velocity ``(3,)`` [m/s] (copies).
        """
        P = self.covariance
        K = self.gain
        innovation = np.vstack(
            [np.asarray(position, float) - self.position, np.asarray(velocity, float) - self.velocity]
        )
        correction = K @ innovation  # (2, 3)
        self.position = self.position + correction[0]
        self.velocity = self.velocity + correction[1]
        self.covariance = (np.eye(2) - K) @ P
        return self.position.copy(), self.velocity.copy()

    @property
    def gain(self) -> Array:
        """``(2, 2)`` the gain the next update would use (after a prediction)."""
        if not self._R.any():  # an exact measurement: it is the state
            return np.eye(2)
        return self.covariance @ np.linalg.pinv(self.covariance + self._R)
