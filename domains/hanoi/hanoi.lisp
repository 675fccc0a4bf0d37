;;;; The Tower of Hanoi (domains/hanoi), in the ICARUS v3.1 dialect.
;;;; Percepts (domains/hanoi/world.py):
;;;;   (peg NAME)                   pega, pegb, pegc, ...
;;;;   (disk NAME size S peg P)     a disk of size S resting on peg P (1 is the smallest)
;;;; Action: (*move DISK FROM TO), the top disk of FROM onto TO.
;;;; The problem: every disk on pegc. No skill achieves (all-on ?peg): the problem solver
;;;; decomposes it into the tower of the largest disk, which the recursive skill builds in
;;;; 2^n - 1 moves; the skill it learns from that states the decomposition.

(create-concepts
 ((on-peg ?disk ?peg)
  :percepts ((disk ?disk peg ?peg)))

 ((smaller ?small ?large)
  :percepts ((disk ?small size ?s)
             (disk ?large size ?l))
  :tests ((< ?s ?l)))

 ;; a disk whose size lies strictly between two others
 ((between ?small ?large)
  :relations ((smaller ?small ?middle)
              (smaller ?middle ?large)))

 ;; ?small is the next disk down from ?large
 ((next-smaller ?small ?large)
  :relations ((smaller ?small ?large)
              (not (between ?small ?large))))

 ((smallest ?disk)
  :percepts ((disk ?disk))
  :relations ((not (smaller ?other ?disk))))

 ((largest ?disk)
  :percepts ((disk ?disk))
  :relations ((not (smaller ?disk ?other))))

 ;; a disk smaller than ?disk sits on ?peg: ?disk may not leave or land on ?peg
 ((blocked ?disk ?peg)
  :percepts ((peg ?peg))
  :relations ((smaller ?small ?disk)
              (on-peg ?small ?peg)))

 ;; a disk smaller than ?disk is not on ?peg
 ((stray ?disk ?peg)
  :percepts ((peg ?peg))
  :relations ((smaller ?small ?disk)
              (not (on-peg ?small ?peg))))

 ;; ?disk and every smaller disk on ?peg
 ((tower ?disk ?peg)
  :percepts ((peg ?peg))
  :relations ((on-peg ?disk ?peg)
              (not (stray ?disk ?peg))))

 ;; three different pegs
 ((spare ?spare ?from ?to)
  :percepts ((peg ?spare) (peg ?from) (peg ?to))
  :tests ((neq ?spare ?from) (neq ?spare ?to) (neq ?from ?to)))

 ;; every disk on ?peg
 ((all-on ?peg)
  :percepts ((peg ?peg) (disk ?disk))
  :relations ((largest ?disk)
              (tower ?disk ?peg))))

(create-skills
 ;; one move: ?disk has nothing smaller on it, nor on the peg it goes to
 ((move ?disk ?from ?to)
  :percepts ((disk ?disk) (peg ?to))
  :tests ((neq ?from ?to))
  :conditions ((on-peg ?disk ?from)
               (not (blocked ?disk ?from))
               (not (blocked ?disk ?to)))
  :effects ((on-peg ?disk ?to)
            (not (on-peg ?disk ?from)))
  :action (*move ?disk ?from ?to))

 ;; the tower of the smallest disk is the disk alone
 ((move-tower ?disk ?from ?to ?spare)
  :conditions ((smallest ?disk)
               (on-peg ?disk ?from)
               (spare ?spare ?from ?to))
  :effects ((tower ?disk ?to))
  :subskills ((move ?disk ?from ?to)))

 ;; the tower of ?disk: the tower above it to the spare peg, ?disk across, the tower back
 ((move-tower ?disk ?from ?to ?spare)
  :conditions ((next-smaller ?smaller ?disk)
               (tower ?disk ?from)
               (spare ?spare ?from ?to))
  :effects ((tower ?disk ?to))
  :subskills ((move-tower ?smaller ?from ?spare ?to)
              (move ?disk ?from ?to)
              (move-tower ?smaller ?spare ?to ?from))))

(create-problems
 ((all-on pegc)))
