# Talos humanoid in MuJoCo (robot.world.MujocoWorld). Every other key is a field of
# robot.world.MujocoConfig (the schema is derived from it; its defaults apply when unset), e.g.
#   sim.grasp=weld                hold a grasped block with a weld (default: friction, the
#                                 fingers' grip)
#   sim.scene.collisions=false    with sim.grasp=weld: the robot passes through table and
#                                 blocks (default: its collision hulls touch them)
#   sim.scene.sleep=false         simulate blocks at rest too (default: MuJoCo's sleeping;
#                                 the same moves, a third less physics time)
# (docs/robot.md: figures for each).
kind: mujoco
