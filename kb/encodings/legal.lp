% Legal actions in one state, for KnowledgeBase.legal_actions and .forbids.
%
% Provides legal(B,L): put(B,L) is allowed at step 0 by the domain's executability conditions
%   and every known or learned rule; shows legal/2 and kb_ruled_out/2 (the puts the rules
%   alone forbid, without the domain's conditions).
% Needs domain.lp parts base and state(0), and the rules part (kb/program.py) at 0. Not valid(0):
%   the knowledge base checks each state in Python (one place per block, no cycles) instead.
%   The state comes as init/2 facts, or as the externals of part state_externals, which the
%   knowledge base grounds once per scene and then switches from state to state.

#program state_externals.
#external init(B,L) : block(B), loc(L), B != L.

#program legal(t).
legal(B,L) :- block(B), loc(L), B != L, not -occurs(put(B,L),t).
#show legal/2.
#show kb_ruled_out/2.
