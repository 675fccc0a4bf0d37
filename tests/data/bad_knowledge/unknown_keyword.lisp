(create-concepts
 ((bk-red ?a)
  :percepts ((block ?a colour ?c))
  :colour ((eq ?c 'red))))
