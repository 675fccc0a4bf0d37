# Talos humanoid in MuJoCo (robot.world.MujocoWorld). Every other key is a field of
# robot.world.MujocoConfig (the schema is derived from it; its defaults apply when unset), e.g.
#   sim.grasp=friction            hold blocks by the fingers' friction (default: weld)
#   sim.scene.collisions=false    the robot passes through table and blocks (default: its
#                                 collision hulls touch them)
# (docs/robot.md: figures for each).
kind: mujoco
