;;; EVALUATE (§2.1, phase 3): judge the consequences of the behaviours. Python reports the
;;; end of a behaviour as an `outcome`; a dispatched goal is then finished, and evaluated
;;; with a verdict. A route goal that made no progress blocks the leg it was on: its cost is
;;; raised, the goal is tried again from the start of that leg, and the goals already
;;; expanded are expanded again (§2.2: "the decomposition of the task is not sure to
;;; succeed"). Watch goals end with their window, and turn percepts of their event inside
;;; their region into alarms.

(defmodule EVALUATE (import MAIN ?ALL))

;;; The lifecycle: dispatched -> finished -> evaluated.

(defrule EVALUATE::behaviour-ended
   ?goal <- (goal (id ?id) (status dispatched))
   (outcome (goal ?id))
   =>
   (modify ?goal (status finished)))

(defrule EVALUATE::done
   ?goal <- (goal (id ?id) (status finished))
   ?outcome <- (outcome (goal ?id) (status done) (reason ?reason))
   =>
   (retract ?outcome)
   (modify ?goal (status evaluated) (verdict done) (reason ?reason)))

(defrule EVALUATE::failed
   ?goal <- (goal (id ?id) (status finished))
   ?outcome <- (outcome (goal ?id) (status failed) (reason ?reason) (leg $?leg))
   (test (< (length$ ?leg) 2))
   =>
   (retract ?outcome)
   (modify ?goal (status evaluated) (verdict failed) (reason ?reason)))

;;; A blocked route: raise its cost both ways, try again from the leg's start (at most
;;; route-attempts times in all), replan.

(deftemplate EVALUATE::replan
   "The goals after `goal` follow its retry `again` (none after the last attempt: `at` is
   then the last place the robot reached, and `route` the route goal that failed), and are
   expanded again."
   (slot goal (type SYMBOL))
   (slot again (type SYMBOL))
   (slot at (type SYMBOL) (default nil))
   (slot route (type SYMBOL) (default nil)))

(defrule EVALUATE::route-blocked
   ?goal <- (goal (id ?id) (task ?task) (kind route) (status finished) (places $? ?to)
                  (start ?start) (end ?end) (origin ?origin) (attempt ?attempt))
   ?outcome <- (outcome (goal ?id) (status failed) (reason ?reason) (leg ?a ?b))
   (clock (t ?t))
   =>
   (retract ?outcome)
   (modify ?goal (status evaluated) (verdict failed)
                 (reason (str-cat ?reason " on " ?a "→" ?b)))
   (assert (blocked (from ?a) (to ?b) (t ?t) (until (+ ?t ?*block-retry*))))
   (assert (request (kind replan) (goal ?id) (args ?a ?b)))
   (if (>= ?attempt ?*route-attempts*)
    then (assert (replan (goal ?id) (again none) (at ?a) (route ?id)))
    else (bind ?again (sym-cat ?origin "-" (+ ?attempt 1)))
         (assert (goal (id ?again) (task ?task) (kind route) (places ?a ?to)
                       (start ?t) (end (+ ?t (- ?end ?start))) (after ?id)
                       (origin ?origin) (attempt (+ ?attempt 1))))
         (assert (replan (goal ?id) (again ?again)))))

(defrule EVALUATE::follow-the-retry
   (replan (goal ?id) (again ?again&~none))
   ?next <- (goal (id ~?again) (after ?id))
   =>
   (modify ?next (after ?again)))

(deftemplate EVALUATE::resume
   "The robot stopped short of where goal `after` was to leave it: the route after that
   goal starts from `at`, the last place it reached."
   (slot after (type SYMBOL))
   (slot at (type SYMBOL)))

(defrule EVALUATE::abandon-unreached
   "Once the last attempt of a route has failed, the goals after it at its destination fail
   too: the robot never got there."
   (replan (goal ?id) (again none) (at ?at) (route ?route))
   (goal (id ?id) (places $? ?to))
   ?next <- (goal (id ?n) (kind ~route&~watch) (after ?id) (places ?to)
                  (status formulated|selected|expanded|committed))
   =>
   (modify ?next (status evaluated) (verdict failed)
                 (reason (str-cat "never reached " ?to ": " ?route " failed")))
   (assert (replan (goal ?n) (again none) (at ?at) (route ?route))))

