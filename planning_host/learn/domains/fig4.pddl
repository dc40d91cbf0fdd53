; PAPER.md §3.2, Fig. 4: B on place 1 with A on it, D on place 2 with C on it; place 3 is
; free (the paper's Fig. 5). Objects and facts in the order of worlds/fig4.world.
(define (problem fig4) (:domain paper-blocks)
  (:objects b a d c - block 1 2 3 - place)
  (:init (at b 1) (on a b) (at d 2) (on c d) (clear a) (clear c) (free 3) (arm-empty))
  (:goal (and (on b d))))
