"""Walking in physics: the generator in closed loop with a robot in MuJoCo (the ``physics`` extra).

:mod:`~vhwalkgen.physics.settings` (the scenario's ``[physics]`` table, read without MuJoCo),
:mod:`~vhwalkgen.physics.model` (the robot's MuJoCo model from its URDF),
:mod:`~vhwalkgen.physics.terrain` (the terrain as MuJoCo geometry),
:mod:`~vhwalkgen.physics.control` (the whole-body controller),
:mod:`~vhwalkgen.physics.run` (the closed loop and its log),
:mod:`~vhwalkgen.physics.verdict` (the physical checks) and
:mod:`~vhwalkgen.physics.figure` (``fig_physics.png``). See docs/physics.md.
"""
