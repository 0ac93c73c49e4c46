"""The pendulum-cart plant and its disturbances."""

from __future__ import annotations

import numpy as np
import pytest

from vhwalkgen.errors import ConfigError
from vhwalkgen.model.integrator import propagate
from vhwalkgen.scenario import scenario_from_dict
from vhwalkgen.sim.plant import Force, Impulse, PendulumCart, disturbance_from_dict


def test_plant_is_the_exact_triple_integrator():
    rng = np.random.default_rng(1)
    state = rng.normal(size=(3, 3))
    plant = PendulumCart(state, 0.005)
    expected = state.copy()
    for _ in range(50):
        jerk = rng.normal(size=3)
        plant.advance(jerk)
        expected = np.stack([propagate(expected[a], jerk[a], 0.005) for a in range(3)])
    assert np.allclose(plant.state, expected, atol=1e-12)


def test_impulse_changes_velocity_once_at_its_time():
    plant = PendulumCart(np.zeros((3, 3)), 0.005, [Impulse(0.02, (0.3, -0.1, 0.0))])
    velocities = []
    for _ in range(8):
        plant.advance(np.zeros(3))
        velocities.append(plant.state[:2, 1].copy())
    assert np.allclose(velocities[2], 0.0) and np.allclose(velocities[3], (0.3, -0.1))
    assert np.allclose(velocities[-1], (0.3, -0.1))


def test_impulse_in_newton_seconds_uses_the_mass():
    push = Impulse.from_impulse(1.0, (15.0, 0.0, 0.0), 58.0)  # HRP-2-like: 15 N s on 58 kg
    assert push.velocity_change[0] == pytest.approx(15.0 / 58.0)


def test_constant_force_is_integrated_exactly_even_off_the_tick_grid():
    force = Force(0.0125, 0.0375, (10.0, 0.0, -4.0), 2.0)  # starts and ends mid-tick
    plant = PendulumCart(np.zeros((3, 3)), 0.005, [force])
    for _ in range(10):
        plant.advance(np.zeros(3))
    a, duration, coast = 10.0 / 2.0, 0.025, 0.05 - 0.0375
    assert plant.state[0, 1] == pytest.approx(a * duration)
    assert plant.state[0, 0] == pytest.approx(a * duration**2 / 2 + a * duration * coast)
    assert plant.state[2, 1] == pytest.approx(-2.0 * duration)


@pytest.mark.parametrize(
    "spec, kind",
    [
        ({"time": 1.0, "velocity_change": [0.1, 0.0, 0.0]}, Impulse),
        ({"time": 1.0, "impulse": [15.0, 0.0, 0.0], "mass": 58.0}, Impulse),
        ({"start": 1.0, "end": 1.5, "force": [0.0, 40.0, 0.0], "mass": 58.0}, Force),
    ],
)
def test_disturbance_kinds_from_scenario_tables(spec, kind):
    assert isinstance(disturbance_from_dict(spec), kind)
    scenario = scenario_from_dict({"disturbance": [spec]})
    assert isinstance(scenario.disturbances[0], kind)
    assert scenario_from_dict(scenario.to_dict()).disturbances == scenario.disturbances


@pytest.mark.parametrize(
    "spec, field",
    [
        ({"time": 1.0}, "disturbance[0]"),
        ({"start": 2.0, "end": 1.0, "force": [0, 0, 0], "mass": 1.0}, "disturbance[0].end"),
        ({"time": 1.0, "impulse": [1, 0, 0], "mass": 0.0}, "disturbance[0].mass"),
    ],
)
def test_bad_disturbances_name_the_field(spec, field):
    with pytest.raises(ConfigError) as error:
        scenario_from_dict({"disturbance": [spec]})
    assert error.value.field == field
