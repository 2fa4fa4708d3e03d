% Goal-directed redundant constraints for the plain blocks world (no rules at all), for
% on and tower goals. They keep at least one shortest plan because the table is always
% free and no put is forbidden beyond the domain's conditions:
%  * a block whose goal chain down to the table holds ("well placed") never moves;
%  * a put onto a block is a goal put, onto a well-placed block when the target's own
%    goal chain is given (any other put onto a block can go to the table instead).
% With rules (which may forbid puts onto the table) the knowledge base leaves this out.
%
% Provides pruned/2 and specified/1 (base), wp/2 (goal_state(t), t >= 0) and constraints on
%   the put at t-1 (goal_step(t), t >= 1). Needs domain.lp and planning.lp (goal_on/2 and
%   goal_one_tower as facts, so pruned/2 is known when grounding and the planner's choice
%   leaves those puts out).

#program base.
pruned(B,L) :- block(B), block(L), B != L, not goal_on(B,L), not goal_one_tower.
specified(B) :- goal_on(B,table).
specified(B) :- goal_on(B,L), block(L), specified(L).

#program goal_state(t).
wp(B,t) :- goal_on(B,table), holds(on(B,table),t).
wp(B,t) :- goal_on(B,L), block(L), holds(on(B,L),t), wp(L,t).

#program goal_step(t).
:- occurs(put(B,_),t-1), wp(B,t-1).
:- occurs(put(B,L),t-1), block(L), specified(L), not wp(L,t-1), not goal_one_tower.
