;;;; Package delivery (domains/delivery): trucks carry packages along roads. Stanford
;;;; ICARUS dialect. Percepts (domains/delivery/world.py):
;;;;   (location NAME)              (road NAME from A to B)   one per direction
;;;;   (truck NAME at LOCATION)     (package NAME at PLACE)   PLACE: a location or a truck
;;;; Actions: (*load PACKAGE TRUCK), (*unload PACKAGE TRUCK), (*drive TRUCK FROM TO).

(create-concepts
 ((at ?package ?location)
  :percepts ((package ?package at ?location)
             (location ?location)))

 ((in ?package ?truck)
  :percepts ((package ?package at ?truck)
             (truck ?truck)))

 ((truck-at ?truck ?location)
  :percepts ((truck ?truck at ?location)
             (location ?location)))

 ((road ?from ?to)
  :percepts ((road ?road from ?from to ?to)))

 ;; a package set down at a location (not merely passing through in a truck)
 ((delivered ?package ?location)
  :percepts ((package ?package)
             (location ?location))
  :relations ((at ?package ?location)))

 ;; two packages at one location
 ((together ?package1 ?package2 ?location)
  :percepts ((package ?package1)
             (package ?package2)
             (location ?location))
  :relations ((at ?package1 ?location)
              (at ?package2 ?location))))

(create-skills
 ;; set a package down where its truck stands
 ((at ?package ?location)
  :percepts ((package ?package)
             (truck ?truck)
             (location ?location))
  :start ((in ?package ?truck)
          (truck-at ?truck ?location))
  :actions ((*unload ?package ?truck)))

 ;; load a package onto a truck at its location
 ((in ?package ?truck)
  :percepts ((package ?package)
             (truck ?truck)
             (location ?location))
  :start ((at ?package ?location)
          (truck-at ?truck ?location))
  :actions ((*load ?package ?truck)))

 ;; drive one road
 ((truck-at ?truck ?to)
  :percepts ((truck ?truck)
             (location ?from)
             (location ?to))
  :start ((truck-at ?truck ?from)
          (road ?from ?to))
  :actions ((*drive ?truck ?from ?to))))

(create-goals (at pkg1 loc3))
