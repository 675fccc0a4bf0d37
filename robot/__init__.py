"""The simulated humanoid: PAL Talos in MuJoCo, arm IK with pink, the ICARUS Environment.

Entry point: :class:`robot.world.MujocoWorld` (with :class:`robot.world.MujocoConfig`).
This is the only package that imports mujoco, pinocchio and pink.
"""

if __name__ == "__main__":  # a library module, not a script
    raise SystemExit(f"error: {__file__} is a library module, not a script; "
                     "the commands: icarus, icarus-run, icarus-replay, icarus-compare")

# First: imports mujoco with its GL backend deferred to the first render (see robot.render), so
# no robot module needs an OpenGL library and a MUJOCO_GL naming a missing one harms no run.
from . import render as _render  # noqa: F401, E402
