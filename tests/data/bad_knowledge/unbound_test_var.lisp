(create-concepts
 ((bk-t ?a)
  :percepts ((block ?a x ?x))
  :tests ((> ?y 0.1))))
