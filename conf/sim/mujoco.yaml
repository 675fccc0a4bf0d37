# Talos humanoid in MuJoCo (robot.world.MujocoWorld). Every other key is a field of
# robot.world.MujocoConfig (the schema is derived from it; its defaults apply when unset), e.g.
#   sim.grasp=friction            hold blocks by the fingers' friction (default: weld)
#   sim.scene.collisions=true     robot collision hulls touch table and blocks (default: off)
# (docs/robot.md: figures for each).
kind: mujoco
