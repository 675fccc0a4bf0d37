;;;; Blocks stacking (domains/stacking) in the ICARUS v3.1 dialect: the same world as
;;;; stacking.lisp (Stanford dialect), written as operators with conditions and effects.
;;;; Percepts (domains/stacking/world.py):
;;;;   (block NAME on SUPPORT)  SUPPORT: a block, the table or the hand holding it
;;;;   (table NAME)             (hand NAME status S)  S: empty or the held block
;;;; Actions: (*pickup B), (*unstack B FROM), (*stack B TO), (*putdown B).
;;;; The problem is the Sussman anomaly: a on b on c, from c on a with a and b on the
;;;; table. No skill achieves it as a whole: the problem solver chains through the
;;;; operators' effects, and a goal that the other one undid is worked on again. Skills
;;;; are retrieved in file order among those equally close to applicable: an empty hand is
;;;; sought by putting down before stacking (stacking the held block back where it came
;;;; from would undo the clear block it was lifted for).

(create-concepts
 ((on ?upper ?lower)
  :percepts ((block ?upper on ?lower)
             (block ?lower)))

 ((on-table ?block ?table)
  :percepts ((block ?block on ?table)
             (table ?table)))

 ((holding ?block)
  :percepts ((hand ?hand status ?block)
             (block ?block)))

 ((hand-empty ?hand)
  :percepts ((hand ?hand status empty)))

 ;; no block rests on ?block
 ((clear ?block)
  :percepts ((block ?block))
  :relations ((not (on ?other ?block))))

 ;; something rests on ?block
 ((covered ?block)
  :percepts ((block ?block))
  :relations ((on ?other ?block))))

(create-skills
 ;; take a clear block from the table into the empty hand
 ((pickup ?block ?table)
  :percepts ((block ?block) (table ?table) (hand ?hand))
  :conditions ((on-table ?block ?table)
               (clear ?block)
               (hand-empty ?hand))
  :effects ((holding ?block)
            (not (on-table ?block ?table))
            (not (hand-empty ?hand)))
  :action (*pickup ?block))

 ;; take a clear block off the block beneath it
 ((unstack ?block ?from)
  :percepts ((block ?block) (block ?from) (hand ?hand))
  :conditions ((on ?block ?from)
               (clear ?block)
               (hand-empty ?hand))
  :effects ((holding ?block)
            (not (on ?block ?from))
            (not (hand-empty ?hand)))
  :action (*unstack ?block ?from))

 ;; set the held block on the table
 ((putdown ?block ?table)
  :percepts ((block ?block) (table ?table) (hand ?hand))
  :conditions ((holding ?block))
  :effects ((on-table ?block ?table)
            (hand-empty ?hand)
            (not (holding ?block)))
  :action (*putdown ?block))

 ;; set the held block on a clear one
 ((stack ?block ?to)
  :percepts ((block ?block) (block ?to) (hand ?hand))
  :tests ((neq ?block ?to))
  :conditions ((holding ?block)
               (clear ?to))
  :effects ((on ?block ?to)
            (hand-empty ?hand)
            (not (holding ?block)))
  :action (*stack ?block ?to))

 ;; uncover a block: lift what rests on it and set that on the table
 ((uncover ?block ?upper ?table)
  :percepts ((block ?block) (block ?upper) (table ?table))
  :conditions ((on ?upper ?block)
               (clear ?upper))
  :effects ((clear ?block))
  :subskills ((unstack ?upper ?block)
              (putdown ?upper ?table))))

(create-problems
 ((on a b) (on b c)))
