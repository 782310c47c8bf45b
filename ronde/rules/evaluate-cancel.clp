;;; EVALUATE: a user's cancel. The task's goals not yet dispatched end at once; Python ends
;;; the behaviours of those already running with a "cancelled" outcome, and what comes after
;;; a cancel that stopped the robot on a route starts where the robot is (the `resume` of
;;; evaluate-recovery.clp).

(defrule EVALUATE::cancelled
   (cancel (task ?cancelled))
   ?goal <- (goal (task ?task&:(or (eq ?cancelled nil) (eq ?cancelled ?task)))
                  (status formulated|selected|expanded|committed))
   =>
   (modify ?goal (status evaluated) (verdict failed) (reason "cancelled")))

(defrule EVALUATE::cancel-a-watch
   "A watch has no behaviour for Python to end: its cancel is its outcome."
   (cancel (task ?cancelled))
   (goal (id ?id) (kind watch) (status dispatched)
         (task ?task&:(or (eq ?cancelled nil) (eq ?cancelled ?task))))
   (not (outcome (goal ?id)))
   =>
   (assert (outcome (goal ?id) (status failed) (reason "cancelled"))))

(defrule EVALUATE::resume-after-a-cancel
   "A cancel that stopped the robot on a route: what comes after starts where it is."
   (cancel (at ?at&~nil))
   (goal (id ?id) (status evaluated) (reason "cancelled"))
   =>
   (assert (resume (after ?id) (at ?at))))
