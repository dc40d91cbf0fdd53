; Lamps (issue 28): a robot fits bulbs in lamps. A bulb can be taken only in a store room,
; with nothing in the hand; a lamp can be fitted only while its room's switch is off and
; the lamp has no bulb yet. Typed, with negative preconditions and equality.
(define (domain lamps)
  (:requirements :strips :typing :negative-preconditions :equality)
  (:types room lamp bulb)
  (:predicates (robot-at ?r - room) (connected ?a - room ?b - room) (store ?r - room)
               (bulb-at ?b - bulb ?r - room) (holding ?b - bulb) (holding-bulb)
               (lamp-in ?l - lamp ?r - room) (fitted ?l - lamp) (switch-on ?r - room))
  (:action move
    :parameters (?from - room ?to - room)
    :precondition (and (robot-at ?from) (connected ?from ?to) (not (= ?from ?to)))
    :effect (and (robot-at ?to) (not (robot-at ?from))))
  (:action take-bulb
    :parameters (?b - bulb ?r - room)
    :precondition (and (robot-at ?r) (store ?r) (bulb-at ?b ?r) (not (holding-bulb)))
    :effect (and (holding ?b) (holding-bulb) (not (bulb-at ?b ?r))))
  (:action put-bulb
    :parameters (?b - bulb ?r - room)
    :precondition (and (robot-at ?r) (holding ?b))
    :effect (and (bulb-at ?b ?r) (not (holding ?b)) (not (holding-bulb))))
  (:action fit
    :parameters (?b - bulb ?l - lamp ?r - room)
    :precondition (and (robot-at ?r) (lamp-in ?l ?r) (holding ?b) (not (switch-on ?r)) (not (fitted ?l)))
    :effect (and (fitted ?l) (not (holding ?b)) (not (holding-bulb))))
  (:action switch-off
    :parameters (?r - room)
    :precondition (and (robot-at ?r) (switch-on ?r))
    :effect (not (switch-on ?r)))
  (:action switch-on
    :parameters (?r - room)
    :precondition (and (robot-at ?r) (not (switch-on ?r)))
    :effect (switch-on ?r)))
