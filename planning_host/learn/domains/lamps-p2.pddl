; A corridor hall - cellar - store - attic; a spare bulb lies in the hall (no store: it
; cannot be taken there), the lamps are in the attic and the cellar, both switched on.
(define (problem lamps-p2) (:domain lamps)
  (:objects hall cellar store attic - room la lc - lamp b1 b2 b3 - bulb)
  (:init (robot-at hall) (store store)
         (connected hall cellar) (connected cellar hall) (connected cellar store)
         (connected store cellar) (connected store attic) (connected attic store)
         (bulb-at b1 hall) (bulb-at b2 store) (bulb-at b3 store)
         (lamp-in la attic) (lamp-in lc cellar) (switch-on attic) (switch-on cellar))
  (:goal (and (fitted la) (fitted lc) (switch-on attic) (switch-on cellar))))
