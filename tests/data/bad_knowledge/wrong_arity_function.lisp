(create-concepts
 ((bk-abs ?a)
  :percepts ((block ?a x ?x))
  :tests ((abs ?x 2))))
