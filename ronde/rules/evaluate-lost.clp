;;; EVALUATE: a robot perception reports lost (a kidnap it could not relocalize from, the
;;; "lost" percept): its estimate is no guide to where it is, so no task can be carried out
;;; or judged done. Every goal not over fails with the reason LOST: those not dispatched
;;; at once, the running behaviours stopped by Python (a route stopped so is no blocked
;;; route to try again), a watch by its outcome.

(defglobal EVALUATE ?*lost* = "robot lost: kidnap not recovered")

(defrule EVALUATE::lost-ends-the-goals-to-come
   (percept (kind lost))
   ?goal <- (goal (status formulated|selected|expanded|committed))
   =>
   (modify ?goal (status evaluated) (verdict failed) (reason ?*lost*)))

(defrule EVALUATE::lost-stops-the-running-behaviour
   (percept (kind lost))
   (goal (id ?id) (kind ~watch) (status dispatched))
   (not (outcome (goal ?id)))
   (not (request (kind stop) (goal ?id)))
   =>
   (assert (request (kind stop) (goal ?id) (args ?*lost*))))

(defrule EVALUATE::lost-ends-a-watch
   (percept (kind lost))
   (goal (id ?id) (kind watch) (status dispatched))
   (not (outcome (goal ?id)))
   =>
   (assert (outcome (goal ?id) (status failed) (reason ?*lost*))))

(defrule EVALUATE::lost-is-no-blocked-route
   "A route stopped because the robot is lost fails; it is not tried again."
   (declare (salience 10))
   ?goal <- (goal (id ?id) (status finished))
   ?outcome <- (outcome (goal ?id) (status failed) (reason ?reason&:(eq ?reason ?*lost*)))
   =>
   (retract ?outcome)
   (modify ?goal (status evaluated) (verdict failed) (reason ?reason)))
