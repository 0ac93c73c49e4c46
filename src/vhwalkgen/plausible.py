"""Plausible ranges of scenario values: what a child-size to adult-size biped could walk with.

The hard checks of the dataclasses (``__post_init__``: finite, positive, ...) say what the solver
can work with; this table says what a real biped would use. A value outside its range is almost
always a unit slip (``com_height = 800``: millimetres typed for metres), and a run with it ends
with an exit status of 0 and a meaningless log. So the scenario loader
(:func:`vhwalkgen.scenario.scenario_from_dict`, :func:`vhwalkgen.scenario.load_scenario`) checks
the file's values against :data:`RANGES` once, after the hard checks, and refuses the first one
outside with an :class:`ImplausibleValueError` that names the field, the value, the unit and, when
the value divided by a usual unit factor (1000 for mm as m, ...) falls in the range, the value
meant (one line)::

    com_height: got 800; expected metres (0.2-3), a humanoid's COM height above its feet:
    did you mean 0.8 (mm typed as m)? (--unsafe, or unsafe=True in Python, runs it anyway)

``unsafe=True`` (``vhwalkgen simulate --unsafe``) skips this check for research runs that go past
the ranges on purpose. Scenarios built in Python (``Scenario(...)``, ``Scenario.replace``) are not
checked: :func:`check` takes their :meth:`~vhwalkgen.scenario.Scenario.to_dict` too.

Keys are the file's dotted keys; ``[]`` stands for every entry of an array (``footsteps[]``,
``disturbance[]``, the rows of ``velocity.segments``) and ``[n]`` for column ``n`` of a row. A
value that is a list (``[min, max]`` bounds, ``[x, y, z]`` weights and vectors) is checked entry
by entry. The ranges are documented in docs/scenarios.md (a test keeps both equal).
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

from vhwalkgen.errors import ConfigError

__all__ = ["Plausible", "RANGES", "ImplausibleValueError", "check", "check_value"]

#: A unit slip: (factor, what was typed). The value divided by the factor is what was meant.
Slip = tuple[float, str]

LENGTH: tuple[Slip, ...] = ((1000.0, "mm typed as m"), (100.0, "cm typed as m"))
TIME: tuple[Slip, ...] = ((1000.0, "ms typed as s"),)
SPEED: tuple[Slip, ...] = ((1000.0, "mm/s typed as m/s"), (100.0, "cm/s typed as m/s"))
TURN_RATE: tuple[Slip, ...] = ((180.0 / math.pi, "deg/s typed as rad/s"),)
MASS: tuple[Slip, ...] = ((1000.0, "g typed as kg"),)
GRADE: tuple[Slip, ...] = ((100.0, "percent typed as a fraction"),)


@dataclass(frozen=True)
class Plausible:
    """The range of one scenario value that a real biped could walk with.

    Attributes:
        low: Smallest plausible value (inclusive), in SI units.
        high: Largest plausible value (inclusive).
        unit: The unit, in words (``"metres"``, ``"seconds"``, ``"m/s"``, ...).
        hint: What the value is, for the message (``"a humanoid's COM height"``).
        slips: Usual unit slips ``(factor, what was typed)``: when ``value / factor`` is inside
            the range, the message suggests it.
    """

    low: float
    high: float
    unit: str
    hint: str
    slips: tuple[Slip, ...] = ()

    def contains(self, number: float) -> bool:
        """Whether ``number`` lies in ``[low, high]``."""
        return self.low <= number <= self.high

    @property
    def span(self) -> str:
        """The range as text: ``"0.2-3"``, ``"-1 to 1.5"``."""
        sep = "-" if self.low >= 0 else " to "
        return f"{self.low:g}{sep}{self.high:g}"


_LEG = "a humanoid's COM height above its feet"
_SS = "one swing of a walking biped"
_DS = "both feet on the ground between two steps"
_WIDTH = "the lateral distance between a biped's feet"
_RUN = "a run of up to an hour"

#: Dotted scenario key -> plausible range. Child-size (about 0.5 m tall) to adult-size
#: (about 2 m) humanoids, with a wide margin on either side.
RANGES: dict[str, Plausible] = {
    # top level
    "duration": Plausible(0.001, 3600.0, "seconds", _RUN, TIME),
    "tick": Plausible(0.0005, 0.1, "seconds", "a control period of 0.5 ms to 0.1 s", TIME),
    "com_height": Plausible(0.2, 3.0, "metres", _LEG, LENGTH),
    "gravity": Plausible(1.0, 30.0, "m/s^2", "a gravity from the Moon's to beyond Jupiter's"),
    "freeze_landing": Plausible(0.0, 5.0, "seconds", "the end of a swing", TIME),
    # [horizon]
    "horizon.steps": Plausible(1, 200, "preview steps", "a preview of up to 200 steps"),
    "horizon.dt": Plausible(0.005, 1.0, "seconds", "a preview step", TIME),
    "horizon.phases": Plausible(1, 50, "support phases", "the phases a preview spans"),
    # [weights]
    "weights.jerk": Plausible(0.0, 1e6, "(a goal weight)", "the paper's are 1e-6 to 1e3"),
    "weights.velocity": Plausible(0.0, 1e6, "(a goal weight)", "the paper's are 1e-6 to 1e3"),
    "weights.com": Plausible(0.0, 1e6, "(a goal weight)", "the paper's are 1e-6 to 1e3"),
    "weights.foot": Plausible(0.0, 1e6, "(a goal weight)", "the paper's are 1e-6 to 1e3"),
    # [bounds]
    "bounds.zmp_x": Plausible(-0.5, 0.5, "metres", "a ZMP box within a foot's reach", LENGTH),
    "bounds.zmp_y": Plausible(-0.5, 0.5, "metres", "a ZMP box within a foot's reach", LENGTH),
    "bounds.foot_distance_x": Plausible(-1.5, 1.5, "metres", "feet apart by at most a leg's reach", LENGTH),
    "bounds.foot_distance_y": Plausible(-1.5, 1.5, "metres", "feet apart by at most a leg's reach", LENGTH),
    "bounds.min_zdd_plus_g": Plausible(0.01, 30.0, "m/s^2", "a contact margin below about 3 g"),
    "bounds.max_zdd_plus_g": Plausible(0.5, 60.0, "m/s^2", "a leg push below about 6 g"),
    "bounds.com_height": Plausible(0.1, 3.5, "metres", _LEG, LENGTH),
    # [terrain], by kind (a key means the same in every kind that has it)
    "terrain.height": Plausible(-10.0, 10.0, "metres", "a floor height", LENGTH),
    "terrain.offset": Plausible(-10.0, 10.0, "metres", "a floor height", LENGTH),
    "terrain.amplitude": Plausible(-2.0, 2.0, "metres", "the amplitude of walkable waves", LENGTH),
    "terrain.amplitude_x": Plausible(-2.0, 2.0, "metres", "the amplitude of walkable waves", LENGTH),
    "terrain.amplitude_y": Plausible(-2.0, 2.0, "metres", "the amplitude of walkable waves", LENGTH),
    "terrain.wavenumber": Plausible(-50.0, 50.0, "rad/m", "waves longer than 0.13 m"),
    "terrain.wavenumber_x": Plausible(-50.0, 50.0, "rad/m", "waves longer than 0.13 m"),
    "terrain.wavenumber_y": Plausible(-50.0, 50.0, "rad/m", "waves longer than 0.13 m"),
    "terrain.grade": Plausible(-1.0, 1.0, "(rise over run)", "a slope of at most 45 degrees", GRADE),
    "terrain.direction_deg": Plausible(-360.0, 360.0, "degrees", "a direction of the slope"),
    "terrain.levels": Plausible(-10.0, 10.0, "metres", "tread heights", LENGTH),
    "terrain.base": Plausible(-10.0, 10.0, "metres", "a floor height", LENGTH),
    "terrain.transition": Plausible(0.001, 1.0, "metres", "the width of a riser", LENGTH),
    "terrain.resolution": Plausible(0.001, 10.0, "metres", "a heightmap's grid spacing", LENGTH),
    # [walk]
    "walk.steps": Plausible(0, 10000, "steps", "a walk of up to 10000 steps"),
    "walk.step_length": Plausible(-1.0, 1.5, "metres", "a biped's step, backwards to a long stride", LENGTH),
    "walk.step_width": Plausible(0.03, 1.0, "metres", _WIDTH, LENGTH),
    "walk.single_support": Plausible(0.05, 10.0, "seconds", _SS, TIME),
    "walk.double_support": Plausible(0.005, 10.0, "seconds", _DS, TIME),
    "walk.initial_double_support": Plausible(0.005, 60.0, "seconds", "standing before the first step", TIME),
    # [[footsteps]]
    "footsteps[].single_support": Plausible(0.05, 10.0, "seconds", _SS, TIME),
    "footsteps[].double_support": Plausible(0.005, 10.0, "seconds", _DS, TIME),
    # [velocity]
    "velocity.segments[][0]": Plausible(0.0, 3600.0, "seconds", "a command's start time", TIME),
    "velocity.segments[][1]": Plausible(
        -2.0, 3.0, "m/s", "a biped's forward speed, backwards to a run", SPEED
    ),
    "velocity.segments[][2]": Plausible(-1.5, 1.5, "m/s", "a biped's sideways speed", SPEED),
    "velocity.segments[][3]": Plausible(-3.0, 3.0, "rad/s", "a biped's turning rate", TURN_RATE),
    "velocity.duration": Plausible(0.001, 3600.0, "seconds", _RUN, TIME),
    "velocity.step_width": Plausible(0.03, 1.0, "metres", _WIDTH, LENGTH),
    "velocity.single_support": Plausible(0.05, 10.0, "seconds", _SS, TIME),
    "velocity.double_support": Plausible(0.005, 10.0, "seconds", _DS, TIME),
    "velocity.initial_double_support": Plausible(
        0.005, 60.0, "seconds", "standing before the first step", TIME
    ),
    # [sqp]
    "sqp.max_iterations": Plausible(1, 1000, "iterations", "up to 1000 SQP iterations per tick"),
    "sqp.max_backtracks": Plausible(0, 60, "halvings", "step halvings per iteration"),
    "sqp.extra_iterations": Plausible(0, 1000, "iterations", "up to 1000 extra SQP iterations"),
    "sqp.sample_tolerance": Plausible(0.0, 0.1, "metres", "a ZMP tolerance below 10 cm", LENGTH),
    "sqp.step_tolerance": Plausible(1e-15, 0.1, "(relative)", "a convergence tolerance"),
    "sqp.violation_tolerance": Plausible(1e-15, 0.1, "metres", "a constraint tolerance below 10 cm", LENGTH),
    "sqp.soft_penalty": Plausible(1e-3, 1e12, "(a price per unit of violation)", "an l1 price"),
    # [[disturbance]]
    "disturbance[].time": Plausible(0.0, 3600.0, "seconds", "a time within the run", TIME),
    "disturbance[].start": Plausible(0.0, 3600.0, "seconds", "a time within the run", TIME),
    "disturbance[].end": Plausible(0.0, 3600.0, "seconds", "a time within the run", TIME),
    "disturbance[].velocity_change": Plausible(-5.0, 5.0, "m/s", "a push a biped could survive", SPEED),
    "disturbance[].impulse": Plausible(-2000.0, 2000.0, "N s", "a push a biped could survive"),
    "disturbance[].force": Plausible(-1e4, 1e4, "N", "a steady push a biped could lean into"),
    "disturbance[].mass": Plausible(1.0, 500.0, "kg", "a humanoid's mass", MASS),
    # [timing]
    "timing.min_single_support": Plausible(0.05, 10.0, "seconds", _SS, TIME),
    "timing.max_single_support": Plausible(0.05, 10.0, "seconds", _SS, TIME),
    "timing.min_double_support": Plausible(0.005, 10.0, "seconds", _DS, TIME),
    "timing.freeze": Plausible(0.0, 2.0, "seconds", "the end of a swing", TIME),
    "timing.threshold": Plausible(0.0, 1.0, "seconds", "a change of a landing time", TIME),
    "timing.deadband": Plausible(0.0, 0.5, "metres", "a DCM error a foot's box could hold", LENGTH),
    "timing.time_weight": Plausible(0.0, 1e6, "(a cost weight)", "the default is 0.1 per s^2"),
    "timing.offset_weight": Plausible(0.0, 1e6, "(a cost weight)", "the default is 10 per m^2"),
}


class ImplausibleValueError(ConfigError):
    """A scenario value outside its plausible range (:data:`RANGES`); ``unsafe=True`` lets it pass.

    Attributes:
        range: The range it left.
        suggestions: ``(value meant, slip)`` pairs: the value divided by a usual unit factor,
            where that lies in the range.
    """

    def __init__(
        self, field: str, value: Any, allowed: str, range: Plausible, suggestions: list[tuple[Any, str]]
    ):
        super().__init__(field, value, allowed)
        self.range = range
        self.suggestions = suggestions


_TOKEN = re.compile(r"([^.\[\]]+)|\[(\d*)\]")


def _resolve(data: Any, key: str) -> Iterator[tuple[str, Any]]:
    """``(field, value)`` of every place ``key`` names in ``data`` (none where it is absent)."""
    found: list[tuple[str, Any]] = [("", data)]
    for name, index in _TOKEN.findall(key):
        nxt: list[tuple[str, Any]] = []
        for field, value in found:
            if name:
                if isinstance(value, dict) and name in value:
                    nxt.append((f"{field}.{name}" if field else name, value[name]))
            elif isinstance(value, (list, tuple)):
                if index == "":
                    nxt.extend((f"{field}[{k}]", item) for k, item in enumerate(value))
                elif int(index) < len(value):
                    nxt.append((f"{field}[{index}]", value[int(index)]))
        found = nxt
    yield from found


def _numbers(value: Any) -> list[float] | None:
    """The numbers of a number or a (nested) list of numbers; ``None`` for anything else."""
    if isinstance(value, bool):
        return None
    if isinstance(value, (int, float)):
        return [float(value)]
    if isinstance(value, (list, tuple)):
        out: list[float] = []
        for item in value:
            numbers = _numbers(item)
            if numbers is None:
                return None
            out += numbers
        return out
    return None


def _scaled(value: Any, factor: float) -> Any:
    if isinstance(value, (list, tuple)):
        return [_scaled(item, factor) for item in value]
    return float(f"{value / factor:.6g}")


def check_value(field: str, value: Any, plausible: Plausible) -> None:
    """Refuse ``value`` (a number or a list of numbers) if any entry is outside ``plausible``.

    Raises:
        ImplausibleValueError: Naming ``field``, the value, the unit and the value meant.
    """
    numbers = _numbers(value)
    if numbers is None or all(plausible.contains(x) for x in numbers if math.isfinite(x)):
        return
    suggestions = []
    for factor, slip in plausible.slips:
        if all(plausible.contains(x / factor) for x in numbers):
            suggestions.append((_scaled(value, factor), slip))
    allowed = f"{plausible.unit} ({plausible.span}), {plausible.hint}"
    if suggestions:
        meant = " or ".join(f"{meant!r} ({slip})" for meant, slip in suggestions)
        allowed += f": did you mean {meant}?"
    allowed += " (--unsafe, or unsafe=True in Python, runs it anyway)"
    raise ImplausibleValueError(field, value, allowed, plausible, suggestions)


def check(data: Any, ranges: dict[str, Plausible] | None = None) -> None:
    """Check every value of a scenario in the file's layout (parsed TOML, or ``Scenario.to_dict()``).

    Keys absent from ``data`` are not checked (their defaults are plausible); values that are not
    numbers are left to the hard checks.

    Args:
        data: The scenario as plain data.
        ranges: The table (default :data:`RANGES`).

    Raises:
        ImplausibleValueError: The first value outside its range, in the table's order.
    """
    for key, plausible in (RANGES if ranges is None else ranges).items():
        for field, value in _resolve(data, key):
            check_value(field, value, plausible)
