;;; SELECT (§2.1, phase 1): choose the goals that should now bring the robot or the world
;;; to their desired state. A goal is selected when its planned start has come, less the
;;; lead time, and the goal planned before it has been selected; positional goals may be
;;; selected while the robot is still busy, so that COMMIT finds them expanded.

(defmodule SELECT (import MAIN ?ALL))

(defrule SELECT::start-has-come
   ?goal <- (goal (id ?id) (status formulated) (after ?before) (start ?start))
   (not (goal (id ?before) (status formulated)))
   (clock (t ?t&:(>= ?t (- ?start ?*lead-time*))))
   =>
   (modify ?goal (status selected)))

(defrule SELECT::held-back-by-order
   (logical
      (goal (id ?id) (status formulated) (after ?before))
      (goal (id ?before) (status formulated)))
   =>
   (assert (hold-back (goal ?id) (context SELECT)
                      (condition (str-cat "queued after " ?before)))))

(defrule SELECT::held-back-by-time
   (logical
      (goal (id ?id) (status formulated) (after ?before) (start ?start))
      (not (goal (id ?before) (status formulated))))
   (not (hold-back (goal ?id) (context SELECT)))
   (clock (t ?t&:(< ?t (- ?start ?*lead-time*))))
   =>
   (assert (hold-back (goal ?id) (context SELECT)
                      (condition (str-cat "waiting for "
                                          (ronde-time (- ?start ?*lead-time*)))))))
