;;; EVALUATE: the watch goals (§2.2: "signal the detection of event X within a region R
;;; during T"). A watch ends with its window, and turns the percepts of its event inside its
;;; region into alarms.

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
