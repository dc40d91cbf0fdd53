(define (problem workshop-p1) (:domain workshop)
  (:objects lathe mill - machine p1 p2 - part)
  (:init (at p1 lathe) (at p2 mill))
  (:goal (and (done p1) (done p2))))
