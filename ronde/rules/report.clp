;;; REPORT: every change to a goal, told to Python as it happens, whichever rule made it.
;;; Auto-focus runs it between any two rule firings of the other contexts, so the event
;;; stream sees each step of a goal's lifecycle even when several happen in one cycle.

(defmodule REPORT (import MAIN ?ALL))

(defrule REPORT::goal-changed
   (declare (auto-focus TRUE))
   (goal (id ?id) (task ?task) (kind ?kind) (places $?places) (start ?start) (end ?end)
         (status ?status) (verdict ?verdict) (reason ?reason))
   =>
   (ronde-goal-changed ?id ?task ?kind ?start ?end ?status ?verdict ?reason ?places))
