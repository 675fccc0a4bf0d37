(create-concepts
 ((bk-p ?a) :percepts ((block ?a)) :relations ((not (bk-q ?a))))
 ((bk-q ?a) :percepts ((block ?a)) :relations ((not (bk-p ?a)))))
