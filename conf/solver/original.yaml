# "original": the published solver; goal variables are constants, so an underspecified goal
# (letter-t ?b1 ...) is unsatisfiable (icarus/solver.py). Grounded baselines:
# original_grounded (by name), original_random (seeded by `seed`).
variant: original
grounding: none   # none | name | random; name/random only with variant original
depth_limit: 12
