(create-concepts ((bk-x ?a) :percepts ((block ?a))))
(create-skills
 ((bk-x ?a)
  :percepts ((block ?a))
  :actions ((*grasp (__class__ ?a)))))
