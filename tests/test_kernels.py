"""The compiled kernels (vhwalkgen.mpc.kernels) against the NumPy reference (tests/numpy_reference.py).

* The same rows (A, M, bounds, equality), evaluated quantities, violations and l1 residual, to
  1e-13 relative, on horizons with every optional row family (turned ZMP boxes, next-tick samples,
  COM-height band, capture rows, pins), on sine terrain and with constant height, at several
  iterates, over consecutive ticks of one constraint set (foot entries moving with the support).
* Every terrain kind: the closed forms (flat, slope, sine, 2-D sine) evaluated inside the kernel
  equal the terrain's own methods bit for bit; stairs and height maps go through their methods.
* The same plans in closed loop (paper-sim1, turn-in-place), ticks interleaved in one process.
* The same goal value and gradient (the line search's) as the NumPy goal.
* ``import vhwalkgen`` does not import Numba; a read-only install (no cache location) works and is
  silent; the hot path compiles each kernel for one signature only; a broken Numba is one clear
  error when the generator is built.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pytest

from cases import Case, make_case
from numpy_reference import NumpyConstraints, NumpyGoal, numpy_generator, use_numpy_reference
from test_least_distance import RICH, UNEVEN, _rich
from test_terrains import TERRAINS
from vhwalkgen import WalkingGenerator
from vhwalkgen.mpc import kernels
from vhwalkgen.terrain.base import trusted_closed_form
from vhwalkgen.terrain.sinusoid import SineTerrain

SRC = Path(__file__).resolve().parents[1] / "src"

CASES = RICH + [
    _rich(make_case(47, steps=12, phases=4, terrain="sine", zmp=0.08, start="double"), weights=UNEVEN),
    make_case(48, steps=16, phases=4, terrain="sine", zmp=0.1, start="single"),
    make_case(49, steps=10, phases=4, terrain="flat", zmp=0.1, start="double", backend="quadprog"),
]


def _pair(case: Case) -> tuple[WalkingGenerator, WalkingGenerator]:
    numpy_path, compiled = numpy_generator(case.config), WalkingGenerator(case.config)
    assert isinstance(numpy_path.constraints, NumpyConstraints) and isinstance(numpy_path.goal, NumpyGoal)
    assert type(compiled.constraints) is not NumpyConstraints
    return numpy_path, compiled


def _state(cons) -> dict[str, object]:
    """Everything the SQP and the tests read from a constraint set after evaluate and linearize."""
    return {
        "A": cons.A.copy(),
        "M": None if cons.M is None else cons.M.copy(),
        "lower": cons.lower.copy(),
        "upper": cons.upper.copy(),
        "equality": cons.equality.copy(),
        "position": np.array(cons.position),
        "acceleration": np.array(cons.acceleration),
        "centre": np.array(cons.centre),
        "moment": np.array(cons.moment),
        "moment_box": np.array(cons.moment_box),
        "zmp_excursion": cons.zmp_excursion(),
        "sample_excursion": cons.sample_excursion(),
        "l1": cons.l1_residual(),
        "violations": cons.violations(),
        "worst": cons.worst_violation(),
    }


def _assert_same(reference: dict[str, object], compiled: dict[str, object], where: str) -> None:
    assert reference["violations"].keys() == compiled["violations"].keys()
    for state in (reference, compiled):  # the SQP's convergence test reads the largest value alone
        assert state["worst"] == max(state["violations"].values()), where
    for key, expected in reference.items():
        got = compiled[key]
        if key == "violations":
            for family, value in expected.items():
                assert abs(got[family] - value) <= 1e-13 * (1.0 + abs(value)), f"{where}: {family}"
            continue
        if expected is None:
            assert got is None, f"{where}: {key}"
            continue
        expected, got = np.asarray(expected), np.asarray(got)
        assert got.shape == expected.shape, f"{where}: {key}"
        if expected.dtype == bool:
            assert np.array_equal(got, expected), f"{where}: {key}"
            continue
        infinite = ~np.isfinite(expected)
        assert np.array_equal(got[infinite], expected[infinite]), f"{where}: {key} (infinite entries)"
        scale = 1.0 + np.abs(expected[~infinite]).max(initial=0.0)
        error = np.abs(got[~infinite] - expected[~infinite]).max(initial=0.0)
        assert error <= 1e-13 * scale, f"{where}: {key} differs by {error:.2e} (scale {scale:.1e})"


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_same_rows_values_and_violations(case: Case) -> None:
    numpy_path, compiled = _pair(case)
    rng = np.random.default_rng(11)
    h = case.horizon
    # Consecutive ticks on the same constraint sets: the support moves (foot entries are cleared and
    # rewritten), the boxes turn and stop turning.
    later = replace(h, preview_phase=np.minimum(h.preview_phase + 1, h.phases - 1), centre_weights=None)
    if h.zmp_yaw is not None:
        later = replace(later, zmp_yaw=None)
    for tick, horizon in enumerate((h, later, h)):
        chi0 = numpy_path.initial_guess(horizon)
        for generator in (numpy_path, compiled):
            generator.constraints.set_tick(horizon)
        for scale in (0.0, 0.05, 0.5):
            chi = chi0 + rng.normal(scale=scale, size=chi0.size)
            states = []
            for generator in (numpy_path, compiled):
                cons = generator.constraints
                cons.evaluate(chi)
                before = cons.l1_residual(), cons.violations()  # before linearize, as the line search
                cons.linearize()
                states.append(_state(cons))
                assert before[0] == states[-1]["l1"] and before[1] == states[-1]["violations"]
            _assert_same(*states, where=f"tick {tick}, scale {scale}")


@pytest.mark.parametrize("name", sorted(TERRAINS))
def test_kernel_evaluates_closed_form_terrains_as_their_methods(name: str) -> None:
    """Heights and slopes under the feet from the evaluate kernel equal the terrain's own, bit for bit."""
    terrain = TERRAINS[name]
    form = terrain.closed_form()
    if name in ("stairs", "heightmap"):
        assert form is None  # evaluated through its methods
        return
    assert form is not None and len(form) == 7
    k = kernels.load()
    rng = np.random.default_rng(5)
    F = 400
    chi = np.concatenate([rng.uniform(-0.45, 2.3, F), rng.uniform(-0.55, 0.45, F), np.zeros(F)])
    chi[:4] = (0.0, -0.0, np.pi, -1.5)  # zeros of the sines and of the slope terms
    foot_xyz = np.arange(3 * F, dtype=np.int64).reshape(3, F)
    S, N = 1, 1
    ev, foot, ground = np.zeros((kernels.EV_ROWS, S)), np.zeros((3, F)), np.full((3, F), np.nan)
    tick, cols, rows = np.zeros((12, S)), np.zeros((6, S), dtype=np.int64), np.zeros((2, 2, 3, S, N))
    const = np.array([9.81, -0.1, -0.1, 0.1, 0.1, 1.0, np.inf])
    k.evaluate(chi, tick, cols, rows, const, foot_xyz, ev, foot, np.array(form), ground)
    expected = terrain.height_and_gradient(foot[0], foot[1])
    for axis, label in enumerate(("height", "dz/dx", "dz/dy")):
        np.testing.assert_array_equal(ground[axis], expected[axis], err_msg=label)


