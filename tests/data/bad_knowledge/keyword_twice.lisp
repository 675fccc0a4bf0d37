(create-concepts
 ((bk-k ?a)
  :percepts ((block ?a))
  :percepts ((block ?a))))
