; Container positioning in a port (Yildirim & Tunali, ADVIS 2002, Sec. 2-3 and Fig. 1).
;
; The port is a 3D grid of cells: depth (bays) x height (tiers) x width (columns). A small
; container fills one cell; a large one fills two cells next to each other along the width and
; is named by its left cell. Support is per cell, the paper's rule ("checks that underneath is
; full"): every cell a container fills needs the cell below it full, or the floor. So a large
; container may stand on two small ones, on a large one, or on a small one and half a large one,
; and a small one may stand on either half of a large one.
;
; Cells of tiers 1..max height are slots, where containers may stand. The problem adds two rows
; of plain cells so that no action needs a disjunction: tier 0 is the floor (never free: it
; supports) and tier max+1 the ceiling (always free and not a slot: nothing goes there, so a
; top-tier container is never covered). Every move lifts a container whose cells above are free
; and puts it on free slots whose cells below are full and are not the cells it leaves.
; Floating, overlapping or too high containers are therefore unreachable.
;
; Containers come from the ship (insert-*), go back to it in any order (return-*) or in a given
; order (retrieve-*: the container of rank (turn) leaves next). Which containers may do what
; is static (to-insert, to-return, ranked), so the ship is never a free buffer.
;
; Relocations are free (relocate-*: any uncovered container to any valid place) unless the
; problem says (restricted): the restricted block relocation problem, where only a container
; lying above the next one to retrieve may move, and only to another stack. The zero-cost
; aim-* action marks that target and its stack(s); it moves nothing.
;
; Cost: a relocation costs (move-cost ?from ?to), an insertion or a removal (ship-cost ?slot):
; static functions the problem fills for its cost model, arm travel in millimetres, or 1 for a
; relocation and 0 for the ship's legs.
; (rank-value ?r) numbers the retrieval order, (tier ?p) a slot's tier (1 at the bottom), and
; (least-move-cost) is the cheapest relocation's cost; no action uses them: they are there for
; control rules (domains/port.rules), to compare priorities and heights, as block relocation
; heuristics and bounds do.
(define (domain port)
  (:requirements :strips :typing :negative-preconditions :equality :action-costs)
  (:types
    cell stack rank container - object
    slot - cell
    small large - container)
  (:predicates
    (small-at ?c - small ?p - slot)       ; small container ?c fills ?p
    (large-at ?c - large ?p - slot)       ; large container ?c fills ?p and the slot right of it
    (on-ship ?c - container)
    (in-port ?c - container)
    (free ?p - cell)                      ; nothing fills ?p (the floor is never free)
    (below ?p ?q - cell)                  ; ?q is directly on top of ?p, same bay and column
    (right-of ?p ?q - slot)               ; ?q is next to ?p along the width, same tier
    (stack-of ?p - slot ?s - stack)       ; ?p is in stack (bay, column) ?s
    (covers ?p - slot ?s - stack)         ; a large container at ?p is in stack ?s (one of two)
    (to-insert ?c - container)            ; ?c may come from the ship
    (to-return ?c - container)            ; ?c may go back to the ship, in any order
    (ranked ?c - container ?r - rank)     ; ?c is the ?r-th container to retrieve
    (next-rank ?r ?r2 - rank)
    (turn ?r - rank)                      ; the container of rank ?r is the next to retrieve
    (restricted)                          ; relocations only above the aimed target
    (target ?c - container)               ; ?c is the aimed retrieval target (restricted only)
    (target-stack ?s - stack))            ; the aimed target stands in ?s (restricted only)
  (:functions
    (move-cost ?from ?to - slot) - number
    (ship-cost ?p - slot) - number
    (rank-value ?r - rank) - number       ; 1 for the first retrieval, 2 the next...: for rules
    (tier ?p - slot) - number             ; 1 for the lowest slot of a stack: for rules
    (least-move-cost) - number            ; no relocation costs less: for rules' bounds
    (total-cost) - number)

  (:action insert-small
    :parameters (?c - small ?to - slot ?base - cell)
    :precondition (and (on-ship ?c) (to-insert ?c)
                       (free ?to) (below ?base ?to) (not (free ?base)))
    :effect (and (not (on-ship ?c)) (in-port ?c) (small-at ?c ?to) (not (free ?to))
                 (increase (total-cost) (ship-cost ?to))))

  (:action insert-large
    :parameters (?c - large ?to ?to2 - slot ?base ?base2 - cell)
    :precondition (and (on-ship ?c) (to-insert ?c)
                       (right-of ?to ?to2) (free ?to) (free ?to2)
                       (below ?base ?to) (below ?base2 ?to2) (not (free ?base)) (not (free ?base2)))
    :effect (and (not (on-ship ?c)) (in-port ?c) (large-at ?c ?to)
                 (not (free ?to)) (not (free ?to2))
                 (increase (total-cost) (ship-cost ?to))))

  (:action relocate-small
    :parameters (?c - small ?from - slot ?over - cell ?to - slot ?base - cell)
    :precondition (and (not (restricted))
                       (small-at ?c ?from) (below ?from ?over) (free ?over)
                       (free ?to) (below ?base ?to) (not (free ?base)) (not (= ?base ?from)))
    :effect (and (not (small-at ?c ?from)) (free ?from) (small-at ?c ?to) (not (free ?to))
                 (increase (total-cost) (move-cost ?from ?to))))

  (:action relocate-large
    :parameters (?c - large ?from ?from2 - slot ?over ?over2 - cell
                 ?to ?to2 - slot ?base ?base2 - cell)
    :precondition (and (not (restricted))
                       (large-at ?c ?from) (right-of ?from ?from2)
                       (below ?from ?over) (below ?from2 ?over2) (free ?over) (free ?over2)
                       (right-of ?to ?to2) (free ?to) (free ?to2)
                       (below ?base ?to) (below ?base2 ?to2) (not (free ?base)) (not (free ?base2))
                       (not (= ?base ?from)) (not (= ?base ?from2))
                       (not (= ?base2 ?from)) (not (= ?base2 ?from2)))
    :effect (and (not (large-at ?c ?from)) (free ?from) (free ?from2)
                 (large-at ?c ?to) (not (free ?to)) (not (free ?to2))
                 (increase (total-cost) (move-cost ?from ?to))))

  (:action relocate-small-restricted
    :parameters (?c - small ?from - slot ?over - cell ?to - slot ?base - cell ?s ?sto - stack)
    :precondition (and (small-at ?c ?from) (below ?from ?over) (free ?over)
                       (stack-of ?from ?s) (target-stack ?s) (not (target ?c))
                       (free ?to) (below ?base ?to) (not (free ?base)) (not (= ?base ?from))
                       (stack-of ?to ?sto) (not (target-stack ?sto)))
    :effect (and (not (small-at ?c ?from)) (free ?from) (small-at ?c ?to) (not (free ?to))
                 (increase (total-cost) (move-cost ?from ?to))))

  (:action relocate-large-restricted
    :parameters (?c - large ?from ?from2 - slot ?over ?over2 - cell
                 ?to ?to2 - slot ?base ?base2 - cell ?s ?sto ?sto2 - stack)
    :precondition (and (large-at ?c ?from) (right-of ?from ?from2)
                       (below ?from ?over) (below ?from2 ?over2) (free ?over) (free ?over2)
                       (covers ?from ?s) (target-stack ?s) (not (target ?c))
                       (right-of ?to ?to2) (free ?to) (free ?to2)
                       (below ?base ?to) (below ?base2 ?to2) (not (free ?base)) (not (free ?base2))
                       (not (= ?base ?from)) (not (= ?base ?from2))
                       (not (= ?base2 ?from)) (not (= ?base2 ?from2))
                       (stack-of ?to ?sto) (stack-of ?to2 ?sto2)
                       (not (target-stack ?sto)) (not (target-stack ?sto2)))
    :effect (and (not (large-at ?c ?from)) (free ?from) (free ?from2)
                 (large-at ?c ?to) (not (free ?to)) (not (free ?to2))
                 (increase (total-cost) (move-cost ?from ?to))))

  (:action return-small
    :parameters (?c - small ?from - slot ?over - cell)
    :precondition (and (to-return ?c) (small-at ?c ?from) (below ?from ?over) (free ?over))
    :effect (and (not (small-at ?c ?from)) (free ?from) (not (in-port ?c)) (on-ship ?c)
                 (increase (total-cost) (ship-cost ?from))))

  (:action return-large
    :parameters (?c - large ?from ?from2 - slot ?over ?over2 - cell)
    :precondition (and (to-return ?c) (large-at ?c ?from) (right-of ?from ?from2)
                       (below ?from ?over) (below ?from2 ?over2) (free ?over) (free ?over2))
    :effect (and (not (large-at ?c ?from)) (free ?from) (free ?from2)
                 (not (in-port ?c)) (on-ship ?c)
                 (increase (total-cost) (ship-cost ?from))))

  (:action retrieve-small
    :parameters (?c - small ?from - slot ?over - cell ?s - stack ?r ?r2 - rank)
    :precondition (and (turn ?r) (ranked ?c ?r) (next-rank ?r ?r2)
                       (small-at ?c ?from) (below ?from ?over) (free ?over) (stack-of ?from ?s))
    :effect (and (not (turn ?r)) (turn ?r2) (not (target ?c)) (not (target-stack ?s))
                 (not (small-at ?c ?from)) (free ?from) (not (in-port ?c)) (on-ship ?c)
                 (increase (total-cost) (ship-cost ?from))))

  (:action retrieve-large
    :parameters (?c - large ?from ?from2 - slot ?over ?over2 - cell ?s ?s2 - stack ?r ?r2 - rank)
    :precondition (and (turn ?r) (ranked ?c ?r) (next-rank ?r ?r2)
                       (large-at ?c ?from) (right-of ?from ?from2)
                       (below ?from ?over) (below ?from2 ?over2) (free ?over) (free ?over2)
                       (stack-of ?from ?s) (stack-of ?from2 ?s2))
    :effect (and (not (turn ?r)) (turn ?r2) (not (target ?c))
                 (not (target-stack ?s)) (not (target-stack ?s2))
                 (not (large-at ?c ?from)) (free ?from) (free ?from2)
                 (not (in-port ?c)) (on-ship ?c)
                 (increase (total-cost) (ship-cost ?from))))

  (:action aim-small
    :parameters (?c - small ?p - slot ?s - stack ?r - rank)
    :precondition (and (restricted) (turn ?r) (ranked ?c ?r) (small-at ?c ?p) (stack-of ?p ?s))
    :effect (and (target ?c) (target-stack ?s)))

  (:action aim-large
    :parameters (?c - large ?p ?p2 - slot ?s ?s2 - stack ?r - rank)
    :precondition (and (restricted) (turn ?r) (ranked ?c ?r)
                       (large-at ?c ?p) (right-of ?p ?p2) (stack-of ?p ?s) (stack-of ?p2 ?s2))
    :effect (and (target ?c) (target-stack ?s) (target-stack ?s2))))