@dataclass(frozen=True)
class _SteeperSine(SineTerrain):
    """A user's terrain built on the sine with its own height (and gradient): another surface."""

    def height(self, x, y):  # type: ignore[no-untyped-def]
        return 2.0 * super().height(x, y)

    def gradient(self, x, y):  # type: ignore[no-untyped-def]
        gx, gy = super().gradient(x, y)
        return 2.0 * gx, 2.0 * gy

    def height_and_gradient(self, x, y):  # type: ignore[no-untyped-def]
        return self.height(x, y), *self.gradient(x, y)


def test_a_subclass_with_its_own_methods_loses_the_closed_form() -> None:
    assert trusted_closed_form(SineTerrain()) == SineTerrain().closed_form()
    assert trusted_closed_form(_SteeperSine()) is None  # (its inherited closed_form describes the sine)
    assert trusted_closed_form(TERRAINS["stairs"]) is None


@pytest.mark.parametrize("name", sorted(TERRAINS) + ["user subclass"])
def test_same_rows_on_every_terrain_kind(name: str) -> None:
    """Closed-form terrains in the kernel, the others through their methods: the NumPy path's rows."""
    case = CASES[0].with_config(terrain=_SteeperSine() if name == "user subclass" else TERRAINS[name])
    numpy_path, compiled = _pair(case)
    rng = np.random.default_rng(3)
    chi0 = numpy_path.initial_guess(case.horizon)
    for generator in (numpy_path, compiled):
        generator.constraints.set_tick(case.horizon)
    for scale in (0.0, 0.05):
        chi = chi0 + rng.normal(scale=scale, size=chi0.size)
        states = []
        for generator in (numpy_path, compiled):
            generator.constraints.evaluate(chi)
            generator.constraints.linearize()
            states.append(_state(generator.constraints))
        _assert_same(*states, where=f"{name}, scale {scale}")


@pytest.mark.parametrize("case", CASES[:3] + CASES[-2:], ids=[c.name for c in CASES[:3] + CASES[-2:]])
def test_same_plans(case: Case) -> None:
    numpy_path, compiled = _pair(case)
    a, b = numpy_path.solve(case.horizon), compiled.solve(case.horizon)
    assert a.status is b.status and a.iterations == b.iterations
    scale = 1.0 + np.abs(a.decision).max()
    assert np.abs(a.decision - b.decision).max() <= 1e-9 * scale
    assert abs(a.objective - b.objective) <= 1e-10 * (1.0 + abs(a.objective))
    assert abs(a.max_violation - b.max_violation) <= 1e-12


