# "extended": the paper's Section III-B, the solver chooses the goal's bindings itself
# (icarus/bindings.py). Grounding up front would remove that choice: refused.
variant: extended
grounding: none   # only none with this variant
depth_limit: 12
