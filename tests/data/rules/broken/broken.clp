;;; A rule file CLIPS refuses: a deftemplate pattern with an unknown slot.

(defrule MAIN::note-dispatch
   (goal (idd ?id) (status dispatched))
   =>
   (printout t "dispatched " ?id crlf))
