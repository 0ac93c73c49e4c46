"""Sweeps: many closed-loop walks, one per cell of a grid or of random samples, on Ray or serially.

The cells run on :func:`vhwalkgen.parallel.run_tasks` (a local Ray by default, a Ray cluster, or
serially). A walk is deterministic (no random numbers, no threads in the solver), so the engines
give the same results; only the measured times per tick differ.

**A sweep specification** (TOML, :func:`load_spec`)::

    scenario = "paper-sim1"        # a shipped name, or a scenario file (relative to this file)
    duration = 2.0                 # [s] optional: override the scenario's duration
    metric = "zmp_worst_m"         # optional: what the figure plots (a column of the CSV)

    [grid]                         # every combination of these values (dotted scenario keys)
    "weights.jerk" = [1e-6, 1e-5]
    "horizon.steps" = [12, 16]

    [random]                       # optional: samples drawn uniformly within these ranges
    samples = 4
    seed = 0
    [random.ranges]
    "terrain.amplitude" = [0.0, 0.3]

The grid and the random samples combine (every grid cell with every sample). Keys are the
scenario file's dotted keys (``bounds.zmp_x`` takes a ``[min, max]`` list as its value), plus a
push: ``push.time`` [s], ``push.direction_deg`` (0 forward, 90 left) and ``push.velocity_change``
[m/s], which add one impulse; a cell with a push also says whether it was ``recovered``
(:func:`vhwalkgen.sim.push.recovery_verdict`, against the same cell without the push).

Each cell gives one row (:data:`CELL_COLUMNS` then its parameters); :func:`run_sweep` writes them
to ``sweep.csv`` as they finish and skips the cells already there (a sweep resumes where it
stopped).
"""

from __future__ import annotations

import copy
import csv
import itertools
import json
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from vhwalkgen._extras import tomllib
from vhwalkgen.errors import ConfigError
from vhwalkgen.parallel import run_tasks

__all__ = [
    "SweepSpec",
    "load_spec",
    "spec_from_dict",
    "cell_scenario",
    "run_cell",
    "run_sweep",
    "CELL_COLUMNS",
    "TIMING_COLUMNS",
]

#: The columns of a cell's row before its parameters. ``tick_*`` are measured times [ms] (the
#: only ones that differ between two runs of the same cell).
CELL_COLUMNS = (
    "cell",
    "key",
    "outcome",
    "fall_criterion",
    "fall_time_s",
    "recovered",
    "zmp_worst_m",
    "steps_landed",
    "max_violation",
    "sqp_iterations_mean",
    "final_com_x",
    "final_com_y",
    "tick_median_ms",
    "tick_max_ms",
)
TIMING_COLUMNS = ("tick_median_ms", "tick_max_ms")
_PUSH_KEYS = ("push.time", "push.direction_deg", "push.velocity_change")


@dataclass(frozen=True)
class SweepSpec:
    """A parsed sweep specification (module docstring).

    Attributes:
        scenario: The scenario file's data (parsed TOML, in the file's layout).
        base: Folder that relative paths of the scenario are read from.
        cells: One ``{dotted key: value}`` per cell, in order.
        metric: The column the figure plots.
        name: The scenario's name or file.
    """

    scenario: dict[str, Any]
    base: Path | None
    cells: tuple[dict[str, Any], ...]
    metric: str = "zmp_worst_m"
    name: str = "scenario"
    keys: tuple[str, ...] = field(default=())


