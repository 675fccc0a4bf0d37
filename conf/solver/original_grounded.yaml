# "original, grounded by name": the published solver with the goal's variables bound up front
# to blocks in name order (those out of reach last), the baseline of the paper's comparison.
variant: original
grounding: name
depth_limit: 12
