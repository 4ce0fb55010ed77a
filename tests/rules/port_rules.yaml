# Rule-level tests of domains/port.rules: one small state per claim a rule makes.
# Port: one bay of 5 columns (stacks b1c1..b1c5) and 3 tiers; tier 0 is the floor, tier 4
# the ceiling. Container ck is the k-th to retrieve (rank-value rk = k); big and huge are
# large; e is to return; m arrives from the ship; s, t and u stay. Run by test_rule_cases.py.
rules: ../../domains/port.rules
domain: ../../domains/port.pddl
statics: >-
  (below b1t0c1 b1t1c1) (below b1t1c1 b1t2c1) (below b1t2c1 b1t3c1) (below b1t3c1 b1t4c1) (stack-of b1t1c1 b1c1) (stack-of b1t2c1 b1c1) (stack-of b1t3c1 b1c1) (below b1t0c2 b1t1c2) (below b1t1c2 b1t2c2) (below b1t2c2 b1t3c2) (below b1t3c2 b1t4c2) (stack-of b1t1c2 b1c2) (stack-of b1t2c2 b1c2) (stack-of b1t3c2 b1c2) (below b1t0c3 b1t1c3) (below b1t1c3 b1t2c3) (below b1t2c3 b1t3c3) (below b1t3c3 b1t4c3) (stack-of b1t1c3 b1c3) (stack-of b1t2c3 b1c3) (stack-of b1t3c3 b1c3) (below b1t0c4 b1t1c4) (below b1t1c4 b1t2c4) (below b1t2c4 b1t3c4) (below b1t3c4 b1t4c4) (stack-of b1t1c4 b1c4) (stack-of b1t2c4 b1c4) (stack-of b1t3c4 b1c4) (below b1t0c5 b1t1c5) (below b1t1c5 b1t2c5) (below b1t2c5 b1t3c5) (below b1t3c5 b1t4c5) (stack-of b1t1c5 b1c5) (stack-of b1t2c5 b1c5) (stack-of b1t3c5 b1c5) (right-of b1t1c1 b1t1c2) (covers b1t1c1 b1c1) (covers b1t1c1 b1c2) (right-of b1t1c2 b1t1c3) (covers b1t1c2 b1c2) (covers b1t1c2 b1c3) (right-of b1t1c3 b1t1c4) (covers b1t1c3 b1c3) (covers b1t1c3 b1c4) (right-of b1t1c4 b1t1c5) (covers b1t1c4 b1c4) (covers b1t1c4 b1c5) (right-of b1t2c1 b1t2c2) (covers b1t2c1 b1c1) (covers b1t2c1 b1c2) (right-of b1t2c2 b1t2c3) (covers b1t2c2 b1c2) (covers b1t2c2 b1c3) (right-of b1t2c3 b1t2c4) (covers b1t2c3 b1c3) (covers b1t2c3 b1c4) (right-of b1t2c4 b1t2c5) (covers b1t2c4 b1c4) (covers b1t2c4 b1c5) (right-of b1t3c1 b1t3c2) (covers b1t3c1 b1c1) (covers b1t3c1 b1c2) (right-of b1t3c2 b1t3c3) (covers b1t3c2 b1c2) (covers b1t3c2 b1c3) (right-of b1t3c3 b1t3c4) (covers b1t3c3 b1c3) (covers b1t3c3 b1c4) (right-of b1t3c4 b1t3c5) (covers b1t3c4 b1c4) (covers b1t3c4 b1c5) (ranked c1 r1) (ranked c2 r2) (ranked c3 r3) (ranked c4 r4) (ranked c5 r5) (ranked c6 r6) (ranked c7 r7) (ranked c8 r8) (ranked c9 r9) (next-rank r1 r2) (next-rank r2 r3) (next-rank r3 r4) (next-rank r4 r5) (next-rank r5 r6) (next-rank r6 r7) (next-rank r7 r8) (next-rank r8 r9) (next-rank r9 r10) (free b1t4c1) (free b1t4c2) (free b1t4c3) (free b1t4c4) (free b1t4c5)
functions:
  (rank-value r1): 1
  (rank-value r2): 2
  (rank-value r3): 3
  (rank-value r4): 4
  (rank-value r5): 5
  (rank-value r6): 6
  (rank-value r7): 7
  (rank-value r8): 8
  (rank-value r9): 9
  (rank-value r10): 10
