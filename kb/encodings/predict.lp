% The outcome of one put that causal laws predict (KnowledgeBase.predict, CONTRACT section 2c).
%
% Provides kb_effect(B,L,1) (shown): the learned causal laws' word on where put(B,_) at step 0
%   leaves B; none means the intended effect. Executability is not asked: a prediction is for
%   any put the gripper can attempt, forbidden or not.
% Needs domain.lp part base (loc/1, holds/2 at 0 from init/2), the scene facts, sizes.lp and
%   the laws part (kb/program.py) at 1. The state and the put come as externals, so the knowledge
%   base grounds this once per rule set and switches from query to query.

#program predict.
#external init(B,L) : block(B), loc(L), B != L.
#external kb_put(B,L) : block(B), loc(L), B != L.
step(0).
occurs(put(B,L),0) :- kb_put(B,L).
#show kb_effect/3.
