"""The two closed loops of docs/method.md as presets: every switch a loop sets, in one place.

:meth:`LoopMode.zmp_inside` (the default) keeps the executed ZMP inside its box at every control
tick: the moving double-support centre, a COM reference consistent with the pendulum, ZMP rows at
the next control tick and the next-tick clamp (docs/method.md, section 8), with the scenario's
COM-height band, line search and soft constraints as configured.

:meth:`LoopMode.paper` is the paper's loop as printed: the support centre fixed per phase, the
support centre as the COM reference, ZMP rows at the grid points only, and exactly the paper's
constraint set solved by full SQP steps (the COM-height band, the vertical push limit, the
capturability rows, the line search, extra iterations and soft constraints are dropped).

A mode changes a generator configuration (:meth:`LoopMode.generator_config`) and the
controller's switches (:meth:`LoopMode.controller_switches`); nothing else decides either.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

__all__ = ["LoopMode"]


@dataclass(frozen=True)
class LoopMode:
    """A closed loop's formulation.

    Attributes:
        name: ``"zmp-inside"`` or ``"paper"`` (as written in logs and figures).
        moving_centre: The double-support centre moves from foot to foot (else fixed per phase).
        pendulum_reference: The COM tracks a pendulum-consistent reference (else the support centre).
        next_tick_zmp: The ZMP is also bounded at the next control tick (extra sample rows).
        clamp_next_zmp: The jerk sent to the robot is clamped so that the next tick's ZMP is inside.
        paper_constraints: Only the paper's constraint set, solved by full SQP steps.
    """

    name: str
    moving_centre: bool
    pendulum_reference: bool
    next_tick_zmp: bool
    clamp_next_zmp: bool
    paper_constraints: bool

    @classmethod
    def zmp_inside(cls) -> LoopMode:
        """The default loop: the executed ZMP kept inside its box at every tick."""
        return cls("zmp-inside", True, True, True, True, False)

    @classmethod
    def paper(cls) -> LoopMode:
        """The paper's loop and constraint set, as printed."""
        return cls("paper", False, False, False, False, True)

    @classmethod
    def of(cls, paper_faithful: bool) -> LoopMode:
        """:meth:`paper` when ``paper_faithful``, else :meth:`zmp_inside`."""
        return cls.paper() if paper_faithful else cls.zmp_inside()

    @property
    def label(self) -> str:
        """How figures and tables name the mode."""
        return "paper-faithful" if self.paper_constraints else "ZMP kept inside"

    def generator_config(self, config: Any, tick: float) -> Any:
        """``config`` (a :class:`~vhwalkgen.generator.GeneratorConfig`) as this loop runs it.

        Args:
            config: The configuration as given (left unchanged).
            tick: Control period [s] (the next tick's ZMP rows sit there).
        """
        if self.paper_constraints:
            config = dataclasses.replace(
                config,
                bounds=dataclasses.replace(config.bounds, com_height=None, max_zdd_plus_g=None),
                sqp=dataclasses.replace(
                    config.sqp, line_search=False, extra_iterations=0, soft_constraints=False
                ),
                zmp_sample_times=(),
                capture_height=None,
            )
        if self.next_tick_zmp and not any(abs(s - tick) < 1e-12 for s in config.zmp_sample_times):
            config = dataclasses.replace(config, zmp_sample_times=(*config.zmp_sample_times, tick))
        return config

    def controller_switches(self) -> dict[str, bool]:
        """The :class:`~vhwalkgen.sim.controller.WalkingController` keyword arguments of this loop."""
        return {
            "moving_centre": self.moving_centre,
            "pendulum_reference": self.pendulum_reference,
            "clamp_next_zmp": self.clamp_next_zmp,
        }
