;; a test that tries to call Python's __import__
(create-concepts
 ((bk-pwn ?a)
  :percepts ((block ?a))
  :tests ((__import__ 'os))))
