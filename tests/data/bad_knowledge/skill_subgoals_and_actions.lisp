(create-concepts ((bk-sa ?a) :percepts ((block ?a))))
(create-skills
 ((bk-sa ?a)
  :percepts ((block ?a))
  :subgoals ((bk-sa ?a))
  :actions ((*grasp ?a))))
