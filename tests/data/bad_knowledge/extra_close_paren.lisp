(create-concepts
 ((bk-one ?a) :percepts ((block ?a))))
)
