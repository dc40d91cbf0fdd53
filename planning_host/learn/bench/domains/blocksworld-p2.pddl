(define (problem bw-p2) (:domain blocksworld)
  (:objects a b c d - block)
  (:init (on a b) (on b c) (ontable c) (ontable d) (clear a) (clear d) (handempty))
  (:goal (and (on d c) (on c a) (ontable b))))
