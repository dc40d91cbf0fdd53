; Sokoban, a lite STRIPS version (no costs, one robot): the robot moves to a free adjacent
; cell, or pushes a box one cell on in the direction it moves.
(define (domain sokoban)
  (:requirements :strips :typing :negative-preconditions :equality)
  (:types cell dir)
  (:predicates (at-robot ?c - cell) (at-box ?c - cell) (adj ?a - cell ?b - cell ?d - dir))
  (:action move
    :parameters (?from - cell ?to - cell ?d - dir)
    :precondition (and (at-robot ?from) (adj ?from ?to ?d) (not (at-box ?to)))
    :effect (and (at-robot ?to) (not (at-robot ?from))))
  (:action push
    :parameters (?r - cell ?b - cell ?to - cell ?d - dir)
    :precondition (and (at-robot ?r) (at-box ?b) (adj ?r ?b ?d) (adj ?b ?to ?d) (not (at-box ?to))
                       (not (= ?r ?to)))
    :effect (and (at-robot ?b) (not (at-robot ?r)) (at-box ?to) (not (at-box ?b)))))