cases:
  # ---- which task
  - rule: retrieve-in-turn
    name: "only the next retrieval; a return is not ranked and stays"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at c4 b1t2c1) (in-port c4) (small-at c2 b1t1c2) (in-port c2) (small-at e b1t1c3) (in-port e) (free b1t3c1) (free b1t2c2) (free b1t3c2) (free b1t2c3) (free b1t3c3) (free b1t1c4) (free b1t2c4) (free b1t3c4) (free b1t1c5) (free b1t2c5) (free b1t3c5) (turn r2) (to-return e)
    goals: (on-ship c1) (on-ship c2) (on-ship c4) (on-ship e)
    candidates: [(on-ship c4), (on-ship c2), (on-ship e), (on-ship c1)]
    expect: {kept: [(on-ship c2), (on-ship e)], dropped: [(on-ship c4), (on-ship c1)]}
  - rule: retrieve-in-turn
    name: "the first turn"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at c4 b1t2c1) (in-port c4) (small-at c2 b1t1c2) (in-port c2) (small-at c5 b1t1c3) (in-port c5) (free b1t3c1) (free b1t2c2) (free b1t3c2) (free b1t2c3) (free b1t3c3) (free b1t1c4) (free b1t2c4) (free b1t3c4) (free b1t1c5) (free b1t2c5) (free b1t3c5) (turn r1)
    goals: (on-ship c1) (on-ship c2)
    candidates: [(on-ship c2), (on-ship c1)]
    expect: {kept: [(on-ship c1)]}
  - rule: leave-when-uncovered
    name: "an uncovered return before a covered retrieval"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at c4 b1t2c1) (in-port c4) (small-at c2 b1t1c2) (in-port c2) (small-at e b1t1c3) (in-port e) (free b1t3c1) (free b1t2c2) (free b1t3c2) (free b1t2c3) (free b1t3c3) (free b1t1c4) (free b1t2c4) (free b1t3c4) (free b1t1c5) (free b1t2c5) (free b1t3c5) (turn r1) (to-return e)
    goals: (on-ship c1) (on-ship e)
    candidates: [(on-ship c1), (on-ship e)]
    expect: {order: [(on-ship e), (on-ship c1)], fired: true}
  - rule: leave-when-uncovered
    name: "an uncovered retrieval in turn goes first too"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at e b1t1c2) (in-port e) (small-at c5 b1t2c2) (in-port c5) (free b1t2c1) (free b1t3c1) (free b1t3c2) (free b1t1c3) (free b1t2c3) (free b1t3c3) (free b1t1c4) (free b1t2c4) (free b1t3c4) (free b1t1c5) (free b1t2c5) (free b1t3c5) (turn r1) (to-return e)
    goals: (on-ship c1) (on-ship e)
    candidates: [(on-ship e), (on-ship c1)]
    expect: {order: [(on-ship c1), (on-ship e)]}
  - rule: leave-when-uncovered
    name: "a covered return does not jump the queue"
    state: (small-at e b1t1c1) (in-port e) (small-at c1 b1t2c1) (in-port c1) (small-at c2 b1t1c2) (in-port c2) (free b1t3c1) (free b1t2c2) (free b1t3c2) (free b1t1c3) (free b1t2c3) (free b1t3c3) (free b1t1c4) (free b1t2c4) (free b1t3c4) (free b1t1c5) (free b1t2c5) (free b1t3c5) (turn r2) (to-return e)
    goals: (on-ship c2) (on-ship e)
    candidates: [(on-ship c2), (on-ship e)]
    expect: {order: [(on-ship c2), (on-ship e)]}
  - rule: leave-before-arriving
    name: "departures before arrivals"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at c4 b1t2c1) (in-port c4) (small-at c2 b1t1c2) (in-port c2) (small-at c5 b1t1c3) (in-port c5) (free b1t3c1) (free b1t2c2) (free b1t3c2) (free b1t2c3) (free b1t3c3) (free b1t1c4) (free b1t2c4) (free b1t3c4) (free b1t1c5) (free b1t2c5) (free b1t3c5) (turn r1) (on-ship m) (to-insert m)
    goals: (in-port m) (on-ship c1)
    candidates: [(in-port m), (on-ship c1)]
    expect: {order: [(on-ship c1), (in-port m)]}
  # ---- how to free a cell
  - rule: free-by-return-small
    name: "a blocker that is to return goes to the ship"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at e b1t2c1) (in-port e) (small-at c2 b1t1c2) (in-port c2) (small-at c5 b1t1c3) (in-port c5) (free b1t3c1) (free b1t2c2) (free b1t3c2) (free b1t2c3) (free b1t3c3) (free b1t1c4) (free b1t2c4) (free b1t3c4) (free b1t1c5) (free b1t2c5) (free b1t3c5) (turn r1) (to-return e)
    goal: (free b1t2c1)
    candidates: [relocate-small-restricted, return-small]
    expect: {order: [return-small, relocate-small-restricted], fired: true}
  - rule: free-by-return-small
    name: "a blocker that stays is relocated"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at c4 b1t2c1) (in-port c4) (small-at c2 b1t1c2) (in-port c2) (small-at c5 b1t1c3) (in-port c5) (free b1t3c1) (free b1t2c2) (free b1t3c2) (free b1t2c3) (free b1t3c3) (free b1t1c4) (free b1t2c4) (free b1t3c4) (free b1t1c5) (free b1t2c5) (free b1t3c5) (turn r1)
    goal: (free b1t2c1)
    candidates: [relocate-small-restricted, return-small]
    expect: {fired: false}
  - rule: free-by-return-large
    name: "a large blocker that is to return, met by its right half"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at c2 b1t1c2) (in-port c2) (small-at c5 b1t1c3) (in-port c5) (small-at c6 b1t1c4) (in-port c6) (small-at c3 b1t1c5) (in-port c3) (large-at big b1t2c1) (in-port big) (free b1t3c1) (free b1t3c2) (free b1t2c3) (free b1t3c3) (free b1t2c4) (free b1t3c4) (free b1t2c5) (free b1t3c5) (turn r1) (to-return big)
    goal: (free b1t2c2)
    candidates: [relocate-large-restricted, return-large]
    expect: {order: [return-large, relocate-large-restricted], fired: true}
  - rule: free-by-return-large
    name: "a large blocker that stays"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at c2 b1t1c2) (in-port c2) (small-at c5 b1t1c3) (in-port c5) (small-at c6 b1t1c4) (in-port c6) (small-at c3 b1t1c5) (in-port c3) (large-at big b1t2c1) (in-port big) (free b1t3c1) (free b1t3c2) (free b1t2c3) (free b1t3c3) (free b1t2c4) (free b1t3c4) (free b1t2c5) (free b1t3c5) (turn r1)
    goal: (free b1t2c2)
    candidates: [relocate-large-restricted, return-large]
    expect: {fired: false}
  - rule: no-retrieval-out-of-turn-small
    name: "a later container is relocated, not retrieved"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at c4 b1t2c1) (in-port c4) (small-at c2 b1t1c2) (in-port c2) (small-at c5 b1t1c3) (in-port c5) (free b1t3c1) (free b1t2c2) (free b1t3c2) (free b1t2c3) (free b1t3c3) (free b1t1c4) (free b1t2c4) (free b1t3c4) (free b1t1c5) (free b1t2c5) (free b1t3c5) (turn r1)
    goal: (free b1t2c1)
    candidates: [(retrieve-small c4 b1t2c1 b1t3c1 b1c1 r4 r5)]
    expect: {kept: [], dropped: [(retrieve-small c4 b1t2c1 b1t3c1 b1c1 r4 r5)]}
  - rule: no-retrieval-out-of-turn-small
    name: "the container in turn may leave"
    state: (small-at c2 b1t1c1) (in-port c2) (small-at c1 b1t2c1) (in-port c1) (free b1t3c1) (free b1t1c2) (free b1t2c2) (free b1t3c2) (free b1t1c3) (free b1t2c3) (free b1t3c3) (free b1t1c4) (free b1t2c4) (free b1t3c4) (free b1t1c5) (free b1t2c5) (free b1t3c5) (turn r1)
    goal: (free b1t2c1)
    candidates: [(retrieve-small c1 b1t2c1 b1t3c1 b1c1 r1 r2)]
    expect: {kept: [(retrieve-small c1 b1t2c1 b1t3c1 b1c1 r1 r2)], fired: false}
  - rule: no-retrieval-out-of-turn-large
    name: "a later large container is relocated"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at c2 b1t1c2) (in-port c2) (small-at c5 b1t1c3) (in-port c5) (small-at c6 b1t1c4) (in-port c6) (small-at c3 b1t1c5) (in-port c3) (large-at big b1t2c1) (in-port big) (free b1t3c1) (free b1t3c2) (free b1t2c3) (free b1t3c3) (free b1t2c4) (free b1t3c4) (free b1t2c5) (free b1t3c5) (turn r1) (ranked big r4)
    goal: (free b1t2c2)
    candidates: [(retrieve-large big b1t2c1 b1t2c2 b1t3c1 b1t3c2 b1c1 b1c2 r4 r5)]
    expect: {kept: []}
  - rule: no-retrieval-out-of-turn-large
    name: "the large container in turn may leave"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at c2 b1t1c2) (in-port c2) (small-at c5 b1t1c3) (in-port c5) (small-at c6 b1t1c4) (in-port c6) (small-at c3 b1t1c5) (in-port c3) (large-at big b1t2c1) (in-port big) (free b1t3c1) (free b1t3c2) (free b1t2c3) (free b1t3c3) (free b1t2c4) (free b1t3c4) (free b1t2c5) (free b1t3c5) (turn r4) (ranked big r4)
    goal: (free b1t2c2)
    candidates: [(retrieve-large big b1t2c1 b1t2c2 b1t3c1 b1t3c2 b1c1 b1c2 r4 r5)]
    expect: {kept: [(retrieve-large big b1t2c1 b1t2c2 b1t3c1 b1t3c2 b1c1 b1c2 r4 r5)], fired: false}
  # ---- which instance: the container where it stands
  - rule: retrieve-small-where-it-is
    name: "lift it from its cell"
    state: (small-at c2 b1t1c1) (in-port c2) (small-at c1 b1t2c1) (in-port c1) (free b1t3c1) (free b1t1c2) (free b1t2c2) (free b1t3c2) (free b1t1c3) (free b1t2c3) (free b1t3c3) (free b1t1c4) (free b1t2c4) (free b1t3c4) (free b1t1c5) (free b1t2c5) (free b1t3c5) (turn r1)
    goal: (on-ship c1)
    candidates: [(retrieve-small c1 b1t1c2 b1t2c2 b1c2 r1 r2), (retrieve-small c1 b1t2c1 b1t3c1 b1c1 r1 r2)]
    expect: {kept: [(retrieve-small c1 b1t2c1 b1t3c1 b1c1 r1 r2)]}
  - rule: retrieve-large-where-it-is
    name: "lift it from its cells"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at c2 b1t1c2) (in-port c2) (small-at c5 b1t1c3) (in-port c5) (small-at c6 b1t1c4) (in-port c6) (small-at c3 b1t1c5) (in-port c3) (large-at big b1t2c1) (in-port big) (free b1t3c1) (free b1t3c2) (free b1t2c3) (free b1t3c3) (free b1t2c4) (free b1t3c4) (free b1t2c5) (free b1t3c5) (turn r4) (ranked big r4)
    goal: (on-ship big)
    candidates: [(retrieve-large big b1t2c3 b1t2c4 b1t3c3 b1t3c4 b1c3 b1c4 r4 r5), (retrieve-large big b1t2c1 b1t2c2 b1t3c1 b1t3c2 b1c1 b1c2 r4 r5)]
    expect: {kept: [(retrieve-large big b1t2c1 b1t2c2 b1t3c1 b1t3c2 b1c1 b1c2 r4 r5)]}
  - rule: return-small-where-it-is
    name: "lift it from its cell"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at e b1t2c1) (in-port e) (small-at c2 b1t1c2) (in-port c2) (small-at c5 b1t1c3) (in-port c5) (free b1t3c1) (free b1t2c2) (free b1t3c2) (free b1t2c3) (free b1t3c3) (free b1t1c4) (free b1t2c4) (free b1t3c4) (free b1t1c5) (free b1t2c5) (free b1t3c5) (to-return e)
    goal: (on-ship e)
    candidates: [(return-small e b1t1c4 b1t2c4), (return-small e b1t2c1 b1t3c1)]
    expect: {kept: [(return-small e b1t2c1 b1t3c1)]}
  - rule: return-large-where-it-is
    name: "lift it from its cells"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at c2 b1t1c2) (in-port c2) (small-at c5 b1t1c3) (in-port c5) (small-at c6 b1t1c4) (in-port c6) (small-at c3 b1t1c5) (in-port c3) (large-at big b1t2c1) (in-port big) (free b1t3c1) (free b1t3c2) (free b1t2c3) (free b1t3c3) (free b1t2c4) (free b1t3c4) (free b1t2c5) (free b1t3c5) (to-return big)
    goal: (on-ship big)
    candidates: [(return-large big b1t2c2 b1t2c3 b1t3c2 b1t3c3), (return-large big b1t2c1 b1t2c2 b1t3c1 b1t3c2)]
    expect: {kept: [(return-large big b1t2c1 b1t2c2 b1t3c1 b1t3c2)]}
  - rule: aim-first
    name: "the aim before the blocker's own cover"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at c4 b1t2c1) (in-port c4) (small-at c5 b1t3c1) (in-port c5) (small-at c2 b1t1c2) (in-port c2) (free b1t4c1) (free b1t2c2) (free b1t3c2) (free b1t4c2) (turn r1) (restricted)
    goal: (free b1t2c1)
    candidates: [(free b1t3c1), (target-stack b1c1)]
    expect: {order: [(target-stack b1c1), (free b1t3c1)]}
  - rule: aim-small-where-it-is
    name: "the target where it stands"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at c4 b1t2c1) (in-port c4) (small-at c2 b1t1c2) (in-port c2) (small-at c5 b1t1c3) (in-port c5) (free b1t3c1) (free b1t2c2) (free b1t3c2) (free b1t2c3) (free b1t3c3) (free b1t1c4) (free b1t2c4) (free b1t3c4) (free b1t1c5) (free b1t2c5) (free b1t3c5) (turn r1) (restricted)
    goal: (target-stack b1c1)
    candidates: [(aim-small c1 b1t1c2 b1c2 r1), (aim-small c1 b1t1c1 b1c1 r1)]
    expect: {kept: [(aim-small c1 b1t1c1 b1c1 r1)]}
  - rule: aim-small-where-it-is
    name: "the next retrieval, not another container of its stack"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at c4 b1t2c1) (in-port c4) (small-at c2 b1t1c2) (in-port c2) (free b1t3c1) (free b1t2c2) (free b1t3c2) (turn r1) (restricted)
    goal: (target-stack b1c1)
    candidates: [(aim-small c4 b1t2c1 b1c1 r4), (aim-small c1 b1t1c1 b1c1 r1)]
    expect: {kept: [(aim-small c1 b1t1c1 b1c1 r1)]}
  - rule: aim-large-where-it-is
    name: "the large target where it stands"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at c2 b1t1c2) (in-port c2) (small-at c5 b1t1c3) (in-port c5) (small-at c6 b1t1c4) (in-port c6) (small-at c3 b1t1c5) (in-port c3) (large-at big b1t2c1) (in-port big) (free b1t3c1) (free b1t3c2) (free b1t2c3) (free b1t3c3) (free b1t2c4) (free b1t3c4) (free b1t2c5) (free b1t3c5) (turn r4) (ranked big r4) (restricted)
    goal: (target-stack b1c2)
    candidates: [(aim-large big b1t2c2 b1t2c3 b1c2 b1c3 r4), (aim-large big b1t2c1 b1t2c2 b1c1 b1c2 r4)]
    expect: {kept: [(aim-large big b1t2c1 b1t2c2 b1c1 b1c2 r4)]}
  - rule: only-the-occupant-small-restricted
    name: "a large occupant: no small container moves"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at c2 b1t1c2) (in-port c2) (small-at c5 b1t1c3) (in-port c5) (small-at c6 b1t1c4) (in-port c6) (small-at c3 b1t1c5) (in-port c3) (large-at big b1t2c1) (in-port big) (free b1t3c1) (free b1t3c2) (free b1t2c3) (free b1t3c3) (free b1t2c4) (free b1t3c4) (free b1t2c5) (free b1t3c5) (turn r1) (target c1) (target-stack b1c1)
    goal: (free b1t2c1)
    candidates: [(relocate-small-restricted c2 b1t2c1 b1t3c1 b1t2c3 b1t1c3 b1c1 b1c3)]
    expect: {kept: [], dropped: [(relocate-small-restricted c2 b1t2c1 b1t3c1 b1t2c3 b1t1c3 b1c1 b1c3)]}
  - rule: only-the-occupant-small-restricted
    name: "the small occupant stays a candidate"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at c4 b1t2c1) (in-port c4) (small-at c2 b1t1c2) (in-port c2) (small-at c5 b1t1c3) (in-port c5) (free b1t3c1) (free b1t2c2) (free b1t3c2) (free b1t2c3) (free b1t3c3) (free b1t1c4) (free b1t2c4) (free b1t3c4) (free b1t1c5) (free b1t2c5) (free b1t3c5) (turn r1) (target c1) (target-stack b1c1)
    goal: (free b1t2c1)
    candidates: [(relocate-small-restricted c4 b1t2c1 b1t3c1 b1t2c2 b1t1c2 b1c1 b1c2)]
    expect: {kept: [(relocate-small-restricted c4 b1t2c1 b1t3c1 b1t2c2 b1t1c2 b1c1 b1c2)], fired: false}
  - rule: large-from-the-target-stack
    name: "the large blocker is moved off the target's stack, not its other one"
    state: (small-at c9 b1t1c1) (in-port c9) (small-at c1 b1t1c2) (in-port c1) (small-at c5 b1t1c3) (in-port c5) (large-at big b1t2c1) (in-port big) (free b1t3c1) (free b1t3c2) (free b1t2c3) (free b1t3c3) (free b1t1c4) (free b1t2c4) (free b1t3c4) (turn r1) (ranked c1 r1) (restricted)
    goal: (free b1t2c2)
    candidates: [(relocate-large-restricted big b1t2c1 b1t2c2 b1t3c1 b1t3c2 b1t2c3 b1t2c4 b1t1c3 b1t1c4 b1c1 b1c3 b1c4), (relocate-large-restricted big b1t2c1 b1t2c2 b1t3c1 b1t3c2 b1t2c3 b1t2c4 b1t1c3 b1t1c4 b1c2 b1c3 b1c4)]
    expect: {kept: [(relocate-large-restricted big b1t2c1 b1t2c2 b1t3c1 b1t3c2 b1t2c3 b1t2c4 b1t1c3 b1t1c4 b1c2 b1c3 b1c4)]}
  - rule: only-the-occupant-large-restricted
    name: "a small occupant: no large container moves"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at c4 b1t2c1) (in-port c4) (small-at c2 b1t1c2) (in-port c2) (small-at c5 b1t1c3) (in-port c5) (free b1t3c1) (free b1t2c2) (free b1t3c2) (free b1t2c3) (free b1t3c3) (free b1t1c4) (free b1t2c4) (free b1t3c4) (free b1t1c5) (free b1t2c5) (free b1t3c5) (turn r1) (large-at big b1t1c4) (in-port big) (target c1) (target-stack b1c1)
    goal: (free b1t2c1)
    candidates: [(relocate-large-restricted big b1t1c4 b1t1c5 b1t2c4 b1t2c5 b1t2c2 b1t2c3 b1t1c2 b1t1c3 b1c4 b1c2 b1c3)]
    expect: {kept: [], dropped: [(relocate-large-restricted big b1t1c4 b1t1c5 b1t2c4 b1t2c5 b1t2c2 b1t2c3 b1t1c2 b1t1c3 b1c4 b1c2 b1c3)]}
  - rule: only-the-occupant-small
    name: "a large occupant: no small container moves (free relocations)"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at c2 b1t1c2) (in-port c2) (small-at c5 b1t1c3) (in-port c5) (small-at c6 b1t1c4) (in-port c6) (small-at c3 b1t1c5) (in-port c3) (large-at big b1t2c1) (in-port big) (free b1t3c1) (free b1t3c2) (free b1t2c3) (free b1t3c3) (free b1t2c4) (free b1t3c4) (free b1t2c5) (free b1t3c5) (turn r1)
    goal: (free b1t2c1)
    candidates: [(relocate-small c2 b1t2c1 b1t3c1 b1t2c3 b1t1c3)]
    expect: {kept: [], dropped: [(relocate-small c2 b1t2c1 b1t3c1 b1t2c3 b1t1c3)]}
  - rule: only-the-occupant-large
    name: "a small occupant: no large container moves (free relocations)"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at c4 b1t2c1) (in-port c4) (small-at c2 b1t1c2) (in-port c2) (small-at c5 b1t1c3) (in-port c5) (free b1t3c1) (free b1t2c2) (free b1t3c2) (free b1t2c3) (free b1t3c3) (free b1t1c4) (free b1t2c4) (free b1t3c4) (free b1t1c5) (free b1t2c5) (free b1t3c5) (turn r1) (large-at big b1t1c4) (in-port big)
    goal: (free b1t2c1)
    candidates: [(relocate-large big b1t1c4 b1t1c5 b1t2c4 b1t2c5 b1t2c2 b1t2c3 b1t1c2 b1t1c3)]
    expect: {kept: [], dropped: [(relocate-large big b1t1c4 b1t1c5 b1t2c4 b1t2c5 b1t2c2 b1t2c3 b1t1c2 b1t1c3)]}
  - rule: aim-small-where-it-is
    name: "a large target: no small container is aimed at"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at c2 b1t1c2) (in-port c2) (small-at c5 b1t1c3) (in-port c5) (small-at c6 b1t1c4) (in-port c6) (small-at c3 b1t1c5) (in-port c3) (large-at big b1t2c1) (in-port big) (free b1t3c1) (free b1t3c2) (free b1t2c3) (free b1t3c3) (free b1t2c4) (free b1t3c4) (free b1t2c5) (free b1t3c5) (turn r1) (ranked big r1) (restricted)
    goal: (target-stack b1c1)
    candidates: [(aim-small c1 b1t1c1 b1c1 r2)]
    expect: {kept: [], dropped: [(aim-small c1 b1t1c1 b1c1 r2)]}
  # ---- relocations (restricted, small): the occupant, onto a top, min-max
  - rule: move-the-occupant-small-restricted
    name: "the container in the cell moves"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at c4 b1t2c1) (in-port c4) (small-at c2 b1t1c2) (in-port c2) (small-at c5 b1t1c3) (in-port c5) (free b1t3c1) (free b1t2c2) (free b1t3c2) (free b1t2c3) (free b1t3c3) (free b1t1c4) (free b1t2c4) (free b1t3c4) (free b1t1c5) (free b1t2c5) (free b1t3c5) (turn r1) (target c1) (target-stack b1c1)
    goal: (free b1t2c1)
    candidates: [(relocate-small-restricted c5 b1t2c1 b1t3c1 b1t2c2 b1t1c2 b1c1 b1c2), (relocate-small-restricted c4 b1t2c1 b1t3c1 b1t2c2 b1t1c2 b1c1 b1c2)]
    expect: {kept: [(relocate-small-restricted c4 b1t2c1 b1t3c1 b1t2c2 b1t1c2 b1c1 b1c2)]}
  - rule: onto-a-top-small-restricted
    name: "valid tops only (not a full cell, not in the air, not the target stack)"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at c4 b1t2c1) (in-port c4) (small-at c2 b1t1c2) (in-port c2) (small-at c5 b1t1c3) (in-port c5) (free b1t3c1) (free b1t2c2) (free b1t3c2) (free b1t2c3) (free b1t3c3) (free b1t1c4) (free b1t2c4) (free b1t3c4) (free b1t1c5) (free b1t2c5) (free b1t3c5) (turn r1) (target c1) (target-stack b1c1)
    goal: (free b1t2c1)
    candidates: [(relocate-small-restricted c4 b1t2c1 b1t3c1 b1t1c3 b1t0c3 b1c1 b1c3), (relocate-small-restricted c4 b1t2c1 b1t3c1 b1t3c2 b1t2c2 b1c1 b1c2), (relocate-small-restricted c4 b1t2c1 b1t3c1 b1t2c2 b1t1c2 b1c1 b1c2), (relocate-small-restricted c4 b1t2c1 b1t3c1 b1t3c1 b1t2c1 b1c1 b1c1), (relocate-small-restricted c4 b1t2c1 b1t3c1 b1t1c4 b1t0c4 b1c1 b1c4)]
    expect: {kept: [(relocate-small-restricted c4 b1t2c1 b1t3c1 b1t2c2 b1t1c2 b1c1 b1c2), (relocate-small-restricted c4 b1t2c1 b1t3c1 b1t1c4 b1t0c4 b1c1 b1c4)]}
  - rule: min-max-small-restricted
    name: "a stack it does not block beats one it blocks"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at c4 b1t2c1) (in-port c4) (small-at c2 b1t1c2) (in-port c2) (small-at c5 b1t1c3) (in-port c5) (small-at c7 b1t1c4) (in-port c7) (small-at c8 b1t2c4) (in-port c8) (small-at c9 b1t3c4) (in-port c9) (small-at c6 b1t1c5) (in-port c6) (small-at c3 b1t2c5) (in-port c3) (small-at c10 b1t3c5) (in-port c10) (free b1t3c1) (free b1t2c2) (free b1t3c2) (free b1t2c3) (free b1t3c3) (turn r1) (target c1) (target-stack b1c1)
    candidates: [(relocate-small-restricted c4 b1t2c1 b1t3c1 b1t2c2 b1t1c2 b1c1 b1c2), (relocate-small-restricted c4 b1t2c1 b1t3c1 b1t2c3 b1t1c3 b1c1 b1c3)]
    expect: {order: [(relocate-small-restricted c4 b1t2c1 b1t3c1 b1t2c3 b1t1c3 b1c1 b1c3), (relocate-small-restricted c4 b1t2c1 b1t3c1 b1t2c2 b1t1c2 b1c1 b1c2)]}
  - rule: min-max-small-restricted
    name: "of the stacks it fits, the most urgent (keep later ones free)"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at c3 b1t2c1) (in-port c3) (small-at c5 b1t1c2) (in-port c5) (small-at c4 b1t1c3) (in-port c4) (small-at c7 b1t1c4) (in-port c7) (small-at c8 b1t2c4) (in-port c8) (small-at c9 b1t3c4) (in-port c9) (small-at c6 b1t1c5) (in-port c6) (small-at c2 b1t2c5) (in-port c2) (small-at c10 b1t3c5) (in-port c10) (free b1t3c1) (free b1t2c2) (free b1t3c2) (free b1t2c3) (free b1t3c3) (turn r1) (target c1) (target-stack b1c1)
    candidates: [(relocate-small-restricted c3 b1t2c1 b1t3c1 b1t2c2 b1t1c2 b1c1 b1c2), (relocate-small-restricted c3 b1t2c1 b1t3c1 b1t2c3 b1t1c3 b1c1 b1c3)]
    expect: {order: [(relocate-small-restricted c3 b1t2c1 b1t3c1 b1t2c3 b1t1c3 b1c1 b1c3), (relocate-small-restricted c3 b1t2c1 b1t3c1 b1t2c2 b1t1c2 b1c1 b1c2)]}
  - rule: min-max-small-restricted
    name: "it blocks everywhere: the least urgent stack"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at c6 b1t2c1) (in-port c6) (small-at c2 b1t1c2) (in-port c2) (small-at c4 b1t1c3) (in-port c4) (small-at c7 b1t1c4) (in-port c7) (small-at c8 b1t2c4) (in-port c8) (small-at c9 b1t3c4) (in-port c9) (small-at c5 b1t1c5) (in-port c5) (small-at c3 b1t2c5) (in-port c3) (small-at c10 b1t3c5) (in-port c10) (free b1t3c1) (free b1t2c2) (free b1t3c2) (free b1t2c3) (free b1t3c3) (turn r1) (target c1) (target-stack b1c1)
    candidates: [(relocate-small-restricted c6 b1t2c1 b1t3c1 b1t2c2 b1t1c2 b1c1 b1c2), (relocate-small-restricted c6 b1t2c1 b1t3c1 b1t2c3 b1t1c3 b1c1 b1c3)]
    expect: {order: [(relocate-small-restricted c6 b1t2c1 b1t3c1 b1t2c3 b1t1c3 b1c1 b1c3), (relocate-small-restricted c6 b1t2c1 b1t3c1 b1t2c2 b1t1c2 b1c1 b1c2)]}
  - rule: min-max-small-restricted
    name: "an empty stack only when no occupied stack fits"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at c3 b1t2c1) (in-port c3) (small-at c5 b1t1c3) (in-port c5) (small-at c7 b1t1c4) (in-port c7) (small-at c8 b1t2c4) (in-port c8) (small-at c9 b1t3c4) (in-port c9) (small-at c6 b1t1c5) (in-port c6) (small-at c2 b1t2c5) (in-port c2) (small-at c10 b1t3c5) (in-port c10) (free b1t3c1) (free b1t1c2) (free b1t2c2) (free b1t3c2) (free b1t2c3) (free b1t3c3) (turn r1) (target c1) (target-stack b1c1)
    candidates: [(relocate-small-restricted c3 b1t2c1 b1t3c1 b1t1c2 b1t0c2 b1c1 b1c2), (relocate-small-restricted c3 b1t2c1 b1t3c1 b1t2c3 b1t1c3 b1c1 b1c3)]
    expect: {order: [(relocate-small-restricted c3 b1t2c1 b1t3c1 b1t2c3 b1t1c3 b1c1 b1c3), (relocate-small-restricted c3 b1t2c1 b1t3c1 b1t1c2 b1t0c2 b1c1 b1c2)]}
  - rule: min-max-small-restricted
    name: "a container to return makes its stack urgent"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at c6 b1t2c1) (in-port c6) (small-at e b1t1c2) (in-port e) (small-at c2 b1t1c3) (in-port c2) (small-at c7 b1t1c4) (in-port c7) (small-at c8 b1t2c4) (in-port c8) (small-at c4 b1t3c4) (in-port c4) (small-at c5 b1t1c5) (in-port c5) (small-at c3 b1t2c5) (in-port c3) (small-at c10 b1t3c5) (in-port c10) (free b1t3c1) (free b1t2c2) (free b1t3c2) (free b1t2c3) (free b1t3c3) (turn r1) (target c1) (target-stack b1c1) (to-return e)
    candidates: [(relocate-small-restricted c6 b1t2c1 b1t3c1 b1t2c2 b1t1c2 b1c1 b1c2), (relocate-small-restricted c6 b1t2c1 b1t3c1 b1t2c3 b1t1c3 b1c1 b1c3)]
    expect: {order: [(relocate-small-restricted c6 b1t2c1 b1t3c1 b1t2c3 b1t1c3 b1c1 b1c3), (relocate-small-restricted c6 b1t2c1 b1t3c1 b1t2c2 b1t1c2 b1c1 b1c2)]}
  - rule: min-max-small-restricted
    name: "equally good: the lower stack"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at c3 b1t2c1) (in-port c3) (small-at s b1t1c2) (in-port s) (small-at c7 b1t1c4) (in-port c7) (small-at c8 b1t2c4) (in-port c8) (small-at c9 b1t3c4) (in-port c9) (small-at t b1t1c5) (in-port t) (small-at u b1t2c5) (in-port u) (free b1t3c1) (free b1t2c2) (free b1t3c2) (free b1t1c3) (free b1t2c3) (free b1t3c3) (free b1t3c5) (turn r1) (target c1) (target-stack b1c1)
    candidates: [(relocate-small-restricted c3 b1t2c1 b1t3c1 b1t3c5 b1t2c5 b1c1 b1c5), (relocate-small-restricted c3 b1t2c1 b1t3c1 b1t2c2 b1t1c2 b1c1 b1c2)]
    expect: {order: [(relocate-small-restricted c3 b1t2c1 b1t3c1 b1t2c2 b1t1c2 b1c1 b1c2), (relocate-small-restricted c3 b1t2c1 b1t3c1 b1t3c5 b1t2c5 b1c1 b1c5)]}
  # ---- relocations (restricted, large)
  - rule: move-the-occupant-large-restricted
    name: "freeing the right half moves the large container"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at c2 b1t1c2) (in-port c2) (small-at c5 b1t1c3) (in-port c5) (small-at c6 b1t1c4) (in-port c6) (small-at c3 b1t1c5) (in-port c3) (large-at big b1t2c1) (in-port big) (free b1t3c1) (free b1t3c2) (free b1t2c3) (free b1t3c3) (free b1t2c4) (free b1t3c4) (free b1t2c5) (free b1t3c5) (turn r1) (target c1) (target-stack b1c1) (ranked big r4) (in-port huge) (large-at huge b1t2c3)
    goal: (free b1t2c2)
    candidates: [(relocate-large-restricted huge b1t2c1 b1t2c2 b1t3c1 b1t3c2 b1t2c3 b1t2c4 b1t1c3 b1t1c4 b1c1 b1c3 b1c4), (relocate-large-restricted big b1t2c1 b1t2c2 b1t3c1 b1t3c2 b1t2c3 b1t2c4 b1t1c3 b1t1c4 b1c1 b1c3 b1c4)]
    expect: {kept: [(relocate-large-restricted big b1t2c1 b1t2c2 b1t3c1 b1t3c2 b1t2c3 b1t2c4 b1t1c3 b1t1c4 b1c1 b1c3 b1c4)]}
  - rule: onto-a-top-large-restricted
    name: "two full cells under both halves"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at c2 b1t1c2) (in-port c2) (small-at c5 b1t1c3) (in-port c5) (small-at c6 b1t1c4) (in-port c6) (large-at big b1t2c1) (in-port big) (free b1t3c1) (free b1t3c2) (free b1t2c3) (free b1t3c3) (free b1t2c4) (free b1t3c4) (free b1t1c5) (free b1t2c5) (free b1t3c5) (turn r1) (target c1) (target-stack b1c1) (ranked big r4)
    candidates: [(relocate-large-restricted big b1t2c1 b1t2c2 b1t3c1 b1t3c2 b1t2c4 b1t2c5 b1t1c4 b1t1c5 b1c1 b1c4 b1c5), (relocate-large-restricted big b1t2c1 b1t2c2 b1t3c1 b1t3c2 b1t2c3 b1t2c4 b1t1c3 b1t1c4 b1c1 b1c3 b1c4)]
    expect: {kept: [(relocate-large-restricted big b1t2c1 b1t2c2 b1t3c1 b1t3c2 b1t2c3 b1t2c4 b1t1c3 b1t1c4 b1c1 b1c3 b1c4)]}
  - rule: min-max-large-restricted
    name: "the pair of stacks it blocks nobody on"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at c2 b1t1c2) (in-port c2) (small-at c5 b1t1c3) (in-port c5) (small-at c6 b1t1c4) (in-port c6) (small-at c3 b1t1c5) (in-port c3) (large-at big b1t2c1) (in-port big) (free b1t3c1) (free b1t3c2) (free b1t2c3) (free b1t3c3) (free b1t2c4) (free b1t3c4) (free b1t2c5) (free b1t3c5) (turn r1) (target c1) (target-stack b1c1) (ranked big r4)
    candidates: [(relocate-large-restricted big b1t2c1 b1t2c2 b1t3c1 b1t3c2 b1t2c4 b1t2c5 b1t1c4 b1t1c5 b1c1 b1c4 b1c5), (relocate-large-restricted big b1t2c1 b1t2c2 b1t3c1 b1t3c2 b1t2c3 b1t2c4 b1t1c3 b1t1c4 b1c1 b1c3 b1c4)]
    expect: {order: [(relocate-large-restricted big b1t2c1 b1t2c2 b1t3c1 b1t3c2 b1t2c3 b1t2c4 b1t1c3 b1t1c4 b1c1 b1c3 b1c4), (relocate-large-restricted big b1t2c1 b1t2c2 b1t3c1 b1t3c2 b1t2c4 b1t2c5 b1t1c4 b1t1c5 b1c1 b1c4 b1c5)]}
  # ---- relocations (free)
  - rule: move-the-occupant-small
    name: "the container in the cell moves"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at c4 b1t2c1) (in-port c4) (small-at c2 b1t1c2) (in-port c2) (small-at c5 b1t1c3) (in-port c5) (free b1t3c1) (free b1t2c2) (free b1t3c2) (free b1t2c3) (free b1t3c3) (free b1t1c4) (free b1t2c4) (free b1t3c4) (free b1t1c5) (free b1t2c5) (free b1t3c5) (turn r1)
    goal: (free b1t2c1)
    candidates: [(relocate-small c2 b1t2c1 b1t3c1 b1t2c2 b1t1c2), (relocate-small c4 b1t2c1 b1t3c1 b1t2c2 b1t1c2)]
    expect: {kept: [(relocate-small c4 b1t2c1 b1t3c1 b1t2c2 b1t1c2)]}
  - rule: onto-a-top-small
    name: "valid tops only"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at c4 b1t2c1) (in-port c4) (small-at c2 b1t1c2) (in-port c2) (small-at c5 b1t1c3) (in-port c5) (free b1t3c1) (free b1t2c2) (free b1t3c2) (free b1t2c3) (free b1t3c3) (free b1t1c4) (free b1t2c4) (free b1t3c4) (free b1t1c5) (free b1t2c5) (free b1t3c5) (turn r1)
    goal: (free b1t2c1)
    candidates: [(relocate-small c4 b1t2c1 b1t3c1 b1t3c2 b1t2c2), (relocate-small c4 b1t2c1 b1t3c1 b1t1c3 b1t0c3), (relocate-small c4 b1t2c1 b1t3c1 b1t1c5 b1t0c5)]
    expect: {kept: [(relocate-small c4 b1t2c1 b1t3c1 b1t1c5 b1t0c5)]}
  - rule: min-max-small
    name: "min-max first, then the shorter move"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at c3 b1t2c1) (in-port c3) (small-at c2 b1t1c2) (in-port c2) (small-at c9 b1t1c5) (in-port c9) (free b1t3c1) (free b1t2c2) (free b1t3c2) (free b1t1c3) (free b1t2c3) (free b1t3c3) (free b1t1c4) (free b1t2c4) (free b1t3c4) (free b1t2c5) (free b1t3c5) (turn r1)
    functions: {'(move-cost b1t2c1 b1t1c4)': 316, '(move-cost b1t2c1 b1t2c2)': 100, '(move-cost b1t2c1 b1t1c3)': 224}
    candidates: [(relocate-small c3 b1t2c1 b1t3c1 b1t1c4 b1t0c4), (relocate-small c3 b1t2c1 b1t3c1 b1t2c2 b1t1c2), (relocate-small c3 b1t2c1 b1t3c1 b1t1c3 b1t0c3)]
    expect: {order: [(relocate-small c3 b1t2c1 b1t3c1 b1t1c3 b1t0c3), (relocate-small c3 b1t2c1 b1t3c1 b1t1c4 b1t0c4), (relocate-small c3 b1t2c1 b1t3c1 b1t2c2 b1t1c2)]}
  - rule: min-max-small
    name: "a container that stays fits on stacks no retrieval needs"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at s b1t2c1) (in-port s) (small-at c2 b1t1c2) (in-port c2) (small-at t b1t1c3) (in-port t) (free b1t3c1) (free b1t2c2) (free b1t3c2) (free b1t2c3) (free b1t3c3) (free b1t1c4) (free b1t2c4) (free b1t3c4) (free b1t1c5) (free b1t2c5) (free b1t3c5) (turn r1)
    functions: {'(move-cost b1t2c1 b1t2c2)': 100, '(move-cost b1t2c1 b1t2c3)': 200}
    candidates: [(relocate-small s b1t2c1 b1t3c1 b1t2c2 b1t1c2), (relocate-small s b1t2c1 b1t3c1 b1t2c3 b1t1c3)]
    expect: {order: [(relocate-small s b1t2c1 b1t3c1 b1t2c3 b1t1c3), (relocate-small s b1t2c1 b1t3c1 b1t2c2 b1t1c2)]}
  - rule: min-max-small
    name: "equal moves: off the cells near the ship while arrivals wait"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at c3 b1t2c1) (in-port c3) (small-at c2 b1t1c3) (in-port c2) (small-at c9 b1t1c5) (in-port c9) (free b1t3c1) (free b1t1c2) (free b1t2c2) (free b1t3c2) (free b1t2c3) (free b1t3c3) (free b1t1c4) (free b1t2c4) (free b1t3c4) (free b1t2c5) (free b1t3c5) (turn r1) (on-ship m) (to-insert m)
    functions: {'(move-cost b1t2c1 b1t1c2)': 200, '(move-cost b1t2c1 b1t1c4)': 200, '(ship-cost b1t1c2)': 200, '(ship-cost b1t1c4)': 400}
    candidates: [(relocate-small c3 b1t2c1 b1t3c1 b1t1c2 b1t0c2), (relocate-small c3 b1t2c1 b1t3c1 b1t1c4 b1t0c4)]
    expect: {order: [(relocate-small c3 b1t2c1 b1t3c1 b1t1c4 b1t0c4), (relocate-small c3 b1t2c1 b1t3c1 b1t1c2 b1t0c2)]}
  - rule: min-max-small
    name: "no arrivals: the near cell is as good"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at c3 b1t2c1) (in-port c3) (small-at c2 b1t1c3) (in-port c2) (small-at c9 b1t1c5) (in-port c9) (free b1t3c1) (free b1t1c2) (free b1t2c2) (free b1t3c2) (free b1t2c3) (free b1t3c3) (free b1t1c4) (free b1t2c4) (free b1t3c4) (free b1t2c5) (free b1t3c5) (turn r1)
    functions: {'(move-cost b1t2c1 b1t1c2)': 200, '(move-cost b1t2c1 b1t1c4)': 200, '(ship-cost b1t1c2)': 200, '(ship-cost b1t1c4)': 400}
    candidates: [(relocate-small c3 b1t2c1 b1t3c1 b1t1c2 b1t0c2), (relocate-small c3 b1t2c1 b1t3c1 b1t1c4 b1t0c4)]
    expect: {order: [(relocate-small c3 b1t2c1 b1t3c1 b1t1c2 b1t0c2), (relocate-small c3 b1t2c1 b1t3c1 b1t1c4 b1t0c4)]}
  - rule: move-the-occupant-large
    name: "freeing the left half moves the large container"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at c2 b1t1c2) (in-port c2) (small-at c5 b1t1c3) (in-port c5) (small-at c6 b1t1c4) (in-port c6) (small-at c3 b1t1c5) (in-port c3) (large-at big b1t2c1) (in-port big) (large-at huge b1t2c3) (in-port huge) (free b1t3c1) (free b1t3c2) (free b1t3c3) (free b1t3c4) (free b1t2c5) (free b1t3c5) (turn r1)
    goal: (free b1t2c1)
    candidates: [(relocate-large huge b1t2c1 b1t2c2 b1t3c1 b1t3c2 b1t3c3 b1t3c4 b1t2c3 b1t2c4), (relocate-large big b1t2c1 b1t2c2 b1t3c1 b1t3c2 b1t3c3 b1t3c4 b1t2c3 b1t2c4)]
    expect: {kept: [(relocate-large big b1t2c1 b1t2c2 b1t3c1 b1t3c2 b1t3c3 b1t3c4 b1t2c3 b1t2c4)]}
  - rule: onto-a-top-large
    name: "two full cells under both halves"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at c2 b1t1c2) (in-port c2) (small-at c5 b1t1c3) (in-port c5) (small-at c6 b1t1c4) (in-port c6) (large-at big b1t2c1) (in-port big) (free b1t3c1) (free b1t3c2) (free b1t2c3) (free b1t3c3) (free b1t2c4) (free b1t3c4) (free b1t1c5) (free b1t2c5) (free b1t3c5) (turn r1)
    candidates: [(relocate-large big b1t2c1 b1t2c2 b1t3c1 b1t3c2 b1t2c4 b1t2c5 b1t1c4 b1t1c5), (relocate-large big b1t2c1 b1t2c2 b1t3c1 b1t3c2 b1t1c4 b1t1c5 b1t0c4 b1t0c5), (relocate-large big b1t2c1 b1t2c2 b1t3c1 b1t3c2 b1t2c3 b1t2c4 b1t1c3 b1t1c4)]
    expect: {kept: [(relocate-large big b1t2c1 b1t2c2 b1t3c1 b1t3c2 b1t2c3 b1t2c4 b1t1c3 b1t1c4)]}
  - rule: min-max-large
    name: "the pair it blocks nobody on, then the shorter move"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at c2 b1t1c2) (in-port c2) (small-at c5 b1t1c3) (in-port c5) (small-at c6 b1t1c4) (in-port c6) (small-at c3 b1t1c5) (in-port c3) (large-at big b1t2c1) (in-port big) (free b1t3c1) (free b1t3c2) (free b1t2c3) (free b1t3c3) (free b1t2c4) (free b1t3c4) (free b1t2c5) (free b1t3c5) (turn r1) (ranked big r4)
    functions: {'(move-cost b1t2c1 b1t2c4)': 300, '(move-cost b1t2c1 b1t2c3)': 200}
    candidates: [(relocate-large big b1t2c1 b1t2c2 b1t3c1 b1t3c2 b1t2c4 b1t2c5 b1t1c4 b1t1c5), (relocate-large big b1t2c1 b1t2c2 b1t3c1 b1t3c2 b1t2c3 b1t2c4 b1t1c3 b1t1c4)]
    expect: {order: [(relocate-large big b1t2c1 b1t2c2 b1t3c1 b1t3c2 b1t2c3 b1t2c4 b1t1c3 b1t1c4), (relocate-large big b1t2c1 b1t2c2 b1t3c1 b1t3c2 b1t2c4 b1t2c5 b1t1c4 b1t1c5)]}
  # ---- insertions
  - rule: insert-small-onto-a-top
    name: "onto the floor or a full cell, not in the air"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at c4 b1t2c1) (in-port c4) (small-at c2 b1t1c2) (in-port c2) (small-at c5 b1t1c3) (in-port c5) (free b1t3c1) (free b1t2c2) (free b1t3c2) (free b1t2c3) (free b1t3c3) (free b1t1c4) (free b1t2c4) (free b1t3c4) (free b1t1c5) (free b1t2c5) (free b1t3c5) (on-ship m) (to-insert m)
    goal: (in-port m)
    candidates: [(insert-small m b1t3c2 b1t2c2), (insert-small m b1t1c2 b1t0c2), (insert-small m b1t2c3 b1t1c3)]
    expect: {kept: [(insert-small m b1t2c3 b1t1c3)]}
  - rule: insert-small-where-it-blocks-nobody
    name: "an empty stack, not on a container to retrieve"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at c4 b1t2c1) (in-port c4) (small-at c2 b1t1c2) (in-port c2) (small-at c5 b1t1c3) (in-port c5) (free b1t3c1) (free b1t2c2) (free b1t3c2) (free b1t2c3) (free b1t3c3) (free b1t1c4) (free b1t2c4) (free b1t3c4) (free b1t1c5) (free b1t2c5) (free b1t3c5) (on-ship m) (to-insert m)
    goal: (in-port m)
    functions: {'(ship-cost b1t2c3)': 300, '(ship-cost b1t1c4)': 400, '(ship-cost b1t1c5)': 500}
    candidates: [(insert-small m b1t2c3 b1t1c3), (insert-small m b1t1c5 b1t0c5), (insert-small m b1t1c4 b1t0c4)]
    expect: {order: [(insert-small m b1t1c4 b1t0c4), (insert-small m b1t1c5 b1t0c5), (insert-small m b1t2c3 b1t1c3)]}
  - rule: insert-small-where-it-blocks-nobody
    name: "no free stack: on the least urgent"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at c4 b1t2c1) (in-port c4) (small-at c2 b1t1c2) (in-port c2) (small-at c5 b1t1c3) (in-port c5) (small-at c3 b1t1c4) (in-port c3) (small-at c6 b1t1c5) (in-port c6) (free b1t3c1) (free b1t2c2) (free b1t3c2) (free b1t2c3) (free b1t3c3) (free b1t2c4) (free b1t3c4) (free b1t2c5) (free b1t3c5) (on-ship m) (to-insert m)
    goal: (in-port m)
    functions: {'(ship-cost b1t2c2)': 200, '(ship-cost b1t2c3)': 300, '(ship-cost b1t2c5)': 500}
    candidates: [(insert-small m b1t2c2 b1t1c2), (insert-small m b1t2c5 b1t1c5), (insert-small m b1t2c3 b1t1c3)]
    expect: {order: [(insert-small m b1t2c5 b1t1c5), (insert-small m b1t2c3 b1t1c3), (insert-small m b1t2c2 b1t1c2)]}
  - rule: insert-large-onto-a-top
    name: "both halves supported"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at c2 b1t1c2) (in-port c2) (small-at c5 b1t1c3) (in-port c5) (free b1t2c1) (free b1t3c1) (free b1t2c2) (free b1t3c2) (free b1t2c3) (free b1t3c3) (free b1t1c4) (free b1t2c4) (free b1t3c4) (free b1t1c5) (free b1t2c5) (free b1t3c5) (on-ship big) (to-insert big)
    goal: (in-port big)
    candidates: [(insert-large big b1t2c3 b1t2c4 b1t1c3 b1t1c4), (insert-large big b1t1c4 b1t1c5 b1t0c4 b1t0c5), (insert-large big b1t2c1 b1t2c2 b1t1c1 b1t1c2)]
    expect: {kept: [(insert-large big b1t1c4 b1t1c5 b1t0c4 b1t0c5), (insert-large big b1t2c1 b1t2c2 b1t1c1 b1t1c2)]}
  - rule: insert-large-where-it-blocks-nobody
    name: "on two stacks no retrieval needs"
    state: (small-at c1 b1t1c1) (in-port c1) (small-at c2 b1t1c2) (in-port c2) (small-at s b1t1c3) (in-port s) (small-at t b1t1c4) (in-port t) (free b1t2c1) (free b1t3c1) (free b1t2c2) (free b1t3c2) (free b1t2c3) (free b1t3c3) (free b1t2c4) (free b1t3c4) (free b1t1c5) (free b1t2c5) (free b1t3c5) (on-ship big) (to-insert big)
    goal: (in-port big)
    functions: {'(ship-cost b1t2c1)': 100, '(ship-cost b1t2c3)': 300}
    candidates: [(insert-large big b1t2c1 b1t2c2 b1t1c1 b1t1c2), (insert-large big b1t2c3 b1t2c4 b1t1c3 b1t1c4)]
    expect: {order: [(insert-large big b1t2c3 b1t2c4 b1t1c3 b1t1c4), (insert-large big b1t2c1 b1t2c2 b1t1c1 b1t1c2)]}
