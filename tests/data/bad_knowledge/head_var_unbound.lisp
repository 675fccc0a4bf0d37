(create-concepts
 ((bk-h ?a ?b)
  :percepts ((block ?a))))
