; Two children at one table, one of them allergic.
(define (problem childsnack-p1) (:domain childsnack)
  (:objects ch1 ch2 - child br1 br2 - bread-portion co1 co2 - content-portion s1 s2 - sandwich
            tr1 - tray table1 - place)
  (:init (at tr1 kitchen) (at-kitchen-bread br1) (at-kitchen-bread br2) (at-kitchen-content co1)
         (at-kitchen-content co2) (no-gluten-bread br1) (no-gluten-content co1)
         (allergic-gluten ch1) (waiting ch1 table1) (waiting ch2 table1))
  (:goal (and (served ch1) (served ch2))))
