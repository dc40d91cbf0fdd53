(define (problem gripper-p2) (:domain gripper)
  (:objects rooma roomb roomc - room b1 b2 b3 - ball left right - gripper)
  (:init (at-robby roomb) (free left) (free right) (at b1 rooma) (at b2 roomb) (at b3 roomc))
  (:goal (and (at b1 roomc) (at b2 rooma) (at b3 roomb))))
