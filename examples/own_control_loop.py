"""Embed vhwalkgen in your own control loop.

The generator is built once; every tick you give it the COM state you measured and get back the
jerk to apply (and the whole plan). Here the "robot" is a triple integrator with a little model
error and sensor noise, and the footstep plan comes from vhwalkgen's own plan builder; replace
both with yours. Run: ``python examples/own_control_loop.py [--seconds 6]``.
"""

from __future__ import annotations

import argparse

import numpy as np

from vhwalkgen import Bounds, GeneratorConfig, SineTerrain, SQPSettings
from vhwalkgen.footsteps.plan import FootstepPlan, WalkCommand
from vhwalkgen.model.integrator import propagate
from vhwalkgen.model.zmp import zmp_from_state
from vhwalkgen.sim.controller import WalkingController


def main(seconds: float = 6.0) -> dict[str, float]:
    """Walk ``seconds`` [s] with a noisy state estimate and a 1 % actuation error."""
    terrain = SineTerrain(amplitude=0.3, wavenumber=1.0)
    config = GeneratorConfig(
        steps=16,
        dt=0.1,
        phases=5,
        terrain=terrain,
        bounds=Bounds.symmetric(0.1, com_height=(0.6, 1.0)),
        sqp=SQPSettings(max_iterations=2, line_search=True),
    )
    plan = FootstepPlan.walk(WalkCommand(steps=6), terrain)
    # The generator (prediction matrices, Hessian factorisation: once) and the ZMP-inside loop;
    # mode=LoopMode.paper() (vhwalkgen.sim.mode) gives the paper's loop instead.
    controller = WalkingController.create(config, plan, com_height=0.8, tick=0.005)
    rng = np.random.default_rng(0)
    state = np.zeros((3, 3))  # rows x, y, z; columns position [m], velocity [m/s], acceleration [m/s^2]
    state[2, 0] = 0.8
    worst_zmp_offset, statuses = 0.0, set()
    for i in range(int(round(seconds / 0.005))):
        t = 0.005 * i
        measured = state + rng.normal(scale=1e-5, size=state.shape)  # your state estimate
        outcome = controller.tick(t, measured)
        statuses.add(outcome.plan.status.value)
        # Your plant: here the exact integrator with a 1 % actuation error.
        state = np.stack([propagate(state[a], 0.99 * outcome.jerk[a], 0.005) for a in range(3)])
        zmp = zmp_from_state(state[:, 0], state[:, 2], outcome.support_centre[2])
        worst_zmp_offset = max(worst_zmp_offset, float(np.max(np.abs(zmp - outcome.support_centre[:2]))))
    print(
        f"walked {seconds:g} s: COM at x = {state[0, 0]:.3f} m, statuses {sorted(statuses)}, "
        f"largest ZMP offset from the support centre {worst_zmp_offset:.3f} m"
    )
    return {"x": float(state[0, 0]), "worst_zmp_offset": worst_zmp_offset}


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seconds", type=float, default=6.0)
    main(parser.parse_args().seconds)
