"""Solve one horizon from Python, the way ``vhwalkgen solve`` does from a file.

Run: ``python examples/one_horizon.py``. It loads the shipped example problem, solves it with the
paper's 2 SQP iterations and to convergence, and prints what changed.
"""

from __future__ import annotations

from vhwalkgen import SQPSettings, WalkingGenerator
from vhwalkgen.io import load_example_problem


def main() -> dict[str, float]:
    """Solve the example problem twice and compare."""
    config, horizon = load_example_problem()
    generator = WalkingGenerator(config)
    realtime = generator.solve(horizon, settings=SQPSettings(max_iterations=2))
    generator.reset()
    converged = generator.solve(horizon, settings=SQPSettings.converged())
    for name, plan in (("2 iterations", realtime), ("converged", converged)):
        print(
            f"{name:>12}: {plan.status.value}, {plan.iterations} iterations, objective {plan.objective:.6f}, "
            f"max violation {plan.max_violation:.2e}, first jerk {plan.jerk[0].round(3)} m/s^3"
        )
    print("landing of the next step (left, right):", converged.feet[1].round(4).tolist())
    return {"gap": realtime.objective - converged.objective, "violation": realtime.max_violation}


if __name__ == "__main__":
    main()
