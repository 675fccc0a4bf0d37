(create-concepts
 ((bk-far ?a)
  :percepts ((block ?a x ?x))
  :tests ((> (sqrt ?x) 1))))
