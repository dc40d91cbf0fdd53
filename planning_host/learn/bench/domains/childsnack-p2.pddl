; Three children at two tables, two allergic.
(define (problem childsnack-p2) (:domain childsnack)
  (:objects ch1 ch2 ch3 - child br1 br2 br3 - bread-portion co1 co2 co3 - content-portion
            s1 s2 s3 - sandwich tr1 - tray table1 table2 - place)
  (:init (at tr1 kitchen) (at-kitchen-bread br1) (at-kitchen-bread br2) (at-kitchen-bread br3)
         (at-kitchen-content co1) (at-kitchen-content co2) (at-kitchen-content co3)
         (no-gluten-bread br1) (no-gluten-bread br3) (no-gluten-content co2) (no-gluten-content co3)
         (allergic-gluten ch1) (allergic-gluten ch3)
         (waiting ch1 table1) (waiting ch2 table2) (waiting ch3 table2))
  (:goal (and (served ch1) (served ch2) (served ch3))))
