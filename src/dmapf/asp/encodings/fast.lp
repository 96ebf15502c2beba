% dmapf's default ("fast") encoding of MAPF and D-MAPF stages for multi-shot clingo.
%
% Same meaning as the paper's encoding (encodings/paper/), built so that grounding is small:
%  * an agent A gets an atom at(s,A,N,T) only for nodes N it can reach by time T from where it
%    is at the stage's start and from which it can still reach its goal by the horizon h
%    (dstart/dgoal: breadth-first distances computed once per agent and stage by the driver);
%  * raising the horizon from h-1 to h adds only the band of new (node, time) cells with
%    T = h - dgoal(N): step(s,h) grounds just that band, and every constraint below is either
%    complete when grounded or re-grounded for the cells that the band touches (a stronger copy;
%    the older, weaker copy stays valid), so no rule of an earlier step is ever wrong later;
%  * positions need no "exactly one" rule: a position is a choice that must follow a position
%    at T-1 (support), at most one successor of a position is chosen, and the goal check at h
%    needs an unbroken chain back to the start;
%  * conflicts are cardinality constraints of linear size per vertex, per edge and per time.
%
% Stage s is one solve of the online framework (s=0 the initial MAPF; s>0 after a change at
% time K = stagetime(s,K)). Nodes are grid vertices (integers y*width+x), an agent's waiting
% place outside the grid o(A) (at_start: wait), or p(s,A,I), the I-th vertex of an old agent's
% remaining path (Revise-and-Augment). vx(N,V) maps a node to the vertex it occupies.

#program base.
% link(M,N): a move between 4-neighbours M and N of the grid; vx(V,V): V is a grid vertex.
% Both are given by the driver as facts, with the settings: stay or vanish, soc, sop, following.
#show at/4.

#program stage(s).
#external active(s).
link(s,M,N) :- link(M,N).
link(s,V,V) :- vx(V,V).
link(s,o(A),o(A)) :- waitjoin(s,A).
link(s,o(A),N) :- waitjoin(s,A), start(s,A,N).
vx(p(s,A,I),V) :- pathnode(s,A,I,V).
link(s,p(s,A,I),p(s,A,I)) :- pathnode(s,A,I,_).
link(s,p(s,A,I),p(s,A,I+1)) :- pathnode(s,A,I,_), pathnode(s,A,I+1,_).

#program step(s,h).
% the band of cells that horizon h adds
newcell(s,h,A,N,T) :- dgoal(s,A,N,D), dstart(s,A,N,S), stagetime(s,K), T = h-D, T >= K+S.
cell(s,A,N,T) :- newcell(s,h,A,N,T).

% the start position at the stage's time, then a choice of position at every later time
at(s,A,N,K) :- newcell(s,h,A,N,K), stagetime(s,K), active(s).
{ at(s,A,N,T) } :- newcell(s,h,A,N,T), stagetime(s,K), T > K, active(s).

% support: a position follows a position at T-1 through a link (in vanish mode not from the
% goal: the agent disappeared there). Complete when grounded: a later band never adds a
% predecessor to an existing cell, since dgoal differs by at most one along a link.
:- at(s,A,N,T), newcell(s,h,A,N,T), stagetime(s,K), T > K,
   not at(s,A,M,T-1) : cell(s,A,M,T-1), link(s,M,N), not vanishgoal(s,A,M).

% at most one successor of a position (so at most one position per time, by induction)
succ(s,h,A,M,T-1) :- newcell(s,h,A,N,T), cell(s,A,M,T-1), link(s,M,N).
:- succ(s,h,A,M,T-1), at(s,A,M,T-1), 2 { at(s,A,N,T) : cell(s,A,N,T), link(s,M,N) }.

% no obstacles: cells are never created on blocked vertices (dstart is undefined there).
% Tunnels as constraints (tc): an old agent never visits a vertex forbidden to it.
:- newcell(s,h,A,N,T), at(s,A,N,T), vx(N,V), forbidden(s,A,V).

% vertex conflicts: at most one agent on a vertex at a time
vt(s,h,V,T) :- newcell(s,h,_,N,T), vx(N,V).
:- vt(s,h,V,T), 2 { at(s,A,N,T) : cell(s,A,N,T), vx(N,V) }.

