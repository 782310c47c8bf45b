;;; EXPAND (§2.2): turn a selected goal into what a behaviour needs. A route goal gets its
;;; place sequence from a graph query over the network of places, with the route costs
;;; the rules have raised (from where the robot stands, for a retry on a leg); the other
;;; kinds already name their place.

(defmodule EXPAND (import MAIN ?ALL))

(defrule EXPAND::route-by-graph-query
   ?goal <- (goal (kind route) (status selected) (places ?from $? ?to) (on))
   (not (request (kind raise-cost)))  ; costs Python has yet to apply
   =>
   (bind ?places (ronde-route ?from ?to))
   (if (= (length$ ?places) 0)
    then (modify ?goal (status evaluated) (verdict failed)
                 (reason (str-cat "no route from " ?from " to " ?to)))
    else (modify ?goal (places ?places) (status expanded))))

(defrule EXPAND::route-from-where-the-robot-stands
   "A retry on a leg, planned from the robot's position on it: back to the leg's start or
   on to its end, whichever is quicker on to the goal's end."
   ?goal <- (goal (kind route) (status selected) (places $? ?to) (on ?a ?b))
   (not (request (kind raise-cost)))
   =>
   (bind ?places (ronde-route-here ?a ?b ?to))
   (if (= (length$ ?places) 0)
    then (modify ?goal (status evaluated) (verdict failed)
                 (reason (str-cat "no route to " ?to " from the robot on " ?a "→" ?b)))
    else (modify ?goal (places ?places) (status expanded))))

(defrule EXPAND::in-place
   ?goal <- (goal (kind ?kind) (status selected) (places $?places))
   (test (or (neq ?kind route) (< (length$ ?places) 2)))
   =>
   (modify ?goal (status expanded)))
