; Workshop: a part is processed only where it is, on a powered machine, and only once —
; one hidden precondition that is a conjunction of three literals.
(define (domain workshop)
  (:requirements :strips :typing :negative-preconditions :equality)
  (:types part machine)
  (:predicates (at ?p - part ?m - machine) (powered ?m - machine) (done ?p - part))
  (:action switch-on
    :parameters (?m - machine)
    :precondition (not (powered ?m))
    :effect (powered ?m))
  (:action switch-off
    :parameters (?m - machine)
    :precondition (powered ?m)
    :effect (not (powered ?m)))
  (:action carry
    :parameters (?p - part ?from - machine ?to - machine)
    :precondition (and (at ?p ?from) (not (= ?from ?to)))
    :effect (and (at ?p ?to) (not (at ?p ?from))))
  (:action process
    :parameters (?p - part ?m - machine)
    :precondition (and (at ?p ?m) (powered ?m) (not (done ?p)))
    :effect (done ?p)))

;;problem
(define (problem workshop-p1) (:domain workshop)
  (:objects lathe mill - machine p1 p2 - part)
  (:init (at p1 lathe) (at p2 mill))
  (:goal (and (done p1) (done p2))))
