"""clamp_next_zmp: the ZMP one tick later, recomputed with the exact integrator and eq. 2, is in the
box; the jerk is untouched when it already was; only x/y change; and the change is the smallest."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from vhwalkgen.model.integrator import propagate
from vhwalkgen.model.zmp import clamp_next_zmp

G = 9.81
TAU = 0.005
BOX_TOL = 1e-12


def zmp_after(state: np.ndarray, jerk: np.ndarray, tau: float, support_z: float) -> np.ndarray:
    """ZMP x, y after tau: exact triple-integrator update per axis, then eq. 2."""
    nxt = propagate(state, jerk, tau)  # rows x, y, z; columns p, v, a
    lever = (nxt[2, 0] - support_z) / (nxt[2, 2] + G)
    return nxt[:2, 0] - lever * nxt[:2, 2]


def box_distance(zmp: np.ndarray, centre: np.ndarray, bounds) -> np.ndarray:
    """Per axis: how far the ZMP is outside [centre + min, centre + max] (negative inside)."""
    off = zmp - centre[:2]
    return np.array([max(off[a] - bounds[a][1], bounds[a][0] - off[a]) for a in range(2)])


finite = dict(allow_nan=False, allow_infinity=False)


@st.composite
def cases(draw):
    centre = np.array(
        [
            draw(st.floats(-3.0, 3.0, **finite)),
            draw(st.floats(-1.0, 1.0, **finite)),
            draw(st.floats(-0.3, 0.3, **finite)),
        ]
    )
    state = np.zeros((3, 3))
    for axis in range(2):
        state[axis] = [
            centre[axis] + draw(st.floats(-0.3, 0.3, **finite)),
            draw(st.floats(-1.5, 1.5, **finite)),
            draw(st.floats(-4.0, 4.0, **finite)),
        ]
    state[2] = [
        centre[2] + draw(st.floats(0.5, 1.1, **finite)),
        draw(st.floats(-0.5, 0.5, **finite)),
        draw(st.floats(-8.0, 8.0, **finite)),
    ]
    jerk = np.array(
        [draw(st.floats(-300.0, 300.0, **finite)) for _ in range(2)]
        + [draw(st.floats(-50.0, 50.0, **finite))]
    )
    bounds = tuple(
        (draw(st.floats(-0.15, 0.0, **finite)), draw(st.floats(0.0, 0.15, **finite))) for _ in range(2)
    )
    tau = draw(st.sampled_from([TAU, 0.001, 0.01, 0.05]))
    assume(state[2, 2] + jerk[2] * tau + G > 0.5)  # the feet push at tau (eq. 2 holds; see the test below)
    return state, jerk, tau, centre, bounds


def check(state, jerk, tau, centre, bounds) -> None:
    before = box_distance(zmp_after(state, jerk, tau, centre[2]), centre, bounds)
    out = clamp_next_zmp(state, jerk.copy(), tau, centre, bounds, G)
    assert out.shape == (3,)
    # only the horizontal jerks change
    assert out[2] == jerk[2]
    after = box_distance(zmp_after(state, out, tau, centre[2]), centre, bounds)
    # the ZMP after tau is in the box
    assert np.all(after <= BOX_TOL), (before, after)
    for axis in range(2):
        if before[axis] < -BOX_TOL:  # already inside on this axis: untouched
            assert out[axis] == jerk[axis]
        elif before[axis] > BOX_TOL:
            # smallest change: the ZMP lands on the violated face ...
            assert abs(after[axis]) <= BOX_TOL, (axis, after)
            # ... and any shorter move leaves it outside, on the same side
            for shrink in (1 - 1e-6, 0.999, 0.5):
                shorter = jerk.copy()
                shorter[axis] += shrink * (out[axis] - jerk[axis])
                assert box_distance(zmp_after(state, shorter, tau, centre[2]), centre, bounds)[axis] > 0
        else:  # on the face already (within rounding): at most a rounding-sized change
            assert abs(after[axis]) <= BOX_TOL


@settings(max_examples=400, derandomize=True, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(cases())
def test_clamp_properties(case) -> None:
    check(*case)


def test_clamp_seeded_random_states() -> None:
    """The same properties on many seeded states, mostly far outside the box."""
    rng = np.random.default_rng(20240605)
    moved = inside = 0
    for _ in range(3000):
        centre = rng.uniform([-3, -1, -0.3], [3, 1, 0.3])
        state = np.zeros((3, 3))
        state[:2, 0] = centre[:2] + rng.uniform(-0.12, 0.12, 2)
        state[:2, 1] = rng.uniform(-1.5, 1.5, 2)
        state[:2, 2] = rng.uniform(-1.5, 1.5, 2)
        state[2] = [centre[2] + rng.uniform(0.5, 1.1), rng.uniform(-0.5, 0.5), rng.uniform(-8, 8)]
        scale = rng.choice([20.0, 300.0, 3000.0])
        jerk = rng.uniform([-scale, -scale, -50], [scale, scale, 50])
        half = rng.uniform(0.01, 0.15, 2)
        bounds = ((-half[0], half[0]), (-half[1], rng.uniform(0.0, half[1])))
        before = box_distance(zmp_after(state, jerk, TAU, centre[2]), centre, bounds)
        moved += int(np.any(before > 0))
        inside += int(np.all(before < 0))
        check(state, jerk, TAU, centre, bounds)
    assert moved > 1000 and inside > 250  # both branches well exercised


def test_clamp_known_case() -> None:
    """A hand-computed case: COM at rest 0.8 m above the centre, ZMP pushed 0.2 m forward."""
    state = np.zeros((3, 3))
    state[2, 0] = 0.8
    tau = 0.01
    slope = tau**3 / 6 - 0.8 / G * tau  # d zmp_x / d jerk_x
    jerk = np.array([0.2 / slope, 0.0, 0.0])
    np.testing.assert_allclose(zmp_after(state, jerk, tau, 0.0), [0.2, 0.0], atol=1e-12)
    out = clamp_next_zmp(state, jerk, tau, np.zeros(3), ((-0.1, 0.1), (-0.1, 0.1)), G)
    np.testing.assert_allclose(out, [0.1 / slope, 0.0, 0.0], rtol=1e-12)
    np.testing.assert_allclose(zmp_after(state, out, tau, 0.0), [0.1, 0.0], atol=1e-12)


def test_clamp_leaves_the_jerk_when_the_feet_cannot_push() -> None:
    """With z'' + g <= 0 at tau eq. 2 does not hold; the jerk is returned unchanged."""
    state = np.zeros((3, 3))
    state[:, 0] = [0.5, 0.0, 0.8]
    state[2, 2] = -G - 1.0
    jerk = np.array([10.0, -10.0, 0.0])
    out = clamp_next_zmp(state, jerk, TAU, np.zeros(3), ((-0.1, 0.1), (-0.1, 0.1)), G)
    np.testing.assert_array_equal(out, jerk)


@pytest.mark.parametrize("tau", [TAU, 0.1])
def test_clamp_does_not_modify_its_inputs(tau: float) -> None:
    state = np.array([[0.3, 0.1, 2.0], [0.0, 0.0, 0.0], [0.8, 0.0, 0.0]])
    jerk = np.array([500.0, 0.0, 1.0])
    s0, j0 = state.copy(), jerk.copy()
    out = clamp_next_zmp(state, jerk, tau, np.zeros(3), ((-0.1, 0.1), (-0.1, 0.1)), G)
    np.testing.assert_array_equal(state, s0)
    np.testing.assert_array_equal(jerk, j0)
    assert out is not jerk