% swapping conflicts: at most one traversal of an edge {U,V} between T-1 and T
pair(s,h,A,M,N,T) :- newcell(s,h,A,N,T), cell(s,A,M,T-1), link(s,M,N), M != N.
pair(s,h,A,M,N,T) :- newcell(s,h,A,M,T-1), cell(s,A,N,T), link(s,M,N), M != N.
mv(s,A,M,N,T) :- pair(s,h,A,M,N,T), at(s,A,M,T-1), at(s,A,N,T).
mvc(s,A,M,N,T) :- pair(s,h,A,M,N,T).
ev(s,h,U,V,T) :- pair(s,h,_,M,N,T), vx(M,U), vx(N,V), U < V.
ev(s,h,V,U,T) :- pair(s,h,_,M,N,T), vx(M,U), vx(N,V), U > V.
:- ev(s,h,U,V,T), 2 { mv(s,A,M,N,T) : mvc(s,A,M,N,T), vx(M,U), vx(N,V);
                      mv(s,B,M,N,T) : mvc(s,B,M,N,T), vx(M,V), vx(N,U) }.

% following conflicts (optional): no agent enters a vertex that another agent left at the same
% step; an agent that vanished at T-1 or was outside at T-1 is not present at both times.
fv(s,h,V,T) :- following, vt(s,h,V,T).
fv(s,h,V,T+1) :- following, vt(s,h,V,T).
:- fv(s,h,V,T), stagetime(s,K), T > K,
   2 #count { A : at(s,A,N,T-1), cell(s,A,N,T-1), vx(N,V), not vanishgoal(s,A,N);
              A : at(s,A,N,T), cell(s,A,N,T), vx(N,V), not at(s,A,o(A),T-1) }.

#program check(s,h).
#external query(s,h).
% stay: every agent is at its goal at the horizon
:- query(s,h), stay, agent(s,A), goal(s,A,N), not at(s,A,N,h).
% vanish: every agent has reached its goal by the horizon
reached(s,A,h) :- vanish, goal(s,A,N), at(s,A,N,T), cell(s,A,N,T), T <= h.
:- query(s,h), vanish, agent(s,A), not reached(s,A,h).

% sum of costs (stay): an agent is done at T when it is on its goal from T to h; it costs every
% inside time before that. home(s,A,R): on its goal at the stage's start since time R < K.
done(s,A,h,h) :- stay, soc, goal(s,A,N), at(s,A,N,h).
done(s,A,T,h) :- stay, soc, done(s,A,T+1,h), goal(s,A,N), at(s,A,N,T), stagetime(s,K), T >= K.
#minimize { 1,A,T : query(s,h), stay, soc, agent(s,A), at(s,A,N,T), cell(s,A,N,T), vx(N,_),
                    T < h, not done(s,A,T,h);
            K-R,A,home : query(s,h), stay, soc, home(s,A,R), stagetime(s,K), not done(s,A,K,h) }.
% sum of costs (vanish): every inside time after the stage's start until the goal
#minimize { 1,A,T : query(s,h), vanish, soc, at(s,A,N,T), cell(s,A,N,T), vx(N,_), stagetime(s,K),
                    T > K }.
% sum of path lengths: every move
#minimize { 1,A,T : query(s,h), sop, mv(s,A,M,N,T), mvc(s,A,M,N,T), vx(M,_) }.

% a bound tau on the cost (the driver passes bound(s,B) with B = tau - the cost already fixed)
:- query(s,h), stay, soc, bound(s,B),
   #sum { 1,A,T : agent(s,A), at(s,A,N,T), cell(s,A,N,T), vx(N,_), T < h, not done(s,A,T,h);
          K-R,A,home : home(s,A,R), stagetime(s,K), not done(s,A,K,h) } > B.
:- query(s,h), vanish, soc, bound(s,B),
   #sum { 1,A,T : at(s,A,N,T), cell(s,A,N,T), vx(N,_), stagetime(s,K), T > K } > B.
:- query(s,h), sop, bound(s,B), #sum { 1,A,T : mv(s,A,M,N,T), mvc(s,A,M,N,T), vx(M,_) } > B.

