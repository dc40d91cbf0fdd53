; A corridor c0 c1 c2 c3: the robot at c0 pushes the box from c1 to c3.
(define (problem sokoban-p1) (:domain sokoban)
  (:objects c0 c1 c2 c3 - cell right left - dir)
  (:init (at-robot c0) (at-box c1)
         (adj c0 c1 right) (adj c1 c2 right) (adj c2 c3 right)
         (adj c1 c0 left) (adj c2 c1 left) (adj c3 c2 left))
  (:goal (at-box c3)))
