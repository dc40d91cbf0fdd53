(define (problem gripper-p1) (:domain gripper)
  (:objects rooma roomb - room b1 b2 - ball left right - gripper)
  (:init (at-robby rooma) (free left) (free right) (at b1 rooma) (at b2 rooma))
  (:goal (and (at b1 roomb) (at b2 roomb))))
