# "optimal": fewest moves over the placements of the letter (icarus/optimal.py), the
# reference of the optimality gap. Grounding up front would remove that choice: refused.
variant: optimal
grounding: none   # only none with this variant
depth_limit: 12
