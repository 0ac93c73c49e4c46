"""The same SQP with forward-difference constraint Jacobians instead of the analytic ones.

For the benchmark only (the paper claims analytic gradients pay off; this measures it). The
nonlinear rows (ZMP, terrain and the self-evaluated families such as reach) are evaluated
once at the iterate and once per decision variable with that variable perturbed by
``step * max(1, |chi_i|)``: n + 1 evaluations per linearisation, each vectorised over the
rows. Values and bounds at the iterate are exact, so a converged fixed point is the same; only
the Jacobian, hence the path, differs.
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
        t = k + terrain.stop - terrain.start
        self.A[zmp] = jacobian[:k]
        self.upper[zmp] = jacobian[:k] @ chi - g0[:k]
        self.A[terrain] = jacobian[k:t]
        self.lower[terrain] = self.upper[terrain] = jacobian[k:t] @ chi - g0[k:t]
        for family, rows in self.evaluated_families:  # g within bounds: J chi within bound - g0 + J chi
            J, g, (low, high) = jacobian[t : t + family.size], g0[t : t + family.size], family.value_bounds()
            on = np.isfinite(low) | np.isfinite(high)
            rows.A[:] = np.where(on[:, None], J, 0.0)
            shift = J @ chi - g
            rows.lower[:], rows.upper[:] = low + shift, high + shift
            t += family.size
        if self.M is not None and self.factor is not None:  # the same rows in the factored form
            for name in ("zmp", "terrain", *(family.name for family, _ in self.evaluated_families)):
                block = self.blocks[name].rows
                self.factor.transform_rows(self.A[block], out=self.M[block])


def use_finite_differences(generator: WalkingGenerator, step: float = DEFAULT_STEP) -> None:
    """Make ``generator`` linearise by forward differences (its constraint set changes class)."""
    generator.constraints.__class__ = FiniteDifferenceConstraints
    generator.constraints.fd_step = step  # type: ignore[attr-defined]
