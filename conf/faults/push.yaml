# After move `move` (or before cycle `at_cycle` if > 0), a block that touches another is moved
# offset_min..offset_max m in a seeded direction; the agent must notice and repair it.
kind: push
move: 1
at_cycle: 0
block: ""          # "" = a seeded choice among blocks touching another
offset_min: 0.03   # [m]
offset_max: 0.06   # [m]
