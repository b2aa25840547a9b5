; The rover domain (spec 3.1): a rover on a grid collects resources, stores them,
; observes cells. All actions cost 1.
(define (domain rover)
  (:requirements :strips :typing :negative-preconditions)
  (:types cell)
  (:predicates
    (at ?l - cell)              ; the rover is at ?l
    (adj ?a ?b - cell)          ; ?a and ?b are 4-neighbours
    (visited ?l - cell)         ; the rover has been at ?l
    (observed ?l - cell)        ; ?l has been observed
    (resource-at ?l - cell)     ; a resource lies at ?l
    (loaded)                    ; the rover carries a resource
    (storage-empty ?l - cell)   ; ?l is a storage area holding nothing
    (stored ?l - cell))         ; the storage area at ?l holds a resource
  (:action navigate
    :parameters (?from ?to - cell)
    :precondition (and (at ?from) (adj ?from ?to))
    :effect (and (not (at ?from)) (at ?to) (visited ?to)))
  (:action observe
    :parameters (?l - cell)
    :precondition (at ?l)
    :effect (observed ?l))
  (:action load
    :parameters (?l - cell)
    :precondition (and (at ?l) (resource-at ?l) (not (loaded)))
    :effect (and (loaded) (not (resource-at ?l))))
  (:action unload
    :parameters (?l - cell)
    :precondition (and (at ?l) (loaded) (storage-empty ?l))
    :effect (and (not (loaded)) (not (storage-empty ?l)) (stored ?l))))
