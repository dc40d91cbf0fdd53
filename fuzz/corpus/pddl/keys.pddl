; Keys and doors: a door opens only while its key is held (a positive precondition).
(define (domain keys)
  (:requirements :strips :typing :negative-preconditions)
  (:types room door key)
  (:predicates (robot-at ?r - room) (key-at ?k - key ?r - room) (holding ?k - key)
               (opens ?k - key ?d - door) (connects ?d - door ?from - room ?to - room)
               (locked ?d - door))
  (:action pick
    :parameters (?k - key ?r - room)
    :precondition (and (robot-at ?r) (key-at ?k ?r))
    :effect (and (holding ?k) (not (key-at ?k ?r))))
  (:action drop
    :parameters (?k - key ?r - room)
    :precondition (and (robot-at ?r) (holding ?k))
    :effect (and (key-at ?k ?r) (not (holding ?k))))
  (:action unlock
    :parameters (?d - door ?k - key ?r - room ?to - room)
    :precondition (and (robot-at ?r) (connects ?d ?r ?to) (holding ?k) (opens ?k ?d) (locked ?d))
    :effect (not (locked ?d)))
  (:action go
    :parameters (?d - door ?from - room ?to - room)
    :precondition (and (robot-at ?from) (connects ?d ?from ?to) (not (locked ?d)))
    :effect (and (robot-at ?to) (not (robot-at ?from)))))
