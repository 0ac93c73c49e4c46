r"""The quadratic goal of eq. 17-18, written as :math:`f(\chi) = \tfrac12 \chi^T H \chi + q^T \chi + c`.

Per axis e, with positions :math:`p = P_{ps} \bar e_0 + P_{pu} u` and velocities
:math:`v = P_{vs} \bar e_0 + P_{vu} u`:

.. math::
    H_{ee} = R_e I + \alpha_e P_{vu}^T P_{vu} + \beta_e P_{pu}^T P_{pu}, \quad
    q_e = \alpha_e P_{vu}^T P_{vs} \bar e_0 + \beta_e P_{pu}^T (P_{ps} \bar e_0 - e^{ref}),

and for the feet :math:`H = \gamma_e I`, :math:`q = -\gamma_e L^{ref}_e`. H (twice the paper's
:math:`Q_{goal}`) depends only on the weights, N and dt: it is built and factorised once.
The constant c makes :meth:`QuadraticGoal.value` the true goal, not just its variable part.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from vhwalkgen.model.integrator import PredictionMatrices
from vhwalkgen.mpc import kernels as _kernels
from vhwalkgen.mpc.layout import DecisionLayout
from vhwalkgen.mpc.weights import Weights

__all__ = ["QuadraticGoal"]

Array = NDArray[np.float64]


class QuadraticGoal:
    """The goal's constant Hessian, and its linear and constant terms for one tick.

    Args:
        layout: Decision-vector layout.
        prediction: Prediction matrices of the preview grid.
        weights: Goal weights.

    :meth:`set_tick` and :meth:`value_and_gradient` are compiled loops of :mod:`vhwalkgen.mpc.kernels`.

    Attributes:
        hessian: ``(n, n)`` constant Hessian H.
        linear: ``(n,)`` q of the current tick (after :meth:`set_tick`).
        constant: c of the current tick.
    """

    def __init__(
        self,
        layout: DecisionLayout,
        prediction: PredictionMatrices,
        weights: Weights,
    ) -> None:
        self.layout = layout
        self.prediction = prediction
        n = layout.size
        self.hessian = np.zeros((n, n))
        self._foot_weight = np.zeros(n - layout.foot_offset)
        P = prediction
        for axis in range(3):
            jerk, velocity, com, foot = weights.axis(axis)
            block = layout.jerk(axis)
            self.hessian[block, block] = (
                jerk * np.eye(layout.steps) + velocity * P.vel_u.T @ P.vel_u + com * P.pos_u.T @ P.pos_u
            )
            feet = slice(axis * 2 * layout.phases, (axis + 1) * 2 * layout.phases)
            self._foot_weight[feet] = foot
        foot_index = np.arange(layout.foot_offset, n)
        self.hessian[foot_index, foot_index] = self._foot_weight
        N = layout.steps
        # Per axis e, q_e = alpha_e P_vu^T v_free + beta_e P_pu^T (p_free - ref): the matrices stacked
        # over the axes, (3, N, N), for one batched product each per tick.
        # (C order: the kernel's one signature)
        self._velocity_terms = np.ascontiguousarray([weights.axis(e)[1] * P.vel_u.T for e in range(3)])
        self._position_terms = np.ascontiguousarray([weights.axis(e)[2] * P.pos_u.T for e in range(3)])
        #: (3, 2 N): com_state @ this is the free motion [velocity | position] at steps 1..N.
        self._free_rows = np.ascontiguousarray(np.hstack([P.vel_s.T, P.pos_s.T]))
        # 1/2 the velocity and COM weights, per axis and step, in the same layout: the constant's
        # motion part is one dot product.
        self._half_weights = np.stack(
            [np.repeat([0.5 * weights.axis(e)[1], 0.5 * weights.axis(e)[2]], N) for e in range(3)]
        )
        self._negative_foot_weight = -self._foot_weight
        self.linear = np.zeros(n)
        self.constant = 0.0
        self._kernels = _kernels.load()
        #: (3, N, N) the jerk blocks of the Hessian, for the kernel.
        self._jerk_hessian = np.stack([self.hessian[layout.jerk(e), layout.jerk(e)] for e in range(3)])
        # The tick's inputs, for the kernel.
        self._state, self._reference = np.zeros((3, 3)), np.zeros((N, 3))
        self._foot_reference = np.zeros((layout.phases, 2, 3))

    def set_tick(self, com_state: Array, com_reference: Array, foot_reference: Array) -> None:
        """Compute q and c for a tick.

        Args:
            com_state: ``(3, 3)`` COM state, rows x, y, z; columns p [m], v [m/s], a [m/s^2].
            com_reference: ``(N, 3)`` COM reference [m].
            foot_reference: ``(M, 2, 3)`` foot references [m].
        """
        # (copied into the kernel's buffers: one array type whatever the caller's flags and layout)
        self._state[...], self._reference[...], self._foot_reference[...] = (
            com_state,
            com_reference,
            foot_reference,
        )
        self.constant = self._kernels.goal_tick(
            self._state,
            self._reference,
            self._foot_reference,
            self._free_rows,
            self._velocity_terms,
            self._position_terms,
            self._half_weights,
            self._negative_foot_weight,
            self.linear,
        )

    def value(self, chi: Array) -> float:
        """Goal value at ``chi``, constant terms included."""
        return self.value_and_gradient(chi)[0]

    def value_and_gradient(self, chi: Array) -> tuple[float, Array]:
        """Goal value at ``chi`` (as :meth:`value`) and the ``(n,)`` gradient ``H chi + q``: one ``H chi``."""
        value, gradient = self._kernels.goal_value_gradient(
            chi, self._jerk_hessian, self._foot_weight, self.linear, self.constant
        )
        return float(value), gradient

    def gradient(self, chi: Array) -> Array:
        """``(n,)`` gradient ``H chi + q``."""
        return self.hessian @ chi + self.linear
