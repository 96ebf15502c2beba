% The paper's multi-shot MAPF program (appendix B): base, step(t), check(t).
%
% Instance facts (vertex/1, edge/2, agent/1, init/2, goal/2) are added by the controller;
% vertices are (X,Y) tuples, X the column and Y the row.
%
% Two deviations from the listing, both marked "deviation" below:
%  1. goal_reached(A,0) is defined in base: the listing defines goal_reached/2 only in step(t)
%     (t >= 1), so check(0) could never hold and an instance whose agents all start at their
%     goals got makespan 1 instead of 0.
%  2. Revise-and-Augment-in-Tunnels with tunnels in the generate rules (section 6, "TG") replaces
%     the move choice rule by one that also requires tunnel(A,Y). Both rules are written here, one
%     beside the other, and the fact tunnels_in_generate (tunnels_generate.lp) selects which one
%     the grounder keeps: without it the listing's rule is the only one left after grounding.

#defined tunnels_in_generate/0.
#defined tunnel/2.

#program base.
time(0).

% agent A is at its initial location X at time 0
plan(A,0,X):- init(A,X), agent(A).

% deviation 1: an agent that starts at its goal has reached it at time 0
goal_reached(A,0) :- goal(A,X), plan(A,0,X), agent(A).

#program step(t).
time(t).

% agent A can stay at its current location or
% move to an adjacent vertex at time t
{plan(A,t,X)}1 :- plan(A,t-1,X), agent(A).
{plan(A,t,Y): edge(X,Y)}1 :- plan(A,t-1,X), agent(A), not tunnels_in_generate.
% deviation 2 (TG, appendix B): the move rule above, with Y in A's tunnel
{plan(A,t,Y): edge(X,Y), tunnel(A,Y)}1 :- plan(A,t-1,X), agent(A), tunnels_in_generate.

% each agent has exactly one location at time t
:- {plan(A,t,X): vertex(X)}0, agent(A).
:- 2{plan(A,t,X): vertex(X)}, agent(A).

% no two agents are at the same vertex at time t.
:- 2{plan(A,t,X): agent(A)}, vertex(X), time(t).

% no two agents can swap their locations between times t-1 and t
plan_to(X,Y,t,0) :- plan(A,t-1,X), plan(A,t,Y), edge(X,Y), agent(A).
:- plan_to(X,Y,t,_), plan_to(Y,X,t,_).

% if an agent visits its goal at t, then that agent has reached its goal
goal_reached(A,t) :- goal(A,X), plan(A,t,X), agent(A).

% if an agent has reached its goal at t-1, then it reached its goal at t
goal_reached(A,t) :- goal_reached(A,t-1).

#program check(t).
#external query(t).

% there cannot be an agent that did not reach its goal until time t
:- not goal_reached(A,t), agent(A), query(t).

% last step of the plan of each agent is its goal,
% allowing the agents to leave their goals and come back at the end
:- not goal(A,X), plan(A,t,X), agent(A), query(t).
