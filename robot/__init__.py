"""The simulated humanoid: PAL Talos in MuJoCo, arm IK with pink, the ICARUS Environment.

Entry point: :class:`robot.world.MujocoWorld` (with :class:`robot.world.MujocoConfig`).
This is the only package that imports mujoco, pinocchio and pink.

Importing the package imports nothing heavy: :mod:`robot.config` (the world's dataclasses)
needs no simulator, so a kinematic run never loads mujoco or pinocchio. Every module that uses
mujoco takes it from :mod:`robot.render` (``from .render import mujoco``), which imports it
with its GL backend deferred to the first render, so no robot module needs an OpenGL library
and a MUJOCO_GL naming a missing one harms no run.
"""

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback
