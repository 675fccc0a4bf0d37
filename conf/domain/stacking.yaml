# @package _global_
# Blocks stacking with one hand (domains/stacking, Stanford dialect); towers bottom first:
#   python experiments/run.py domain=stacking domain.stacks='c a; b' goal='((on a b) (on b c))'
domain:
  name: stacking
  knowledge: [stacking.lisp]  # in domains/stacking/ unless absolute
  stacks: "a c; b"  # the Sussman anomaly: c on a; a and b on the table
goal: "((on a b) (on b c))"
