# @package _global_
# Tower of Hanoi (domains/hanoi, ICARUS v3.1 dialect): every disk from pega to pegc.
#   python experiments/run.py domain=hanoi domain.disks=4
domain:
  name: hanoi
  knowledge: [hanoi.lisp]  # in domains/hanoi/ unless absolute
  disks: 3
  pegs: 3
goal: "(all-on pegc)"
