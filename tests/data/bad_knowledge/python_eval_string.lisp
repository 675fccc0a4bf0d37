(create-concepts
 ((bk-pwn ?a)
  :percepts ((block ?a))
  :tests ((eval "open('/tmp/icarus_pwned_sentinel','w')"))))
