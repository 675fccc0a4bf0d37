(create-goals
 (bk-undefined ?x ?y))
