# The held block slips out of the gripper at the start of the carry of move `move` (and of the
# next times-1 carries); it drops near where it was picked up and the *release fails.
kind: slip
move: 1
times: 1
