"""Scenarios: a whole closed-loop run described in one TOML file.

Shipped scenarios (``vhwalkgen scenarios`` lists them, ``vhwalkgen scenarios show NAME`` prints
one): ``paper-sim1``, ``paper-sim2``, ``flat``, ``stairs``, ... A scenario file has top-level keys
``name``, ``description``, ``duration`` [s], ``tick`` [s], ``com_height`` [m], ``paper_faithful``
and the tables ``horizon``, ``weights``, ``bounds``, ``terrain``, ``walk`` (or an array of
``footsteps``, or a ``velocity`` command), ``sqp``, ``timing`` (online step-timing adaptation,
off by default) and an optional array of ``disturbance``.
Every key has a default and a plausible range (:mod:`vhwalkgen.plausible`); the reference of all
of them is ``docs/scenarios.md``, and :func:`accepted_keys` is the loader's own list.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from vhwalkgen import _validate as v
from vhwalkgen import plausible
from vhwalkgen._extras import tomllib
from vhwalkgen.errors import ConfigError
from vhwalkgen.footsteps.plan import Footstep, FootstepPlan, WalkCommand
from vhwalkgen.footsteps.velocity import VelocityCommand
from vhwalkgen.generator import GeneratorConfig
from vhwalkgen.mapping import Key, Table
from vhwalkgen.physics.settings import PLANTS, PhysicsSettings
from vhwalkgen.robot import PRESETS as ROBOT_PRESETS
from vhwalkgen.sim.mode import LoopMode
from vhwalkgen.sim.plant import Force, Impulse
from vhwalkgen.sim.timing import TimingSettings
from vhwalkgen.sqp.settings import SQPSettings

__all__ = [
    "Scenario",
    "load_scenario",
    "scenario_from_dict",
    "shipped_scenarios",
    "shipped_text",
    "accepted_keys",
    "SCENARIO_FILE",
]


@dataclass(frozen=True)
class Scenario:
    """A closed-loop run.

    Attributes:
        name: Short name.
        description: One line.
        duration: Simulated time [s].
        tick: Control period [s].
        com_height: Nominal COM height above the support centre [m].
        paper_faithful: The paper's formulation as printed (grid-point ZMP rows, fixed
            double-support centre).
        generator: Generator configuration.
        walk: The walking command (when ``footsteps`` is empty).
        footsteps: Explicit steps (override ``walk``).
        disturbances: Pushes.
        reactive_stepping: Let the generator adapt the footholds (the paper); ``False`` holds
            every foothold at the plan's reference.
        freeze_landing: In the last ``freeze_landing`` seconds of each swing the landing position
            no longer adapts [s]; 0 for never.
        velocity: A velocity command whose footsteps override ``walk`` and ``footsteps``.
        robot: A robot (a preset such as ``"talos"``, or a robot TOML file; docs/robot.md), or
            ``None`` for the point mass. With a robot, :func:`vhwalkgen.sim.run.simulate` runs
            the scenario with the robot's sole as ZMP box, its COM height and mass
            (:func:`vhwalkgen.robot.scenario.with_robot`) and adds the whole-body trajectory.
        timing: Online step-timing adaptation (the ``[timing]`` table; off by default).
        plant: What the plan drives: ``"point_mass"`` (the paper's, integrated exactly) or
            ``"mujoco"`` (the robot in MuJoCo, which needs ``robot``; docs/physics.md).
        physics: The MuJoCo plant's settings (the ``[physics]`` table).
    """

    name: str = "custom"
    description: str = ""
    duration: float = 15.0
    tick: float = 0.005
    com_height: float = 0.8
    paper_faithful: bool = False
    generator: GeneratorConfig = field(default_factory=GeneratorConfig)
    walk: WalkCommand = field(default_factory=WalkCommand)
    footsteps: tuple[Footstep, ...] = ()
    disturbances: tuple[Impulse | Force, ...] = ()
    reactive_stepping: bool = True
    freeze_landing: float = 0.0
    velocity: VelocityCommand | None = None
    robot: str | None = None
    timing: TimingSettings = field(default_factory=TimingSettings)
    plant: str = "point_mass"
    physics: PhysicsSettings = field(default_factory=PhysicsSettings)

    def __post_init__(self) -> None:
        if self.plant not in PLANTS:
            raise ConfigError("plant", self.plant, f"one of {', '.join(PLANTS)}")
        if self.plant == "mujoco" and self.robot is None:
            raise ConfigError("plant", self.plant, 'a robot as well (robot = "talos", or --robot talos)')
        if self.robot is not None and not _robot_spec(self.robot):
            presets = ", ".join(sorted(ROBOT_PRESETS))
            raise ConfigError("robot", self.robot, f"a preset ({presets}) or a robot TOML file (*.toml)")
        v.real("freeze_landing", self.freeze_landing, minimum=0.0)
        if not isinstance(self.reactive_stepping, bool):
            raise ConfigError("reactive_stepping", self.reactive_stepping, "true or false")
        v.real("duration", self.duration, minimum=0.0, exclusive=True)
        v.real("tick", self.tick, minimum=0.0, exclusive=True)
        v.real("com_height", self.com_height, minimum=0.0, exclusive=True)
        if self.tick > self.generator.dt:
            raise ConfigError("tick", self.tick, f"a control period <= horizon.dt = {self.generator.dt}")

    @property
    def mode(self) -> LoopMode:
        """The closed loop this scenario runs (``paper_faithful`` chooses it)."""
        return LoopMode.of(self.paper_faithful)

    @property
    def ticks(self) -> int:
        """Number of control ticks."""
        return int(round(self.duration / self.tick))

    def footstep_plan(self) -> FootstepPlan:
        """The plan this scenario walks."""
        terrain, x = self.generator.terrain, self.walk.start_x
        if self.velocity is not None:
            steps, width = tuple(self.velocity.footsteps((x, 0.0))), self.velocity.step_width
            standing = self.velocity.initial_double_support
        elif self.footsteps:
            steps, width, standing = self.footsteps, self.walk.step_width, self.walk.initial_double_support
        else:
            return FootstepPlan.walk(self.walk, terrain)
        left, right = (x, width / 2), (x, -width / 2)
        return FootstepPlan.from_footsteps(
            steps, terrain, left=left, right=right, initial_double_support=standing
        )

    def replace(self, **changes: Any) -> Scenario:
        """A copy with fields changed (``generator`` fields too: ``bounds=..., sqp=...``)."""
        generator_fields = {f.name for f in dataclasses.fields(GeneratorConfig)}
        gen = {k: changes.pop(k) for k in list(changes) if k in generator_fields}
        out = dataclasses.replace(self, **changes)
        if gen:
            out = dataclasses.replace(out, generator=dataclasses.replace(out.generator, **gen))
        return out

    def to_dict(self) -> dict[str, Any]:
        """The scenario as plain data, in the file's layout (:data:`SCENARIO_FILE`)."""
        data: dict[str, Any] = SCENARIO_FILE.encode(self)
        return data


def _robot_spec(robot: Any) -> bool:
    """Whether ``robot`` names a preset or a robot file (a ``*.toml`` name, or a file that exists)."""
    if not isinstance(robot, str) or not robot:
        return False
    return robot in ROBOT_PRESETS or robot.endswith(".toml") or Path(robot).is_file()


#: SQP settings a scenario file does not have (the closed loop sets them).
_SQP_NOT_IN_FILE = ("hot_start", "deadline_ms", "diagnose_infeasibility")
_SQP_KEYS = [f.name for f in dataclasses.fields(SQPSettings) if f.name not in _SQP_NOT_IN_FILE]

#: Where each field of a :class:`Scenario` stands in its file: every field under its own name
#: (``walk``, ``velocity``, a new field ``robot`` too), but the generator's, which are spread
#: over ``[horizon]``, ``[sqp]`` and top-level keys.
SCENARIO_FILE = Table(
    Scenario,
    {
        "horizon": {name: f"generator.{name}" for name in ("steps", "dt", "phases")},
        "gravity": "generator.gravity",
        "weights": "generator.weights",
        "bounds": "generator.bounds",
        "terrain": "generator.terrain",
        "sqp": {**{k: f"generator.sqp.{k}" for k in _SQP_KEYS}, "backend": "generator.backend"},
        "disturbance": "disturbances",
        "velocity": Key("velocity", write="set"),
    },
    what="a TOML table",
)


def accepted_keys() -> dict[str, set[str]]:
    """Every key the loader accepts, by table.

    Returns:
        ``{"": top-level keys, "horizon": ..., "terrain.<kind>": ..., "footsteps[]": ...,
        "disturbance[]": ...}``; a terrain kind's set includes ``kind``.
    """
    return SCENARIO_FILE.keys()


def scenario_from_dict(
    data: Any, source: str = "scenario", base: Path | None = None, *, unsafe: bool = False
) -> Scenario:
    """Build a scenario from parsed TOML; a relative ``terrain.file`` or robot file is read from ``base``.

    Every field is checked as the dataclasses check it (finite, positive, ...), then, unless
    ``unsafe``, against the plausible ranges of :data:`vhwalkgen.plausible.RANGES` (values a
    child-size to adult-size biped could walk with; docs/scenarios.md).

    Args:
        data: The parsed file (a dictionary in the file's layout, as ``Scenario.to_dict`` gives).
        source: Name of the file, for messages and the default ``name``.
        base: Folder that a relative heightmap ``terrain.file`` or robot TOML file is read from.
        unsafe: Skip the plausible ranges (research runs beyond them on purpose).

    Raises:
        ConfigError: Unknown or invalid field (named with its table, e.g. ``bounds.zmp_x``).
        vhwalkgen.plausible.ImplausibleValueError: (a ``ConfigError``) a value outside its
            plausible range, with its unit and the value probably meant.
    """
    if not isinstance(data, dict):
        raise ConfigError(source, data, "a TOML table")
    given = {"name": source, **data}
    terrain = data.get("terrain")
    if base is not None and isinstance(terrain, dict) and isinstance(terrain.get("file"), str):
        given["terrain"] = {**terrain, "file": str(base / terrain["file"])}  # absolute stays absolute
    robot = data.get("robot")
    if base is not None and isinstance(robot, str) and robot.endswith(".toml"):
        given["robot"] = str(base / robot)  # a robot TOML file beside the scenario
    scenario: Scenario = SCENARIO_FILE.decode(given, "")
    if not unsafe:
        plausible.check(data)
    return scenario


def shipped_scenarios() -> list[str]:
    """Names of the scenarios shipped with the package."""
    files = resources.files("vhwalkgen.scenarios")
    return sorted(p.name[:-5] for p in files.iterdir() if p.name.endswith(".toml"))


def shipped_text(name: str) -> str:
    """The text of the shipped scenario file ``name`` (comments and all).

    Raises:
        ConfigError: ``name`` is not a shipped scenario (the message lists them).
    """
    if name not in shipped_scenarios():
        raise ConfigError(
            "scenario", name, f"the name of a shipped scenario ({', '.join(shipped_scenarios())})"
        )
    return resources.files("vhwalkgen.scenarios").joinpath(f"{name}.toml").read_text(encoding="utf-8")


def load_scenario(name_or_path: str | Path, *, unsafe: bool = False) -> Scenario:
    """Load a shipped scenario by name, or a scenario file by path.

    Args:
        name_or_path: A shipped name (``vhwalkgen scenarios`` lists them) or a TOML file.
        unsafe: Skip the plausible ranges (see :func:`scenario_from_dict`).

    Raises:
        ConfigError: Neither a shipped name nor an existing TOML file, or an invalid field;
            a :class:`~vhwalkgen.plausible.ImplausibleValueError` for a value outside its
            plausible range.
    """
    text: str
    source = str(name_or_path)
    if source in shipped_scenarios():
        text = shipped_text(source)
        base = Path(str(resources.files("vhwalkgen.scenarios")))
    else:
        path = Path(source)
        if not path.is_file():
            why = "a folder, not a file" if path.is_dir() else "file not found"
            raise ConfigError(
                "scenario",
                source,
                f"a shipped scenario ({', '.join(shipped_scenarios())}) or a TOML file"
                f" (it is neither: not a shipped name, and {why})",
            )
        try:
            text = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as error:
            raise ConfigError("scenario", source, f"a readable UTF-8 TOML file ({error})") from None
        base = path.parent
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise ConfigError("scenario", source, f"valid TOML ({error})") from None
    return scenario_from_dict(data, source, base, unsafe=unsafe)
