% The paper's newAgent(a,i,g,k) program (section 4 and appendix B), grounded once per agent a
% joining at time k, at its initial location i with goal g.
%
% The fix for the break of the listing (marked "fix" below). As printed, the swap rule derives
% plan_to(X,Y,T,k). For a join at k = 0 these are the very atoms plan_to(X,Y,T,0) that step(T)
% already defined for the old agents in an earlier solving step, and clingo refuses them:
%     redefinition of atom <'plan_to(2,3,2,0)',63>
% (atoms defined before a solve call cannot get new rules afterwards). For k >= 1 the listing's
% atoms only clash with each other, between newAgent parts of the same k, which are grounded
% together, before one solve, so clingo accepts them. The smallest change that keeps the meaning
% names the part that derives the atom by its agent a instead of its time k: agent ids are
% positive, so plan_to(X,Y,T,a) never meets step's plan_to(X,Y,T,0) nor another agent's atoms,
% and the swap constraint reads the fourth argument as "_" anyway.
%
% Two more deviations, for tunnels in the generate rules (TG): the listing's TG variant of the
% move rule writes tunnel(A,Y) with a variable A that is local to the condition, which would let
% a move to Y whenever Y is in *any* agent's tunnel; it is tunnel(a,Y) here. And the joining
% agent's own tunnel externals are declared here (all vertices, true from the start), as base
% declares them for the agents of the initial instance: a new agent's moves are not restricted.

#defined tunnels_in_generate/0.

#program newAgent(a,i,g,k).
agent(a).
init(a,i). % initial location of a
goal(a,g). % goal location of a

% base case of the recursive plan definition, initial step starts from time k
plan(a,k,X) :- init(a,X), agent(a).

% recursive plan generation until the current makespan for agent a,
% time(T) is defined up to makespan in the existing ground program
{plan(a,T,X)}1 :- plan(a,T-1,X), agent(a), time(T), T >= k.
{plan(a,T,Y): edge(X,Y)}1 :- plan(a,T-1,X), agent(a), time(T), T >= k, not tunnels_in_generate.
% TG (appendix B): the move rule above, with Y in a's tunnel
{plan(a,T,Y): edge(X,Y), tunnel(a,Y)}1 :- plan(a,T-1,X), agent(a), time(T), T >= k,
                                          tunnels_in_generate.
#external tunnel(a,X) : vertex(X), tunnels_in_generate. [true]

% the agent a is at exactly one vertex at each time step
:- {plan(a,T,X): vertex(X)}0, agent(a), time(T), T >= k.
:- 2{plan(a,T,X): vertex(X)}, agent(a), time(T), T >= k.

% no two agents are at the same vertex at time T. (includes all agents)
:- 2{plan(A,T,X): agent(A)}, vertex(X), time(T), T >= k.

% no swapping between times T-1 and T (includes all agents)
% fix: the fourth argument is a, not k (see the top of this file)
plan_to(X,Y,T,a) :- plan(a,T-1,X), plan(a,T,Y), edge(X,Y), agent(a),
                    time(T), T>=k.
:- plan_to(X,Y,T,_), plan_to(Y,X,T,_), time(T), T>=k.

% agent a has reached its goal until time T if it visits its goal earlier
goal_reached(a,T) :- goal(a,X), plan(a,T,X), agent(a), time(T), T>=k.
goal_reached(a,T) :- goal_reached(a,T-1), time(T), T>=k.

% checks whether a reached its goal until the current time
% similar to check program
:- not goal_reached(a,T), agent(a), query(T).
:- not goal(a,X), plan(a,T,X), agent(a), query(T).
