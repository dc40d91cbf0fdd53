; Two cities, each with an airport and a post office; one package flies across.
(define (problem logistics-p1) (:domain logistics)
  (:objects c1 c2 - city ap1 ap2 - airport po1 po2 - location t1 t2 - truck pl - airplane pk1 - package)
  (:init (in-city ap1 c1) (in-city po1 c1) (in-city ap2 c2) (in-city po2 c2)
         (at t1 po1) (at t2 ap2) (at pl ap1) (at pk1 po1))
  (:goal (at pk1 po2)))
