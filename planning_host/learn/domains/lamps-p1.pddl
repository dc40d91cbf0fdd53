; store - hall - kitchen in a row; both lamps' rooms lit; the bulbs in the store.
(define (problem lamps-p1) (:domain lamps)
  (:objects store hall kitchen - room l1 l2 - lamp b1 b2 - bulb)
  (:init (robot-at hall) (store store)
         (connected store hall) (connected hall store) (connected hall kitchen) (connected kitchen hall)
         (bulb-at b1 store) (bulb-at b2 store)
         (lamp-in l1 hall) (lamp-in l2 kitchen) (switch-on hall) (switch-on kitchen))
  (:goal (and (fitted l1) (fitted l2) (switch-on hall))))
