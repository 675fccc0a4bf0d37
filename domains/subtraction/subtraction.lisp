;;;; Multi-column subtraction (domains/subtraction), Stanford ICARUS dialect.
;;;; Percepts (domains/subtraction/world.py), one per column, pos 0 the rightmost:
;;;;   (column NAME pos P top T bottom B result R crossed X ten Y)
;;;;   T, B: digits (T may reach 19 after a ten is added); R: the digit written, or nil;
;;;;   X: t once the top digit was crossed out and decremented; Y: t once ten was added.
;;;; Actions: (*write COL DIGIT), (*decrement COL), (*add-ten COL).
;;;; The borrow skills are in borrow.lisp: without them the problem solver borrows by
;;;; decomposing (borrowed ?left ?right) and learns the skill.

(create-concepts
 ((column ?col)
  :percepts ((column ?col)))

 ;; ?left is the column just left of ?right
 ((left-of ?left ?right)
  :percepts ((column ?left pos ?pl)
             (column ?right pos ?pr))
  :tests ((= ?pl (+ ?pr 1))))

 ((processed ?col)
  :percepts ((column ?col result ?r))
  :tests ((not (null ?r))))

 ((unprocessed ?col)
  :percepts ((column ?col result nil)))

 ;; the bottom digit can be taken from the top digit as it stands
 ((top-enough ?col)
  :percepts ((column ?col top ?t bottom ?b))
  :tests ((>= ?t ?b)))

 ((top-short ?col)
  :percepts ((column ?col top ?t bottom ?b))
  :tests ((< ?t ?b)))

 ((top-positive ?col)
  :percepts ((column ?col top ?t))
  :tests ((> ?t 0)))

 ((top-zero ?col)
  :percepts ((column ?col top ?t))
  :tests ((= ?t 0)))

 ((decremented ?col)
  :percepts ((column ?col crossed t)))

 ((added-ten ?col)
  :percepts ((column ?col ten t)))

 ;; ten borrowed from ?left into ?right
 ((borrowed ?left ?right)
  :relations ((left-of ?left ?right)
              (decremented ?left)
              (added-ten ?right)))

 ;; some column right of ?col is still unprocessed
 ((unprocessed-right-of ?col)
  :percepts ((column ?col pos ?p)
             (column ?other pos ?q))
  :tests ((< ?q ?p))
  :relations ((unprocessed ?other)))

 ((rightmost-unprocessed ?col)
  :percepts ((column ?col))
  :relations ((unprocessed ?col)
              (not (unprocessed-right-of ?col))))

 ((all-processed)
  :relations ((not (unprocessed ?col)))))

(create-skills
 ;; right to left: the rightmost unprocessed column, then the rest
 ((all-processed)
  :percepts ((column ?col))
  :start ((rightmost-unprocessed ?col))
  :subgoals ((processed ?col)
             (all-processed)))

 ;; write the difference of a column whose top digit is large enough
 ((processed ?col)
  :percepts ((column ?col top ?t bottom ?b))
  :start ((top-enough ?col))
  :actions ((*write ?col (- ?t ?b))))

 ;; a top digit too small: borrow from the next column left, then write
 ((processed ?col)
  :percepts ((column ?col)
             (column ?left))
  :start ((top-short ?col)
          (left-of ?left ?col))
  :subgoals ((borrowed ?left ?col)
             (processed ?col)))

 ;; a zero cannot lend: it borrows first
 ((top-positive ?col)
  :percepts ((column ?col)
             (column ?left))
  :start ((top-zero ?col)
          (left-of ?left ?col))
  :subgoals ((borrowed ?left ?col)))

 ((decremented ?col)
  :percepts ((column ?col))
  :start ((top-positive ?col))
  :actions ((*decrement ?col)))

 ;; ten is added only for the one crossed out just left of it
 ((added-ten ?col)
  :percepts ((column ?col)
             (column ?left))
  :start ((unprocessed ?col)
          (left-of ?left ?col)
          (decremented ?left))
  :actions ((*add-ten ?col))))

(create-goals (all-processed))
