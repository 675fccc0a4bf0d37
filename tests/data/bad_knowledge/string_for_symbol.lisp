(create-concepts
 ((bk-s ?a)
  :percepts ((block "b1"))))
