(create-concepts
 ((bk-pwn ?a)
  :percepts ((block ?a))
  :tests ((__import__ "os"))))
