# Instant, exact moves (domains.blocks.world.KinematicWorld): tests and fast sweeps.
kind: kinematic
