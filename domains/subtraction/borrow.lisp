;;;; The borrow skills of multi-column subtraction (domains/subtraction), Stanford dialect.
;;;; Load with subtraction.lisp. Without this file the problem solver still borrows: it
;;;; decomposes (borrowed ?left ?right) by its definition and learns a skill for it.

(create-skills
 ;; a lender with a positive top digit: cross it out and decrement, add ten on the right
 ((borrowed ?left ?right)
  :percepts ((column ?left)
             (column ?right))
  :start ((left-of ?left ?right)
          (top-positive ?left))
  :subgoals ((decremented ?left)
             (added-ten ?right)))

 ;; a zero cannot lend: make it positive first (it borrows in turn), then lend
 ((borrowed ?left ?right)
  :percepts ((column ?left)
             (column ?right))
  :start ((left-of ?left ?right)
          (top-zero ?left))
  :subgoals ((top-positive ?left)
             (borrowed ?left ?right))))
