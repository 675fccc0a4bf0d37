(create-concepts
 ((bk-l ?a)
  :percepts ((block ?a x ?x))
  :tests ((lambda ?x))))
