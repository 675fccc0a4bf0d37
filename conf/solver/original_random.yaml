# "original, grounded at random": the published solver with the goal's variables bound up
# front to blocks in a shuffled order seeded by the run's `seed` (those out of reach last).
variant: original
grounding: random
depth_limit: 12
