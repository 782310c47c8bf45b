;;; EVALUATE: recovery from a blocked route (§2.2: "the decomposition of the task is not
;;; sure to succeed"). A route goal that made no progress blocks the leg it was on (the last
;;; resort: perception should have seen the obstacle first, evaluate-obstacles.clp): the
;;; goal is tried again from the start of that leg (at most route-attempts times in all),
;;; and the goals already expanded are expanded again. A blocked route's cost is raised both
;;; ways and decays with cost-half-life, so that a route cleared since is used again; once
;;; block-retry has passed, a goal with no other way tries the route again.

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
   (blocked (from ?a) (to ?b) (t ?t))
   (or ?route <- (route (from ?a) (to ?b) (raised ?raised&:(< ?raised ?t)))
       ?route <- (route (from ?b) (to ?a) (raised ?raised&:(< ?raised ?t))))
   =>
   (modify ?route (cost ?*blocked-cost*) (raised ?t))
   (assert (request (kind raise-cost)
                    (args (fact-slot-value ?route from) (fact-slot-value ?route to)
                          ?*blocked-cost* ?t ?*cost-half-life*))))

(defrule EVALUATE::try-blocked-route-again
   "A goal with no other way than a blocked route tries it again once block-retry has
   passed; the others keep going round it."
   ?blocked <- (blocked (from ?a) (to ?b) (until ?until))
   (goal (kind route) (status expanded) (places $? ?a ?b $?))
   (clock (t ?t&:(>= ?t ?until)))
   =>
   (retract ?blocked))
