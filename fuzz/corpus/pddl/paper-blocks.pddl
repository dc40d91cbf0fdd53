; PAPER.md §3.2: the blocks world of the paper's learning experiment in PDDL. The robot's
; primitives liftup(X) and release(Y) are two actions each here, because STRIPS needs
; the place or block X leaves (or Y is) as a parameter; clear, free and arm-empty are
; the encoding's bookkeeping for "nothing on it" and "the arm holds nothing".
; `planning_host learn --goal "puton(B D)"` on this domain and fig4.pddl prints the
; paper's Fig. 4 trace exactly as the built-in world does.
(define (domain paper-blocks)
  (:requirements :strips :typing :negative-preconditions :equality)
  (:types block place)
  (:predicates (at ?x - block ?p - place) (on ?x - block ?y - block) (holding ?x - block)
               (clear ?x - block) (free ?p - place) (arm-empty))
  (:action liftup-from-place
    :parameters (?x - block ?p - place)
    :precondition (and (at ?x ?p) (clear ?x) (arm-empty))
    :effect (and (not (at ?x ?p)) (not (arm-empty)) (holding ?x) (free ?p)))
  (:action liftup-from-block
    :parameters (?x - block ?y - block)
    :precondition (and (on ?x ?y) (clear ?x) (arm-empty))
    :effect (and (not (on ?x ?y)) (not (arm-empty)) (holding ?x) (clear ?y)))
  (:action release-on-place
    :parameters (?x - block ?p - place)
    :precondition (and (holding ?x) (free ?p))
    :effect (and (not (holding ?x)) (not (free ?p)) (at ?x ?p) (arm-empty)))
  (:action release-on-block
    :parameters (?x - block ?y - block)
    :precondition (and (holding ?x) (clear ?y) (not (= ?x ?y)))
    :effect (and (not (holding ?x)) (not (clear ?y)) (on ?x ?y) (arm-empty))))
