;;; EVALUATE (§2.1, phase 3): judge the consequences of the behaviours, by concern in its
;;; files: the outcomes of behaviours (here), recovery from blocked routes
;;; (evaluate-recovery.clp), a user's cancel (evaluate-cancel.clp), a robot lost
;;; (evaluate-lost.clp) and the watch goals
;;; (evaluate-watch.clp). Python reports the end of a behaviour as an `outcome`; the goal
;;; moves from dispatched to finished, and from finished to evaluated with a verdict (the
;;; lifecycle is the goal template's, in main.clp).

(defmodule EVALUATE (import MAIN ?ALL))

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
