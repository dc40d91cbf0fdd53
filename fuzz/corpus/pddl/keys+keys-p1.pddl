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

;;problem
; hall -d1- store -d2- vault; both doors locked; k1 opens d1, k2 opens d2.
(define (problem keys-p1) (:domain keys)
  (:objects hall store vault - room d1 d2 - door k1 k2 - key)
  (:init (robot-at hall) (key-at k1 hall) (key-at k2 hall) (opens k1 d1) (opens k2 d2)
         (connects d1 hall store) (connects d1 store hall) (connects d2 store vault)
         (connects d2 vault store) (locked d1) (locked d2))
  (:goal (robot-at vault)))
