(create-concepts
 ((bk-vp ?a)
  :percepts ((block ?a))
  :relations ((?p ?a))))
