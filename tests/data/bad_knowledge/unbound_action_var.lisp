(create-concepts ((bk-here ?a) :percepts ((block ?a))))
(create-skills
 ((bk-here ?a)
  :percepts ((block ?a x ?x))
  :actions ((*move ?a ?x ?z))))
