(create-concepts
 ((bk-u ?a)
  :percepts ((block ?a))
  :relations ((bk-nowhere ?a))))
