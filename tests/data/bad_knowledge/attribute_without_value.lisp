(create-concepts
 ((bk-v ?a)
  :percepts ((block ?a x))))
