;; a clause whose closing parenthesis is missing
(create-concepts
 ((bk-on ?a ?b)
  :percepts ((block ?a) (block ?b)))
