% The paper's path_constraints(t,k) program for Revise-and-Augment (section 6, appendix B),
% as printed. The controller adds the facts
%   old_agent(A)              A was in the environment before a change,
%   path(A,X,I)               X is the I-th vertex of A's path (waits removed), and
%   path_pair_count(A,X,Y,C)  X, Y (X != Y) are consecutive C times in A's path,
% taken from the plan A had when it first became old: its whole path, from its start time, since
% the pairs below are counted over the whole plan, executed prefix included. It grounds this part
% for the current makespan t and the time k of the last change, and assigns path_query(t,k); when
% the makespan grows it releases path_query(t-1,k) and grounds the part again for t.

#defined old_agent/1.
#defined path/3.
#defined path_pair_count/4.

#program path_constraints(t,k).
#external path_query(t,k). % rescheduling of the plan starts at time k

% every two consecutive and different vertex pair in the plan forms a plan pair
plan_pair(A,X,Y,t,k) :- plan(A,T-1,X), plan(A,T,Y), X!=Y,
                         old_agent(A), path_query(t,k).

% number of occurrences of each pair in the plan are counted
plan_pair_count(A,X,Y,C1,t,k):- C1 = #count{X,Y,T: plan(A,T-1,X), plan(A,T,Y),
                                 X!=Y}, plan_pair(A,X,Y,t,k), old_agent(A),
                                  path_query(t,k).

% the number of occurrences of a pair in the plan and
% the number of occurrences of a pair in the path should be the same
:- plan_pair_count(A,X,Y,C1,t,k), path_pair_count(A,X,Y,C), C1!=C,
    old_agent(A), path_query(t,k).

% every vertex appearing in the plan should also appear in the path
:- plan(A,_,X), not path(A,X,_), old_agent(A), path_query(t,k).

% every vertex appearing in the path should also appear in the plan
:- not plan(A,_,X), path(A,X,_), old_agent(A), path_query(t,k).
