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
import sys
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from vhwalkgen import _validate as v
from vhwalkgen import plausible
from vhwalkgen.errors import ConfigError
from vhwalkgen.footsteps.plan import Footstep, FootstepPlan, WalkCommand
from vhwalkgen.footsteps.velocity import VelocityCommand
from vhwalkgen.generator import GeneratorConfig
from vhwalkgen.mpc.bounds import Bounds
from vhwalkgen.mpc.weights import Weights
from vhwalkgen.qp import BACKENDS
from vhwalkgen.sim.mode import LoopMode
from vhwalkgen.sim.plant import Force, Impulse, disturbance_from_dict
from vhwalkgen.sim.timing import TimingSettings
from vhwalkgen.sqp.settings import SQPSettings
from vhwalkgen.terrain.factory import TERRAIN_KEYS, terrain_from_dict

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = [
    "Scenario",
    "load_scenario",
    "scenario_from_dict",
    "shipped_scenarios",
    "shipped_text",
    "accepted_keys",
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
        timing: Online step-timing adaptation (the ``[timing]`` table; off by default).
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
    timing: TimingSettings = field(default_factory=TimingSettings)

    def __post_init__(self) -> None:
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
        terrain = self.generator.terrain
        if self.velocity is not None:
            half = self.velocity.step_width / 2
            return FootstepPlan.from_footsteps(
                self.velocity.footsteps((self.walk.start_x, 0.0)),
                terrain,
                left=(self.walk.start_x, half),
                right=(self.walk.start_x, -half),
                initial_double_support=self.velocity.initial_double_support,
            )
        if self.footsteps:
            half = self.walk.step_width / 2
            return FootstepPlan.from_footsteps(
                self.footsteps,
                terrain,
                left=(self.walk.start_x, half),
                right=(self.walk.start_x, -half),
                initial_double_support=self.walk.initial_double_support,
            )
        return FootstepPlan.walk(self.walk, terrain)

    def replace(self, **changes: Any) -> Scenario:
        """A copy with fields changed (``generator`` fields too: ``bounds=..., sqp=...``)."""
        generator_fields = {f.name for f in dataclasses.fields(GeneratorConfig)}
        gen = {k: changes.pop(k) for k in list(changes) if k in generator_fields}
        out = dataclasses.replace(self, **changes)
        if gen:
            out = dataclasses.replace(out, generator=dataclasses.replace(out.generator, **gen))
        return out

    def to_dict(self) -> dict[str, Any]:
        """The scenario as plain data, in the file's layout."""
        g = self.generator
        return {
            "name": self.name,
            "description": self.description,
            "duration": self.duration,
            "tick": self.tick,
            "com_height": self.com_height,
            "paper_faithful": self.paper_faithful,
            "reactive_stepping": self.reactive_stepping,
            "freeze_landing": self.freeze_landing,
            "horizon": {"steps": g.steps, "dt": g.dt, "phases": g.phases},
            "gravity": g.gravity,
            "weights": g.weights.to_dict(),
            "bounds": {
                "zmp_x": list(g.bounds.zmp_x),
                "zmp_y": list(g.bounds.zmp_y),
                "foot_distance_x": list(g.bounds.foot_distance_x),
                "foot_distance_y": list(g.bounds.foot_distance_y),
                "min_zdd_plus_g": g.bounds.min_zdd_plus_g,
                "max_zdd_plus_g": g.bounds.max_zdd_plus_g,
                "com_height": None if g.bounds.com_height is None else list(g.bounds.com_height),
            },
            "terrain": g.terrain.to_dict(),
            "walk": dataclasses.asdict(self.walk),
            "footsteps": [dataclasses.asdict(s) for s in self.footsteps],
            "sqp": {
                "max_iterations": g.sqp.max_iterations,
                "backend": g.backend,
                "line_search": g.sqp.line_search,
                "step_tolerance": g.sqp.step_tolerance,
                "violation_tolerance": g.sqp.violation_tolerance,
                "max_backtracks": g.sqp.max_backtracks,
                "extra_iterations": g.sqp.extra_iterations,
                "sample_tolerance": g.sqp.sample_tolerance,
                "soft_constraints": g.sqp.soft_constraints,
                "soft_penalty": g.sqp.soft_penalty,
            },
            "disturbance": [d.to_dict() for d in self.disturbances],
            "timing": self.timing.to_dict(),
            **(
                {}
                if self.velocity is None
                else {
                    "velocity": {
                        **dataclasses.asdict(self.velocity),
                        "segments": [list(s) for s in self.velocity.segments],
                    }
                }
            ),
        }


_TOP = {
    "name",
    "description",
    "duration",
    "tick",
    "com_height",
    "paper_faithful",
    "reactive_stepping",
    "freeze_landing",
    "horizon",
    "gravity",
    "weights",
    "bounds",
    "terrain",
    "walk",
    "footsteps",
    "sqp",
    "disturbance",
    "velocity",
    "timing",
}


_HORIZON = {"steps", "dt", "phases"}
_SQP = {
    "max_iterations",
    "backend",
    "step_tolerance",
    "violation_tolerance",
    "line_search",
    "max_backtracks",
    "extra_iterations",
    "sample_tolerance",
    "soft_constraints",
    "soft_penalty",
}
_WEIGHTS = ("jerk", "velocity", "com", "foot")
#: The keys of a ``[[disturbance]]`` table: a velocity change, an impulse on a mass or a force.
_DISTURBANCE = ("time", "velocity_change", "impulse", "mass", "start", "end", "force")


def accepted_keys() -> dict[str, set[str]]:
    """Every key the loader accepts, by table.

    Returns:
        ``{"": top-level keys, "horizon": ..., "terrain.<kind>": ..., "footsteps[]": ...,
        "disturbance[]": ...}``; a terrain kind's set includes ``kind``.
    """
    keys: dict[str, set[str]] = {
        "": set(_TOP),
        "horizon": set(_HORIZON),
        "weights": set(_WEIGHTS),
        "bounds": {f.name for f in dataclasses.fields(Bounds)},
        "walk": {f.name for f in dataclasses.fields(WalkCommand)},
        "footsteps[]": {f.name for f in dataclasses.fields(Footstep)},
        "velocity": {f.name for f in dataclasses.fields(VelocityCommand)},
        "sqp": set(_SQP),
        "disturbance[]": set(_DISTURBANCE),
        "timing": {f.name for f in dataclasses.fields(TimingSettings)},
    }
    for kind, names in TERRAIN_KEYS.items():
        keys[f"terrain.{kind}"] = {"kind", *names}
    return keys


def _table(data: dict[str, Any], key: str, known: set[str]) -> dict[str, Any]:
    value = data.get(key, {})
    if not isinstance(value, dict):
        raise ConfigError(key, value, "a table")
    unknown = sorted(set(value) - known)
    if unknown:
        raise ConfigError(f"{key}.{unknown[0]}", value[unknown[0]], f"one of {sorted(known)}")
    return value


def _within(table: str, error: ConfigError) -> ConfigError:
    """``error`` with its field named inside ``table``.

    ``zmp_x`` becomes ``bounds.zmp_x`` and ``footstep.side`` becomes ``footsteps[1].side``.
    """
    name = error.field
    if name == table or name.startswith(table + "."):
        return error
    leaf = name.split(".", 1)[1] if "." in name else name
    return ConfigError(f"{table}.{leaf}", error.value, error.allowed)


def _build(cls: Any, field_name: str, kwargs: dict[str, Any]) -> Any:
    try:
        return cls(**kwargs)
    except TypeError as error:
        raise ConfigError(field_name, kwargs, f"valid keys ({error})") from None
    except ConfigError as error:
        raise _within(field_name, error) from None


def _velocity(spec: Any) -> VelocityCommand | None:
    if spec is None:
        return None
    if not isinstance(spec, dict):
        raise ConfigError("velocity", spec, "a table with segments = [[time, vx, vy, yaw_rate], ...]")
    known = {f.name for f in dataclasses.fields(VelocityCommand)}
    unknown = sorted(set(spec) - known)
    if unknown:
        raise ConfigError(f"velocity.{unknown[0]}", spec[unknown[0]], f"one of {sorted(known)}")
    segments = spec.get("segments", [[0.0, 0.25, 0.0, 0.0]])
    if not isinstance(segments, list) or not all(isinstance(s, list) for s in segments):
        raise ConfigError("velocity.segments", segments, "a list of [time, vx, vy, yaw_rate] rows")
    return _build(VelocityCommand, "velocity", {**spec, "segments": tuple(tuple(s) for s in segments)})


def _disturbance(k: int, spec: Any) -> Impulse | Force:
    if not isinstance(spec, dict):
        raise ConfigError(f"disturbance[{k}]", spec, "a table")
    try:
        return disturbance_from_dict(spec)
    except ConfigError as error:
        if error.field == "disturbance":
            raise ConfigError(f"disturbance[{k}]", error.value, error.allowed) from None
        raise _within(f"disturbance[{k}]", error) from None


def scenario_from_dict(
    data: Any, source: str = "scenario", base: Path | None = None, *, unsafe: bool = False
) -> Scenario:
    """Build a scenario from parsed TOML; a relative heightmap ``terrain.file`` is read from ``base``.

    Every field is checked as the dataclasses check it (finite, positive, ...), then, unless
    ``unsafe``, against the plausible ranges of :data:`vhwalkgen.plausible.RANGES` (values a
    child-size to adult-size biped could walk with; docs/scenarios.md).

    Args:
        data: The parsed file (a dictionary in the file's layout, as ``Scenario.to_dict`` gives).
        source: Name of the file, for messages and the default ``name``.
        base: Folder that a relative heightmap ``terrain.file`` is read from.
        unsafe: Skip the plausible ranges (research runs beyond them on purpose).

    Raises:
        ConfigError: Unknown or invalid field (named with its table, e.g. ``bounds.zmp_x``).
        vhwalkgen.plausible.ImplausibleValueError: (a ``ConfigError``) a value outside its
            plausible range, with its unit and the value probably meant.
    """
    scenario = _from_dict(data, source, base)
    if not unsafe:
        plausible.check(data)
    return scenario


def _from_dict(data: Any, source: str, base: Path | None) -> Scenario:
    if not isinstance(data, dict):
        raise ConfigError(source, data, "a TOML table")
    unknown = sorted(set(data) - _TOP)
    if unknown:
        raise ConfigError(unknown[0], data[unknown[0]], f"one of the scenario keys {sorted(_TOP)}")
    horizon = _table(data, "horizon", _HORIZON)
    bounds = _table(data, "bounds", {f.name for f in dataclasses.fields(Bounds)})
    walk = _table(data, "walk", {f.name for f in dataclasses.fields(WalkCommand)})
    timing = _table(data, "timing", {f.name for f in dataclasses.fields(TimingSettings)})
    sqp = dict(_table(data, "sqp", _SQP))  # a copy: "backend" is popped below, the caller's data stays
    backend = sqp.pop("backend", "daqp") if sqp else "daqp"
    for flag in ("line_search", "soft_constraints"):
        if not isinstance(sqp.get(flag, False), bool):
            raise ConfigError(f"sqp.{flag}", sqp[flag], "true or false")
    if not isinstance(backend, str) or backend not in BACKENDS:
        raise ConfigError("sqp.backend", backend, f"one of {sorted(BACKENDS)}")
    terrain_spec = data.get("terrain", {"kind": "flat"})
    if (
        base is not None
        and isinstance(terrain_spec, dict)
        and isinstance(terrain_spec.get("file"), str)
        and not Path(terrain_spec["file"]).is_absolute()
    ):
        terrain_spec = {**terrain_spec, "file": str(base / terrain_spec["file"])}
    terrain = terrain_from_dict(terrain_spec)
    weights = Weights.from_dict(data.get("weights", {}))
    phases = v.integer("horizon.phases", horizon.get("phases", 5), minimum=1)
    generator = GeneratorConfig(
        steps=horizon.get("steps", 16),
        dt=horizon.get("dt", 0.1),
        phases=phases,
        gravity=data.get("gravity", 9.81),
        weights=weights,
        bounds=_build(Bounds, "bounds", bounds),
        terrain=terrain,
        sqp=_build(SQPSettings, "sqp", sqp),
        backend=backend,
    )
    steps = data.get("footsteps", [])
    if not isinstance(steps, list):
        raise ConfigError(
            "footsteps", steps, "an array of tables {side, x, y, single_support, double_support}"
        )
    footsteps = tuple(
        _build(Footstep, f"footsteps[{k}]", dict(s))
        if isinstance(s, dict)
        else _build(Footstep, f"footsteps[{k}]", {"side": s})
        for k, s in enumerate(steps)
    )
    pushes = data.get("disturbance", [])
    if not isinstance(pushes, list):
        raise ConfigError("disturbance", pushes, "an array of tables {time, velocity_change}")
    disturbances = tuple(_disturbance(k, p) for k, p in enumerate(pushes))
    paper = data.get("paper_faithful", False)
    if not isinstance(paper, bool):
        raise ConfigError("paper_faithful", paper, "true or false")
    return Scenario(
        name=str(data.get("name", source)),
        description=str(data.get("description", "")),
        duration=data.get("duration", 15.0),
        tick=data.get("tick", 0.005),
        com_height=data.get("com_height", 0.8),
        paper_faithful=paper,
        reactive_stepping=data.get("reactive_stepping", True),
        freeze_landing=data.get("freeze_landing", 0.0),
        generator=generator,
        walk=_build(WalkCommand, "walk", walk),
        footsteps=footsteps,
        velocity=_velocity(data.get("velocity")),
        disturbances=disturbances,
        timing=_build(TimingSettings, "timing", timing),
    )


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
