; Two discs (d1 the smaller) on peg1.
(define (problem hanoi-p1) (:domain hanoi)
  (:objects peg1 peg2 peg3 - peg d1 d2 - disc)
  (:init (smaller peg1 d1) (smaller peg2 d1) (smaller peg3 d1) (smaller peg1 d2) (smaller peg2 d2)
         (smaller peg3 d2) (smaller d2 d1)
         (on d2 peg1) (on d1 d2) (clear d1) (clear peg2) (clear peg3))
  (:goal (and (on d2 peg3) (on d1 d2))))
