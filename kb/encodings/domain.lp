% The tabletop domain: the system description of Sridharan & Rainge (2014), section 3.2,
% translated to ASP, one program part per time step so clingo can ground it incrementally.
%
% Provides
%   loc/1                    the table and every block
%   holds(on(B,L),t)         the inertial fluent: block B rests on location L at step t
%   -holds(on(B,L),t)        from the state constraint "a block is in one place"
%                            (part state_constraint(t))
%   clear(L,t), covered(L,t) defined fluents, closed world (clear unless something rests on it)
%   above(B,L,t)             defined fluent, recursive (checked on the given state, step 0)
%   -occurs(put(B,L),t)      the domain's executability conditions
%   holds/2 at step t>0      from the causal law and inertia, given occurs(put(B,L),t-1)
% Needs
%   block/1 facts and the statics (written by kb/program.py); init(B,L), the state at step 0,
%   as facts (the planner's one start state) or as externals (legal.lp's part state_externals,
%   for a program ground once and queried on many states); occurs/2 from a planning module
%   (planning.lp) for steps t > 0.
% Parts: base, state(t) and state_constraint(t) for every t >= 0, valid(0), step(t) for every
% t >= 1 (inertia at t reads -holds at t, so a planner grounds state_constraint at every step).

#program base.
loc(table).
loc(B) :- block(B).
holds(on(B,L),0) :- init(B,L).

#program state(t).
step(t).
% Defined fluents under the closed world assumption: a block is clear unless something
% rests on it; the table is always clear.
covered(L,t) :- holds(on(_,L),t), block(L).
clear(L,t) :- loc(L), not covered(L,t).
% Executability conditions: impossible put(B,L) if ...
-occurs(put(B,L),t) :- block(B), loc(L), B != L, not clear(B,t).   % ... B is not clear
-occurs(put(B,L),t) :- block(B), block(L), B != L, not clear(L,t). % ... the block L is not clear
-occurs(put(B,B),t) :- block(B).                                 % ... onto itself
-occurs(put(B,L),t) :- holds(on(B,L),t).                         % ... where B already is

#program state_constraint(t).
% State constraint: a block is in one place (this also ends inertia when a block moves).
% Its own part: a program that only reads one given state (legal.lp) has no use for it.
-holds(on(B,L),t) :- holds(on(B,L2),t), loc(L), L != L2.

#program valid(t).
% Reality checks on a given state: every block is somewhere, and no block is above itself
% (the executability conditions keep both true after every put, so step 0 suffices).
above(B,L,t) :- holds(on(B,L),t).
above(B,L,t) :- holds(on(B,B2),t), above(B2,L,t).
:- above(B,B,t).
located(B,t) :- holds(on(B,_),t).
:- block(B), not located(B,t).

#program step(t).
% Causal law: put(B,L) causes on(B,L).
holds(on(B,L),t) :- occurs(put(B,L),t-1).
% Inertia: on(B,L) persists unless the state constraint says otherwise.
holds(on(B,L),t) :- holds(on(B,L),t-1), not -holds(on(B,L),t).
