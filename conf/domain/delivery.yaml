# @package _global_
# Package delivery (domains/delivery, Stanford dialect): trucks, packages, two-way roads.
#   python experiments/run.py domain=delivery goal='((at pkg1 loc3) (at pkg2 loc1))'
#   python experiments/run.py domain=delivery goal='(delivered ?p loc3)'
domain:
  name: delivery
  knowledge: [delivery.lisp]  # in domains/delivery/ unless absolute
  roads: "loc1-loc2 loc2-loc3 loc2-loc4"
  trucks: "truck1@loc1"
  packages: "pkg1@loc1 pkg2@loc4"
  capacity: 4
goal: "(at pkg1 loc3)"
