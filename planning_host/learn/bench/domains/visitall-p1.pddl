; A 2x2 grid.
(define (problem visitall-p1) (:domain visitall)
  (:objects x0y0 x1y0 x0y1 x1y1 - place)
  (:init (at-robot x0y0) (visited x0y0)
         (connected x0y0 x1y0) (connected x1y0 x0y0) (connected x0y0 x0y1) (connected x0y1 x0y0)
         (connected x1y0 x1y1) (connected x1y1 x1y0) (connected x0y1 x1y1) (connected x1y1 x0y1))
  (:goal (and (visited x0y0) (visited x1y0) (visited x0y1) (visited x1y1))))
