% dmapf's default ("fast") encoding of MAPF and D-MAPF stages for multi-shot clingo.
%
% Same meaning as the paper's encoding (encodings/paper/), built so that grounding is small:
%  * an agent A gets an atom at(s,h,A,N,T) only for nodes N it can reach by time T from where
%    it is at the stage's start K and from which it can still reach its goal by the horizon h:
%    dstart/dgoal are breadth-first distances computed once per agent and stage by the driver,
%    so a cell (N,T) exists iff K + dstart(N) <= T <= h - dgoal(N);
%  * that pruning depends on h, so step(s,h) grounds the whole pruned window of stage s for
%    horizon h, guarded by the external query(s,h): the driver raises h from the stage's lower
%    bound and releases query(s,h) before trying h+1, which switches that copy off for good.
%    (A band-incremental variant that shared layers across horizons re-grounded its conflict
%    aggregates over ever-growing domains and was slower: see docs/benchmarks.md.)
%  * positions need no "exactly one per time" rule: from each position exactly one move (or
%    wait) is chosen, and conflicts are counting constraints of linear size per vertex, per
%    edge and per time.
%
% Stage s is one solve of the online framework (s=0 the initial MAPF; s>0 after a change at
% time K = stagetime(s,K)). Nodes are grid vertices (integers y*width+x), an agent's waiting
% place outside the grid o(A) (at_start: wait), or p(s,A,I), the I-th vertex of an old agent's
% remaining path (Revise-and-Augment). vx(N,V) maps a node to the vertex it occupies.

#program base.
% link(M,N): a move between 4-neighbours M and N of the grid; vx(V,V): V is a grid vertex.
% Both are given by the driver as facts, with the settings: stay or vanish, soc, sop, following.
#show at/5.

#program stage(s).
link(s,M,N) :- link(M,N).
link(s,V,V) :- vx(V,V).
link(s,o(A),o(A)) :- waitjoin(s,A).
link(s,o(A),N) :- waitjoin(s,A), start(s,A,N).
vx(p(s,A,I),V) :- pathnode(s,A,I,V).
% the same relations indexed the other way round: the grounder looks them up by their first
% arguments, so lookups by the target node or the vertex need these
xv(s,V,N) :- vx(N,V), vx(V,V).
xv(s,V,p(s,A,I)) :- pathnode(s,A,I,V).
knil(s,N,M) :- link(s,M,N).
link(s,p(s,A,I),p(s,A,I)) :- pathnode(s,A,I,_).
link(s,p(s,A,I),p(s,A,I+1)) :- pathnode(s,A,I,_), pathnode(s,A,I+1,_).

#program step(s,h).
#external query(s,h).

% the cells of horizon h
cell(s,h,A,N,T) :- dstart(s,A,N,S), dgoal(s,A,N,D), stagetime(s,K), T = K+S..h-D.

% the start position at the stage's time; then from every position one move (or wait) to a
% cell at the next time: exactly one until the horizon, or in vanish mode until the goal, where
% the agent disappears. A position is only ever reached by a move from a position, so each
% agent has one position per time, all chained back to its start.
at(s,h,A,N,K) :- stagetime(s,K), cell(s,h,A,N,K), query(s,h).
1 { go(s,h,A,M,N,P+1) : link(s,M,N), cell(s,h,A,N,P+1) } 1 :-
    cell(s,h,A,M,P), P < h, at(s,h,A,M,P), not vanishgoal(s,A,M).
at(s,h,A,N,T) :- go(s,h,A,_,N,T).

% no obstacles: cells are never created on blocked vertices (dstart is undefined there).
% Tunnels as constraints (tc): an old agent never visits a vertex forbidden to it.
:- forbidden(s,A,V), xv(s,V,N), cell(s,h,A,N,T), at(s,h,A,N,T).

% vertex conflicts: at most one agent on a vertex at a time
vt(s,h,V,T) :- cell(s,h,_,N,T), vx(N,V).
:- vt(s,h,V,T), #count { A : xv(s,V,N), at(s,h,A,N,T) } >= 2.

% swapping conflicts: at most one traversal of an edge {U,V} between T-1 and T
ev(s,h,U,V,T) :- cell(s,h,A,N,T), knil(s,N,M), M != N, cell(s,h,A,M,T-1), vx(M,U), vx(N,V), U < V.
:- ev(s,h,U,V,T), #count { A,M,N : xv(s,U,M), xv(s,V,N), go(s,h,A,M,N,T);
                           A,M,N : xv(s,V,M), xv(s,U,N), go(s,h,A,M,N,T) } >= 2.

% following conflicts (optional): no agent enters a vertex that another agent left at the same
% step; an agent that vanished at T-1 or was outside at T-1 is not present at both times.
:- following, vt(s,h,V,T), stagetime(s,K), T > K,
   2 #count { A : xv(s,V,N), cell(s,h,A,N,T-1), at(s,h,A,N,T-1), not vanishgoal(s,A,N);
              A : xv(s,V,N), cell(s,h,A,N,T), at(s,h,A,N,T), not at(s,h,A,o(A),T-1) }.

% stay: every agent is at its goal at the horizon
:- query(s,h), stay, agent(s,A), goal(s,A,N), not at(s,h,A,N,h).
% vanish: every agent has reached its goal by the horizon
reached(s,h,A) :- vanish, goal(s,A,N), cell(s,h,A,N,T), at(s,h,A,N,T).
:- query(s,h), vanish, agent(s,A), not reached(s,h,A).

% sum of costs (stay): an agent is done at T when it is on its goal from T to h; it costs every
% inside time before that. home(s,A,R): on its goal at the stage's start since time R < K.
done(s,h,A,h) :- stay, soc, goal(s,A,N), at(s,h,A,N,h).
done(s,h,A,T) :- stay, soc, done(s,h,A,T+1), goal(s,A,N), cell(s,h,A,N,T), at(s,h,A,N,T).
#minimize { 1,A,T : query(s,h), stay, soc, vx(N,_), cell(s,h,A,N,T), at(s,h,A,N,T), T < h, not done(s,h,A,T);
            K-R,A,home : query(s,h), stay, soc, home(s,A,R), stagetime(s,K), not done(s,h,A,K) }.
% sum of costs (vanish): every inside time after the stage's start until the goal
#minimize { 1,A,T : query(s,h), vanish, soc, vx(N,_), cell(s,h,A,N,T), at(s,h,A,N,T), stagetime(s,K), T > K }.
% sum of path lengths: every move
#minimize { 1,A,T : query(s,h), sop, go(s,h,A,M,N,T), M != N }.

% a bound tau on the cost (the driver passes bound(s,B) with B = tau - the cost already fixed)
:- query(s,h), stay, soc, bound(s,B),
   #sum { 1,A,T : vx(N,_), cell(s,h,A,N,T), at(s,h,A,N,T), T < h, not done(s,h,A,T);
          K-R,A,home : home(s,A,R), stagetime(s,K), not done(s,h,A,K) } > B.
:- query(s,h), vanish, soc, bound(s,B),
   #sum { 1,A,T : vx(N,_), cell(s,h,A,N,T), at(s,h,A,N,T), stagetime(s,K), T > K } > B.
:- query(s,h), sop, bound(s,B), #sum { 1,A,T : go(s,h,A,M,N,T), M != N } > B.
