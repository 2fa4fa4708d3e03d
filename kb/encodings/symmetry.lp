% Symmetry breaking among interchangeable blocks, for stack_all goals (one tower, any order).
%
% Blocks are interchangeable when they have the same attributes, stand alone on the table in
% the start state (on the table, nothing on them), and no rule names them apart (no rule
% mentions them, and no rule orders block names with <). Swapping two of them maps the start
% state, the goal and every rule onto themselves, so a plan with the two swapped is a plan of the
% same length that ends in the final tower with the two swapped. Hence among the shortest plans
% there is one whose final tower holds the interchangeable blocks of each class in name order
% (clingo's term order), bottom to top, and only such plans are looked for. prune.lp's normal
% form keeps a shortest plan to every final state (it reorders and merges puts, never changing
% where they lead), so the two together keep a shortest plan.
%
% The final tower is guessed as positions sym_pos(B,P), P = 1 (on the table) .. number of
% blocks; the goal test at the queried horizon reads the state off them, as for a tower goal,
% which lets clingo propagate far better than "exactly one block on the table" does. (When all
% blocks are interchangeable, the knowledge base plans for the tower in name order instead.)
%
% Provides sym_pos/2 (part base) and the goal test on it (part symmetry(t), t >= 0).
% Needs domain.lp and planning.lp (query/1, goal_one_tower), and sym_next(A,B) facts (part
%   base): A and B are interchangeable and A comes just before B in term order.

#program base.
sym_place(1..N) :- N = #count { B : block(B) }.
1 { sym_pos(B,P) : sym_place(P) } 1 :- block(B).
1 { sym_pos(B,P) : block(B) } 1 :- sym_place(P).
% the interchangeable blocks of a class in name order, bottom to top
:- sym_next(A,B), sym_pos(A,P), sym_pos(B,Q), Q < P.

#program symmetry(t).
:- query(t), sym_pos(B,1), not holds(on(B,table),t).
:- query(t), sym_pos(B,P+1), sym_pos(L,P), not holds(on(B,L),t).
