;;;; Small letters for the binding tests (tests/test_binding_world.py): an L of 3, T of 4 and 5.
(create-concepts
 ((letter-l3 ?b1 ?b2 ?b3)
  :percepts ((block ?b1) (block ?b2) (block ?b3))
  :relations ((next-on-y-axis ?b1 ?b2) (next-on-x-axis ?b3 ?b2)))
 ((letter-t4 ?b1 ?b2 ?b3 ?b4)
  :percepts ((block ?b1) (block ?b2) (block ?b3) (block ?b4))
  :relations ((next-on-x-axis ?b1 ?b2) (next-on-x-axis ?b2 ?b3) (next-on-y-axis ?b2 ?b4)))
 ((letter-t5 ?b1 ?b2 ?b3 ?b4 ?b5)
  :percepts ((block ?b1) (block ?b2) (block ?b3) (block ?b4) (block ?b5))
  :relations ((next-on-x-axis ?b1 ?b2) (next-on-x-axis ?b2 ?b3) (next-on-y-axis ?b2 ?b4)
              (next-on-y-axis ?b4 ?b5))))