@pytest.mark.parametrize(("name", "seconds"), [("paper-sim1", 1.5), ("turn-in-place", 1.0)])
def test_same_walk_in_closed_loop(name: str, seconds: float) -> None:
    """Both paths walk side by side, tick by tick: the same plans and states to 1e-9."""
    from vhwalkgen.scenario import load_scenario
    from vhwalkgen.sim.loop import closed_loop

    scenario = load_scenario(name)
    loops = [closed_loop(scenario), closed_loop(scenario)]
    use_numpy_reference(loops[0][0].generator)
    for i in range(int(round(seconds / scenario.tick))):
        outcomes = []
        for controller, plant in loops:
            outcome = controller.tick(i * scenario.tick, plant.state)
            plant.advance(outcome.jerk)
            outcomes.append(outcome)
        a, b = outcomes
        assert a.plan.status is b.plan.status and a.plan.iterations == b.plan.iterations, f"tick {i}"
        assert np.abs(a.jerk - b.jerk).max() <= 1e-6 * (1.0 + np.abs(a.jerk).max()), f"tick {i}"
        assert np.abs(loops[0][1].state - loops[1][1].state).max() <= 1e-9, f"tick {i}"
    # The hot path passed every kernel the same argument types throughout: one compilation each.
    for name_ in ("evaluate", "linearize", "residuals"):
        assert len(getattr(kernels.load(), name_).signatures) == 1, name_


def test_a_broken_numba_is_one_clear_error_at_construction() -> None:
    """Numba missing or failing to compile: a WalkingError naming what and how to mend it, not a tick."""
    done = _python(
        """
        import sys
        sys.modules["numba"] = None  # import numba now fails, as on a broken install
        from vhwalkgen import GeneratorConfig, WalkingGenerator
        from vhwalkgen.errors import WalkingError
        try:
            WalkingGenerator(GeneratorConfig(steps=8, phases=3))
        except WalkingError as error:
            print(error)
        """
    )
    assert done.returncode == 0, done.stderr
    assert "not available (ModuleNotFoundError: import of numba halted" in done.stdout
    assert "vhwalkgen needs a working Numba (pip install numba)" in done.stdout


def _python(code: str, **env: str) -> subprocess.CompletedProcess[str]:
    environment = {**os.environ, "PYTHONPATH": str(SRC), **env}
    return subprocess.run(
        [sys.executable, "-W", "error", "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        env=environment,
        timeout=300,
    )


def test_import_does_not_load_numba() -> None:
    done = _python(
        """
        import sys
        import vhwalkgen, vhwalkgen.sim.run, vhwalkgen.mpc.constraints
        assert "numba" not in sys.modules, "numba imported by import vhwalkgen"
        """
    )
    assert done.returncode == 0, done.stderr


def test_read_only_install_is_silent() -> None:
    """No writable cache location (a read-only install, no writable home): compiled per process, quietly.

    Simulated by making every cache directory unwritable to Numba (the tests may run as root, for whom
    file modes do not hold). ``-W error`` turns any warning into a failure.
    """
    done = _python(
        """
        import numba.core.caching as caching

        def unwritable(self):
            raise PermissionError("read-only")

        caching._CacheLocator.ensure_cache_path = unwritable
        from vhwalkgen import GeneratorConfig, WalkingGenerator
        from vhwalkgen.mpc import kernels

        generator = WalkingGenerator(GeneratorConfig(steps=8, phases=3))
        assert kernels.load().evaluate._cache.__class__.__name__ == "NullCache"
        print("ok")
        """
    )
    assert done.returncode == 0 and done.stdout.strip() == "ok", done.stderr
    assert done.stderr == ""


@pytest.mark.parametrize("case", CASES[:3], ids=[c.name for c in CASES[:3]])
def test_same_goal_value_and_gradient(case: Case) -> None:
    """The goal kernel against NumPy, at several points of a tick, and one compilation for the walk."""
    numpy_path, compiled = _pair(case)
    h = case.horizon
    for generator in (numpy_path, compiled):
        generator.goal.set_tick(h.com_state, h.com_reference, h.foot_reference)
    # The tick's q and c (the kernel's set_tick; sums in another order: equal to rounding).
    q, q_c = numpy_path.goal.linear, compiled.goal.linear
    assert np.abs(q_c - q).max() <= 1e-13 * (1.0 + np.abs(q).max())
    c, c_c = numpy_path.goal.constant, compiled.goal.constant
    assert abs(c_c - c) <= 1e-13 * (1.0 + abs(c))
    rng = np.random.default_rng(5)
    chi0 = numpy_path.initial_guess(h)
    for scale in (0.0, 0.05, 0.5):
        chi = chi0 + rng.normal(scale=scale, size=chi0.size)
        value, gradient = numpy_path.goal.value_and_gradient(chi)
        value_c, gradient_c = compiled.goal.value_and_gradient(chi)
        # The value's terms cancel (c against q'chi): compare on the scale of its largest term.
        terms = abs(numpy_path.goal.constant) + abs(float(numpy_path.goal.linear @ chi)) + abs(value)
        assert abs(value_c - value) <= 1e-13 * (1.0 + terms)
        assert np.abs(gradient_c - gradient).max() <= 1e-13 * (1.0 + np.abs(gradient).max())
        assert compiled.goal.value(chi) == value_c
    compiled.solve(h)
    assert len(kernels.load().goal_value_gradient.signatures) == 1
    assert len(kernels.load().goal_tick.signatures) == 1  # read-only inputs are copied, not retyped