(defrule EVALUATE::resume-after-the-last-attempt
   (replan (goal ?id) (again none) (at ?at&~nil))
   =>
   (assert (resume (after ?id) (at ?at))))

(defrule EVALUATE::start-from-the-last-place-reached
   ?resume <- (resume (after ?id) (at ?at))
   ?next <- (goal (kind route) (after ?id) (places $? ?to)
                  (status formulated|selected|expanded|committed))
   =>
   (retract ?resume)
   (if (eq ?at ?to)
    then (modify ?next (places ?at))
    else (modify ?next (places ?at ?to))))

(defrule EVALUATE::expand-again
   (replan)
   ?next <- (goal (kind route) (status expanded|committed))
   =>
   (modify ?next (status selected)))

(defrule EVALUATE::replanned
   (declare (salience -10))
   ?replan <- (replan)
   =>
   (retract ?replan))

(defrule EVALUATE::raise-cost
   (blocked (from ?a) (to ?b))
   (or ?route <- (route (from ?a) (to ?b) (cost ?cost&:(< ?cost ?*blocked-cost*)))
       ?route <- (route (from ?b) (to ?a) (cost ?cost&:(< ?cost ?*blocked-cost*))))
   =>
   (modify ?route (cost ?*blocked-cost*))
   (assert (request (kind raise-cost)
                    (args (fact-slot-value ?route from) (fact-slot-value ?route to)
                          ?*blocked-cost*))))

(defrule EVALUATE::try-blocked-route-again
   "A goal with no other way than a blocked route tries it again once block-retry has
   passed; the others keep going round it."
   ?blocked <- (blocked (from ?a) (to ?b) (until ?until))
   (goal (kind route) (status expanded) (places $? ?a ?b $?))
   (clock (t ?t&:(>= ?t ?until)))
   =>
   (retract ?blocked))

(defrule EVALUATE::restore-cost
   ?route <- (route (from ?a) (to ?b) (cost ?cost&:(= ?cost ?*blocked-cost*)))
   (not (blocked (from ?a) (to ?b)))
   (not (blocked (from ?b) (to ?a)))
   =>
   (modify ?route (cost 1.0))
   (assert (request (kind restore-cost) (args ?a ?b))))

;;; A user's cancel: the task's goals not yet dispatched end at once; Python ends the
;;; behaviours of those already running with a "cancelled" outcome.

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

;;; Watch goals (§2.2: "signal the detection of event X within a region R during T").

(defrule EVALUATE::window-closed
   (goal (id ?id) (kind watch) (status dispatched) (end ?end))
   (not (outcome (goal ?id)))
   (clock (t ?t&:(>= ?t ?end)))
   =>
   (assert (outcome (goal ?id) (status done) (reason "window closed"))))

(defrule EVALUATE::event-detected
   (goal (id ?id) (kind watch) (status dispatched) (task ?task) (region ?region)
         (start ?start) (end ?end))
   (task (id ?task) (event ?event))
   (percept (id ?percept) (kind ?event) (x ?x) (y ?y) (t ?t&:(<= ?start ?t ?end)))
   (test (ronde-in-region ?region ?x ?y))
   (not (alarm (percept ?percept) (region ?region)))
   =>
   (assert (alarm (event ?event) (region ?region) (x ?x) (y ?y) (t ?t)
                  (percept ?percept) (goal ?id)))
   (assert (request (kind alarm) (goal ?id) (args ?event ?region ?x ?y ?t))))

(defrule EVALUATE::percept-evaluated
   "A percept is kept for the cycle of its time, so that a watch dispatched in that cycle
   still sees it, and forgotten once the clock has passed it."
   (declare (salience -10))
   ?percept <- (percept (t ?seen))
   (clock (t ?t&:(> ?t ?seen)))
   =>
   (retract ?percept))