def load_spec(path: str | Path) -> SweepSpec:
    """Read a sweep specification file (module docstring).

    Raises:
        ConfigError: Not a readable TOML file, or an invalid entry (named).
    """
    source = Path(path)
    if not source.is_file():
        raise ConfigError("sweep", str(source), "a sweep specification (TOML file): file not found")
    try:
        data = tomllib.loads(source.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as error:
        raise ConfigError("sweep", str(source), f"a readable TOML file ({error})") from None
    return spec_from_dict(data, source.parent)


def _scenario_data(name: str, folder: Path | None) -> tuple[dict[str, Any], Path | None]:
    from importlib import resources

    from vhwalkgen.scenario import shipped_scenarios, shipped_text

    if name in shipped_scenarios():
        return tomllib.loads(shipped_text(name)), Path(str(resources.files("vhwalkgen.scenarios")))
    path = Path(name)
    if not path.is_absolute() and folder is not None:
        path = folder / path
    if not path.is_file():
        raise ConfigError("sweep.scenario", name, "a shipped scenario or a scenario file")
    return tomllib.loads(path.read_text(encoding="utf-8")), path.parent


def spec_from_dict(data: dict[str, Any], folder: Path | None = None) -> SweepSpec:
    """Build a :class:`SweepSpec` from parsed TOML; a scenario file is read relative to ``folder``.

    Raises:
        ConfigError: An unknown table or key, an empty value list, a bad range.
    """
    known = {"scenario", "duration", "metric", "grid", "random"}
    unknown = sorted(set(data) - known)
    if unknown:
        raise ConfigError(f"sweep.{unknown[0]}", data[unknown[0]], f"one of {sorted(known)}")
    name = data.get("scenario", "paper-sim1")
    if not isinstance(name, str):
        raise ConfigError("sweep.scenario", name, "a shipped scenario's name or a file")
    scenario, base = _scenario_data(name, folder)
    if "duration" in data:
        scenario["duration"] = data["duration"]
    grid = data.get("grid", {})
    if not isinstance(grid, dict) or not all(isinstance(v, list) and v for v in grid.values()):
        raise ConfigError(
            "sweep.grid", grid, 'a table of non-empty value lists ("weights.jerk" = [1e-6, 1e-5])'
        )
    random = dict(data.get("random", {}))
    samples: list[dict[str, Any]] = [{}]
    if random:
        count = random.pop("samples", 0)
        seed = random.pop("seed", 0)
        ranges = random.pop("ranges", {})
        if random:
            raise ConfigError(f"sweep.random.{sorted(random)[0]}", None, "samples, seed or ranges")
        if not isinstance(count, int) or count < 1:
            raise ConfigError("sweep.random.samples", count, "a whole number >= 1")
        for key, span in ranges.items():
            if not (
                isinstance(span, list) and len(span) == 2 and all(isinstance(x, (int, float)) for x in span)
            ):
                raise ConfigError(f"sweep.random.ranges.{key}", span, "[low, high]")
        rng = np.random.default_rng(seed)
        samples = [
            {key: float(rng.uniform(low, high)) for key, (low, high) in ranges.items()} for _ in range(count)
        ]
    combos = [dict(zip(grid, values, strict=True)) for values in itertools.product(*grid.values())]
    cells = tuple({**combo, **sample} for combo in combos for sample in samples)
    keys = tuple(dict.fromkeys(k for cell in cells for k in cell))
    for key in keys:
        if key.startswith("push.") and key not in _PUSH_KEYS:
            raise ConfigError(f"sweep.{key}", None, f"one of {', '.join(_PUSH_KEYS)}")
    metric = data.get("metric", "zmp_worst_m")
    if metric not in CELL_COLUMNS:
        raise ConfigError(
            "sweep.metric", metric, f"a column of the cell rows ({', '.join(CELL_COLUMNS[2:])})"
        )
    return SweepSpec(scenario, base, cells, metric, name, keys)


def cell_key(cell: dict[str, Any]) -> str:
    """The cell's identity in ``sweep.csv``: its parameters as canonical JSON."""
    return json.dumps(cell, sort_keys=True, separators=(",", ":"))


def cell_scenario(spec: SweepSpec, cell: dict[str, Any], *, push: bool = True) -> Any:
    """The scenario of one cell (the spec's scenario with the cell's values; its push if ``push``).

    Raises:
        ConfigError: A key the scenario loader refuses, or a value outside its plausible range.
    """
    from vhwalkgen.scenario import scenario_from_dict

    data = copy.deepcopy(spec.scenario)
    for key, value in cell.items():
        if key.startswith("push."):
            continue
        *tables, leaf = key.split(".")
        target = data
        for table in tables:
            target = target.setdefault(table, {})
            if not isinstance(target, dict):
                raise ConfigError(f"sweep.{key}", value, f"a key inside the table {table}")
        target[leaf] = value
    if push and "push.velocity_change" in cell:
        angle = math.radians(float(cell.get("push.direction_deg", 0.0)))
        dv = float(cell["push.velocity_change"])
        when = float(cell.get("push.time", 2.0))
        pushes = list(data.get("disturbance", []))
        pushes.append({"time": when, "velocity_change": [dv * math.cos(angle), dv * math.sin(angle), 0.0]})
        data["disturbance"] = pushes
    return scenario_from_dict(data, spec.name, spec.base)


def run_cell(task: tuple[SweepSpec, int]) -> dict[str, Any]:
    """One cell's row (:data:`CELL_COLUMNS`, then the cell's parameters)."""
    from vhwalkgen.sim.push import recovery_verdict
    from vhwalkgen.sim.run import simulate

    spec, index = task
    cell = spec.cells[index]
    scenario = cell_scenario(spec, cell)
    result = simulate(scenario)
    summary, log = result.summary, result.log
    fall = summary.get("fall", {})
    recovered: Any = ""
    if "push.velocity_change" in cell:
        nominal = simulate(cell_scenario(spec, cell, push=False)).log
        recovered = recovery_verdict(log, nominal, float(cell.get("push.time", 2.0)), scenario).recovered
    row: dict[str, Any] = {
        "cell": index,
        "key": cell_key(cell),
        "outcome": summary["outcome"],
        "fall_criterion": fall.get("criterion", ""),
        "fall_time_s": fall.get("time", ""),
        "recovered": recovered,
        "zmp_worst_m": summary["zmp_excursion"]["worst_m"],
        "steps_landed": summary["steps_landed"],
        "max_violation": float(np.max(log["max_violation"])) if log.size else 0.0,
        "sqp_iterations_mean": summary["sqp_iterations"]["mean"],
        "final_com_x": float(log["com_x"][-1]) if log.size else 0.0,
        "final_com_y": float(log["com_y"][-1]) if log.size else 0.0,
        "tick_median_ms": summary["timing"]["tick"]["median_ms"],
        "tick_max_ms": summary["timing"]["tick"]["max_ms"],
    }
    for key in spec.keys:
        row[key] = json.dumps(cell[key]) if isinstance(cell.get(key), list) else cell.get(key, "")
    return row


def _read_rows(path: Path) -> list[dict[str, str]]:
    if not path.is_file():
        return []
    with open(path, newline="", encoding="utf-8") as handle:
        return list(csv.DictReader(handle))


def run_sweep(
    spec: SweepSpec,
    out: Path,
    *,
    engine: str = "auto",
    address: str | None = None,
    num_cpus: int | None = None,
    progress: Callable[[int], None] | None = None,
    plot: bool = True,
) -> tuple[list[dict[str, Any]], int]:
    """Run the cells of ``spec`` not yet in ``out/sweep.csv``; write the CSV (and ``sweep.png``).

    Rows are appended as cells finish (an interrupted sweep keeps them), and the file is
    rewritten in cell order at the end.

    Returns:
        Every row of the sweep (as read back or computed), and how many cells were run now.
    """
    from vhwalkgen.io.atomic import write_atomic

    out.mkdir(parents=True, exist_ok=True)
    path = out / "sweep.csv"
    fields = [*CELL_COLUMNS, *spec.keys]
    wanted = {cell_key(c): i for i, c in enumerate(spec.cells)}
    kept = [r for r in _read_rows(path) if r.get("key") in wanted]
    done = {r["key"] for r in kept}
    todo = [i for i, c in enumerate(spec.cells) if cell_key(c) not in done]
    rows: dict[int, dict[str, Any]] = {wanted[r["key"]]: dict(r) for r in kept}
    if list(_header(path)) != fields or len(kept) != len(_read_rows(path)):
        _write(path, fields, [rows[i] for i in sorted(rows)], write_atomic)
    with open(path, "a", newline="", encoding="utf-8") as handle:
        writer = csv.DictWriter(handle, fieldnames=fields)

        def arrived(_: int, row: dict[str, Any]) -> None:
            rows[int(row["cell"])] = row
            writer.writerow(row)
            handle.flush()
            if progress is not None:
                progress(1)

        run_tasks(
            run_cell,
            [(spec, i) for i in todo],
            engine=engine,
            address=address,
            num_cpus=num_cpus,
            on_result=arrived,
        )
    ordered = [rows[i] for i in sorted(rows)]
    _write(path, fields, ordered, write_atomic)
    if plot:
        plot_sweep(ordered, spec, out / "sweep.png")
    return ordered, len(todo)


def _header(path: Path) -> list[str]:
    if not path.is_file():
        return []
    with open(path, newline="", encoding="utf-8") as handle:
        return next(csv.reader(handle), [])


def _write(path: Path, fields: list[str], rows: list[dict[str, Any]], write_atomic: Any) -> None:
    def body(handle: Any) -> None:
        writer = csv.DictWriter(handle, fieldnames=fields, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)

    write_atomic(path, body)


def plot_sweep(rows: list[dict[str, Any]], spec: SweepSpec, path: Path) -> None:
    """One panel per swept key: the spec's metric against the key's value (falls in red)."""
    from vhwalkgen.viz.figures import require_matplotlib

    plt = require_matplotlib()
    keys = [k for k in spec.keys if all(_number(r.get(k)) is not None for r in rows)] or ["cell"]
    fig, axes = plt.subplots(1, len(keys), figsize=(4 * len(keys), 3.2), squeeze=False)
    for ax, key in zip(axes[0], keys, strict=True):
        for outcome, colour in (("completed", "C0"), ("fell", "C3")):
            chosen = [r for r in rows if r.get("outcome") == outcome]
            xs = [_number(r.get(key)) for r in chosen]
            ys = [_number(r.get(spec.metric)) for r in chosen]
            ax.plot(xs, ys, "o", color=colour, label=outcome, alpha=0.8)
        ax.set_xlabel(key)
        ax.set_ylabel(spec.metric)
        ax.legend(fontsize=8)
    fig.suptitle(f"{spec.name}: {len(rows)} cells")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _number(value: Any) -> float | None:
    try:
        out = float(value)
    except (TypeError, ValueError):
        return None
    return out if math.isfinite(out) else None
