(create-concepts ((bk-g ?a ?b) :percepts ((block ?a) (block ?b))))
(create-goals
 (bk-g ?x))
