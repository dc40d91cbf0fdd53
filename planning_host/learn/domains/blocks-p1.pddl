; a on b, c on the table; build the tower c on b on a.
(define (problem blocks-p1) (:domain blocks)
  (:objects a b c - block)
  (:init (on a b) (ontable b) (ontable c) (clear a) (clear c) (handempty))
  (:goal (and (on c b) (on b a))))
