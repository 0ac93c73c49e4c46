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

    Attributes:
        hessian: ``(n, n)`` constant Hessian H.
        linear: ``(n,)`` q of the current tick (after :meth:`set_tick`).
        constant: c of the current tick.
    """

    def __init__(self, layout: DecisionLayout, prediction: PredictionMatrices, weights: Weights) -> None:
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
        self._weights = weights
        #: Per axis: (velocity weight, com weight, velocity weight * P_vu^T, com weight * P_pu^T).
        self._tick_terms = []
        for axis in range(3):
            _, velocity, com, _ = weights.axis(axis)
            self._tick_terms.append((velocity, com, velocity * P.vel_u.T, com * P.pos_u.T))
        # The same matrices stacked over the axes, (3, N, N), for one batched product per tick.
        self._velocity_terms = np.stack([term[2] for term in self._tick_terms])
        self._position_terms = np.stack([term[3] for term in self._tick_terms])
        # 1/2 the velocity and COM weights, per axis and step: the constant term is two dot products.
        N = layout.steps
        self._half_velocity = np.repeat([0.5 * term[0] for term in self._tick_terms], N).reshape(3, N)
        self._half_com = np.repeat([0.5 * term[1] for term in self._tick_terms], N).reshape(3, N)
        self._negative_foot_weight = -self._foot_weight
        self.linear = np.zeros(n)
        self.constant = 0.0

    def set_tick(self, com_state: Array, com_reference: Array, foot_reference: Array) -> None:
        """Compute q and c for a tick.

        Args:
            com_state: ``(3, 3)`` COM state, rows x, y, z; columns p [m], v [m/s], a [m/s^2].
            com_reference: ``(N, 3)`` COM reference [m].
            foot_reference: ``(M, 2, 3)`` foot references [m].
        """
        P = self.prediction
        offset = self.layout.foot_offset
        free_position = com_state @ P.pos_s.T - com_reference.T  # (3, N): p - ref with zero jerk
        free_velocity = com_state @ P.vel_s.T  # (3, N)
        # Per axis e: q_e = alpha_e P_vu^T v_free + beta_e P_pu^T (p_free - ref), in one batched product.
        jerk_part = self._velocity_terms @ free_velocity[:, :, None]
        jerk_part += self._position_terms @ free_position[:, :, None]
        self.linear[:offset] = jerk_part.ravel()
        feet_ref = foot_reference.transpose(2, 1, 0).ravel()
        np.multiply(self._negative_foot_weight, feet_ref, out=self.linear[offset:])
        velocity_cost = np.vdot(self._half_velocity, free_velocity * free_velocity)
        com_cost = np.vdot(self._half_com, free_position * free_position)
        foot_cost = 0.5 * float(self._foot_weight @ (feet_ref * feet_ref))
        self.constant = float(velocity_cost + com_cost) + foot_cost

    def value(self, chi: Array) -> float:
        """Goal value at ``chi``, constant terms included."""
        return self.value_and_gradient(chi)[0]

    def value_and_gradient(self, chi: Array) -> tuple[float, Array]:
        """Goal value at ``chi`` (as :meth:`value`) and the ``(n,)`` gradient ``H chi + q``: one ``H chi``."""
        gradient = self.hessian @ chi
        value = 0.5 * float(chi @ gradient) + float(self.linear @ chi) + self.constant
        gradient += self.linear
        return value, gradient

    def gradient(self, chi: Array) -> Array:
        """``(n,)`` gradient ``H chi + q``."""
        return self.hessian @ chi + self.linear
