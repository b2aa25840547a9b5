; An office building (E7): a wheeled courier robot walks the corridors of
; several floors, takes parcels to offices and checks rooms. Between floors it can climb
; the stairs (slow and draining for a wheeled robot: cost 5) or ride the lift (cost 1);
; everything else costs 1. The human's view (human_domain.pddl) is this domain with every
; action costing 1: a person takes the stairs as readily as the lift, so the robot's
; cheap way round by the lift looks like a detour.
;
; Tasks (spec 3.4, by goal predicate): (parcel-at ?p ?l) -> DELIVER, (checked ?l) -> CHECK.
; The robot also runs hidden errands (more parcels, more rooms to check).
(define (domain building)
  (:requirements :strips :typing :action-costs)
  (:types place parcel)
  (:predicates
    (at ?l - place)                    ; the robot is at ?l
    (hall ?a ?b - place)               ; corridor step from ?a to ?b on one floor (static)
    (stairs ?a ?b - place)             ; a flight of stairs from ?a to ?b (static)
    (lift ?a ?b - place)               ; the lift goes from ?a to ?b (static)
    (parcel-at ?p - parcel ?l - place) ; parcel ?p is at ?l
    (carrying ?p - parcel)             ; ?p is on the robot's cart (any number fit)
    (alarm ?l - place)                 ; room ?l has a smoke alarm to check (static)
    (checked ?l - place))              ; room ?l has been checked
  (:functions (total-cost) - number)
  (:action walk
    :parameters (?from ?to - place)
    :precondition (and (at ?from) (hall ?from ?to))
    :effect (and (not (at ?from)) (at ?to) (increase (total-cost) 1)))
  (:action climb
    :parameters (?from ?to - place)
    :precondition (and (at ?from) (stairs ?from ?to))
    :effect (and (not (at ?from)) (at ?to) (increase (total-cost) 5)))
  (:action ride
    :parameters (?from ?to - place)
    :precondition (and (at ?from) (lift ?from ?to))
    :effect (and (not (at ?from)) (at ?to) (increase (total-cost) 1)))
  (:action pick
    :parameters (?p - parcel ?l - place)
    :precondition (and (at ?l) (parcel-at ?p ?l))
    :effect (and (not (parcel-at ?p ?l)) (carrying ?p) (increase (total-cost) 1)))
  (:action drop
    :parameters (?p - parcel ?l - place)
    :precondition (and (at ?l) (carrying ?p))
    :effect (and (not (carrying ?p)) (parcel-at ?p ?l) (increase (total-cost) 1)))
  (:action check
    :parameters (?l - place)
    :precondition (and (at ?l) (alarm ?l))
    :effect (and (checked ?l) (increase (total-cost) 1))))
