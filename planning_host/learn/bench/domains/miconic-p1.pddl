; (above f1 f2): f2 is above f1.
(define (problem miconic-p1) (:domain miconic)
  (:objects p1 p2 - passenger f0 f1 f2 - floor)
  (:init (lift-at f0) (above f0 f1) (above f0 f2) (above f1 f2)
         (origin p1 f0) (destin p1 f2) (origin p2 f2) (destin p2 f1))
  (:goal (and (served p1) (served p2))))
