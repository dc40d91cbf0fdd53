(define (problem ferry-p2) (:domain ferry)
  (:objects c1 c2 c3 - car l1 l2 l3 - location)
  (:init (at-ferry l2) (empty-ferry) (at c1 l1) (at c2 l1) (at c3 l3))
  (:goal (and (at c1 l3) (at c2 l2) (at c3 l1))))
