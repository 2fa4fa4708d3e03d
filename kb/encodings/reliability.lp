% Outcome probabilities (CONTRACT section 2d): the success rate of a put, and planning for reliability.
%
% Provides, with part rates(t) (t >= 0): kb_low(A,P,t), the success rate in whole percent of the
%   put A at step t when an outcome probability applies: the lowest P of those that do (a put no
%   rule speaks of succeeds with 100, and has no kb_low). With part reliability(t) (t >= 1): weak
%   constraints on the put at t-1, and kb_chosen_rate(P,t-1) (shown), the rate of the planned put.
% Needs domain.lp (holds/2 at t), the rates part (kb/program.py: kb_rate(put(X,Y),P,t) from the
%   rules p_success(put(X,Y),P,I) :- body.), and for reliability(t) planning.lp (occurs/2) and the
%   facts kb_weight(P,W) of part base, W = round(-1000 ln(P/100)) for each rate 0 < P < 100 in the
%   rules (kb/knowledge_base.py writes them: clingo has no logarithm). With part better(k,z,w,n):
%   a constraint, switched on by the external kb_bound(k), that keeps only the plans strictly better
%   than one with z puts of rate 0, summed weight w and n puts (n = 0: the puts are not compared).
%
% The product of the success rates of a plan is highest when the sum of -ln(P/100) over its puts
% is lowest: priority 1 minimises that sum in thousandths (rounded per put; 100 % weighs 0). A put
% with rate 0 can never succeed; ln 0 has no weight, so priority 2, above it, minimises the number
% of such puts: a plan through one is taken only when every plan within the slack has one (its
% success probability is 0). The planner finds the shortest horizon with these weak constraints
% ignored (clingo's opt-mode ignore), then optimises that horizon and the longer ones of its slack,
% each bounded by the best plan so far through part better(k,z,w,n) for the horizon it is ground
% at (its aggregates read the puts of the steps ground so far), switched off afterwards. (clingo's
% own initial bound, opt-mode=opt,<bounds>, lists the priority levels in order, but clasp drops a
% level without literals left after a solve, so the levels of the next horizon need not align.)

#program rates(t).
kb_lower(A,P,t) :- kb_rate(A,P,t), kb_rate(A,Q,t), Q < P.
kb_low(A,P,t) :- kb_rate(A,P,t), not kb_lower(A,P,t).

#program reliability(t).
kb_chosen_rate(P,t-1) :- occurs(A,t-1), kb_low(A,P,t-1).
:~ kb_chosen_rate(0,t-1). [1@2,t]
:~ kb_chosen_rate(P,t-1), kb_weight(P,W). [W@1,t]
#show kb_chosen_rate/2.

#program better(k,z,w,n).
#external kb_bound(k).
% strictly better, lexicographically: fewer puts of rate 0; or as few and a lower weight; or neither
% more and fewer puts (bounded aggregates: clasp propagates them as weight constraints)
kb_improves(k) :- #count { T : kb_chosen_rate(0,T) } < z.
kb_improves(k) :- #count { T : kb_chosen_rate(0,T) } <= z, #sum { W,T : kb_chosen_rate(P,T), kb_weight(P,W) } < w.
kb_improves(k) :- #count { T : kb_chosen_rate(0,T) } <= z, #sum { W,T : kb_chosen_rate(P,T), kb_weight(P,W) } <= w,
                  #count { T : occurs(_,T) } < n.
:- kb_bound(k), not kb_improves(k).
