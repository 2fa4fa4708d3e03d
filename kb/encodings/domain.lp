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
%   kb_overridden(B,t)       a learned causal law says where the put at t-1 leaves B (part effect(t))
% Needs
%   block/1 facts and the statics (written by kb/program.py); init(B,L), the state at step 0,
%   as facts (the planner's one start state) or as externals (legal.lp's part state_externals,
%   for a program ground once and queried on many states); occurs/2 from a planning module
%   (planning.lp) for steps t > 0.
% Parts: base, state(t) and state_constraint(t) for every t >= 0, valid(0), step(t) for every
% t >= 1 (inertia at t reads -holds at t, so a planner grounds state_constraint at every step),
% and effect(t) with the laws part for every t >= 1 when there are causal laws.
%
% Causal laws (CONTRACT section 2c). The paper's causal law "put(B,L) causes on(B,L)" is the
% intended effect, a default: it holds unless a learned causal law says where the put leaves B.
% kb/program.py rewrites a law holds(on(X,L),I+1) :- occurs(put(X,Y),I), ... into
% kb_effect(X,L,t) (part laws(t), instantiated with the put at t-1); part effect(t) makes
% kb_effect(B,L,t) the outcome on(B,L) and blocks the default through kb_overridden(B,t).
% Without laws nothing derives kb_overridden, so the default is the plain causal law (clingo
% drops the "not kb_overridden" when grounding: no cost). A put whose laws leave no state of
% the vocabulary is impossible (no answer set through it): two laws that disagree on where B
% lands, B on itself, or B on a block that carries another at t-1. Planning therefore uses a
% law only where it is sure of one outcome; KnowledgeBase.predict answers None for such puts.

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
% Causal law, a default: put(B,L) causes on(B,L), unless a learned causal law overrides it.
holds(on(B,L),t) :- occurs(put(B,L),t-1), not kb_overridden(B,t).
% Inertia: on(B,L) persists unless the state constraint says otherwise.
holds(on(B,L),t) :- holds(on(B,L),t-1), not -holds(on(B,L),t).

#program effect(t).
% Learned causal laws: the put at t-1 leaves B on L (kb_effect/3 from the laws part), not on its target.
kb_overridden(B,t) :- kb_effect(B,_,t).
holds(on(B,L),t) :- kb_effect(B,L,t).
% A law's outcome must be one state of the vocabulary.
:- kb_effect(B,L1,t), kb_effect(B,L2,t), L1 < L2.
:- kb_effect(B,B,t).
:- kb_effect(B,L,t), block(L), holds(on(B2,L),t-1), B2 != B.
