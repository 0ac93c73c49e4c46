"""A scenario run with a robot: the robot's sole, COM height and mass replace the point mass's.

:func:`with_robot` is what :func:`vhwalkgen.sim.run.simulate` applies when ``Scenario.robot``
is set (docs/robot.md):

* ``bounds.zmp_x`` and ``bounds.zmp_y`` become the sole patch's extent in the sole frame,
  ``(x_min, x_max)`` and ``(y_min, y_max)`` around the sole frame's origin, so the patch's
  offset (Talos: its centre 6 mm behind the frame) is kept: in single support the ZMP region is
  the real sole's box (turned with the foot's yaw);
* ``bounds.double_support``, unless the scenario sets it, becomes ``"hull"`` (``"box"`` with
  ``plant = "mujoco"``, below): in the current
  double support the ZMP region is the convex hull of the two soles, each turned by its foot's
  yaw, as linear rows in the feet's positions (:mod:`vhwalkgen.mpc.hull`; the normals and which
  foot owns each edge fixed per tick from the phase's feet), and in the preview's later double
  supports the sole box around the moving centre (``"hull-preview"``: the hull there too).
  ``"box"`` keeps the former region everywhere, the sole box around the support centre (sliding
  along the segment between the sole frames with the moving centre), which lies inside the hull,
  and is what a physics walk takes unless its scenario sets the region (measured, docs/physics.md);
* ``com_height`` becomes the robot's nominal COM height (standing height minus its knee bend);
* a force push's mass becomes the robot's mass (an impulse is stored as its velocity change);
* ``reach`` (:class:`~vhwalkgen.mpc.families.reach.LegReach`) becomes the robot's hips and leg
  reach: the generator keeps every supporting foot within its leg's reach of its hip.

* with a robot step width (:attr:`RobotDescription.step_width`, the G1's), the gait's lateral
  distance between the feet (``walk.step_width``, and a velocity command's) becomes it.

The COM height band (``bounds.com_height``), the foot-distance limits and the rest of the gait
stay the scenario's.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from vhwalkgen.footsteps.swing import SwingProfile
from vhwalkgen.mpc.families.reach import LegReach
from vhwalkgen.robot.description import RobotDescription
from vhwalkgen.sim.plant import Force

__all__ = ["with_robot", "swing_profile"]


def with_robot(scenario: Any, robot: RobotDescription) -> Any:
    """``scenario`` (a :class:`~vhwalkgen.scenario.Scenario`) with its robot's sole, COM, mass, reach."""
    (x0, x1), (y0, y1) = robot.sole_box
    given = scenario.generator.bounds
    region = given.double_support
    if region is None:
        # In MuJoCo the sole box around the support centre: the hull's extra room in the current
        # double support let the 0.2 m/s sideways push at mid-swing slide the stance sole 6.7 mm
        # (4.6 mm with the box; docs/physics.md).
        region = "box" if scenario.plant == "mujoco" else "hull"
    bounds = dataclasses.replace(given, zmp_x=(x0, x1), zmp_y=(y0, y1), double_support=region)
    pushes = tuple(
        dataclasses.replace(d, mass=robot.mass) if isinstance(d, Force) else d for d in scenario.disturbances
    )
    gait: dict[str, Any] = {}
    if robot.step_width is not None:
        gait["walk"] = dataclasses.replace(scenario.walk, step_width=robot.step_width)
        if scenario.velocity is not None:
            gait["velocity"] = dataclasses.replace(scenario.velocity, step_width=robot.step_width)
    return scenario.replace(
        **gait,
        bounds=bounds,
        com_height=robot.nominal_com_height,
        disturbances=pushes,
        reach=LegReach.of_robot(robot),
    )


def swing_profile(robot: RobotDescription | None) -> SwingProfile:
    """The logged swing's profile: the robot's sole polygon (the default sole without a robot)."""
    return SwingProfile() if robot is None else SwingProfile(sole=robot.sole_polygon)
