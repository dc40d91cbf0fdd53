; Towers of Hanoi (the classic STRIPS encoding), typed: pegs and discs are places a disc
; can be on; (smaller ?x ?d): disc ?d may stand on ?x.
(define (domain hanoi)
  (:requirements :strips :typing :equality)
  (:types disc peg - place)
  (:predicates (on ?d - disc ?x - place) (clear ?x - place) (smaller ?x - place ?d - disc))
  (:action move
    :parameters (?d - disc ?from - place ?to - place)
    :precondition (and (smaller ?to ?d) (on ?d ?from) (clear ?d) (clear ?to) (not (= ?from ?to)))
    :effect (and (clear ?from) (on ?d ?to) (not (on ?d ?from)) (not (clear ?to)))))
