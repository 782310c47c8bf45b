;;; EVALUATE: obstacles perception saw across the routes (§2.4). A "route-blocked" percept
;;; (something across a route) or a "door-closed" one (a door the map says is open) names a
;;; route of the network. That route is blocked both ways as a stalled drive blocks it
;;; (evaluate-recovery.clp: its cost raised, decaying, the goals that would take it held
;;; back until block-retry), the goals planned along it are planned again, and when it lies
;;; ahead on the route the robot is driving, the robot stops short of it and the goal is
;;; tried again from where the robot stands, never touching the obstacle.

(deftemplate EVALUATE::stopping
   "The robot was told to stop the route goal `goal` short of route from-to, seen blocked."
   (slot goal (type SYMBOL))
   (slot from (type SYMBOL))
   (slot to (type SYMBOL)))

(defrule EVALUATE::route-seen-blocked
   "A route seen blocked is blocked both ways, unless it was seen so in the last seen-again
   seconds already."
   (percept (kind route-blocked|door-closed) (route ?a ?b) (t ?t))
   (not (blocked (from ?a) (to ?b) (t ?seen&:(>= ?seen (- ?t ?*seen-again*)))))
   =>
   (do-for-all-facts ((?old blocked))
      (or (and (eq ?old:from ?a) (eq ?old:to ?b)) (and (eq ?old:from ?b) (eq ?old:to ?a)))
      (retract ?old))
   (assert (blocked (from ?a) (to ?b) (t ?t) (until (+ ?t ?*block-retry*))))
   (assert (blocked (from ?b) (to ?a) (t ?t) (until (+ ?t ?*block-retry*)))))

(defrule EVALUATE::stop-short-of-a-seen-obstacle
   "The route seen blocked is ahead on the route the robot drives: stop it there."
   (percept (kind route-blocked|door-closed) (route ?a ?b))
   (goal (id ?id) (kind route) (status dispatched) (places $?places))
   (robot (leg ?c ?d))
   (test (ahead-on-route ?a ?b ?c ?d $?places))
   (not (stopping (goal ?id)))
   =>
   (assert (stopping (goal ?id) (from ?a) (to ?b)))
   (assert (request (kind stop) (goal ?id)
                    (args (str-cat "stopped short: route " ?a "→" ?b " seen blocked")))))

(defrule EVALUATE::plan-again-around-a-seen-obstacle
   "A route goal not started yet that would take the route seen blocked is planned again."
   (percept (kind route-blocked|door-closed) (route ?a ?b))
   ?goal <- (goal (kind route) (status expanded|committed) (places $?places))
   (test (on-route ?a ?b $?places))
   =>
   (modify ?goal (status selected)))

(defrule EVALUATE::try-again-from-where-the-robot-stopped
   "A route goal stopped short of a route seen blocked is tried again from where the robot
   stands, on the leg it was on (at most route-attempts times in all; after the last, what
   comes next starts from that leg's start)."
   (declare (salience 10))  ; before route-blocked would take its outcome for a stall
   ?goal <- (goal (id ?id) (task ?task) (kind route) (status finished) (places $? ?to)
                  (start ?start) (end ?end) (origin ?origin) (attempt ?attempt))
   ?outcome <- (outcome (goal ?id) (status failed) (reason ?reason) (leg ?c ?d))
   ?stopping <- (stopping (goal ?id) (from ?a) (to ?b))
   (clock (t ?t))
   =>
   (retract ?outcome ?stopping)
   (modify ?goal (status evaluated) (verdict failed) (reason ?reason))
   (assert (request (kind replan) (goal ?id) (args ?a ?b)))
   (if (>= ?attempt ?*route-attempts*)
    then (assert (replan (goal ?id) (again none) (at ?c) (route ?id)))
    else (bind ?again (sym-cat ?origin "-" (+ ?attempt 1)))
         (assert (goal (id ?again) (task ?task) (kind route) (places ?c ?to) (on ?c ?d)
                       (start ?t) (end (+ ?t (- ?end ?start))) (after ?id)
                       (origin ?origin) (attempt (+ ?attempt 1))))
         (assert (replan (goal ?id) (again ?again)))))
