;;; ronde's supervisor: the facts every context shares (paper §2.1, §2.2).
;;;
;;; The supervisor is a symbolic servo loop in contexts, one CLIPS module each, run every
;;; cycle in the order servo-cycle gives: EVALUATE, SELECT, EXPAND, COMMIT, DISPATCH, each
;;; moving goals on through the lifecycle the goal template below documents. The paper's
;;; loop is select, activate, evaluate; starting each cycle with EVALUATE lets a behaviour's
;;; end and the next behaviour's start fall in the same cycle. Python asserts the facts
;;; below, answers the graph queries (ronde-route, ronde-in-region, ronde-time) and carries
;;; out `request`s; REPORT tells it of every goal change.

(defmodule MAIN (export ?ALL))

(defglobal MAIN
   ?*lead-time* = 0.0        ; s before its planned start at which a goal is selected
   ?*blocked-cost* = 1000.0  ; the time factor of a route found blocked, at first
   ?*cost-half-life* = 60.0  ; s in which a raised factor's excess over 1 halves (below 2
                             ; after 10 min: a route cleared since is used again)
   ?*block-retry* = 60.0     ; s after which a goal with no other way tries a blocked route
   ?*seen-again* = 10.0      ; s: a route seen blocked again within this is blocked already
   ?*route-attempts* = 3)    ; how many times a route goal is tried, its retries included

;;; The network of places (§2.2).

(deftemplate MAIN::place
   (slot name (type SYMBOL))
   (slot x (type NUMBER))
   (slot y (type NUMBER))
   (slot radius (type NUMBER)))

(deftemplate MAIN::route
   "One direction a route can be travelled. Graph queries multiply its time by a factor
   that was raised to `cost` at time `raised` and decays toward 1 with ?*cost-half-life*
   (Python applies it: 1 + (cost - 1) 2^(-(t - raised) / half-life))."
   (slot from (type SYMBOL))
   (slot to (type SYMBOL))
   (slot length (type NUMBER))
   (slot time (type NUMBER))
   (slot cost (type NUMBER) (default 1.0))
   (slot raised (type NUMBER) (default -1.0))
   (slot procedure (type SYMBOL)))

(deftemplate MAIN::region
   (slot name (type SYMBOL))
   (multislot places (type SYMBOL)))

(deftemplate MAIN::blocked
   "A route found blocked at t (a behaviour made no progress on it, or perception saw it
   blocked), to be tried again at until."
   (slot from (type SYMBOL))
   (slot to (type SYMBOL))
   (slot t (type NUMBER))
   (slot until (type NUMBER)))

;;; The mission (§2.2): its tasks, and the goals the plan decomposed them into.

(deftemplate MAIN::task
   (slot id (type SYMBOL))
   (slot kind (allowed-symbols be-at survey signal))
   (slot place (type SYMBOL) (default nil))
   (slot region (type SYMBOL) (default nil))
   (slot event (type SYMBOL) (default nil))
   (slot start (type NUMBER))
   (slot end (type NUMBER)))

(deftemplate MAIN::goal
   "A subgoal of a task. Its lifecycle, each status moved on by one context (§2.1):
   formulated (asserted by Python from the plan's subgoal) -> selected (SELECT: its start
   has come) -> expanded (EXPAND: its places found) -> committed (COMMIT: the robot is free
   for it) -> dispatched (DISPATCH: its behaviour started) -> finished (EVALUATE: the
   behaviour ended, Python asserted its outcome) -> evaluated (EVALUATE: with its verdict,
   done or failed, and the reason). A goal that cannot go on (no route, never reached,
   cancelled) is evaluated failed from any status before dispatched, and a replan sends
   expanded and committed routes back to selected. Positional goals (all kinds but watch)
   run one at a time, each after the goal in `after`; a retry of a goal keeps its `origin`
   and counts `attempt`, and a retry `on` a leg is planned from where the robot stands."
   (slot id (type SYMBOL))
   (slot task (type SYMBOL))
   (slot kind (type SYMBOL))
   (multislot places (type SYMBOL))
   (slot region (type SYMBOL) (default nil))
   (slot start (type NUMBER))
   (slot end (type NUMBER))
   (slot after (type SYMBOL) (default none))
   (slot origin (type SYMBOL))
   (slot attempt (type INTEGER) (default 1))
   (multislot on (type SYMBOL))  ; a route goal planned from where the robot stands on this leg
   (slot status
      (allowed-symbols formulated selected expanded committed dispatched finished evaluated)
      (default formulated))
   (slot verdict (allowed-symbols none done failed) (default none))
   (slot reason (type STRING) (default "")))

