"""The same SQP with forward-difference constraint Jacobians instead of the analytic ones.

For the benchmark only (the paper claims analytic gradients pay off; this measures it). The
nonlinear rows (ZMP and terrain) are evaluated once at the iterate and once per decision
variable with that variable perturbed by ``step * max(1, |chi_i|)``: n + 1 evaluations per
linearisation, each vectorised over the rows. Values and bounds at the iterate are exact, so a
converged fixed point is the same; only the Jacobian, hence the path, differs.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from vhwalkgen.generator import WalkingGenerator
from vhwalkgen.mpc.constraints import HorizonConstraints

__all__ = ["FiniteDifferenceConstraints", "use_finite_differences", "DEFAULT_STEP"]

Array = NDArray[np.float64]

#: Relative forward-difference step, about the square root of the machine epsilon.
DEFAULT_STEP = 1.5e-8


class FiniteDifferenceConstraints(HorizonConstraints):
    """:class:`HorizonConstraints` whose :meth:`linearize` differentiates numerically."""

    fd_step: float = DEFAULT_STEP

    def linearize(self) -> None:
        """Forward differences of :meth:`nonlinear_values` at the evaluated iterate."""
        chi = self._chi.copy()
        g0 = self.nonlinear_values(chi)
        jacobian = np.empty((g0.size, chi.size))
        for i in range(chi.size):
            h = self.fd_step * max(1.0, abs(chi[i]))
            saved = chi[i]
            chi[i] = saved + h
            jacobian[:, i] = (self.nonlinear_values(chi) - g0) / h
            chi[i] = saved
        zmp, terrain = self.blocks["zmp"].rows, self.blocks["terrain"].rows
        k = zmp.stop - zmp.start
        self.A[zmp] = jacobian[:k]
        self.upper[zmp] = jacobian[:k] @ chi - g0[:k]
        self.A[terrain] = jacobian[k:]
        self.lower[terrain] = self.upper[terrain] = jacobian[k:] @ chi - g0[k:]


def use_finite_differences(generator: WalkingGenerator, step: float = DEFAULT_STEP) -> None:
    """Make ``generator`` linearise by forward differences (its constraint set changes class)."""
    generator.constraints.__class__ = FiniteDifferenceConstraints
    generator.constraints.fd_step = step  # type: ignore[attr-defined]
