(create-concepts ((bk-c ?a) :percepts ((block ?a))))
#| a comment
   that never ends
