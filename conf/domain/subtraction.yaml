# @package _global_
# Multi-column subtraction with borrowing (domains/subtraction, Stanford dialect):
#   python experiments/run.py domain=subtraction domain.top=1000 domain.bottom=1
# Without the borrow skills the solver borrows by problem solving (and learns them):
#   domain.knowledge=[subtraction.lisp]
domain:
  name: subtraction
  knowledge: [subtraction.lisp, borrow.lisp]  # in domains/subtraction/ unless absolute
  top: 52
  bottom: 17
goal: "(all-processed)"
