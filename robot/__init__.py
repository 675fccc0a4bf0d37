"""The simulated humanoid: PAL Talos in MuJoCo, arm IK with pink, the ICARUS Environment.

Entry point: :class:`robot.world.MujocoWorld` (with :class:`robot.world.MujocoConfig`).
This is the only package that imports mujoco, pinocchio and pink.
"""

# First: imports mujoco with its GL backend deferred to the first render (see robot.render), so
# no robot module needs an OpenGL library and a MUJOCO_GL naming a missing one harms no run.
import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from . import render as _render  # noqa: F401, E402
