"""What every constraint family is: its rows' size and flags, its structure, its per-tick update.

A family owns a block of consecutive rows ``lower <= A chi <= upper`` of the horizon's QP
(:class:`~vhwalkgen.mpc.constraints.HorizonConstraints` stacks the families, in the order of
:data:`vhwalkgen.mpc.families.FAMILIES`, and owns the buffers). It writes its rows through
:class:`Rows`, views into those buffers: once its structure (:meth:`RowFamily.write_structure`),
then at every tick what the tick changes (:meth:`RowFamily.set_tick`), from a :class:`Tick` that
the stacker computes once for all families. Two nonlinear families (ZMP and terrain) are
evaluated and linearised at each SQP iterate by the compiled loops of
:mod:`vhwalkgen.mpc.kernels`; the others (``reach``, flag ``evaluated``) by their own methods,
which the stacker calls; every other family is linear in chi, and its rows stay as
:meth:`RowFamily.set_tick` wrote them for the whole tick.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numpy.typing import NDArray

from vhwalkgen.mpc.factor import GoalFactor
from vhwalkgen.mpc.horizon import HorizonInput
from vhwalkgen.mpc.layout import DecisionLayout

__all__ = ["Rows", "Tick", "RowFamily", "EvaluatedFamily"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Rows:
    """A family's rows: views of the stacked constraint matrix and bounds.

    Attributes:
        A: ``(size, n)`` the family's rows of ``A`` (a C-contiguous view: flat indices into it
            are ``row * n + column``).
        lower: ``(size,)`` their lower bounds.
        upper: ``(size,)`` their upper bounds.
        start: Index of the first row in the stack.
    """

    A: Array
    lower: Array
    upper: Array
    start: int


@dataclass(frozen=True)
class Tick:
    """What the families read at a tick, computed once by the stacker (S = N + K ZMP samples).

    Attributes:
        horizon: The tick's input.
        free_position: ``(3, S)`` the samples' COM position with zero jerk [m] (the first N are
            the grid steps 1..N).
        free_acceleration: ``(3, S)`` their acceleration with zero jerk [m/s^2].
        weights: ``(S, 2)`` the left and right foot's weight in the support centre at each sample.
        phase_of: ``(S,)`` the phase of each sample.
        phases_moved: Whether ``phase_of`` differs from the previous tick's.
    """

    horizon: HorizonInput
    free_position: Array
    free_acceleration: Array
    weights: Array
    phase_of: NDArray[np.int64]
    phases_moved: bool


class RowFamily:
    """One constraint family (subclasses set the class flags and ``size``).

    Attributes:
        name: The family's name (``violations()`` keys, ``Plan.infeasible_families``).
        linear: Its rows are linear in chi (their violation is read from ``A chi``).
        follows_tick: Its entries in ``A`` change per tick (such families are stacked last, so
            that their rows are one block to copy and to rescale into ``M``).
        soft: Elastic mode may relax it (``SQPSettings.soft_constraints``).
        reported: ``violations()`` reports it from its rows (in metres).
        evaluated: A nonlinear family that evaluates and linearises itself: the stacker calls its
            ``evaluate(chi)``, ``linearize(rows, factored_rows)`` and ``violation()`` (worst and
            summed, in metres) at each iterate (ZMP and terrain are the compiled kernels' instead).
        size: Its number of rows (0: the family is off for this generator).
    """

    name: ClassVar[str]
    linear: ClassVar[bool] = True
    follows_tick: ClassVar[bool] = False
    soft: ClassVar[bool] = False
    reported: ClassVar[bool] = True
    evaluated: ClassVar[bool] = False
    size: int = 0

    def __init__(self, layout: DecisionLayout) -> None:
        self.layout = layout

    def write_structure(self, rows: Rows) -> None:
        """Write what never changes (entries of ``A``, fixed bounds); once, into zeroed rows.

        Called only for a family with rows (``size > 0``), as is :meth:`set_tick`.
        """

    def set_tick(self, rows: Rows, tick: Tick) -> None:
        """Write what this tick changes."""


class EvaluatedFamily(RowFamily):
    """A nonlinear family that evaluates and linearises itself (outside the compiled kernels).

    At each SQP iterate the stacker calls :meth:`evaluate`, then :meth:`linearize` (rows of ``A``
    as ``J chi`` within the shifted bounds ``bound - g(chi) + J chi``, and of ``M`` when the goal
    is factored), and reads :meth:`violation`.
    """

    linear = False
    evaluated = True

    def set_factor(self, factor: GoalFactor) -> None:
        """Keep the goal's factor, to write the rows of ``M = A R^{-1}`` (called once, if factored)."""

    def evaluate(self, chi: Array) -> None:
        """Evaluate the family's functions at ``chi`` ``(n,)`` (kept for :meth:`linearize`)."""
        raise NotImplementedError

    def linearize(self, rows: Rows, factored: Array | None) -> None:
        """Write the rows' Jacobian and bounds at the evaluated iterate; ``factored``: its rows of ``M``."""
        raise NotImplementedError

    def violation(self) -> tuple[float, float]:
        """Worst and summed violation at the evaluated iterate, in the rows' unit (NaN propagates)."""
        raise NotImplementedError

    def values(self, chi: Array) -> Array:
        """``(size,)`` the rows' functions g at ``chi``, leaving the evaluated iterate alone.

        For finite differences and other solvers.
        """
        raise NotImplementedError

    def value_bounds(self) -> tuple[Array, Array]:
        """``(size,)`` lower and upper bounds on :meth:`values` this tick (infinite: row off)."""
        raise NotImplementedError
