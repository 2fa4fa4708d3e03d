% Planning module for shortest plans by incremental (multi-shot) solving, as in clingo's
% iclingo example: ground base, then step(t)/check(t) for t = 1, 2, ... and solve with
% query(t) true until an answer set exists; its occurs/2 atoms are the plan.
%
% Provides occurs(put(B,L),t-1): at most one put per step (sequential plans), chosen among
%   candidate(B,L) (every put but those a pruning module declares pruned/2), the goal
%   test at the queried horizon, and part minimal_puts(t) (fewest puts, for plans that wait).
% Needs domain.lp (holds/2, -occurs/2 executability) with init/2 facts for the start state,
%   and the goal as facts of part base: goal_on(B,L) for on/tower goals, goal_one_tower for
%   stack_all. Facts let clingo ground only what can happen from this start to this goal.

#program base.
#defined goal_on/2.
#defined goal_one_tower/0.
#defined pruned/2.
candidate(B,L) :- block(B), loc(L), B != L, not pruned(B,L).
#show occurs/2.

#program step(t).
% Choose at most one action per step; -occurs (executability, rules) excludes a put.
{ occurs(put(B,L),t-1) : candidate(B,L) } 1.

% With rules that read the step (the planner adds this part only then), a shortest plan may have to
% wait, and puts at waiting steps could be anything harmless: among the shortest, take one with the
% fewest puts. Without such rules every shortest plan puts at every step, so no optimisation is needed.
#program minimal_puts(t).
#minimize { 1,B,L,t : occurs(put(B,L),t-1) }.

#program check(t).
#external query(t).
:- query(t), goal_on(B,L), not holds(on(B,L),t).
% stack_all: one tower of every block, i.e. exactly one block stands on the table.
:- query(t), goal_one_tower, holds(on(B1,table),t), holds(on(B2,table),t), B1 < B2.
