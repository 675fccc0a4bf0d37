(create-concepts
 ((bk-pair ?a ?b) :percepts ((block ?a) (block ?b)))
 ((bk-trio ?a ?b ?c)
  :percepts ((block ?c))
  :relations ((bk-pair ?a ?b ?c))))
