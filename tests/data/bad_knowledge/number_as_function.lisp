(create-concepts
 ((bk-n ?a)
  :percepts ((block ?a x ?x))
  :tests ((1 ?x))))
