r"""PendulumComReference: its ZMP is the plan's centre, it is smooth, and z = smoothed centre z + height.

The reference x solves x'' = omega^2 (x - c). On the table (step h) we take second differences
D2 x = x[i+1] - 2 x[i] + x[i-1]. For the table's kernel K_k ~ r^{|k|}, r = exp(-omega h), one
finds D2 K = lam (K - delta) with lam = 2 (cosh(omega h) - 1), so x - D2 x / lam = c holds on the
grid up to the kernel's truncation at +-span. Using omega^2 h^2 instead of lam (the continuous
ZMP x - x'' / omega^2) adds the relative error lam / (omega h)^2 - 1 ~ (omega h)^2 / 12 times
x'' / omega^2 = x - c. The tolerances below are built from these two terms.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from vhwalkgen.footsteps.plan import FINAL_TRANSITION, Footstep, FootstepPlan, WalkCommand
from vhwalkgen.footsteps.reference import PendulumComReference
from vhwalkgen.terrain.flat import FlatTerrain
from vhwalkgen.terrain.sinusoid import SineTerrain

G, HEIGHT = 9.81, 0.8
OMEGA = math.sqrt(G / HEIGHT)
H = 0.005  # the table step the controller uses
SPAN = 4.0
UNTIL = 20.0


def plans() -> dict[str, FootstepPlan]:
    sine = SineTerrain(0.3, 1.0)
    steps = [
        Footstep("right", 0.2, -0.12, 0.7, 0.3),
        Footstep("left", 0.5, 0.08, 0.9, 0.15),
        Footstep("right", 0.65, -0.15, 0.6, 0.25),
        Footstep("left", 1.0, 0.1, 0.8, 0.4),
    ]
    return {
        "paper": FootstepPlan.walk(WalkCommand(), sine),
        "explicit": FootstepPlan.from_footsteps(
            steps, sine, left=(0.05, 0.1), right=(0.0, -0.1), initial_double_support=0.6
        ),
    }


PLANS = plans()


def table(plan: FootstepPlan, moving: bool) -> tuple[PendulumComReference, np.ndarray, np.ndarray]:
    ref = PendulumComReference(plan, OMEGA, HEIGHT, moving=moving, until=UNTIL, resolution=H, span=SPAN)
    t = H * np.arange(int(round(UNTIL / H)) + 1)  # the table's own nodes inside its valid range
    return ref, t, ref(t)


@pytest.mark.parametrize("moving", [True, False])
@pytest.mark.parametrize("name", sorted(PLANS))
def test_reference_zmp_is_the_plan_centre(name: str, moving: bool) -> None:
    plan = PLANS[name]
    _, t, x = table(plan, moving)
    c = plan.centre(t, moving=moving)
    x[:, 2] -= HEIGHT  # the height reference is the smoothed centre height plus HEIGHT
    d2 = x[2:] - 2 * x[1:-1] + x[:-2]
    lam = 2.0 * (math.cosh(OMEGA * H) - 1.0)
    off = np.abs(x - c).max(axis=0)  # |x - c| = |x''| / omega^2
    # Truncating the kernel at +-span (weight exp(-omega span) ~ 8e-7 left outside) adds to D2 K
    # terms ~ (omega h / 2) exp(-omega span) at lags +-span: after division by lam they move the
    # identity by exp(-omega span) * (|c(t+span+h) - c(t+span)| / (omega h) + |c(t+-span) - c(t)|).
    step = np.abs(np.diff(c, axis=0)).max(axis=0)  # largest node-to-node change (a jump of the fixed centre)
    truncation = math.exp(-OMEGA * SPAN) * (step / (OMEGA * H) + np.ptp(c, axis=0)) + 1e-12
    exact = np.abs(x[1:-1] - d2 / lam - c[1:-1]).max(axis=0)
    assert np.all(exact <= truncation), exact
    continuous = np.abs(x[1:-1] - d2 / (OMEGA * H) ** 2 - c[1:-1]).max(axis=0)
    bound = (OMEGA * H) ** 2 / 12 * off * 1.05 + truncation
    assert np.all(continuous <= bound), (continuous, bound)
    assert continuous.max() < 1e-5  # 0.01 mm
    # and it can fail: a reference built for another omega is off by far more
    wrong = PendulumComReference(
        plan, 1.1 * OMEGA, HEIGHT, moving=moving, until=UNTIL, resolution=H, span=SPAN
    )(t)
    wrong[:, 2] -= HEIGHT
    d2w = wrong[2:] - 2 * wrong[1:-1] + wrong[:-2]
    assert np.abs(wrong[1:-1] - d2w / lam - c[1:-1])[:, :2].max() > 100 * continuous.max()


@pytest.mark.parametrize("name", sorted(PLANS))
def test_reference_is_smooth(name: str) -> None:
    """x'' = omega^2 (x - c) is bounded, and with the moving (continuous) centre it is continuous:
    x''' = omega^2 (x' - c') is bounded by omega^2 (max |x'| + max |c'|)."""
    plan = PLANS[name]
    _, t, x = table(plan, True)
    c = plan.centre(t, moving=True)
    acc = (x[2:] - 2 * x[1:-1] + x[:-2]) / H**2
    assert np.all(np.abs(acc) <= OMEGA**2 * np.abs(x - c).max(axis=0) * 1.01 + 1e-6)
    assert np.abs(acc[:, :2]).max() < 2.0  # m/s^2: a pendulum 0.1 m off its ZMP at most
    speed_x = np.abs(np.diff(x, axis=0)).max(axis=0) / H
    speed_c = np.abs(np.diff(c, axis=0)).max(axis=0) / H
    jerk = np.abs(np.diff(x, 3, axis=0)).max(axis=0) / H**3
    assert np.all(jerk <= OMEGA**2 * (speed_x + speed_c) * 1.01), (jerk, OMEGA**2 * (speed_x + speed_c))
    # the paper's jumping centre gives a reference whose acceleration jumps: the bound fails there
    _, _, xf = table(plan, False)
    jerk_fixed = np.abs(np.diff(xf, 3, axis=0)).max(axis=0) / H**3
    assert jerk_fixed[0] > 10 * jerk[0]


@pytest.mark.parametrize("name", sorted(PLANS))
def test_height_reference_is_smoothed_centre_height_plus_com_height(name: str) -> None:
    """Against the continuous filter (omega/2) int exp(-omega |t - s|) c_z(s) ds by quadrature
    (the centre before t = 0 is the standing one). The discrete table differs by the rule's
    (omega h)^2 / 12 relative error on z - c_z, and linear interpolation between nodes (the times
    below are off the nodes) by h^2 / 8 * max |z''|."""
    plan = PLANS[name]
    ref, t_nodes, x = table(plan, True)
    c = plan.centre(t_nodes, moving=True)
    zdd = np.abs(np.diff(x[:, 2], 2)).max() / H**2
    tol = H**2 / 8 * zdd + (OMEGA * H) ** 2 / 12 * np.abs(x[:, 2] - HEIGHT - c[:, 2]).max() + 1e-7
    kinks = [p.start for p in plan.phases] + [plan.duration + FINAL_TRANSITION]
    times = np.linspace(0.2, UNTIL - 0.5, 17) + 0.00123
    got = ref(times)[:, 2]
    for t, z in zip(times, got, strict=True):
        lo, hi = t - 15.0, t + 15.0
        edges = sorted({lo, hi, t, *[k for k in kinks if lo < k < hi]})
        f = lambda s: 0.5 * OMEGA * math.exp(-OMEGA * abs(t - s)) * plan.centre(max(s, 0.0), moving=True)[2]  # noqa: B023,E731
        smoothed = sum(
            quad(f, a, b, epsabs=1e-13, epsrel=1e-13, limit=200)[0]
            for a, b in zip(edges[:-1], edges[1:], strict=True)
        )
        assert abs(z - (smoothed + HEIGHT)) <= tol, (t, z - smoothed - HEIGHT, tol)
    assert tol < 5e-6


def test_flat_ground_height_reference_is_constant() -> None:
    plan = FootstepPlan.walk(WalkCommand(steps=4), FlatTerrain(0.25))
    ref = PendulumComReference(plan, OMEGA, 0.7, until=10.0)
    z = ref(np.linspace(0.0, 10.0, 2001))[:, 2]
    np.testing.assert_allclose(z, 0.95, atol=1e-12, rtol=0)


def test_reference_settles_at_the_final_centre_and_clamps_outside_its_table() -> None:
    plan = PLANS["paper"]
    ref = PendulumComReference(plan, OMEGA, HEIGHT, until=UNTIL)
    final = plan.phases[-1].feet.mean(axis=0) + [0.0, 0.0, HEIGHT]
    # 4 s after the final transition the kernel weight left on the moving part is < exp(-14)
    t_settled = plan.duration + FINAL_TRANSITION + SPAN
    np.testing.assert_allclose(ref(np.array([t_settled, UNTIL])), np.tile(final, (2, 1)), atol=1e-5, rtol=0)
    # beyond the table: the end values, not the zero padding of the convolution
    np.testing.assert_array_equal(ref(np.array([UNTIL + 50.0])), ref(np.array([UNTIL])))
    np.testing.assert_array_equal(ref(np.array([-3.0])), ref(np.array([0.0])))
    # standing at t = 0 the reference already leans towards the first stance foot (the right one)
    start = ref(np.array([0.0]))[0]
    assert -0.1 < start[1] < 0.0
