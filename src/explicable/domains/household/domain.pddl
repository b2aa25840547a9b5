; A household service robot (E7): the robot moves between rooms through doors,
; carries objects in its basket (any number) and wipes rooms clean. Every action costs 1.
;
; Tasks (spec 3.4, by goal predicate): (obj-at ?o ?r) -> DELIVER, (clean ?r) -> CLEAN.
; The human knows the public errands; the robot also runs hidden ones (more deliveries,
; more rooms to wipe) that only its own goal names. The human's view is this domain.
(define (domain household)
  (:requirements :strips :typing)
  (:types room item)
  (:predicates
    (robot-at ?r - room)          ; the robot is in ?r
    (door ?a ?b - room)           ; a door leads from ?a to ?b (static, both ways listed)
    (obj-at ?o - item ?r - room)  ; item ?o is in room ?r
    (holding ?o - item)           ; the robot carries ?o in its basket
    (dirty ?r - room)             ; room ?r needs wiping
    (clean ?r - room))            ; room ?r has been wiped
  (:action move
    :parameters (?from ?to - room)
    :precondition (and (robot-at ?from) (door ?from ?to))
    :effect (and (not (robot-at ?from)) (robot-at ?to)))
  (:action pick
    :parameters (?o - item ?r - room)
    :precondition (and (robot-at ?r) (obj-at ?o ?r))
    :effect (and (not (obj-at ?o ?r)) (holding ?o)))
  (:action place
    :parameters (?o - item ?r - room)
    :precondition (and (robot-at ?r) (holding ?o))
    :effect (and (not (holding ?o)) (obj-at ?o ?r)))
  (:action wipe
    :parameters (?r - room)
    :precondition (and (robot-at ?r) (dirty ?r))
    :effect (and (not (dirty ?r)) (clean ?r))))
