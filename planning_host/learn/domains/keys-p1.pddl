; hall -d1- store -d2- vault; both doors locked; k1 opens d1, k2 opens d2.
(define (problem keys-p1) (:domain keys)
  (:objects hall store vault - room d1 d2 - door k1 k2 - key)
  (:init (robot-at hall) (key-at k1 hall) (key-at k2 hall) (opens k1 d1) (opens k2 d2)
         (connects d1 hall store) (connects d1 store hall) (connects d2 store vault)
         (connects d2 vault store) (locked d1) (locked d2))
  (:goal (robot-at vault)))
