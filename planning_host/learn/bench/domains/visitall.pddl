; Visitall (IPC 2011), typed: a robot must visit every cell of a grid.
(define (domain visitall)
  (:requirements :strips :typing :equality)
  (:types place)
  (:predicates (at-robot ?p - place) (visited ?p - place) (connected ?a - place ?b - place))
  (:action move
    :parameters (?from - place ?to - place)
    :precondition (and (at-robot ?from) (connected ?from ?to) (not (= ?from ?to)))
    :effect (and (at-robot ?to) (visited ?to) (not (at-robot ?from)))))
