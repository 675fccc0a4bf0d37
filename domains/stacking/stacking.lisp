;;;; Blocks stacking (domains/stacking): towers of named blocks on a table, one hand.
;;;; Stanford ICARUS dialect. Percepts (domains/stacking/world.py):
;;;;   (block NAME on SUPPORT)  SUPPORT: a block, the table or the hand holding it
;;;;   (table NAME)             (hand NAME status S)  S: empty or the held block
;;;; The goal of the Sussman anomaly: ((on a b) (on b c)) from c on a, a and b on the table.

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

 ;; nothing rests on ?block
 ((clear ?block)
  :percepts ((block ?block))
  :relations ((not (on ?any ?block))))

 ((pickupable ?block ?table)
  :relations ((on-table ?block ?table)
              (clear ?block)
              (hand-empty ?hand)))

 ((unstackable ?block ?from)
  :relations ((on ?block ?from)
              (clear ?block)
              (hand-empty ?hand)))

 ((stackable ?block ?to)
  :relations ((holding ?block)
              (clear ?to)))

 ((putdownable ?block ?table)
  :percepts ((table ?table))
  :relations ((holding ?block)))

 ;; ?top on ?middle on ?bottom
 ((tower ?top ?middle ?bottom)
  :relations ((on ?top ?middle)
              (on ?middle ?bottom))))

(create-skills
 ;; lift a clear block off the table
 ((holding ?block)
  :percepts ((block ?block)
             (table ?table))
  :start ((pickupable ?block ?table))
  :actions ((*pickup ?block)))

 ;; lift a clear block off the block it rests on
 ((holding ?block)
  :percepts ((block ?block)
             (block ?from))
  :start ((unstackable ?block ?from))
  :actions ((*unstack ?block ?from)))

 ((on ?block ?to)
  :percepts ((block ?block)
             (block ?to))
  :start ((stackable ?block ?to))
  :actions ((*stack ?block ?to)))

 ((on-table ?block ?table)
  :percepts ((block ?block)
             (table ?table))
  :start ((putdownable ?block ?table))
  :actions ((*putdown ?block)))

 ;; empty the hand: put the held block on the table
 ((hand-empty ?hand)
  :percepts ((hand ?hand)
             (block ?block)
             (table ?table))
  :start ((holding ?block))
  :subgoals ((on-table ?block ?table)))

 ;; clear a block: lift what rests on it
 ((clear ?block)
  :percepts ((block ?block)
             (block ?upper))
  :start ((on ?upper ?block))
  :subgoals ((holding ?upper))))
