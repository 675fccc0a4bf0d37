(create-concepts
 ((bk-q ?a)
  :percepts ((block ?a s ?s))
  :tests ((eq ?s ' ))))
