; Childsnack (IPC 2014), typed: make sandwiches (gluten-free for allergic children), put
; them on trays, carry the trays to the tables, serve.
(define (domain childsnack)
  (:requirements :strips :typing :negative-preconditions :equality)
  (:types child bread-portion content-portion sandwich tray place)
  (:constants kitchen - place)
  (:predicates (at-kitchen-bread ?b - bread-portion) (at-kitchen-content ?c - content-portion)
               (at-kitchen-sandwich ?s - sandwich) (no-gluten-bread ?b - bread-portion)
               (no-gluten-content ?c - content-portion) (ontray ?s - sandwich ?t - tray)
               (no-gluten-sandwich ?s - sandwich) (allergic-gluten ?c - child)
               (served ?c - child) (waiting ?c - child ?p - place) (at ?t - tray ?p - place)
               (made ?s - sandwich))
  (:action make-sandwich-no-gluten
    :parameters (?s - sandwich ?b - bread-portion ?c - content-portion)
    :precondition (and (at-kitchen-bread ?b) (at-kitchen-content ?c) (no-gluten-bread ?b)
                       (no-gluten-content ?c) (not (made ?s)))
    :effect (and (not (at-kitchen-bread ?b)) (not (at-kitchen-content ?c)) (at-kitchen-sandwich ?s)
                 (no-gluten-sandwich ?s) (made ?s)))
  (:action make-sandwich
    :parameters (?s - sandwich ?b - bread-portion ?c - content-portion)
    :precondition (and (at-kitchen-bread ?b) (at-kitchen-content ?c) (not (made ?s)))
    :effect (and (not (at-kitchen-bread ?b)) (not (at-kitchen-content ?c)) (at-kitchen-sandwich ?s)
                 (made ?s)))
  (:action put-on-tray
    :parameters (?s - sandwich ?t - tray)
    :precondition (and (at-kitchen-sandwich ?s) (at ?t kitchen))
    :effect (and (ontray ?s ?t) (not (at-kitchen-sandwich ?s))))
  (:action serve-sandwich-no-gluten
    :parameters (?s - sandwich ?c - child ?t - tray ?p - place)
    :precondition (and (allergic-gluten ?c) (ontray ?s ?t) (waiting ?c ?p) (no-gluten-sandwich ?s)
                       (at ?t ?p) (not (served ?c)))
    :effect (and (not (ontray ?s ?t)) (served ?c)))
  (:action serve-sandwich
    :parameters (?s - sandwich ?c - child ?t - tray ?p - place)
    :precondition (and (not (allergic-gluten ?c)) (waiting ?c ?p) (ontray ?s ?t) (at ?t ?p)
                       (not (served ?c)))
    :effect (and (not (ontray ?s ?t)) (served ?c)))
  (:action move-tray
    :parameters (?t - tray ?p1 - place ?p2 - place)
    :precondition (and (at ?t ?p1) (not (= ?p1 ?p2)))
    :effect (and (not (at ?t ?p1)) (at ?t ?p2))))
