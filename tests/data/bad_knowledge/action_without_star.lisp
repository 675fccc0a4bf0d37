(create-concepts ((bk-w ?a) :percepts ((block ?a))))
(create-skills
 ((bk-w ?a)
  :percepts ((block ?a))
  :actions ((grasp ?a))))
