;;; COMMIT (§2.1): commit the robot to one positional goal at a time, in plan order, and
;;; not along a route known to be blocked. Watch goals run alongside.

(defmodule COMMIT (import MAIN ?ALL))

(defrule COMMIT::watch
   ?goal <- (goal (kind watch) (status expanded))
   =>
   (modify ?goal (status committed)))

(defrule COMMIT::robot-free
   ?goal <- (goal (id ?id) (kind ~watch) (status expanded) (after ?before))
   (not (goal (id ?before) (status ~evaluated)))
   (not (goal (id ~?id) (kind ~watch) (status committed|dispatched|finished)))
   (not (and (blocked (from ?a) (to ?b))
             (goal (id ?id) (places $? ?a ?b $?))))
   =>
   (modify ?goal (status committed)))

(defrule COMMIT::held-back-by-busy-robot
   (logical
      (goal (id ?id) (kind ~watch) (status expanded))
      (goal (id ?other&~?id) (kind ~watch) (status committed|dispatched|finished)))
   =>
   (assert (hold-back (goal ?id) (context COMMIT)
                      (condition (str-cat "robot busy with " ?other)))))

(defrule COMMIT::held-back-by-order
   (logical
      (goal (id ?id) (kind ~watch) (status expanded) (after ?before))
      (goal (id ?before) (status formulated|selected|expanded)))
   =>
   (assert (hold-back (goal ?id) (context COMMIT)
                      (condition (str-cat "queued after " ?before)))))

(defrule COMMIT::held-back-by-blocked-route
   (logical
      (goal (id ?id) (kind ~watch) (status expanded) (places $? ?a ?b $?))
      (blocked (from ?a) (to ?b)))
   =>
   (assert (hold-back (goal ?id) (context COMMIT)
                      (condition (str-cat "route " ?a "→" ?b " blocked")))))
