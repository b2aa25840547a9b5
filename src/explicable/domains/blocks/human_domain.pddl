; Blocks world with heavy and light blocks (spec 3.3): the HUMAN's view M_R*.
;
; The human cannot tell heavy blocks from light ones, so this is domain.pddl with every
; action costing 1. It reads the same problem files: (lift-cost ?b) is declared, so the
; problem may set it, but no action uses it.
;
; The goal "a tower of height h, whichever blocks" is the derived atom (tower-built):
; (level ?b ?n) holds when block ?b is the ?n-th block from the table (a block on the table
; is at the level marked (bottom ?n)); numbers are objects of type num with a static
; (succ ?n ?m) relation; (top ?n) marks level h. Fast Downward's translator turns the
; derived predicates into axioms, which both Fast Downward and the project's planners
; evaluate.
(define (domain blocks-heavy)
  (:requirements :strips :typing :derived-predicates :existential-preconditions
                 :disjunctive-preconditions :action-costs)
  (:types block num)
  (:predicates (on ?b - block ?c - block) (ontable ?b - block) (clear ?b - block)
               (holding ?b - block) (handempty)
               (succ ?n - num ?m - num) (bottom ?n - num) (top ?n - num)
               (level ?b - block ?n - num) (tower-built))
  (:functions (total-cost) - number (lift-cost ?b - block) - number)

  (:derived (level ?b - block ?n - num)
    (or (and (ontable ?b) (bottom ?n))
        (exists (?c - block ?m - num) (and (on ?b ?c) (level ?c ?m) (succ ?m ?n)))))

  (:derived (tower-built)
    (exists (?b - block ?n - num) (and (top ?n) (level ?b ?n))))

  (:action pick-up
    :parameters (?b - block)
    :precondition (and (clear ?b) (ontable ?b) (handempty))
    :effect (and (not (ontable ?b)) (not (clear ?b)) (not (handempty)) (holding ?b)
                 (increase (total-cost) 1)))

  (:action put-down
    :parameters (?b - block)
    :precondition (holding ?b)
    :effect (and (not (holding ?b)) (clear ?b) (handempty) (ontable ?b)
                 (increase (total-cost) 1)))

  (:action stack
    :parameters (?b - block ?on - block)
    :precondition (and (holding ?b) (clear ?on))
    :effect (and (not (holding ?b)) (not (clear ?on)) (clear ?b) (handempty) (on ?b ?on)
                 (increase (total-cost) 1)))

  (:action unstack
    :parameters (?b - block ?from - block)
    :precondition (and (on ?b ?from) (clear ?b) (handempty))
    :effect (and (holding ?b) (clear ?from) (not (clear ?b)) (not (handempty))
                 (not (on ?b ?from))
                 (increase (total-cost) 1))))
