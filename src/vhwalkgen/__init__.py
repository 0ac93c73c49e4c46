"""vhwalkgen: variable-height walking pattern generation for humanoid robots.

The COM trajectory (jerks over N preview steps, height included) and the footholds of the coming
support phases are planned together as a QCQP and solved by SQP with analytic gradients and a
constant, once-factorised Hessian (Van Heerden, "Planning COM trajectory with variable height and
foot position with reactive stepping for humanoid robots").
"""

from vhwalkgen.errors import ConfigError, InfeasibleStepError, SolverError, WalkingError
from vhwalkgen.footsteps.support import Support
from vhwalkgen.generator import GeneratorConfig, Plan, WalkingGenerator
from vhwalkgen.mpc.bounds import Bounds
from vhwalkgen.mpc.horizon import HorizonInput
from vhwalkgen.mpc.weights import Weights
from vhwalkgen.qp import available_backends
from vhwalkgen.sqp.settings import SQPSettings
from vhwalkgen.sqp.status import IterationStats, SolveStatus
from vhwalkgen.terrain import (
    FlatTerrain,
    HeightmapTerrain,
    Sine2DTerrain,
    SineTerrain,
    SlopeTerrain,
    StairsTerrain,
    Terrain,
)

__version__ = "0.1.0"

__all__ = [
    "Bounds",
    "ConfigError",
    "FlatTerrain",
    "GeneratorConfig",
    "HeightmapTerrain",
    "HorizonInput",
    "InfeasibleStepError",
    "IterationStats",
    "Plan",
    "SQPSettings",
    "Sine2DTerrain",
    "SineTerrain",
    "SlopeTerrain",
    "SolveStatus",
    "StairsTerrain",
    "SolverError",
    "Support",
    "Terrain",
    "WalkingError",
    "WalkingGenerator",
    "Weights",
    "available_backends",
    "__version__",
]
