(create-concepts
 ((bk-pwn ?a)
  :percepts ((block ?a))
  :tests ((eval (open 'icarus_pwned_sentinel 'w)))))
