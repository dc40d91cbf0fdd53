; A corridor c0 .. c4: the robot at c4 must push the box from c2 to c1 (from the right).
(define (problem sokoban-p2) (:domain sokoban)
  (:objects c0 c1 c2 c3 c4 - cell right left - dir)
  (:init (at-robot c4) (at-box c2)
         (adj c0 c1 right) (adj c1 c2 right) (adj c2 c3 right) (adj c3 c4 right)
         (adj c1 c0 left) (adj c2 c1 left) (adj c3 c2 left) (adj c4 c3 left))
  (:goal (at-box c1)))
