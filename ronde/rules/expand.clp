;;; EXPAND (§2.2): turn a selected goal into what a behaviour needs. A route goal gets its
;;; place sequence from a graph query over the network of places, with the route costs
;;; the rules have raised; the other kinds already name their place.

(defmodule EXPAND (import MAIN ?ALL))

(defrule EXPAND::route-by-graph-query
   ?goal <- (goal (kind route) (status selected) (places ?from $? ?to))
   (not (request (kind raise-cost|restore-cost)))  ; costs Python has yet to apply
   =>
   (bind ?places (ronde-route ?from ?to))
   (if (= (length$ ?places) 0)
    then (modify ?goal (status evaluated) (verdict failed)
                 (reason (str-cat "no route from " ?from " to " ?to)))
    else (modify ?goal (places ?places) (status expanded))))

(defrule EXPAND::in-place
   ?goal <- (goal (kind ?kind) (status selected) (places $?places))
   (test (or (neq ?kind route) (< (length$ ?places) 2)))
   =>
   (modify ?goal (status expanded)))