(deftemplate MAIN::hold-back
   "Why a goal does not move on from its status, recorded by the context holding it."
   (slot goal (type SYMBOL))
   (slot context (type SYMBOL))
   (slot condition (type STRING)))

;;; The robot, time and perception.

(deftemplate MAIN::robot
   "Where the robot is, what moves it, and the leg of the route it drives (if it drives one)."
   (slot x (type NUMBER))
   (slot y (type NUMBER))
   (slot theta (type NUMBER))
   (slot busy (allowed-symbols FALSE TRUE) (default FALSE))
   (slot behaviour (type SYMBOL) (default none))
   (multislot leg (type SYMBOL)))

(deftemplate MAIN::clock
   (slot t (type NUMBER)))

(deftemplate MAIN::percept
   "A perception event at (x, y), time t; a route-blocked or door-closed one names the route
   it blocks, a door-closed one its door."
   (slot id (type SYMBOL))
   (slot kind (type SYMBOL))
   (slot x (type NUMBER))
   (slot y (type NUMBER))
   (slot t (type NUMBER))
   (multislot route (type SYMBOL))
   (slot door (type SYMBOL) (default nil)))

(deftemplate MAIN::alarm
   (slot event (type SYMBOL))
   (slot region (type SYMBOL))
   (slot x (type NUMBER))
   (slot y (type NUMBER))
   (slot t (type NUMBER))
   (slot percept (type SYMBOL))
   (slot goal (type SYMBOL)))

;;; Between the rules and Python.

(deftemplate MAIN::cancel
   "Asserted by Python when a user cancels a task (`task` nil: the whole mission); `at`
   is the last place the robot reached, when it was on a route."
   (slot task (type SYMBOL) (default nil))
   (slot at (type SYMBOL) (default nil)))

(deftemplate MAIN::outcome
   "Asserted by Python when a dispatched goal's behaviour ends; `leg` is the route leg a
   failed route behaviour was on."
   (slot goal (type SYMBOL))
   (slot status (allowed-symbols done failed))
   (slot reason (type STRING) (default ""))
   (multislot leg (type SYMBOL)))

(deftemplate MAIN::request
   "A command for Python: dispatch, stop (the goal's behaviour, args: why), raise-cost
   (args: from, to, factor, since, half-life), replan, alarm; any other kind is published
   as an event."
   (slot kind (type SYMBOL))
   (slot goal (type SYMBOL) (default none))
   (multislot args))

(deffunction MAIN::on-route (?a ?b $?places)
   "Whether the route a-b, either way, is a leg of `places`."
   (loop-for-count (?i 1 (- (length$ ?places) 1))
      (bind ?p (nth$ ?i ?places))
      (bind ?q (nth$ (+ ?i 1) ?places))
      (if (or (and (eq ?p ?a) (eq ?q ?b)) (and (eq ?p ?b) (eq ?q ?a))) then (return TRUE)))
   FALSE)

(deffunction MAIN::ahead-on-route (?a ?b ?c ?d $?places)
   "Whether the route a-b, either way, is a leg of `places` from the leg c->d on."
   (loop-for-count (?i 1 (- (length$ ?places) 1))
      (if (and (eq (nth$ ?i ?places) ?c) (eq (nth$ (+ ?i 1) ?places) ?d))
       then (return (on-route ?a ?b (subseq$ ?places ?i (length$ ?places))))))
   FALSE)

(deffunction MAIN::servo-cycle ()
   "The contexts of one supervisor cycle, in the order they run (§2.1); a user's rules
   outside any context are in MAIN, and run last."
   (focus EVALUATE SELECT EXPAND COMMIT DISPATCH MAIN))
