; A toy domain for rule-semantics tests: two operators achieve the same fact (operator choice),
; a negative precondition, constants, and a static numeric function.
(define (domain toy)
  (:requirements :strips :typing :negative-preconditions :equality :action-costs)
  (:types item room)
  (:constants hall yard - room)
  (:predicates (at ?i - item ?r - room) (door ?a ?b - room) (lit ?r - room)
               (clean ?r - room) (heavy ?i - item))
  (:functions (size ?r - room) - number (scale) - number (total-cost) - number)
  (:action carry
    :parameters (?i - item ?a ?b - room)
    :precondition (and (at ?i ?a) (door ?a ?b) (lit ?b))
    :effect (and (at ?i ?b) (not (at ?i ?a)) (increase (total-cost) 1)))
  (:action throw
    :parameters (?i - item ?a ?b - room)
    :precondition (and (at ?i ?a) (not (heavy ?i)) (not (= ?a ?b)))
    :effect (and (at ?i ?b) (not (at ?i ?a)) (increase (total-cost) 5)))
  (:action light
    :parameters (?r - room)
    :precondition (not (lit ?r))
    :effect (and (lit ?r) (increase (total-cost) 1)))
  (:action sweep
    :parameters (?r - room)
    :precondition (lit ?r)
    :effect (and (clean ?r) (increase (total-cost) 1)))
  (:action fetch
    :parameters (?i - item)
    :precondition (lit hall)
    :effect (and (at ?i hall) (increase (total-cost) 3))))
