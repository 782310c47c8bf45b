;;; DISPATCH (§2.1, phase 2): activate the behaviour of each committed goal. Python turns
;;; the request into a behaviour instance and steps it until it ends.

(defmodule DISPATCH (import MAIN ?ALL))

(defrule DISPATCH::activate
   ?goal <- (goal (id ?id) (kind ?kind) (status committed) (places $?places))
   =>
   (modify ?goal (status dispatched))
   (assert (request (kind dispatch) (goal ?id) (args ?kind ?places))))
