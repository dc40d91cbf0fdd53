; No plan exists: the only bulb lies in the hall, and the hall is no store room.
(define (problem lamps-noplan) (:domain lamps)
  (:objects hall kitchen - room l1 - lamp b1 - bulb)
  (:init (robot-at hall) (connected hall kitchen) (connected kitchen hall)
         (bulb-at b1 hall) (lamp-in l1 kitchen) (switch-on kitchen))
  (:goal (fitted l1)))
