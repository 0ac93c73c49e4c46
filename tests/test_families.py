"""Each linear constraint family's rows mean what the family says (tests/../mpc/families/).

For every linear family of horizons that have them all (rich cases: COM-height band, capture
rows, pins, turned feet; and a constant-height case), at random decision vectors, the family's
rows ``A chi`` plus their free part are compared with the quantity the family bounds, computed
here from the decision vector alone: the feet from the layout, the COM by integrating the jerks
step by step (an independent triple integrator), the support centre from the centre weights.
Also: every family is stacked where ``blocks`` says, with its flags, and a family of no rows is
off (no rows, nothing written).
"""

from __future__ import annotations

import numpy as np
import pytest

from test_least_distance import RICH
from vhwalkgen import WalkingGenerator
from vhwalkgen.footsteps.plan import mean_yaw
from vhwalkgen.mpc.families import FAMILY_NAMES

CASES = RICH
G = 9.81


def _integrate(state: np.ndarray, jerks: np.ndarray, dt: float) -> tuple[np.ndarray, ...]:
    """Positions, velocities, accelerations at steps 1..N of one axis, jerk held over each step."""
    p, v, a = state
    out = []
    for u in jerks:
        p, v, a = p + v * dt + a * dt**2 / 2 + u * dt**3 / 6, v + a * dt + u * dt**2 / 2, a + u * dt
        out.append((p, v, a))
    return tuple(np.array(x) for x in zip(*out, strict=True))


def _rows(cons, name):
    block = cons.blocks[name]
    return cons.A[block.rows], cons.lower[block.rows], cons.upper[block.rows]


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_linear_families_bound_what_they_say(case) -> None:
    generator = WalkingGenerator(case.config)
    cons, layout, h, c = generator.constraints, generator.layout, case.horizon, case.config
    cons.set_tick(h)
    N, M = layout.steps, layout.phases
    rng = np.random.default_rng(3)
    weights = np.array([s.centre_weights for s in h.support])[h.preview_phase]  # (N, 2)
    if h.centre_weights is not None:
        weights = h.centre_weights[:N]
    for _ in range(3):
        chi = generator.initial_guess(h) + rng.normal(scale=0.05, size=layout.size)
        feet, jerks = layout.feet_of(chi), layout.jerks_of(chi)  # (M, 2, 3), (N, 3)
        motion = [_integrate(h.com_state[e], jerks[:, e], c.dt) for e in range(3)]
        expected: dict[str, np.ndarray] = {
            "committed": feet[0, :, :2].ravel(),
            "no_slide": (feet[1:, :, :2] - feet[:-1, :, :2]).ravel(),
            "pinned": feet[:, :, :2].ravel(),
        }
        if c.constant_height:
            expected["constant_height"] = jerks[:, 2]
        # z'' + g at the grid steps, and the COM height above the support centre there.
        expected["contact"] = motion[2][2] + G
        centre_z = np.array([weights[j] @ feet[h.preview_phase[j], :, 2] for j in range(N)])
        if c.bounds.com_height is not None:
            expected["com_height"] = motion[2][0] - centre_z
        yaw = np.zeros(M) if h.foot_yaw is None else mean_yaw(h.foot_yaw[:, 0], h.foot_yaw[:, 1])
        d = feet[:, 0, :2] - feet[:, 1, :2]
        cos, sin = np.cos(yaw), np.sin(yaw)
        expected["foot_distance"] = np.concatenate(
            [cos * d[:, 0] + sin * d[:, 1], -sin * d[:, 0] + cos * d[:, 1]]
        )
        if c.capture_height is not None:
            omega = np.sqrt(G / c.capture_height)
            dcm = np.array([motion[e][0][-1] + motion[e][1][-1] / omega for e in range(2)])
            if h.capture_point is None:
                last = h.preview_phase[-1]
                dcm -= np.array([weights[-1] @ feet[last, :, e] for e in range(2)])
            else:
                dcm -= h.capture_point[:2]
            expected["capture"] = dcm
        for name, value in expected.items():
            A, lower, upper = _rows(cons, name)
            got = A @ chi
            # The rows carry the quantity up to the tick's free part (the state's zero-jerk motion),
            # which the bounds carry too: lower + shift must be the family's own lower limit.
            shift = value - got
            family = cons.families[FAMILY_NAMES.index(name)]
            assert family.linear and len(value) == family.size, name
            scale = 1.0 + np.abs(value).max()
            if name in ("committed", "no_slide", "pinned", "constant_height", "foot_distance"):
                assert np.abs(shift).max() <= 1e-12 * scale, name  # no free part: the rows are the quantity
            # The bounds in the quantity's own terms are the family's limits.
            if name == "com_height":
                np.testing.assert_allclose(lower + shift, c.bounds.com_height[0], atol=1e-9)
                np.testing.assert_allclose(upper + shift, c.bounds.com_height[1], atol=1e-9)
            if name == "contact":
                np.testing.assert_allclose(lower + shift, c.bounds.min_zdd_plus_g, atol=1e-9)
                if c.bounds.max_zdd_plus_g is not None:
                    np.testing.assert_allclose(upper + shift, c.bounds.max_zdd_plus_g, atol=1e-9)
            if name == "foot_distance":
                for axis in range(2):
                    low, high = c.bounds.foot_distance[axis]
                    np.testing.assert_array_equal(lower[axis * M : (axis + 1) * M], low)
                    np.testing.assert_array_equal(upper[axis * M : (axis + 1) * M], high)
            if name == "capture":
                for axis in range(2):
                    low, high = c.bounds.zmp[axis]
                    assert lower[axis] + shift[axis] == pytest.approx(low, abs=1e-9)
                    assert upper[axis] + shift[axis] == pytest.approx(high, abs=1e-9)
            if name == "committed":
                np.testing.assert_array_equal(lower, h.feet_committed.ravel())
                np.testing.assert_array_equal(upper, h.feet_committed.ravel())
            if name == "pinned" and h.feet_pinned is not None:
                pins = h.feet_pinned.ravel()
                np.testing.assert_array_equal(lower, np.where(np.isfinite(pins), pins, -np.inf))
                np.testing.assert_array_equal(upper, np.where(np.isfinite(pins), pins, np.inf))


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_families_are_stacked_as_the_blocks_say(case) -> None:
    cons = WalkingGenerator(case.config).constraints
    assert tuple(f.name for f in cons.families) == FAMILY_NAMES == tuple(cons.blocks)
    start = 0
    for family in cons.families:
        block = cons.blocks[family.name]
        assert (block.start, block.stop) == (start, start + family.size)
        start = block.stop
    assert start == cons.A.shape[0]
    # The families whose entries follow the tick come last, and elastic mode relaxes inequalities only.
    ticking = [f.follows_tick for f in cons.families]
    assert ticking == sorted(ticking)
    assert set(cons.soft_families) == {"zmp", "contact", "com_height", "foot_distance", "capture"}
    off = {f.name for f in cons.families if f.size == 0}
    expected_off = set()
    if not case.config.constant_height:
        expected_off.add("constant_height")
    if case.config.bounds.com_height is None:
        expected_off.add("com_height")
    if case.config.capture_height is None:
        expected_off.add("capture")
    if case.config.reach is None:
        expected_off.add("reach")  # (the per-leg reach rows: only with GeneratorConfig.reach)
    assert off == expected_off
