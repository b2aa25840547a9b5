; A warehouse with several carriers (E7): carriers drive between the bays of a
; floor grid, load packages onto their trailers (any number), ship outgoing packages at a dock bay and stow
; incoming ones on their own shelf bay. Every action costs 1.
;
; Tasks (spec 3.4, by goal predicate): (shipped ?p) -> SHIP, (stowed ?p) -> STOW.
; The human knows the public orders; the carriers also serve hidden ones (rush orders only
; the warehouse system knows). The human's view is this domain.
(define (domain warehouse)
  (:requirements :strips :typing)
  (:types bay carrier package)
  (:predicates
    (carrier-at ?c - carrier ?b - bay)   ; carrier ?c stands at bay ?b
    (link ?a ?b - bay)                   ; a lane from ?a to ?b (static, both ways listed)
    (pkg-at ?p - package ?b - bay)       ; package ?p waits at bay ?b
    (carrying ?c - carrier ?p - package) ; ?p is on the trailer of ?c
    (dock ?b - bay)                      ; ?b is a loading dock (static)
    (shelf-of ?p - package ?b - bay)     ; ?p belongs on the shelf at ?b (static)
    (shipped ?p - package)               ; ?p has left on a truck
    (stowed ?p - package))               ; ?p is on its shelf
  (:action drive
    :parameters (?c - carrier ?from ?to - bay)
    :precondition (and (carrier-at ?c ?from) (link ?from ?to))
    :effect (and (not (carrier-at ?c ?from)) (carrier-at ?c ?to)))
  (:action lift
    :parameters (?c - carrier ?p - package ?b - bay)
    :precondition (and (carrier-at ?c ?b) (pkg-at ?p ?b))
    :effect (and (not (pkg-at ?p ?b)) (carrying ?c ?p)))
  (:action ship
    :parameters (?c - carrier ?p - package ?b - bay)
    :precondition (and (carrier-at ?c ?b) (carrying ?c ?p) (dock ?b))
    :effect (and (not (carrying ?c ?p)) (shipped ?p)))
  (:action stow
    :parameters (?c - carrier ?p - package ?b - bay)
    :precondition (and (carrier-at ?c ?b) (carrying ?c ?p) (shelf-of ?p ?b))
    :effect (and (not (carrying ?c ?p)) (stowed ?p))))
