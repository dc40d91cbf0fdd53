; A 3x2 grid, the robot starting in the middle.
(define (problem visitall-p2) (:domain visitall)
  (:objects a0 a1 a2 b0 b1 b2 - place)
  (:init (at-robot a1) (visited a1)
         (connected a0 a1) (connected a1 a0) (connected a1 a2) (connected a2 a1)
         (connected b0 b1) (connected b1 b0) (connected b1 b2) (connected b2 b1)
         (connected a0 b0) (connected b0 a0) (connected a1 b1) (connected b1 a1)
         (connected a2 b2) (connected b2 a2))
  (:goal (and (visited a0) (visited a1) (visited a2) (visited b0) (visited b1) (visited b2))))
